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

One finder serves every switched model: ``solve_orbit`` runs on an ``OrbitSampler``, the
contract of how one system's cycles are computed from a section (its return map, its
monodromy, its periodic cycle sampled for a figure, its transient). A variant is that
sampling plus data that steer the one Newton loop (``chord``, ``newton_tol``,
``max_newton``). ``ReferenceSampler`` is the NumPy/SciPy reference integrator with the exact
variational monodromy (``find_orbit``); the mean-field sarcomere's batch sampler lives with
its model (``models.meanfield.orbit``). ``CycleBatch`` is the same idea for many systems
at once, and ``batch_orbits`` the one finder of a whole batch's orbits (a work map).
"""

from __future__ import annotations

import abc
import math
from dataclasses import dataclass
from typing import ClassVar, NamedTuple

import numpy as np

from ..core.errors import HybridloopError
from ..core.phase import TWO_PI, phase_grid
from ..core.trace import Loop, Trace
from .integrate import Event, Solution, integrate
from .system import SwitchedSystem


def section_time(system: SwitchedSystem, phase: float) -> float:
    """The time in [0, T) at which ωt ≡ phase."""
    return float(np.mod(phase, TWO_PI)) / system.omega


class ReturnMapValue(NamedTuple):
    """One cycle of the return map from a state on the section."""

    image: np.ndarray  # P(x)
    monodromy: np.ndarray | None  # ∂P/∂x (None unless asked for)
    solution: Solution  # the cycle


def return_map(system: SwitchedSystem, x, phase: float, *, dt: float,
               variational: bool = False, mode: str | None = None) -> ReturnMapValue:
    """P(x), ∂P/∂x (or None) and the cycle's solution at the section ``phase`` (radians).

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
    return ReturnMapValue(sol.x_final, sol.monodromy, sol)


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


Jump = tuple[Event, float, float]  # a switch event with the force before and after it


class Linearised(NamedTuple):
    """The return map and its derivative at one state."""

    image: np.ndarray  # P(x)
    monodromy: np.ndarray  # ∂P/∂x
    work: float  # net work −∮F dL of the cycle from x


class PeriodicCycle(NamedTuple):
    """One cycle of a periodic orbit, over [T, 2T) (phase 0 to 2π), as the orbit study shows it."""

    loop: Loop  # on the phase grid 2πk/n; extra: the model's observables
    trace: Trace  # the same cycle from t = 0; stimulus column: 1 in mode "A"
    jumps: list[Jump]  # the switches of the cycle


class OrbitSampler(abc.ABC):
    """How the cycles of one switched system are computed from one Poincaré section.

    The contract of ``solve_orbit`` and of the orbit study (``switched.orbit_study``):

    - ``step(x)``: P(x), one cycle from the state x on the section;
    - ``linearise(x)``: P(x), ∂P/∂x and the cycle's net work;
    - ``multipliers(M)``: the Floquet multipliers that are dynamics (all eigenvalues unless
      a model conserves quantities whose multipliers are exactly 1);
    - ``periodic_cycle(x, n)``: the orbit through x over one cycle, sampled at 2πk/n;
    - ``transient(x0, cycles, n)``: (phase, first state component) from x0 over ``cycles``
      cycles, for the convergence panel;
    - ``basis_state(x0, ...)``: the periodic orbit of a constant-stimulus system from x0.

    The class data steer the one Newton loop: ``chord`` keeps ∂P/∂x while the iteration
    contracts (where ∂P/∂x costs many cycles), else every step linearises afresh;
    ``newton_tol`` and ``max_newton`` are the defaults of ``solve_orbit``; ``label``
    prefixes its errors; ``transient_cycles`` caps the cycles the study shows before
    convergence.
    """

    label: ClassVar[str] = ""
    chord: ClassVar[bool] = False
    newton_tol: ClassVar[float] = 1e-11
    max_newton: ClassVar[int] = 20
    transient_cycles: ClassVar[int] = 8

    def __init__(self, system: SwitchedSystem, phase: float, dt: float,
                 mode: str | None = None):
        self.system, self.phase, self.dt = system, float(phase), float(dt)
        self.t_section = section_time(system, phase)
        self.mode = mode or system.mode_before(self.t_section)

    @abc.abstractmethod
    def step(self, x: np.ndarray) -> np.ndarray:
        """P(x)."""

    @abc.abstractmethod
    def linearise(self, x: np.ndarray) -> Linearised:
        """P(x), ∂P/∂x and the net work of the cycle from x."""

    def multipliers(self, M: np.ndarray) -> np.ndarray:
        """The eigenvalues of M (unsorted)."""
        return np.linalg.eigvals(M) if M.size else np.zeros(0, complex)

    @abc.abstractmethod
    def periodic_cycle(self, x: np.ndarray, n: int) -> PeriodicCycle:
        """The orbit through x (on the section) over the cycle [T, 2T), sampled at 2πk/n."""

    @abc.abstractmethod
    def transient(self, x0: np.ndarray, cycles: int, n: int) -> tuple[np.ndarray, np.ndarray]:
        """(unwrapped phase, first state component) along ``cycles`` cycles from x0."""

    def basis_state(self, x0: np.ndarray, *, transient: int, tolerance: float) -> np.ndarray:
        """The fixed point from x0 of a system without switches (a basis orbit)."""
        return solve_orbit(self, x0, transient=transient, tolerance=tolerance,
                           max_cycles=2).fixed_point


def solve_orbit(sampler: OrbitSampler, x0, *, transient: int = 3,
                newton_tol: float | None = None, max_newton: int | None = None,
                tolerance: float = 1e-6, max_cycles: int = 200) -> PoincareResult:
    """The periodic orbit through the sampler's section, starting from ``x0``.

    ``transient`` return-map iterations precede Newton's method (``newton_tol`` relative,
    at most ``max_newton`` steps; the sampler's defaults unless given). A chord sampler
    takes plain steps while they shrink the residual twentyfold and refreshes ∂P/∂x when
    a step shrinks it less than threefold. ``tolerance`` (relative) defines convergence of
    the plain iteration from ``x0`` (``cycles_to_converge``), tried for at most
    ``max_cycles`` cycles (None beyond; ``cycles_predicted`` from max|μ| then).
    """
    newton_tol = sampler.newton_tol if newton_tol is None else newton_tol
    max_newton = sampler.max_newton if max_newton is None else max_newton
    x = np.asarray(x0, dtype=float)
    for _ in range(transient):
        x = sampler.step(x)
    M, steps, residual = None, 0, np.inf
    for steps in range(1, max_newton + 1):  # noqa: B007 - steps is reported
        if sampler.chord:
            px = sampler.step(x)
        else:
            px, M, _ = sampler.linearise(x)
        r = px - x
        previous, residual = residual, float(np.linalg.norm(r))
        if residual <= newton_tol * max(1.0, float(np.linalg.norm(x))):
            break
        if sampler.chord:
            if residual < 0.05 * previous and M is None:  # the plain iteration contracts fast
                x = px
                continue
            if M is None or residual > 0.3 * previous:  # a stale M: refresh it
                M = sampler.linearise(x).monodromy
        x = x - np.linalg.lstsq(M - np.eye(x.size), r, rcond=None)[0]
    else:
        prefix = f"{sampler.label}: " if sampler.label else ""
        raise HybridloopError(f"{prefix}Newton's method did not converge in {max_newton} "
                              f"steps (|P(x) − x| = {residual:.3g})")
    _, M, work = sampler.linearise(x)
    multipliers = sampler.multipliers(M)
    multipliers = multipliers[np.argsort(-np.abs(multipliers), kind="stable")]
    iterates, distances, converged = iterate_towards(sampler.step, x0, x, tolerance,
                                                     max_cycles)
    predicted = predicted_cycles(distances[0], x, multipliers, tolerance)
    return PoincareResult(sampler.phase, sampler.system.period, sampler.mode, x, M,
                          multipliers, residual, steps, iterates, distances, tolerance,
                          converged, predicted, work)


class ReferenceSampler(OrbitSampler):
    """Cycles by the NumPy/SciPy reference integrator (``switched.integrate``): the exact
    variational monodromy, so every Newton step linearises afresh; samples of the cycle at
    steps of T/max(n, 64)."""

    def step(self, x):
        return return_map(self.system, x, self.phase, dt=self.dt, mode=self.mode).image

    def linearise(self, x):
        px, M, sol = return_map(self.system, x, self.phase, dt=self.dt, variational=True,
                                mode=self.mode)
        return Linearised(px, M, sol.work)

    def periodic_cycle(self, x, n):
        system, T = self.system, self.system.period
        step = T / max(n, 64)
        if self.t_section > 0:  # along the orbit to the cycle start
            x = integrate(system, x, self.t_section, T, dt=step, mode=self.mode).x_final
        sol = integrate(system, x, T, 2 * T, dt=step, samples=T + T * np.arange(n) / n)
        L, v = system.length(sol.t), system.length.velocity(sol.t)
        extra = {f"state_{i + 1}": sol.x[:, i] for i in range(system.dim)}
        extra["velocity"] = v
        loop = Loop(phase_grid(n), L, sol.force, extra)
        mode_a = np.array([m == "A" for m in sol.mode], dtype=float)
        trace = Trace(sol.t - T, L, mode_a, sol.force, extra)
        jumps = [(ev, system.force(ev.mode_before, ev.t, ev.x_minus),
                  system.force(ev.mode_after, ev.t, ev.x_plus))
                 for ev in sol.events if ev.kind == "switch"]
        return PeriodicCycle(loop, trace, jumps)

    def transient(self, x0, cycles, n):
        system, t_s = self.system, self.t_section
        run = integrate(system, x0, t_s, t_s + cycles * system.period, dt=self.dt,
                        mode=self.mode, samples=t_s + system.period / n * np.arange(cycles * n))
        return system.omega * run.t, run.x[:, 0]


def find_orbit(system: SwitchedSystem, phase: float, x0, *, dt: float, transient: int = 3,
               newton_tol: float = 1e-11, max_newton: int = 20, tolerance: float = 1e-6,
               max_cycles: int = 200, mode: str | None = None) -> PoincareResult:
    """The periodic orbit through the section ``phase`` (radians), starting from ``x0``, by
    the reference integrator (``solve_orbit`` on a ``ReferenceSampler``).

    ``mode`` is the mode on the section (see ``return_map``).
    """
    return solve_orbit(ReferenceSampler(system, phase, dt, mode), x0, transient=transient,
                       newton_tol=newton_tol, max_newton=max_newton, tolerance=tolerance,
                       max_cycles=max_cycles)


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



class CycleBatch(abc.ABC):
    """One cycle of many switched systems at once, each from its own section time: the
    contract of ``batch_orbits``.

    - ``cycle(X, rows)``: the end states (k, n) and net works (k,) of one cycle of the
      systems ``rows`` (indices, repeats allowed) from the rows of X (k, n);
    - ``initial_states()``: (batch, n) where the iteration starts (not used when affine).

    ``affine`` says the return maps are affine, ``P(x) = M x + p`` (linear-state modes,
    affine jumps): then n + 1 cycles per system give each fixed point exactly; otherwise
    ``batch_orbits`` iterates P. ``label`` prefixes the errors.
    """

    affine: ClassVar[bool] = False
    label: ClassVar[str] = "work map"

    def __init__(self, systems: list[SwitchedSystem], t_section=0.0):
        self.systems = list(systems)
        self.t_section = np.broadcast_to(np.asarray(t_section, dtype=float),
                                         (len(self.systems),))

    @abc.abstractmethod
    def cycle(self, X: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(end states, net works) of one cycle of ``systems[rows]`` from the rows of X."""

    def initial_states(self) -> np.ndarray:
        """The states (batch, n) the iteration starts from."""
        raise NotImplementedError(f"{type(self).__name__} iterates no return map")


def batch_orbits(batch: CycleBatch, *, tol: float = 1e-9,
                 max_cycles: int = 80) -> tuple[np.ndarray, np.ndarray]:
    """(x*, W): the state on the section (batch, n) and the net work per cycle of every
    system's periodic orbit.

    Affine return maps: one cycle from ``x = 0`` and from each unit vector gives ``M`` and
    ``p``, then ``x* = (I − M)⁻¹ p`` and one cycle from ``x*`` the net work, whatever the
    transient's length (raises if ``I − M`` is singular: a neutral direction). Otherwise
    plain iterations of the whole batch; a system leaves it once its state moves by less
    than ``tol`` (relative) in a cycle, so the slowest orbits no longer keep the converged
    ones cycling.
    """
    nb = len(batch.systems)
    if batch.affine:
        n = batch.systems[0].dim
        basis = np.vstack([np.zeros(n), np.eye(n)])
        end = batch.cycle(np.tile(basis, (nb, 1)), np.repeat(np.arange(nb), n + 1))[0]
        end = end.reshape(nb, n + 1, n)
        p = end[:, 0, :]
        M = np.transpose(end[:, 1:, :] - p[:, None, :], (0, 2, 1))
        lhs = np.eye(n)[None] - M
        if np.any(np.abs(np.linalg.det(lhs)) < 1e-13):
            raise HybridloopError("a return map has a multiplier 1: the periodic orbit is not "
                                  "isolated (no decay in some state direction)")
        x_star = np.linalg.solve(lhs, p[..., None])[..., 0]
        return x_star, batch.cycle(x_star, np.arange(nb))[1]
    X = batch.initial_states()
    work, active = np.zeros(nb), np.arange(nb)
    for _ in range(max_cycles):
        before = X[active]
        ends, works = batch.cycle(before, active)
        change = (np.max(np.abs(ends - before), axis=1)
                  / np.maximum(1e-12, np.abs(before).max(axis=1)))
        X[active], work[active] = ends, works
        active = active[change > tol]
        if not active.size:
            break
    else:
        raise HybridloopError(f"{batch.label}: {active.size} orbits not converged in "
                              f"{max_cycles} cycles (relative change {change.max():.3g})")
    return X, work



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
