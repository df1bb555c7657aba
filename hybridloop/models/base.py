"""The model contracts: ``Model`` maps a protocol to a ``Trace``; ``SwitchedModel`` is also a
piecewise-smooth switched system (modes, switching planes, jumps) whose loops are orbits."""

from __future__ import annotations

import abc
from typing import Protocol

import numpy as np

from ..core.progress import QUIET, Progress
from ..core.protocol import Length, Stimulus
from ..core.trace import Trace
from ..loops.basis import BasisLoop
from ..switched.orbit_study import study_orbit
from ..switched.poincare import CycleBatch, OrbitSampler, OrbitStudy, ReferenceSampler, batch_orbits
from ..switched.system import SwitchedSystem


class Model(abc.ABC):
    """A material or muscle model driven by an imposed length and a stimulus.

    Contract for ``simulate``:
    - returns a ``Trace`` sampled every ``dt`` (or a documented decimation of it) from
      ``t = 0`` to ``t_stop`` inclusive of neither more than one step beyond;
    - ``force`` follows ARCHITECTURE.md's sign (tension positive, so work done by the muscle
      on the cycle is positive);
    - the same ``seed`` gives the same trace, whatever the thread count;
    - it starts from the model's documented initial state (``state`` carries a previous
      run's final state where the model supports continuation).
    """

    @abc.abstractmethod
    def simulate(self, length: Length, stimulus: Stimulus, *, t_stop: float, dt: float,
                 seed: int = 0, progress: Progress = QUIET) -> Trace:
        """Run the model under the protocol."""


class SwitchedModel(Model):
    """A model that is a switched system: what the orbit, work-map and Poincaré tools use.

    Contract, beyond ``simulate`` (which must equal integrating ``system``):
    - ``system(length, stimulus)`` the ``SwitchedSystem``: one mode per stimulus level, the
      stimulus's switching times as switching planes φ_A, φ_B, and the model's jump maps;
    - ``initial_state(system, t0)`` the documented state at ``t0`` (the same one
      ``simulate`` starts from);
    - ``level_bases(length, high, low)`` the basis loops at constant stimulus levels
      ``high`` and ``low`` (closed forms where the model has them), the loops that an
      instantaneous splice of this model joins.

    How its cycles are computed is ``orbit_sampler`` (one system from a section: the orbit
    and ``poincare``) and ``cycle_batch`` (many systems at once: the work map); the orbit
    finders themselves are the same for every model.
    """

    @abc.abstractmethod
    def system(self, length: Length, stimulus: Stimulus) -> SwitchedSystem:
        """The switched system driven by the protocol."""

    @abc.abstractmethod
    def initial_state(self, system: SwitchedSystem, t0: float = 0.0) -> np.ndarray:
        """The internal state at ``t0``."""

    @abc.abstractmethod
    def level_bases(self, length: Length, high: float, low: float
                    ) -> tuple[BasisLoop, BasisLoop]:
        """Basis loops at the constant stimulus levels ``high`` and ``low``."""

    def orbit_sampler(self, system: SwitchedSystem, phase: float, dt: float) -> OrbitSampler:
        """How the orbit tools compute this model's cycles from the section ``phase``: the
        reference integrator with its exact monodromy unless overridden."""
        return ReferenceSampler(system, phase, dt)

    def cycle_batch(self, systems: list[SwitchedSystem], t_section=0.0,
                    **options) -> CycleBatch:
        """Many systems' cycles at once: the Taichi batch of linear-state modes
        (``switched.batch.TaichiCycles``; options ``dt``, ``steps_per_cycle``, ``arch``,
        ``threads``) unless overridden."""
        from ..switched.batch import TaichiCycles

        return TaichiCycles(systems, t_section, **options)

    def orbit_study(self, length: Length, stimulus: Stimulus, phase: float, **options
                    ) -> OrbitStudy:
        """The periodic orbit at the section ``phase`` (``switched.orbit_study``)."""
        return study_orbit(self, length, stimulus, phase, **options)

    def periodic_orbits(self, systems: list[SwitchedSystem], t_section: float = 0.0, *,
                        tol: float = 1e-9, max_cycles: int = 80,
                        **options) -> tuple[np.ndarray, np.ndarray]:
        """Fixed points and net work of many systems' orbits in one batch
        (``poincare.batch_orbits`` on ``cycle_batch``; ``tol`` and ``max_cycles`` bound the
        iteration of a batch whose return maps are not affine)."""
        return batch_orbits(self.cycle_batch(systems, t_section, **options), tol=tol,
                            max_cycles=max_cycles)


class EnsembleRun(Protocol):
    """A run that the Fig 6 flow chart drives (``new_run(seed, dt)`` of the crossbridge
    Monte Carlo and of its mean-field limit): continued by repeated ``advance`` calls.

    - ``equilibrate(length, eps, duration, progress)`` isometric pre-run, clock reset to 0;
    - ``state()`` / ``load(*state)`` save and restore the ensemble;
    - ``use_stream(purpose)`` draw from the seed's stream ``purpose`` from now on;
    - ``advance(length, stimulus, t_stop)`` the trace up to ``t_stop``, its first sample
      repeating the previous call's last.
    """

    def equilibrate(self, length: float, eps: float, duration: float, progress=...) -> Trace:
        ...

    def state(self) -> tuple: ...

    def load(self, *state) -> None: ...

    def use_stream(self, purpose: int) -> None: ...

    def advance(self, length: Length, stimulus: Stimulus, t_stop: float) -> Trace: ...
