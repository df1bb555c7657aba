"""Tunable Maxwell bodies, standard linear solids and generalised Maxwell bodies."""

import math

import numpy as np
import pytest

from hybridloop.core.protocol import ConstantStimulus, PulseTrain, SineLength
from hybridloop.loops.fourier import fourier_moduli
from hybridloop.models.materials import maxwell_moduli
from hybridloop.models.viscoelastic import (
    MaxwellArm,
    ViscoelasticModel,
    ViscoelasticState,
    exact_cycle_work,
    maxwell_state,
)
from hybridloop.scenario.load import load_scenario
from hybridloop.switched.batch import periodic_orbits
from hybridloop.switched.integrate import integrate
from hybridloop.switched.poincare import find_orbit
from hybridloop.workflows.runner import run_scenario


def test_maxwell_moduli_are_the_methods_b_expressions():
    w = np.geomspace(0.05, 20, 30)
    storage, loss = maxwell_state(0.0, 1.0, 1.0).moduli(w)
    assert np.allclose(storage, w**2 / (w**2 + 1), rtol=1e-14)
    assert np.allclose(loss, w / (w**2 + 1), rtol=1e-14)
    s2, l2 = maxwell_state(0.0, 2.0, 0.5).moduli(w)
    assert np.allclose((s2, l2), maxwell_moduli(w, 2.0, 0.5), rtol=1e-14)


def test_simulated_basis_orbit_has_the_closed_form_moduli():
    state = ViscoelasticState(0.7, 0.4, (MaxwellArm(1.0, 0.5), MaxwellArm(3.0, 6.0)), 0.1)
    other = ViscoelasticState(0.0, 0.1, (MaxwellArm(0.5, 1.0), MaxwellArm(0.5, 1.0)))
    model = ViscoelasticModel(state, other)
    length = SineLength(0.6, 1.3, 0.25)
    system = model.system(length, ConstantStimulus(1.0))
    res = find_orbit(system, 0.0, model.initial_state(system), dt=0.002, max_cycles=1)
    n = 512
    times = length.period * np.arange(n) / n
    sol = integrate(system, res.fixed_point, 0.0, length.period, dt=0.002, samples=times)
    moduli = fourier_moduli(length.omega * times, sol.force, length.amplitude)
    basis = state.basis(length)
    assert moduli.f0 == pytest.approx(basis.f0, abs=1e-10)
    assert moduli.storage[0] == pytest.approx(basis.storage, abs=1e-10)
    assert moduli.loss[0] == pytest.approx(basis.loss, abs=1e-10)
    assert basis.storage == pytest.approx(0.4 + 1.0 * 0.65**2 / (1 + 0.65**2)
                                          + 3.0 * 2.6**2 / (1 + 2.6**2))


def test_exact_cycle_work_for_several_arms_matches_rk4():
    a = ViscoelasticState(1.0, 0.3, (MaxwellArm(1.0, 0.5), MaxwellArm(2.0, 4.0)), 0.1)
    b = ViscoelasticState(0.2, 0.1, (MaxwellArm(0.5, 1.0), MaxwellArm(0.3, 0.6)), 0.0)
    model = ViscoelasticModel(a, b)
    length = SineLength(0.9, 1.4, 0.3)
    stims = [PulseTrain(1.0, 0.0, x, y, 1.4) for x, y in ((0.3, 2.0), (4.0, 1.0), (1.0, 6.0))]
    _, works = periodic_orbits([model.system(length, s) for s in stims], 0.0,
                               steps_per_cycle=1024)
    exact = [exact_cycle_work(model, length, s) for s in stims]
    assert np.abs(works - exact).max() < 1e-10


def test_stimulus_level_mixes_the_two_states():
    a, b = maxwell_state(2.0, 1.0, 4.0, 0.4), maxwell_state(0.0, 0.5, 2.0)
    half = ViscoelasticModel(a, b).state(0.5)
    assert half.force == 1.0 and half.neutral_length == pytest.approx(0.2)
    assert half.arms[0] == MaxwellArm(0.75, 3.0)


def test_a_maxwell_model_runs_in_the_generic_loops_analysis(tmp_path):
    path = tmp_path / "maxwell_loops.toml"
    path.write_text("""
name = "maxwell_loops"
[model]
type = "maxwell"
A = { force = 1.0, stiffness = 1.0, viscosity = 0.5 }
B = { force = 0.0, stiffness = 0.5, viscosity = 0.5 }
[length]
amplitude = 1.0
omega = 1.0
[stimulus]
type = "pulse-train"
on = 30.0
off = 225.0
[analysis]
type = "loops"
[run]
cycles = 2
discard = 2
dt = 0.005
samples_per_cycle = 2048
""")
    scenario = load_scenario(path)
    folder = run_scenario(scenario, tmp_path / "out")
    import json

    summary = json.loads((folder / "summary.json").read_text())
    model = scenario.model()
    exact = exact_cycle_work(model, scenario.length_protocol(), scenario.stimulus_protocol())
    # loops are resampled on 2048 phases: the trapezoid across the two force jumps costs ~1e-3
    assert summary["metrics"]["net_work_mean"] == pytest.approx(exact, abs=3e-3)
    assert (folder / "traces" / "replica0.csv").exists()
    assert math.isclose(scenario["run"]["dt"], 0.005)
