"""Periodic orbits of the mean-field sarcomere on a Poincaré section, in batches.

The return map ``P`` integrates one length cycle from the section ``ωt ≡ φ_s`` with
segment-exact RK4 steps (``models.meanfield.batch``); a switch at the section is applied at the
start of the cycle (identity jump: the state is continuous). ``find_orbit`` iterates P
``transient`` times, then runs Newton's chord method ``x ← x − (M − I)⁻¹ (P(x) − x)`` with
the monodromy M from central differences of P, all 2n perturbed cycles in one batch of
the Taichi kernel (the identity jumps have Jacobian I, so no saltation term arises);
the Floquet multipliers are the eigenvalues of M at the fixed point.
``monodromy_complex_step`` is the independent check: the exact derivative of the NumPy
reference's discrete return map by complex steps. ``periodic_orbits`` iterates a whole
work map of orbits at once.
"""

from __future__ import annotations

import numpy as np

from ...core.errors import HybridloopError
from ...core.phase import TWO_PI, phase_grid
from ...core.protocol import ConstantStimulus, PulseTrain
from ...core.trace import Loop, Trace
from ...switched.integrate import Event
from ...switched.poincare import PoincareResult, iterate_towards, predicted_cycles, section_time
from .batch import Plan, make_plan
from .lawson import LawsonTables, lawson_step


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
    """(∂P/∂x, W of the cycle from x; None with central differences).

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
    return M, (None if central else float(works[n]))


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
                        float(c.lam[k]), length)[0]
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


def find_orbit(model, system, phase: float, x0, *, dt: float, transient: int = 3,
               newton_tol: float = 1e-10, max_newton: int = 12, tolerance: float = 1e-6,
               max_cycles: int = 40) -> PoincareResult:
    """The periodic orbit through the section ``phase`` (radians) from ``x0``."""
    t_s = section_time(system, phase)
    mode = system.mode_before(t_s)
    x = np.asarray(x0, dtype=float)
    for _ in range(transient):
        x = _cycle(model, system, x, t_s, dt)[0][:, 0]
    M, steps, residual = None, 0, np.inf
    for steps in range(1, max_newton + 1):  # noqa: B007 - steps is reported
        px = _cycle(model, system, x, t_s, dt)[0][:, 0]
        r = px - x
        previous, residual = residual, float(np.linalg.norm(r))
        if residual <= newton_tol * max(1.0, float(np.linalg.norm(x))):
            break
        if residual < 0.05 * previous and M is None:  # the plain iteration contracts fast
            x = px
            continue
        if M is None or residual > 0.3 * previous:  # chord method: refresh a stale M
            M = monodromy_fd(model, system, x, t_s, dt)
        x = x - np.linalg.lstsq(M - np.eye(x.size), r, rcond=None)[0]
    else:
        raise HybridloopError(f"mean-field orbit: Newton did not converge in {max_newton} "
                              f"steps (|P(x) − x| = {residual:.3g})")
    M, work = _monodromy(model, system, x, t_s, dt)  # its base column is the orbit's cycle
    mult = nontrivial_multipliers(system.lattice, M)
    mult = mult[np.argsort(-np.abs(mult), kind="stable")]
    iterates, distances, converged = _iterate(model, system, x0, x, t_s, dt, tolerance,
                                              max_cycles)
    return PoincareResult(phase, system.period, mode, x, M, mult, residual, steps, iterates,
                          distances, tolerance, converged,
                          predicted_cycles(distances[0], x, mult, tolerance), work)


def _iterate(model, system, x0, x_star, t_s, dt, tolerance, max_cycles):
    return iterate_towards(lambda x: _cycle(model, system, x, t_s, dt)[0][:, 0], x0, x_star,
                           tolerance, max_cycles)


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


def orbit_loop(model, system, phase: float, x, n: int, dt: float):
    """(Loop over phases 2πk/n, Trace of the cycle [0, T), states) of the orbit through x at
    the section ``phase``."""
    T = system.period
    t_s = section_time(system, phase)
    if t_s > 0:  # move along the orbit to the cycle start
        plan = make_plan(system.stimulus, t_s, T, dt)
        x = model.integrate(system.lattice, x, [plan], [system.length]).X[:, 0]
    states, force, modes = sampled_cycle(model, system, x, T, n, dt)
    t = T * np.arange(n) / n
    L, v = system.length(t), system.length.velocity(t)
    extra = {"state_1": states[:, 0], "attached": system.lattice.attached(states.T),
             "velocity": v}
    loop = Loop(phase_grid(n), L, force, extra)
    trace = Trace(t, L, np.array([m == "A" for m in modes], dtype=float), force, extra)
    return loop, trace, states


def basis_loop(model, length, level: float, n: int = 256, dt: float | None = None) -> Loop:
    """The periodic orbit at constant ε = level as a sampled loop."""
    dt = dt or model.dt_default
    system = model.system(length, ConstantStimulus(level))
    x = periodic_orbits(model, [system], 0.0)[0][0]
    return orbit_loop(model, system, 0.0, x, n, dt)[0]


def periodic_orbits(model, systems, t_section=0.0, *, steps_per_cycle: int = 0,
                    arch=None, threads=None, tol: float = 1e-9,
                    max_cycles: int = 80) -> tuple[np.ndarray, np.ndarray]:
    """(x*, W) of many orbits: plain return-map iterations of the whole batch at once.

    The step is the model's dt (``steps_per_cycle`` only refines it); a column leaves the
    batch once it moves by less than ``tol`` (relative) in a cycle, so the slowest orbits
    (the high frequencies of a sweep) no longer keep the converged ones cycling.
    """
    lat = systems[0].lattice
    if any(s.lattice is not lat for s in systems):
        raise HybridloopError("a mean-field batch needs one lattice (one length range)")
    t_section = np.broadcast_to(np.asarray(t_section, dtype=float), (len(systems),))
    plans: list[Plan] = []
    for s, t0 in zip(systems, t_section, strict=True):
        dt = model.dt_default if not steps_per_cycle else min(model.dt_default,
                                                              s.period / steps_per_cycle)
        plans.append(make_plan(s.stimulus, t0, t0 + s.period, dt))
    X = np.stack([model.initial_state(s, t0) for s, t0 in zip(systems, t_section,
                                                              strict=True)], axis=1)
    work, active = np.zeros(len(systems)), np.arange(len(systems))
    for _ in range(max_cycles):
        out = model.integrate(lat, X[:, active], [plans[i] for i in active],
                              [systems[i].length for i in active], arch=arch, threads=threads)
        before = X[:, active]
        change = (np.max(np.abs(out.X - before), axis=0)
                  / np.maximum(1e-12, np.abs(before).max(axis=0)))
        X[:, active], work[active] = out.X, out.work
        active = active[change > tol]
        if not active.size:
            break
    else:
        raise HybridloopError(f"mean-field work map: {active.size} orbits not converged in "
                              f"{max_cycles} cycles (relative change {change.max():.3g})")
    return X.T, work


def orbit_study(model, length, stimulus, phase, *, dt: float, n: int = 256,
                tolerance: float = 1e-6, max_cycles: int = 40, transient: int = 3):
    """The ``orbit`` analysis's study (see ``workflows.switched.OrbitStudy``)."""
    from ...switched.poincare import OrbitStudy

    system = model.system(length, stimulus)
    x0 = model.initial_state(system)
    result = find_orbit(model, system, phase, x0, dt=dt, transient=transient,
                        tolerance=tolerance, max_cycles=max_cycles)
    loop, trace, states = orbit_loop(model, system, phase, result.fixed_point, n, dt)
    lat = system.lattice
    jumps = []
    for sw in system.switches:
        for t in sw.times(system.period, 2 * system.period):
            k = int(round((t - system.period) / system.period * n)) % n
            f = float(lat.tension(states[k][:, None], float(length(t)))[0])
            before = system.mode_before(t)
            jumps.append((Event(t, sw.name, "switch", before, sw.target or before, states[k],
                                states[k]), f, f))
    bases = {}
    if isinstance(stimulus, PulseTrain):
        bases = {"A": basis_loop(model, length, stimulus.high, n, dt),
                 "B": basis_loop(model, length, stimulus.low, n, dt)}
    shown = min(max_cycles if result.cycles_to_converge is None
                else result.cycles_to_converge, 6) + 2
    per = 32
    t_s = section_time(system, phase)
    xs = sampled_states(model, system, x0, t_s, t_s + shown * system.period, shown * per, dt)
    transient_phase = system.omega * (t_s + system.period * np.arange(len(xs)) / per)
    switch_phases = {sw.name: float(np.mod(sw.phase, TWO_PI)) for sw in system.switches
                     if sw.target is not None}
    return OrbitStudy(system, result, loop, trace, jumps, bases,
                      (transient_phase, np.array([x[0] for x in xs])), switch_phases)
