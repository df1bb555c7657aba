"""hybridloop: predict and explain muscle work loops (Nguyen & Venkadesan, splicing hypothesis)."""

from ._basis import BasisLoop, EllipticBasis, HarmonicBasis, SampledBasis
from ._ddf import read_ddf
from ._errors import DataFileError, DegenerateProtocolError, HybridloopError, ScenarioError
from ._fourier import Moduli, fourier_moduli
from ._loo import FitOptions, LoopData, LoopSet
from ._loo import fit as fit_basis_loops
from ._loo import leave_one_out as leave_one_out_fit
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
from ._recording import CycleResult, Recording, fatigue_drift, read_csv, read_recording, run_order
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
from ._twitch import Twitch, TwitchFit, activations, fit_twitch, periodic_response
from ._version import __version__
from ._work import net_work, pearson_r, relative_rms_error

__all__ = [
    "CycleResult", "FitOptions", "LoopData", "LoopSet", "Recording", "Twitch", "TwitchFit",
    "activations", "fatigue_drift", "fit_basis_loops", "fit_twitch", "leave_one_out_fit",
    "periodic_response", "read_csv", "read_ddf", "read_recording", "run_order",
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
