"""The spliced periodic orbit of a switched model, studied for its figure and metrics.

``study_orbit`` takes a model that provides ``system(length, stimulus)`` and
``initial_state(system, t0)`` (``models.base.SwitchedModel``'s default ``orbit_study``):
the return map at a section phase, the orbit over one cycle as a loop and a trace, its
jumps with the force before and after, the basis orbits at the pulse train's two levels
and the transient from the initial state.
"""

from __future__ import annotations

import numpy as np

from ..core.phase import TWO_PI, phase_grid
from ..core.protocol import ConstantStimulus, PulseTrain
from ..core.trace import Loop, Trace
from .integrate import integrate
from .poincare import OrbitStudy, PoincareResult, find_orbit, section_time
from .system import SwitchedSystem


def _cycle_samples(system: SwitchedSystem, x: np.ndarray, t0: float, n: int):
    """One cycle from the state ``x`` at ``t0`` (a multiple of T), sampled at 2πk/n."""
    T = system.period
    times = t0 + T * np.arange(n) / n
    return integrate(system, x, t0, t0 + T, dt=_dt(system, n), samples=times)


def _dt(system: SwitchedSystem, n: int) -> float:
    return system.period / max(n, 64)


def periodic_loop(system: SwitchedSystem, result: PoincareResult, n: int):
    """(Loop, Trace, Solution) of the periodic orbit over the cycle [T, 2T) (phase 0 to 2π)."""
    T = system.period
    t_s = section_time(system, result.section_phase)
    to_zero = integrate(system, result.fixed_point, t_s, T, dt=_dt(system, n),
                        mode=system.mode_before(t_s)) if t_s > 0 else None
    x0 = to_zero.x_final if to_zero else result.fixed_point
    sol = _cycle_samples(system, x0, T, n)
    L, v = system.length(sol.t), system.length.velocity(sol.t)
    extra = {f"state_{i + 1}": sol.x[:, i] for i in range(system.dim)}
    extra["velocity"] = v
    loop = Loop(phase_grid(n), L, sol.force, extra)
    mode_a = np.array([m == "A" for m in sol.mode], dtype=float)
    trace = Trace(sol.t - T, L, mode_a, sol.force, extra)
    return loop, trace, sol


def study_orbit(model, length, stimulus, phase: float, *, dt: float, n: int = 256,
                tolerance: float = 1e-6, max_cycles: int = 200,
                transient: int = 3) -> OrbitStudy:
    """Return map at ``phase``, the periodic orbit, its jumps, basis orbits and transient."""
    system = model.system(length, stimulus)
    result = find_orbit(system, phase, model.initial_state(system), dt=dt, transient=transient,
                        tolerance=tolerance, max_cycles=max_cycles)
    loop, trace, sol = periodic_loop(system, result, n)
    jumps = [(ev, system.force(ev.mode_before, ev.t, ev.x_minus),
              system.force(ev.mode_after, ev.t, ev.x_plus))
             for ev in sol.events if ev.kind == "switch"]
    bases = {}
    if isinstance(stimulus, PulseTrain):
        for name, level in (("A", stimulus.high), ("B", stimulus.low)):
            basis_system = model.system(length, ConstantStimulus(level))
            basis = find_orbit(basis_system, 0.0, model.initial_state(basis_system), dt=dt,
                               transient=transient, tolerance=tolerance, max_cycles=2)
            bases[name] = periodic_loop(basis_system, basis, n)[0]
    converged = result.cycles_to_converge
    shown = min(max_cycles if converged is None else converged, 8) + 2
    t_s = section_time(system, phase)
    run = integrate(system, model.initial_state(system), t_s, t_s + shown * system.period,
                    dt=dt, mode=system.mode_before(t_s),
                    samples=t_s + system.period / n * np.arange(shown * n))
    switch_phases = {sw.name: float(np.mod(sw.phase, TWO_PI)) for sw in system.switches
                     if sw.target is not None}
    return OrbitStudy(system, result, loop, trace, jumps, bases,
                      (system.omega * run.t, run.x[:, 0]), switch_phases)
