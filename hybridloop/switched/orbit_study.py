"""The spliced periodic orbit of a switched model, studied for its figure and metrics.

``study_orbit`` takes a model that provides ``system(length, stimulus)``,
``initial_state(system, t0)`` and ``orbit_sampler(system, phase, dt)`` (``models.base.
SwitchedModel``): the return map at a section phase, the orbit over one cycle as a loop and a
trace, its jumps with the force before and after, the basis orbits at the pulse train's two
levels and the transient from the initial state. How the cycles are computed is the
sampler's (``poincare.OrbitSampler``); the study is the same for every model.
"""

from __future__ import annotations

import numpy as np

from ..core.phase import TWO_PI
from ..core.protocol import ConstantStimulus, Length, PulseTrain, Stimulus
from .poincare import OrbitStudy, solve_orbit


def study_orbit(model, length: Length, stimulus: Stimulus, phase: float, *, dt: float,
                n: int = 256, tolerance: float = 1e-6, max_cycles: int = 200,
                transient: int = 3) -> OrbitStudy:
    """Return map at ``phase``, the periodic orbit, its jumps, basis orbits and transient."""
    system = model.system(length, stimulus)
    sampler = model.orbit_sampler(system, phase, dt)
    x0 = model.initial_state(system)
    result = solve_orbit(sampler, x0, transient=transient, tolerance=tolerance,
                         max_cycles=max_cycles)
    cycle = sampler.periodic_cycle(result.fixed_point, n)
    bases = {}
    if isinstance(stimulus, PulseTrain):
        for name, level in (("A", stimulus.high), ("B", stimulus.low)):
            basis_system = model.system(length, ConstantStimulus(level))
            basis = model.orbit_sampler(basis_system, 0.0, dt)
            x = basis.basis_state(model.initial_state(basis_system), transient=transient,
                                  tolerance=tolerance)
            bases[name] = basis.periodic_cycle(x, n).loop
    converged = result.cycles_to_converge
    shown = min(max_cycles if converged is None else converged, sampler.transient_cycles) + 2
    switch_phases = {sw.name: float(np.mod(sw.phase, TWO_PI)) for sw in system.switches
                     if sw.target is not None}
    return OrbitStudy(system, result, cycle.loop, cycle.trace, cycle.jumps, bases,
                      sampler.transient(x0, shown, n), switch_phases)
