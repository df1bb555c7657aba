"""Poincaré-section analysis of periodically driven switched systems: return maps, fixed
points, monodromy and Floquet multipliers.

The section is a phase plane ``ωt ≡ φ_s (mod 2π)`` (a switching plane or any phase). The
return map ``P`` takes the state on the section to the state one length cycle later; a
switch scheduled exactly at the section is applied at the start of the cycle, so section
states are pre-jump states. A spliced periodic orbit is a fixed point ``x* = P(x*)``.

``find_orbit`` iterates ``P`` a few times (transient), then runs Newton's method
``x ← x − (M − I)⁻¹ (P(x) − x)`` with the monodromy ``M = ∂P/∂x`` from the variational
equations (jump Jacobians at switching planes, saltation matrices at state guards; see
``switched.integrate``). Its eigenvalues are the Floquet multipliers μ, independent of the
section (the monodromies at two sections are similar); the time constants are
``τ = −T / ln|μ|`` and perturbations shrink by ``max|μ|`` per cycle. ``cycles_to_converge``
counts the return-map iterations from the initial state until the distance to ``x*`` is at
most ``tolerance·max(1, |x*|)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.errors import HybridloopError
from ..core.phase import TWO_PI
from ..core.trace import Loop, Trace
from .integrate import Event, Solution, integrate
from .system import SwitchedSystem


def section_time(system: SwitchedSystem, phase: float) -> float:
    """The time in [0, T) at which ωt ≡ phase."""
    return float(np.mod(phase, TWO_PI)) / system.omega


def return_map(system: SwitchedSystem, x, phase: float, *, dt: float,
               variational: bool = False,
               mode: str | None = None) -> tuple[np.ndarray, np.ndarray | None, Solution]:
    """(P(x), ∂P/∂x or None, the cycle's solution) at the section ``phase`` (radians).

    ``mode`` is the mode on the section; by default the one the switching planes leave
    active there (state guards make it history-dependent: then pass it).
    """
    t_s = section_time(system, phase)
    mode = mode or system.mode_before(t_s)
    sol = integrate(system, x, t_s, t_s + system.period, dt=dt, mode=mode,
                    variational=variational)
    if sol.terminated:
        raise HybridloopError("a terminal guard stopped the cycle: no return map")
    if sol.mode_final != mode:
        raise HybridloopError(f"the cycle ends in mode {sol.mode_final!r}, not the mode at the "
                              f"section ({mode!r}): no T-periodic return")
    return sol.x_final, sol.monodromy, sol


def fd_monodromy(system: SwitchedSystem, x, phase: float, *, dt: float, eps: float = 1e-6,
                 mode: str | None = None) -> np.ndarray:
    """∂P/∂x by central differences of the return map (a check of the variational one)."""
    x = np.asarray(x, dtype=float)
    cols = []
    for i in range(x.size):
        e = np.zeros_like(x)
        e[i] = eps * max(1.0, abs(x[i]))
        plus = return_map(system, x + e, phase, dt=dt, mode=mode)[0]
        minus = return_map(system, x - e, phase, dt=dt, mode=mode)[0]
        cols.append((plus - minus) / (2 * e[i]))
    return np.array(cols).T


@dataclass(frozen=True)
class PoincareResult:
    """Fixed point, monodromy and convergence of one section's return map."""

    section_phase: float  # radians
    period: float
    mode: str  # the mode on the section (before any switch there)
    fixed_point: np.ndarray
    monodromy: np.ndarray
    multipliers: np.ndarray  # complex, largest modulus first
    residual: float  # |P(x*) − x*|
    newton_steps: int
    iterates: np.ndarray  # return-map iterates from the initial state, (k + 1, n)
    distances: np.ndarray  # |x_k − x*|
    tolerance: float
    cycles_to_converge: int | None
    cycles_predicted: float | None
    work: float  # net work −∮F dL of the periodic orbit

    @property
    def max_abs_multiplier(self) -> float:
        return float(np.max(np.abs(self.multipliers))) if self.multipliers.size else 0.0

    @property
    def time_constants(self) -> np.ndarray:
        """τ = −T/ln|μ| per multiplier (0 for μ = 0, inf for |μ| >= 1)."""
        mod = np.abs(self.multipliers)
        with np.errstate(divide="ignore"):
            tau = -self.period / np.log(np.where(mod > 0, mod, 1.0))
        return np.where(mod == 0, 0.0, np.where(mod >= 1, np.inf, tau))

    @property
    def slowest_time_constant(self) -> float:
        return float(np.max(self.time_constants)) if self.multipliers.size else 0.0

    def to_json(self) -> dict:
        """The CLI's JSON object (phases in degrees)."""
        return {
            "section_deg": math.degrees(self.section_phase),
            "mode": self.mode,
            "period": self.period,
            "fixed_point": [float(v) for v in self.fixed_point],
            "multipliers": [[float(m.real), float(m.imag)] for m in self.multipliers],
            "max_abs_multiplier": self.max_abs_multiplier,
            "time_constants": [float(t) if np.isfinite(t) else None
                               for t in self.time_constants],
            "slowest_time_constant": self.slowest_time_constant
            if np.isfinite(self.slowest_time_constant) else None,
            "cycles_to_converge": self.cycles_to_converge,
            "cycles_predicted": self.cycles_predicted,
            "tolerance": self.tolerance,
            "residual": self.residual,
            "newton_steps": self.newton_steps,
            "net_work": self.work,
        }


def find_orbit(system: SwitchedSystem, phase: float, x0, *, dt: float, transient: int = 3,
               newton_tol: float = 1e-11, max_newton: int = 20, tolerance: float = 1e-6,
               max_cycles: int = 200, mode: str | None = None) -> PoincareResult:
    """The periodic orbit through the section ``phase`` (radians), starting from ``x0``.

    ``transient`` return-map iterations precede Newton; ``tolerance`` (relative) defines
    convergence of the plain iteration from ``x0`` (``cycles_to_converge``), tried for at
    most ``max_cycles`` cycles (None beyond; ``cycles_predicted`` from max|μ| then).
    ``mode`` is the mode on the section (see ``return_map``).
    """
    mode = mode or system.mode_before(section_time(system, phase))
    x = np.asarray(x0, dtype=float)
    for _ in range(transient):
        x = return_map(system, x, phase, dt=dt, mode=mode)[0]
    steps, residual = 0, np.inf
    for steps in range(1, max_newton + 1):  # noqa: B007 - steps is reported
        px, M, _ = return_map(system, x, phase, dt=dt, variational=True, mode=mode)
        r = px - x
        residual = float(np.linalg.norm(r))
        if residual <= newton_tol * max(1.0, float(np.linalg.norm(x))):
            break
        x = x - np.linalg.lstsq(M - np.eye(x.size), r, rcond=None)[0]
    else:
        raise HybridloopError(f"Newton's method did not converge in {max_newton} steps "
                              f"(|P(x) − x| = {residual:.3g})")
    px, M, sol = return_map(system, x, phase, dt=dt, variational=True, mode=mode)
    multipliers = np.linalg.eigvals(M) if M.size else np.zeros(0, complex)
    multipliers = multipliers[np.argsort(-np.abs(multipliers), kind="stable")]
    iterates, distances, converged = _iterate(system, x0, x, phase, dt, tolerance, max_cycles,
                                              mode)
    predicted = predicted_cycles(distances[0], x, multipliers, tolerance)
    return PoincareResult(phase, system.period, mode, x, M, multipliers,
                          float(np.linalg.norm(px - x)), steps, iterates, distances,
                          tolerance, converged, predicted, sol.work)


def _iterate(system, x0, x_star, phase, dt, tolerance, max_cycles, mode):
    return iterate_towards(lambda x: return_map(system, x, phase, dt=dt, mode=mode)[0], x0,
                           x_star, tolerance, max_cycles)


def iterate_towards(step, x0, x_star, tolerance: float, max_cycles: int):
    """Iterates ``x ← step(x)`` from ``x0`` until within ``tolerance`` (relative) of the fixed
    point ``x_star``: (iterates, distances, cycles to converge or None) for the figure."""
    scale = tolerance * max(1.0, float(np.linalg.norm(x_star)))
    x = np.asarray(x0, dtype=float)
    iterates, distances = [x], [float(np.linalg.norm(x - x_star))]
    converged = 0 if distances[0] <= scale else None
    while converged is None and len(iterates) <= max_cycles:
        x = step(x)
        iterates.append(x)
        distances.append(float(np.linalg.norm(x - x_star)))
        if distances[-1] <= scale:
            converged = len(iterates) - 1
    return np.array(iterates), np.array(distances), converged


def predicted_cycles(d0, x_star, multipliers, tolerance) -> float | None:
    """Cycles for a perturbation d0 to shrink to tolerance at the rate max|μ| per cycle."""
    scale = tolerance * max(1.0, float(np.linalg.norm(x_star)))
    mu = float(np.max(np.abs(multipliers))) if multipliers.size else 0.0
    if d0 <= scale:
        return 0.0
    if mu == 0.0:
        return 1.0
    if mu >= 1.0:
        return None
    return float(np.log(scale / d0) / np.log(mu))



@dataclass
class OrbitStudy:
    """Everything the orbit figure shows; phases in radians."""

    system: SwitchedSystem
    result: PoincareResult
    loop: Loop  # the spliced periodic orbit on the phase grid (extra: state_i)
    trace: Trace  # the same cycle as a trace from t = 0
    jumps: list[tuple[Event, float, float]]  # switch events with force before/after
    bases: dict[str, Loop]  # basis orbits by mode name ("A", "B")
    transient: tuple[np.ndarray, np.ndarray]  # (phase unwrapped, state 0) from the start
    switch_phases: dict[str, float]
