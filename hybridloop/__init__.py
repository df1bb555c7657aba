"""hybridloop: predict and explain muscle work loops (Nguyen & Venkadesan, splicing hypothesis)."""

from ._errors import DataFileError, DegenerateProtocolError, HybridloopError, ScenarioError
from ._model import Model, replica_seed
from ._protocol import (
    ConstantStimulus,
    IsometricLength,
    PulseTrain,
    SampledLength,
    SampledStimulus,
    SineLength,
    SpikeTrain,
    in_window,
)
from ._runner import RunContext, run_scenario
from ._scenario import Scenario, load_scenario
from ._trace import Loop, Trace
from ._version import __version__
from ._work import net_work, pearson_r, relative_rms_error

__all__ = [
    "ConstantStimulus", "DataFileError", "DegenerateProtocolError", "HybridloopError",
    "IsometricLength", "Loop", "Model", "PulseTrain", "RunContext", "SampledLength",
    "SampledStimulus", "Scenario", "ScenarioError", "SineLength", "SpikeTrain", "Trace",
    "__version__", "in_window", "load_scenario", "net_work", "pearson_r", "relative_rms_error",
    "replica_seed", "run_scenario",
]
