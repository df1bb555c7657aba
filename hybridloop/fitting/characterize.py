"""Characterisation protocols of a model, as labs run them: isometric force against stimulus
with its Hill-equation fit, and storage and loss moduli of small sinusoids across frequency.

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
from ..core.protocol import ConstantStimulus, IsometricLength, SineLength
from ..loops.fourier import fourier_moduli
from ..models.base import Model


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
