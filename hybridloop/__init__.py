"""hybridloop: predict and explain muscle work loops (Nguyen & Venkadesan, splicing hypothesis)."""

from ._basis import BasisLoop, EllipticBasis, HarmonicBasis, SampledBasis
from ._errors import DataFileError, DegenerateProtocolError, HybridloopError, ScenarioError
from ._fourier import Moduli, fourier_moduli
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
from ._shape import (
    ShapeCoordinates,
    from_coordinates,
    harmonic_shape,
    moduli_from_coordinates,
    nondimensional_loop,
    shape_coordinates,
    shape_from_moduli,
)
from ._splice import interpolated_splice, splice
from ._trace import Loop, Trace
from ._version import __version__
from ._work import net_work, pearson_r, relative_rms_error

__all__ = [
    "BasisLoop", "EllipticBasis", "HarmonicBasis", "Moduli", "SampledBasis", "ShapeCoordinates",
    "fourier_moduli", "from_coordinates", "harmonic_shape", "interpolated_splice",
    "moduli_from_coordinates", "nondimensional_loop", "shape_coordinates", "shape_from_moduli",
    "splice",
    "ConstantStimulus", "DataFileError", "DegenerateProtocolError", "HybridloopError",
    "IsometricLength", "Loop", "Model", "PulseTrain", "RunContext", "SampledLength",
    "SampledStimulus", "Scenario", "ScenarioError", "SineLength", "SpikeTrain", "Trace",
    "__version__", "in_window", "load_scenario", "net_work", "pearson_r", "relative_rms_error",
    "replica_seed", "run_scenario",
]
