"""Characterisation protocols of a model, as labs run them (force–stimulus, sinusoids,
shortening ramps, length steps, release–restretch) and their fits.

Every protocol drives a ``Model`` through its public contract (``simulate`` under a length
and a constant stimulus), so it runs on any model that maps a protocol to a trace. The
steady part of a run is what follows a settling time given in the model's own time unit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..core.errors import HybridloopError
from ..core.phase import steps_for
from ..core.protocol import ConstantStimulus, IsometricLength, Length, SampledLength, SineLength
from ..loops.fourier import fourier_moduli
from ..models.base import Model, SwitchedModel
from ..models.meanfield.model import MeanfieldModel


def isometric_force(model: Model, level: float, offset: float, *, settle: float,
                    average: float, dt: float, seed: int = 0) -> float:
    """Mean force over ``average`` after ``settle``, at constant length and stimulus."""
    if settle < 0 or average <= 0 or dt <= 0:
        raise ValueError(f"settle >= 0, average > 0 and dt > 0 are needed, got settle = "
                         f"{settle}, average = {average}, dt = {dt}")
    t_stop = settle + average
    trace = model.simulate(IsometricLength(offset), ConstantStimulus(level), t_stop=t_stop,
                           dt=dt, seed=seed)
    keep = trace.t >= settle - 1e-9 * t_stop
    return float(np.mean(trace.force[keep]))


@dataclass(frozen=True)
class SinusoidResponse:
    """First-harmonic moduli of the steady response to L = offset + ΔL sin(ωt)."""

    omega: float
    storage: float
    loss: float
    f0: float


def sinusoid_response(model: Model, level: float, offset: float, amplitude: float,
                      omega: float, *, settle: float, cycles: int, samples_per_cycle: int,
                      dt: float, seed: int = 0) -> SinusoidResponse:
    """Storage and loss moduli (``loops.fourier``) of the ``cycles`` cycles after ``settle``.

    The run starts at phase 0 and lasts a whole number of cycles beyond ``settle``; the
    step is ``dt`` or a cycle / ``samples_per_cycle``, whichever is shorter.
    """
    if amplitude <= 0 or omega <= 0 or cycles < 1:
        raise ValueError(f"amplitude > 0, omega > 0 and cycles >= 1 are needed, got "
                         f"{amplitude}, {omega}, {cycles}")
    period = 2 * math.pi / omega
    step = min(dt, period / samples_per_cycle)
    start = math.ceil(settle / period - 1e-9) * period
    t_stop = start + cycles * period
    trace = model.simulate(SineLength(amplitude, omega, offset), ConstantStimulus(level),
                           t_stop=t_stop, dt=step, seed=seed)
    tol = 1e-9 * t_stop
    keep = (trace.t >= start - tol) & (trace.t < t_stop - tol)
    if np.count_nonzero(keep) < 3 * cycles:
        raise HybridloopError(f"the model's trace has {np.count_nonzero(keep)} samples in the "
                              f"last {cycles} cycles at ω = {omega:g}: too few for moduli")
    moduli = fourier_moduli(omega * trace.t[keep], trace.force[keep], amplitude)
    return SinusoidResponse(float(omega), float(moduli.storage[0]), float(moduli.loss[0]),
                            moduli.f0)


@dataclass(frozen=True)
class HillEquation:
    """F(s) = f_max · sⁿ / (s_halfⁿ + sⁿ): the force–pCa curve's Hill equation in s."""

    f_max: float
    half: float
    coefficient: float

    def __call__(self, s: ArrayLike) -> np.ndarray:
        s = np.asarray(s, dtype=float)
        n = self.coefficient
        return self.f_max * s**n / (self.half**n + s**n)


def fit_hill_equation(levels: ArrayLike, forces: ArrayLike) -> HillEquation | None:
    """Least-squares Hill equation through (level, force); None when the points do not
    determine one (fewer than 3 positive levels, or a curve without a half-activation)."""
    from scipy.optimize import least_squares

    s = np.asarray(levels, dtype=float)
    f = np.asarray(forces, dtype=float)
    pos = s > 0
    if np.count_nonzero(pos) < 3 or not np.max(f) > 0:
        return None
    s, f = s[pos], f[pos]
    f_top = float(np.max(f))
    half0 = float(np.interp(0.5 * f_top, np.sort(f), s[np.argsort(f)]))

    def residual(p: np.ndarray) -> np.ndarray:
        return HillEquation(p[0], math.exp(p[1]), math.exp(p[2]))(s) - f

    fit = least_squares(residual, [f_top, math.log(max(half0, 1e-12)), 0.0],
                        x_scale=[f_top, 1.0, 1.0], max_nfev=2000)
    result = HillEquation(float(fit.x[0]), math.exp(fit.x[1]), math.exp(fit.x[2]))
    if not fit.success or not all(map(math.isfinite, (result.f_max, result.half,
                                                      result.coefficient))):
        return None
    return result


def shortening_ramp(offset: float, velocity: float, settle: float, ramp: float,
                    after: float) -> SampledLength:
    """Held at offset + v·ramp until ``settle``, then shortening at ``v`` (> 0), through
    ``offset`` at ``settle + ramp`` and on for ``after``."""
    start = offset + velocity * ramp
    times, values = (settle, settle + ramp + after), (start, offset - velocity * after)
    if settle > 0:
        times, values = (0.0, *times), (start, *values)
    return SampledLength(times, values)


def ramp_force(model: Model, level: float, offset: float, velocity: float, *, settle: float,
               ramp: float, average: float, dt: float, seed: int = 0) -> float:
    """Steady force while shortening at ``velocity`` through ``offset``: the mean force
    over the ``average`` window centred on the time the length passes ``offset``."""
    if velocity < 0 or ramp <= 0 or average < 0 or average > ramp or dt <= 0:
        raise ValueError(f"velocity >= 0, 0 <= average <= ramp and dt > 0 are needed, got "
                         f"velocity = {velocity}, ramp = {ramp}, average = {average}, dt = {dt}")
    after = max(average / 2, 2 * dt)  # samples on both sides of the crossing
    length = shortening_ramp(offset, velocity, settle, ramp, after)
    t_cross = settle + ramp
    t_stop = t_cross + after
    t, force = _run(model, length, ConstantStimulus(level), t_stop, dt, seed)
    if average == 0:
        return float(np.interp(t_cross, t, force))
    tol = 1e-9 * t_stop
    keep = (t >= t_cross - average / 2 - tol) & (t <= t_cross + average / 2 + tol)
    return float(np.mean(force[keep]))


def _run(model: Model, length: Length, stimulus: ConstantStimulus, t_stop: float, dt: float,
         seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(t, force) every dt: a switched model's own system on the reference integrator (its
    Taichi batch takes only sinusoids), any other model's ``simulate``."""
    if isinstance(model, SwitchedModel) and not isinstance(model, MeanfieldModel):
        from ..switched.integrate import integrate

        system = model.system(length, stimulus)
        n = steps_for(t_stop, dt)
        samples = np.linspace(0.0, t_stop, n + 1)[:-1]
        sol = integrate(system, model.initial_state(system), 0.0, t_stop, dt=t_stop / n,
                        samples=samples)
        return sol.t, sol.force
    trace = model.simulate(length, stimulus, t_stop=t_stop, dt=dt, seed=seed)
    return trace.t, trace.force


@dataclass(frozen=True)
class HillHyperbola:
    """(F + a)(v + b) = (F0 + a) b, v > 0 shortening: F(v) = (F0 b − a v)/(v + b)."""

    f0: float
    a: float
    b: float

    @property
    def v_max(self) -> float:
        """The velocity of zero force, F0·b/a."""
        return self.f0 * self.b / self.a

    def __call__(self, v: ArrayLike) -> np.ndarray:
        v = np.asarray(v, dtype=float)
        return (self.f0 * self.b - self.a * v) / (v + self.b)


def fit_hill_hyperbola(velocities: ArrayLike, forces: ArrayLike) -> HillHyperbola | None:
    """Least-squares Hill hyperbola through (v, F); None when it is not determined (fewer
    than 3 velocities, or the points are no hyperbola with a, b > 0)."""
    from scipy.optimize import least_squares

    v = np.asarray(velocities, dtype=float)
    f = np.asarray(forces, dtype=float)
    if v.size < 3 or not np.max(f) > 0:
        return None
    f0 = float(f[np.argmin(v)])
    scale = float(np.max(v)) or 1.0

    def residual(p: np.ndarray) -> np.ndarray:
        return HillHyperbola(p[0], math.exp(p[1]), math.exp(p[2]))(v) - f

    fit = least_squares(residual, [f0, math.log(0.25 * abs(f0) or 1.0), math.log(scale)],
                        x_scale=[abs(f0) or 1.0, 1.0, 1.0], max_nfev=4000)
    result = HillHyperbola(float(fit.x[0]), math.exp(fit.x[1]), math.exp(fit.x[2]))
    if not fit.success or not all(map(math.isfinite, (result.f0, result.a, result.b))):
        return None
    return result


def _held(times: tuple[float, ...], values: tuple[float, ...]) -> SampledLength:
    """A piecewise-linear length through (times, values), the first point dropped when the
    second is at the same time (no hold before the first change)."""
    if times[1] <= times[0]:
        times, values = times[1:], values[1:]
    return SampledLength(tuple(times), tuple(values))


def step_response(model: Model, level: float, offset: float, step: float, *, settle: float,
                  duration: float, recovery: float, dt: float,
                  seed: int = 0) -> tuple[float, float]:
    """(T1, T2) of a quick length step from isometric: the force at the end of the step
    (``duration`` long, after ``settle``) and ``recovery`` later, the length held."""
    if duration <= 0 or recovery <= 0 or dt <= 0:
        raise ValueError(f"duration, recovery and dt must be > 0, got {duration}, {recovery}, "
                         f"{dt}")
    t1 = settle + duration
    t2 = t1 + recovery
    t_stop = t2 + 2 * dt
    length = _held((0.0, settle, t1, t_stop), (offset, offset, offset + step, offset + step))
    t, force = _run(model, length, ConstantStimulus(level), t_stop, dt, seed)
    return float(np.interp(t1, t, force)), float(np.interp(t2, t, force))


@dataclass(frozen=True)
class Redevelopment:
    """A release–restretch run and the single exponential F = f_ss − amplitude·e^(−ktr·τ)
    fitted to the force from the end of the restretch (τ = 0 there) on."""

    t: np.ndarray
    length: np.ndarray
    force: np.ndarray
    restretched: float
    ktr: float | None
    f_ss: float | None
    amplitude: float | None


def release_restretch(model: Model, level: float, offset: float, release: float, *,
                      settle: float, duration: float, hold: float, redevelop: float,
                      dt: float, seed: int = 0) -> Redevelopment:
    """Shorten by ``release`` (> 0) in ``duration``, hold ``hold``, restretch to ``offset``
    in ``duration`` and let the force redevelop for ``redevelop``; fit its rate ktr."""
    if release <= 0 or duration <= 0 or hold < 0 or redevelop <= 0 or dt <= 0:
        raise ValueError(f"release, duration, redevelop and dt must be > 0 and hold >= 0, got "
                         f"{release}, {duration}, {hold}, {redevelop}, {dt}")
    t_a = settle + duration
    t_b = t_a + hold
    t_c = t_b + duration
    t_stop = t_c + redevelop
    short = offset - release
    times = (0.0, settle, t_a, t_b, t_c, t_stop)
    values = (offset, offset, short, short, offset, offset)
    if hold == 0:
        times, values = times[:3] + times[4:], values[:3] + values[4:]
    length = _held(times, values)
    t, force = _run(model, length, ConstantStimulus(level), t_stop, dt, seed)
    after = t >= t_c - 1e-9 * t_stop
    fit = fit_redevelopment(t[after] - t_c, force[after])
    return Redevelopment(t, np.asarray(length(t)), force, t_c, *(fit or (None, None, None)))


def fit_redevelopment(tau: ArrayLike, force: ArrayLike) -> tuple[float, float, float] | None:
    """(ktr, f_ss, amplitude) of F = f_ss − amplitude·e^(−ktr·τ) by least squares (amplitude
    < 0 where the force relaxes from above); None when no plateau is approached within the
    record (ktr·span < 0.5), the force returns within a sample (ktr·step > 1: an algebraic
    force, as the Hill model's with instant activation) or the fit fails."""
    from scipy.optimize import least_squares

    tau, f = np.asarray(tau, dtype=float), np.asarray(force, dtype=float)
    if tau.size < 4 or not tau[-1] > 0:
        return None
    span = tau[-1]

    def residual(p: np.ndarray) -> np.ndarray:
        return p[0] - p[1] * np.exp(-math.exp(p[2]) * tau) - f

    rise = float(f[-1] - f[0])
    fit = least_squares(residual, [float(f[-1]), rise, math.log(3.0 / span)],
                        x_scale=[abs(f[-1]) or 1.0, abs(rise) or 1.0, 1.0], max_nfev=4000)
    ktr = math.exp(fit.x[2])
    step = float(np.min(np.diff(tau)))
    if not fit.success or not math.isfinite(ktr) or ktr * span < 0.5 or ktr * step > 1.0:
        return None
    return ktr, float(fit.x[0]), float(fit.x[1])
