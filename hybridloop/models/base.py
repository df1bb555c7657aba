"""The model contracts: ``Model`` maps a protocol to a ``Trace``; ``SwitchedModel`` is also a
piecewise-smooth switched system (modes, switching planes, jumps) whose loops are orbits."""

from __future__ import annotations

import abc

import numpy as np

from ..core.progress import QUIET, Progress
from ..core.protocol import Length, Stimulus
from ..core.trace import Trace
from ..loops.basis import BasisLoop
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
