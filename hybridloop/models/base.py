"""The ``Model`` contract: anything that maps a protocol to a ``Trace``."""

from __future__ import annotations

import abc

from ..core.progress import QUIET, Progress
from ..core.protocol import Length, Stimulus
from ..core.trace import Trace


class Model(abc.ABC):
    """A material or muscle model driven by an imposed length and a stimulus.

    Contract for ``simulate``:
    - returns a ``Trace`` sampled every ``dt`` (or a documented decimation of it) from
      ``t = 0`` to ``t_stop`` inclusive of neither more than one step beyond;
    - ``force`` follows DESIGN.md's sign (positive when contracting);
    - the same ``seed`` gives the same trace, whatever the thread count;
    - it starts from the model's documented initial state (``state`` carries a previous
      run's final state where the model supports continuation).
    """

    @abc.abstractmethod
    def simulate(self, length: Length, stimulus: Stimulus, *, t_stop: float, dt: float,
                 seed: int = 0, progress: Progress = QUIET) -> Trace:
        """Run the model under the protocol."""
