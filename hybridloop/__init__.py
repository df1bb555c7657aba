"""hybridloop: predict and explain muscle work loops (Nguyen & Venkadesan, splicing hypothesis)."""

import os as _os
from pathlib import Path as _Path

# Taichi prints a banner to stdout on import; keep stdout clean for `--json` output.
_os.environ.setdefault("ENABLE_TAICHI_HEADER_PRINT", "0")
# Host-side BLAS (NumPy, SciPy) on one thread unless the user says otherwise: multi-threaded
# OpenBLAS changes the last bits of dense products with the thread count (measured: the
# mean-field flow chart differed by 2e-13 between a 2-thread process and a Dask worker,
# which runs with one), and results must not depend on it. Taichi's kernels still use every
# core. Only effective before NumPy is first imported (the CLI, a fresh interpreter).
for _var in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ.setdefault(_var, "1")

# Imported from a source checkout (e.g. `python -m hybridloop` in the repository root):
# find the subpackages that installation maps from top-level folders (kernels/ is
# hybridloop.kernels, scenarios/ is hybridloop.scenarios) beside this folder.
_ROOT = _Path(__file__).resolve().parent.parent
if (_ROOT / "pyproject.toml").is_file() and (_ROOT / "kernels" / "__init__.py").is_file():
    __path__.append(str(_ROOT))  # noqa: F821 (the package's own __path__)

from .system.frozen import map_frozen_modules as _map_frozen_modules

_map_frozen_modules()  # before Taichi is imported: its import then costs 0.1-0.2 s less

from ._version import __version__
from .core.errors import DataFileError, DegenerateProtocolError, HybridloopError, ScenarioError
from .core.protocol import (
    ConstantStimulus,
    IsometricLength,
    PulseTrain,
    SampledLength,
    SampledStimulus,
    SineLength,
    SpikeTrain,
    in_window,
)
from .core.random import replica_seed
from .core.trace import Loop, Trace
from .core.work import net_work, pearson_r, relative_rms_error
from .data.ddf import read_ddf
from .data.read import read_recording
from .data.recording import (
    CycleResult,
    Recording,
    fatigue_drift,
    read_csv,
    run_order,
)
from .fitting.loo import FitOptions, LoopData, LoopSet
from .fitting.loo import fit as fit_basis_loops
from .fitting.loo import leave_one_out as leave_one_out_fit
from .fitting.twitch import Twitch, TwitchFit, activations, fit_twitch, periodic_response
from .loops.basis import BasisLoop, EllipticBasis, HarmonicBasis, SampledBasis
from .loops.fourier import Moduli, fourier_moduli
from .loops.shape import (
    ShapeCoordinates,
    from_coordinates,
    harmonic_shape,
    moduli_from_coordinates,
    nondimensional_loop,
    shape_coordinates,
    shape_from_moduli,
)
from .loops.splice import interpolated_splice, splice
from .loops.steady import SteadyState, detect_steady, transient_cycles
from .models.base import Model, SwitchedModel
from .models.crossbridge import CrossbridgeModel, CrossbridgeParams, CrossbridgeRun
from .models.hill import HillModel, HillState, hill_force
from .models.viscoelastic import MaxwellArm, ViscoelasticModel, ViscoelasticState, exact_cycle_work
from .scenario.load import Scenario, load_scenario
from .switched.batch import periodic_orbits, run_batch
from .switched.integrate import integrate as integrate_switched
from .switched.integrate import integrate_scipy, saltation
from .switched.jumps import AffineJump, Identity, Impulse, Projection, UserJump
from .switched.modes import FunctionMode, LinearMode, Mode
from .switched.poincare import PoincareResult, fd_monodromy, find_orbit, return_map
from .switched.system import (
    StateGuard,
    Switch,
    SwitchedSystem,
    pulse_train_system,
    spike_system,
    system_for_stimulus,
)
from .workflows.runner import RunContext, run_scenario

__all__ = [
    "CrossbridgeModel", "CrossbridgeParams", "CrossbridgeRun", "SteadyState", "detect_steady",
    "transient_cycles",
    "AffineJump", "FunctionMode", "HillModel", "HillState", "Identity", "Impulse", "LinearMode",
    "MaxwellArm", "Mode", "PoincareResult", "Projection", "StateGuard", "Switch",
    "SwitchedSystem", "UserJump", "ViscoelasticModel", "ViscoelasticState", "exact_cycle_work",
    "fd_monodromy", "find_orbit", "hill_force", "integrate_scipy", "integrate_switched",
    "periodic_orbits", "pulse_train_system", "return_map", "run_batch", "saltation",
    "spike_system", "system_for_stimulus",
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
    "replica_seed", "run_scenario", "SwitchedModel",
]
