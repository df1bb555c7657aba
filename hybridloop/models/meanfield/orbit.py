"""Periodic orbits of the mean-field sarcomere on a Poincaré section, in batches.

How the mean-field sarcomere's cycles are computed, for the one orbit finder and orbit study
of ``switched.poincare`` and ``switched.orbit_study``: ``MeanfieldSampler`` (one system from
a section) and ``MeanfieldCycles`` (a work map's systems at once).

The return map ``P`` integrates one length cycle from the section ``ωt ≡ φ_s`` on the
model's batch integrator (``models.meanfield.batch``); a switch at the section is applied at
the start of the cycle (identity jump: the state is continuous). The monodromy M comes from
forward differences of P, all n + 1 cycles in one batch (the identity jumps have Jacobian I,
so no saltation term arises), so Newton runs as the chord method; the Floquet multipliers
are the eigenvalues of M on the invariant set's tangent space. ``monodromy_complex_step``
is the independent check: the exact derivative of the NumPy reference's discrete return map
by complex steps. A work map's orbits are iterated all at once, from the isometric steady
states.
"""

from __future__ import annotations

import numpy as np

from ...core.errors import HybridloopError
from ...core.phase import phase_grid
from ...core.protocol import ConstantStimulus
from ...core.trace import Loop, Trace
from ...switched.integrate import Event
from ...switched.orbit_study import study_orbit
from ...switched.poincare import (
    CycleBatch,
    Linearised,
    OrbitSampler,
    OrbitStudy,
    PeriodicCycle,
    PoincareResult,
    batch_orbits,
    solve_orbit,
)
from .lawson import LawsonTables, lawson_step
from .plans import Plan, make_plan


def _cycle(model, system, X, t_s: float, dt: float):
    """P for the columns of X: (end states, net work per column)."""
    X = np.asarray(X, dtype=float).reshape(system.lattice.dim, -1)
    plan = make_plan(system.stimulus, t_s, t_s + system.period, dt)
    out = model.integrate(system.lattice, X, [plan] * X.shape[1], [system.length] * X.shape[1])
    return out.X, out.work


def monodromy_fd(model, system, x, t_s: float, dt: float, rel: float = 1e-6,
                 central: bool = False) -> np.ndarray:
    """∂P/∂x by forward (or central) differences, all n + 1 (2n) cycles in one batch."""
    return _monodromy(model, system, x, t_s, dt, rel, central)[0]


def _monodromy(model, system, x, t_s, dt, rel=1e-6, central=False):
    """(∂P/∂x, W of the cycle from x, P(x)); W and P(x) are None with central differences.

    Steps are relative to each component (at least 1e-3·rel absolute); forward differences
    are accurate to ~1e-6 here, enough for Newton and for the multipliers' moduli.
    """
    n = x.size
    h = rel * np.maximum(1e-3, np.abs(x))
    minus = x[:, None] - np.diag(h) if central else x[:, None]
    cols = np.concatenate([x[:, None] + np.diag(h), minus], axis=1)
    ends, works = _cycle(model, system, cols, t_s, dt)
    base = ends[:, n:] if central else ends[:, n:n + 1]
    M = (ends[:, :n] - base) / ((2.0 if central else 1.0) * h[None, :])
    if central:
        return M, None, None
    return M, float(works[n]), ends[:, n].copy()


def monodromy_complex_step(model, system, x, t_s: float, dt: float) -> np.ndarray:
    """∂P/∂x of the NumPy reference's return map (the model's integrator), exact to
    round-off (complex steps, all columns at once)."""
    lat, length, h = system.lattice, system.length, 1e-30
    plan = make_plan(system.stimulus, t_s, t_s + system.period, dt)
    Z = x[:, None] + 1j * h * np.eye(x.size)
    if model.params.integrator == "rk4":
        for t, step, eps in zip(plan.t, plan.h, plan.eps, strict=True):
            Z = lat.step(Z, t, step, lambda s: float(length(s)), eps)
        return Z.imag / h
    tab = LawsonTables(lat, [plan])
    exps, c = tab.gap_exps(), tab.choices[0]
    for k, (t, step) in enumerate(zip(plan.t, plan.h, strict=True)):
        Z = lawson_step(tab, exps, Z, t, step, int(c.level[k]), int(c.entry[k]),
                        float(c.lam[k]), length).x
    return Z.imag / h


def nontrivial_multipliers(lat, M: np.ndarray) -> np.ndarray:
    """Eigenvalues of M on the invariant set's tangent space {δ: W δ = 0}.

    The conserved quantities (``Lattice.invariant_rows``: sites; strain mass − attached
    fraction; in the runs closure also clusters − gaps) give multipliers exactly 1 (their
    perturbations persist): they are not dynamics and are left out. M maps that space into
    itself (W M = W), so Qᵀ M Q with an orthonormal basis Q of it carries the others.
    """
    from scipy.linalg import null_space

    Q = null_space(lat.invariant_rows)
    return np.linalg.eigvals(Q.T @ M @ Q)


class MeanfieldSampler(OrbitSampler):
    """The mean-field sarcomere's cycles from one section, on its batch integrator: ∂P/∂x by
    forward differences (n + 1 cycles in one batch), so Newton keeps it while the iteration
    contracts (the chord method); the conserved quantities' multipliers left out; samples of
    the cycle on the batch's step grid."""

    label = "mean-field orbit"
    chord = True
    newton_tol = 1e-10
    max_newton = 12
    transient_cycles = 6
    TRANSIENT_SAMPLES = 32  # per cycle: the transient is drawn, not compared

    def __init__(self, model, system, phase: float, dt: float):
        super().__init__(system, phase, dt)
        self.model = model

    def step(self, x):
        return _cycle(self.model, self.system, x, self.t_section, self.dt)[0][:, 0]

    def linearise(self, x):
        M, work, px = _monodromy(self.model, self.system, x, self.t_section, self.dt)
        return Linearised(px, M, work)

    def multipliers(self, M):
        return nontrivial_multipliers(self.system.lattice, M)

    def periodic_cycle(self, x, n):
        model, system = self.model, self.system
        T, lat = system.period, system.lattice
        if self.t_section > 0:  # move along the orbit to the cycle start
            plan = make_plan(system.stimulus, self.t_section, T, self.dt)
            x = model.integrate(lat, x, [plan], [system.length]).X[:, 0]
        states, force, modes = sampled_cycle(model, system, x, T, n, self.dt)
        t = T * np.arange(n) / n
        L, v = system.length(t), system.length.velocity(t)
        extra = {"state_1": states[:, 0], "attached": lat.attached(states.T), "velocity": v}
        loop = Loop(phase_grid(n), L, force, extra)
        trace = Trace(t, L, np.array([m == "A" for m in modes], dtype=float), force, extra)
        jumps = []  # the state is continuous: the same state and force on both sides
        for sw in system.switches:
            for ts in sw.times(T, 2 * T):
                k = int(round((ts - T) / T * n)) % n
                f = float(lat.tension(states[k][:, None], float(system.length(ts)))[0])
                before = system.mode_before(ts)
                jumps.append((Event(ts, sw.name, "switch", before, sw.target or before,
                                    states[k], states[k]), f, f))
        return PeriodicCycle(loop, trace, jumps)

    def transient(self, x0, cycles, n):
        system, t_s, per = self.system, self.t_section, self.TRANSIENT_SAMPLES
        xs = sampled_states(self.model, system, x0, t_s, t_s + cycles * system.period,
                            cycles * per, self.dt)
        phase = system.omega * (t_s + system.period * np.arange(len(xs)) / per)
        return phase, np.array([x[0] for x in xs])

    def basis_state(self, x0, *, transient, tolerance):
        """By plain iterations of the batch (``batch_orbits``): the basis orbits converge in
        a few cycles, faster than a monodromy."""
        return self.model.periodic_orbits([self.system], self.t_section)[0][0]


class MeanfieldCycles(CycleBatch):
    """Many mean-field systems' cycles in one batch of the model's integrator (one lattice):
    iterated by ``batch_orbits`` from the isometric steady states."""

    label = "mean-field work map"

    def __init__(self, model, systems, t_section=0.0, *, steps_per_cycle: int = 0,
                 arch=None, threads=None):
        super().__init__(systems, t_section)
        self.lattice = self.systems[0].lattice
        if any(s.lattice is not self.lattice for s in self.systems):
            raise HybridloopError("a mean-field batch needs one lattice (one length range)")
        self.model, self.arch, self.threads = model, arch, threads
        self.plans: list[Plan] = []
        for s, t0 in zip(self.systems, self.t_section, strict=True):
            dt = model.dt_default if not steps_per_cycle else min(model.dt_default,
                                                                  s.period / steps_per_cycle)
            self.plans.append(make_plan(s.stimulus, t0, t0 + s.period, dt))

    def initial_states(self):
        return np.stack([self.model.initial_state(s, t0)
                         for s, t0 in zip(self.systems, self.t_section, strict=True)])

    def cycle(self, X, rows):
        out = self.model.integrate(self.lattice, np.ascontiguousarray(X.T),
                                   [self.plans[i] for i in rows],
                                   [self.systems[i].length for i in rows], arch=self.arch,
                                   threads=self.threads)
        return out.X.T, out.work


def find_orbit(model, system, phase: float, x0, *, dt: float, transient: int = 3,
               newton_tol: float = 1e-10, max_newton: int = 12, tolerance: float = 1e-6,
               max_cycles: int = 40) -> PoincareResult:
    """The periodic orbit through the section ``phase`` (radians) from ``x0``
    (``solve_orbit`` on a ``MeanfieldSampler``)."""
    return solve_orbit(MeanfieldSampler(model, system, phase, dt), x0, transient=transient,
                       newton_tol=newton_tol, max_newton=max_newton, tolerance=tolerance,
                       max_cycles=max_cycles)


def sampled_states(model, system, x, t0: float, t1: float, n: int, dt: float) -> np.ndarray:
    """States at t0 + (t1 − t0)k/n, k = 0..n, from x at t0 (one integration)."""
    plan = make_plan(system.stimulus, t0, t1, dt, samples=n)
    out = model.integrate(system.lattice, x, [plan], [system.length], keep_states=True)
    return np.concatenate([np.asarray(x, dtype=float)[None, :], out.states])


def sampled_cycle(model, system, x, t0: float, n: int, dt: float):
    """States and forces at t0 + kT/n (k = 0..n−1) along the orbit from x at t0."""
    lat, T = system.lattice, system.period
    states = sampled_states(model, system, x, t0, t0 + T, n, dt)[:n]
    t = t0 + T * np.arange(n) / n
    forces = np.array([float(lat.tension(xk[:, None], float(system.length(tk)))[0])
                       for xk, tk in zip(states, t, strict=True)])
    modes = [system.mode_before(tk + 1e-9 * T) for tk in t]
    return states, forces, modes


def orbit_loop(model, system, phase: float, x, n: int, dt: float) -> PeriodicCycle:
    """The orbit through x at the section ``phase`` over one cycle (loop, trace, jumps)."""
    return MeanfieldSampler(model, system, phase, dt).periodic_cycle(x, n)


def basis_loop(model, length, level: float, n: int = 256, dt: float | None = None) -> Loop:
    """The periodic orbit at constant ε = level as a sampled loop."""
    system = model.system(length, ConstantStimulus(level))
    x = model.periodic_orbits([system], 0.0)[0][0]
    return MeanfieldSampler(model, system, 0.0, dt or model.dt_default).periodic_cycle(x, n).loop


def periodic_orbits(model, systems, t_section=0.0, *, steps_per_cycle: int = 0,
                    arch=None, threads=None, tol: float = 1e-9,
                    max_cycles: int = 80) -> tuple[np.ndarray, np.ndarray]:
    """(x*, W) of many orbits: ``batch_orbits`` on ``MeanfieldCycles``.

    The step is the model's dt (``steps_per_cycle`` only refines it).
    """
    return batch_orbits(MeanfieldCycles(model, systems, t_section,
                                        steps_per_cycle=steps_per_cycle, arch=arch,
                                        threads=threads), tol=tol, max_cycles=max_cycles)


def orbit_study(model, length, stimulus, phase, *, dt: float, n: int = 256,
                tolerance: float = 1e-6, max_cycles: int = 40, transient: int = 3
                ) -> OrbitStudy:
    """The ``orbit`` analysis's study (``switched.orbit_study.study_orbit``), with the
    mean-field defaults."""
    return study_orbit(model, length, stimulus, phase, dt=dt, n=n, tolerance=tolerance,
                       max_cycles=max_cycles, transient=transient)
