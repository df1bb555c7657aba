"""Isotonic (force-clamp) runs of a model: the length is the state that holds the force at a load.

The protocol: isometric at ``offset`` for ``settle``, its force averaged over ``average``
(F_iso), then the force clamped at ``fraction``·F_iso for ``clamp``; the shortening
velocity is read over the clamp's last ``window`` (the instant at its end when 0).

How the force is held depends on what the model is:

- **Linear modes** (the Maxwell body, the Hill model): an exact clamp. When the force
  depends on the velocity (the Hill model's F_V), F(x, L, v) = F* is solved for v at every
  evaluation (a scalar root) and dL/dt = v is integrated with the state. When it does not
  (a viscoelastic body: F = C·x + D₀ + D₁L), the clamp is an index-2 constraint: the length
  steps by (F* − F)/D₁ at the onset (the springs respond at once) and dF/dt = 0 gives
  v = −C·(A x + B₀ + B₁L)/D₁ from then on. A body whose force has no length term
  (D₁ = 0) cannot be clamped this way and is refused.
- **The crossbridge lattices** (Monte Carlo and mean field): a switched controller. The
  length is linear within each time step at a rate w_k chosen at the step's start, and
  the force responds to a length change at once with the stiffness ρ (the attached
  fraction: F = Σ(x + 1)/N is linear in L with slope ρ). With e_k = F_k − F* and d_k the
  change the step made at fixed length (d_k = e_{k+1} − e_k − ρ_k w_k dt), the rate
  w_k = −(e_k + d_{k−1})/(ρ_k dt) predicts a zero error at the step's end: the loop is
  deadbeat, e_{k+1} = d_k − d_{k−1}, which vanishes as the shortening becomes steady. If
  the force's true response to the step is γρ instead of ρ, the error obeys
  e_{k+1} = 2(1 − γ) e_k + (γ − 1) e_{k−1} + (d_k − d_{k−1}), stable for 0 < γ < 4/3;
  γ − 1 is small (the detachments the step's own length change causes: γ ≈ 0.98–0.999
  measured at the steps these models take, docs/characterize.md), so the clamp converges.
  The Monte Carlo's force noise enters e_k and moves the length by about its size over ρ
  each step, without drift.
  The mean field's anchor grid covers a finite range of lengths; the lattice is
  translation invariant (its rates depend on a + L only), so the clamp recentres the
  grid by whole anchor steps as the length shortens, before a step could attach motors
  beyond it, dropping anchors whose motors are strained beyond ``DROP_STRAIN`` (where none
  survive; the dropped mass is checked).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.errors import HybridloopError
from ..core.phase import steps_for
from ..core.protocol import ConstantStimulus, IsometricLength, SampledLength
from ..models.base import Model, SwitchedModel
from ..models.crossbridge import CrossbridgeModel
from ..models.meanfield.model import MeanfieldModel, MeanfieldRun
from ..switched.modes import LinearMode

# The mean field's clamp: the grid reaches DROP_STRAIN + 2·MOVE below the isometric
# strains; when the length comes within MOVE of the grid's lowest, it is recentred by MOVE,
# dropping the anchors strained below −DROP_STRAIN (at g(−6) = e^{5}/K ≈ 740 per unit time
# no motor lasts there). A step may shorten by at most MOVE, so attachments never miss it.
DROP_STRAIN = 6.0
MOVE = 2.0
DROP_TOLERANCE = 1e-10  # the attached fraction a recentring may drop


@dataclass(frozen=True)
class IsotonicRun:
    """An isotonic release and its reading (velocity > 0 shortening)."""

    t: np.ndarray
    length: np.ndarray
    force: np.ndarray
    isometric: float  # F_iso, the force the load is a fraction of
    load: float  # the clamped force
    clamped_at: float
    velocity: float  # mean shortening velocity over the window
    force_read: float  # mean force over the window
    length_read: float  # the length at the end of the clamp


def isotonic_release(model: Model, level: float, offset: float, fraction: float, *,
                     settle: float, average: float, clamp: float, window: float, dt: float,
                     seed: int = 0) -> IsotonicRun:
    """The isotonic protocol of the module docstring on ``model`` at stimulus ``level``."""
    if fraction < 0 or settle < 0 or average <= 0 or clamp <= 0 or dt <= 0 or not (
            0 <= window <= clamp):
        raise ValueError(f"fraction >= 0, settle >= 0, average > 0, clamp > 0, dt > 0 and "
                         f"0 <= window <= clamp are needed, got fraction = {fraction}, "
                         f"settle = {settle}, average = {average}, clamp = {clamp}, "
                         f"window = {window}, dt = {dt}")
    if isinstance(model, CrossbridgeModel | MeanfieldModel):
        t, length, force, f_iso, v_end = _controlled(model, level, offset, fraction, settle,
                                              average, clamp, dt, seed)
    elif isinstance(model, SwitchedModel):
        t, length, force, f_iso, v_end = _exact(model, level, offset, fraction, settle, average,
                                         clamp, dt)
    else:
        raise HybridloopError(f"{type(model).__name__} takes no force clamp: the isotonic "
                              "mode needs a lattice or a linear-mode switched model")
    t_c = settle + average
    tol = 1e-9 * (t_c + clamp)
    t_end = t[-1]
    if window > 0:
        keep = t >= t_end - window - tol
        start = float(np.interp(t_end - window, t, length))
        velocity = (start - float(length[-1])) / window
        force_read = float(np.mean(force[keep]))
    else:
        velocity = -v_end
        force_read = float(force[-1])
    return IsotonicRun(t, length, force, f_iso, fraction * f_iso, t_c, velocity, force_read,
                       float(length[-1]))


# ------------------------------------------------------------------ the lattices


def _controlled(model, level, offset, fraction, settle, average, clamp, dt, seed):
    stimulus = ConstantStimulus(level)
    t_c = settle + average
    if isinstance(model, MeanfieldModel):
        run = model.new_run(seed, dt, (offset - DROP_STRAIN - 2 * MOVE, offset))
        run.equilibrate(offset, level, 0.0)
    else:
        run = model.start(IsometricLength(offset), stimulus, dt=dt, seed=seed)
    iso = run.advance(IsometricLength(offset), stimulus, t_c)
    keep = iso.t >= settle - 1e-9 * max(t_c, 1.0)
    f_iso = float(np.mean(iso.force[keep]))
    target = fraction * f_iso
    ts, lengths, forces = list(iso.t), list(iso.length), list(iso.force)
    frame = _Frame(run, offset) if isinstance(run, MeanfieldRun) else None
    L, e, w = offset, float(iso.force[-1]) - target, 0.0
    rho = float(iso.extra["attached"][-1])
    drift = 0.0  # the isometric steady state makes no change at fixed length
    for _ in range(steps_for(clamp, dt)):
        if not rho > 0:
            raise HybridloopError("the force clamp lost every attached motor: no stiffness "
                                  "left to hold the load (raise the load or the stimulus)")
        w = -(e + drift) / (rho * dt)
        if frame and abs(w) * dt > MOVE:
            raise HybridloopError(f"the mean-field force clamp would move the length by "
                                  f"{abs(w) * dt:.3g} in one step (at most {MOVE:g}): reduce "
                                  "run.dt")
        t0 = run.t
        shift = frame.shift if frame else 0.0
        step = run.advance(SampledLength((t0, t0 + dt), (L + shift, L + shift + w * dt)),
                           stimulus, t0 + dt)
        L += w * dt
        f_new = float(step.force[-1])
        drift = (f_new - target) - e - rho * w * dt
        e, rho = f_new - target, float(step.extra["attached"][-1])
        ts.append(float(step.t[-1]))
        lengths.append(L)
        forces.append(f_new)
        if frame:
            frame.follow(L)
    return np.array(ts), np.array(lengths), np.array(forces), f_iso, w


class _Frame:
    """The mean-field run's length is L + shift: the grid recentred by whole anchor steps."""

    def __init__(self, run: MeanfieldRun, offset: float):
        self.run, self.shift = run, 0.0
        lat = run.lattice
        self.h = float(lat.anchors[1] - lat.anchors[0])
        margin = lat.params.strain_margin
        self.lowest = margin - float(lat.anchors[-1])  # below: attachments miss the grid
        self.moves = int(round(MOVE / self.h))

    def follow(self, L: float) -> None:
        if L + self.shift >= self.lowest + MOVE:
            return
        run, k = self.run, self.moves
        n_lat = run.lattice.n_lat
        X = run.X.copy()
        p = X[n_lat:]
        dropped = float(p[:k].sum())
        if dropped > DROP_TOLERANCE:
            raise HybridloopError(f"the mean-field force clamp would drop {dropped:.2g} of "
                                  f"attached motors strained beyond −{DROP_STRAIN:g}")
        X[n_lat:] = np.concatenate([p[k:], np.zeros(k)])
        X[n_lat] += dropped  # keep the strain mass equal to the attached fraction
        run.X = X
        self.shift += k * self.h


# ------------------------------------------------------------------ linear modes


def _exact(model: SwitchedModel, level, offset, fraction, settle, average, clamp, dt):
    from scipy.integrate import solve_ivp

    stimulus = ConstantStimulus(level)
    system = model.system(IsometricLength(offset), stimulus)
    mode = system.modes[system.mode_before(0.0)]
    if not isinstance(mode, LinearMode):
        raise HybridloopError(f"{type(model).__name__} takes no force clamp: its modes are "
                              "not linear")
    x0 = model.initial_state(system)
    t_c = settle + average
    n_iso = steps_for(t_c, dt)
    t_iso = np.linspace(0.0, t_c, n_iso + 1)
    rtol, atol = 1e-11, 1e-13
    iso = solve_ivp(lambda t, x: mode.rhs(t, x, offset, 0.0), (0.0, t_c), x0, t_eval=t_iso,
                    rtol=rtol, atol=atol, method="DOP853")
    f_iso_trace = np.array([mode.force(t, x, offset, 0.0) for t, x in zip(
        iso.t, iso.y.T, strict=True)])
    keep = t_iso >= settle - 1e-9 * max(t_c, 1.0)
    f_iso = float(np.mean(f_iso_trace[keep]))
    target = fraction * f_iso
    x, L = iso.y[:, -1], offset
    velocity = _velocity_law(mode, target, x, L)
    if velocity is None:  # the force does not see the velocity: step the springs
        stiffness = float(mode.C @ mode.B[:, 2] + mode.D[1])
        if mode.output is not None or not stiffness:
            raise HybridloopError("the model's force has no instantaneous length term: it "
                                  "takes no force clamp")
        step = (target - mode.force(t_c, x, L, 0.0)) / stiffness
        x, L = x + mode.B[:, 2] * step, L + step

    def v_of(t, x, L):
        if velocity is not None:
            return velocity(x, L)
        return -float(mode.C @ (mode.A @ x + mode.B[:, 0] + mode.B[:, 1] * L)) / stiffness

    def rhs(t, z):
        x, L = z[:-1], z[-1]
        if not np.isfinite(L) or (mode.output is not None and L <= 0):
            raise HybridloopError(f"the force clamp reached length {L:g}: shorten the clamp "
                                  "(analysis.force_velocity.clamp)")
        v = v_of(t, x, L)
        return np.r_[mode.rhs(t, x, L, v), v]

    n = steps_for(clamp, dt)
    t_cl = t_c + clamp * np.arange(n + 1) / n
    sol = solve_ivp(rhs, (t_c, t_c + clamp), np.r_[x, L], t_eval=t_cl, rtol=rtol, atol=atol,
                    method="DOP853")
    if not sol.success:
        raise HybridloopError(f"the force clamp's integration failed: {sol.message}")
    lengths = sol.y[-1]
    forces = np.array([mode.force(t, z[:-1], z[-1], v_of(t, z[:-1], z[-1]))
                       for t, z in zip(sol.t, sol.y.T, strict=True)])
    t = np.concatenate([t_iso, sol.t])
    return (t, np.concatenate([np.full(t_iso.size, offset), lengths]),
            np.concatenate([f_iso_trace, forces]), f_iso,
            v_of(sol.t[-1], sol.y[:-1, -1], sol.y[-1, -1]))


def _velocity_law(mode: LinearMode, target: float, x: np.ndarray, L: float):
    """v(x, L) solving F(x, L, v) = target where the force at (x, L) depends on v, else
    None."""
    from scipy.optimize import brentq

    if mode.force(0.0, x, L, 0.5) == mode.force(0.0, x, L, -0.5):
        return None

    def velocity(x, L):
        def g(v):
            return mode.force(0.0, x, L, v) - target

        lo, hi = -1.0, 1.0
        while g(lo) > 0:
            lo *= 2.0
            if lo < -1e6:
                raise HybridloopError(f"no shortening velocity holds the load {target:g}")
        while g(hi) < 0:
            hi *= 2.0
            if hi > 1e6:
                raise HybridloopError(f"no lengthening velocity holds the load {target:g}")
        return brentq(g, lo, hi, xtol=1e-15, rtol=1e-15)

    return velocity
