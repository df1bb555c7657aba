"""The Fig 6 flow chart at small N: the paper's claims that the runs support, with error bars
from four independent sub-ensembles (5,000 crossbridges each), and the one they do not.

Scale: N = 20,000, dt = 0.05 (the paper scenario: N = 500,000, dt = 0.02). T = 60 is slow
against the activation's decay (~9/k_a); T = 10 is faster than it.
"""

from __future__ import annotations

import json
import math

import pytest

from hybridloop.core.errors import ScenarioError
from hybridloop.scenario.load import validate
from hybridloop.workflows.runner import run_scenario


def _raw(**analysis):
    return {
        "name": "flowchart_test",
        "model": {"type": "crossbridge", "n": 20_000, "groups": 4, "equilibrate": 40.0},
        "length": {"type": "sine", "amplitude": 1.0},
        "stimulus": {"type": "pulse-train", "high": 0.15, "low": math.exp(-5), "on": 45.0,
                     "off": 180.0},
        "run": {"dt": 0.05},
        "analysis": {"type": "flowchart", "periods": [10.0, 60.0], "small_amplitude": 0.25,
                     **analysis},
    }


@pytest.fixture(scope="module")
def summary(tmp_path_factory):
    folder = run_scenario(validate(_raw()), tmp_path_factory.mktemp("fc") / "run")
    data = json.loads((folder / "summary.json").read_text())
    data["folder"] = folder
    return data


def _period(summary, period):
    return next(f for f in summary["metrics"]["frequencies"] if f["period"] == period)


@pytest.mark.slow
def test_run_folder_records_everything(summary):
    names = {c["name"] for c in summary["comparisons"]}
    assert "T60 predicted vs work loop" in names and "T10 spliced vs work loop" in names
    assert (summary["folder"] / "figures" / "flowchart.png").exists()
    assert (summary["folder"] / "figures" / "flowchart_small_amplitude.png").exists()
    slow = _period(summary, 60.0)
    assert all(slow["steady_reached"].values())
    assert set(slow["transient_cycles"]) == {"basis_A", "basis_B", "isometric", "work_loop",
                                            "small_A", "small_B"}


@pytest.mark.slow
def test_predicted_loop_reconstructs_the_slow_work_loop(summary):
    """Claim (holds at T = 60): F = a F_A + (1 − a) F_B reproduces shape and net work."""
    p = _period(summary, 60.0)["predicted"]
    assert p["r"] - 4 * p["r_sem"] > 0.98
    assert abs(p["work_ratio"] - 1) < 4 * p["work_ratio_sem"]
    assert p["rms_relative"] < 0.08


@pytest.mark.slow
def test_spliced_loop_underlies_the_shape(summary):
    """Claim (holds at T = 60): the instantaneous splice already carries the shape (far
    above basis A alone); the isometric dynamics then smooth it (RMS error drops)."""
    f = _period(summary, 60.0)
    spliced, alone, predicted = f["spliced"], f["basis_A_alone"], f["predicted"]
    assert spliced["r"] > 0.85
    assert spliced["r"] - 4 * spliced["r_sem"] > alone["r"] + 4 * alone["r_sem"]
    assert predicted["rms_relative"] < 0.5 * spliced["rms_relative"]


@pytest.mark.slow
def test_small_amplitude_basis_loops_predict_nearly_as_well(summary):
    """Claim (holds at T = 60): moduli from ΔL = 0.25 scaled to ΔL = 1 lose little."""
    f = _period(summary, 60.0)
    small, large = f["predicted_small"], f["predicted"]
    assert small["r"] > 0.98
    assert abs(small["r"] - large["r"]) < 4 * math.hypot(small["r_sem"], large["r_sem"]) + 0.01
    assert abs(small["work_ratio"] - 1) < 4 * small["work_ratio_sem"]


@pytest.mark.slow
def test_fast_work_loop_is_not_reconstructed(summary):
    """The claim does not hold at T = 10 (faster than the activation decays): normalising
    the isometric response to 0..1 forces full swings between F_B and F_A that the work
    loop never makes, and the predicted net work misses by many standard errors."""
    f = _period(summary, 10.0)
    p = f["predicted"]
    assert abs(p["work_ratio"] - 1) > 4 * p["work_ratio_sem"]
    assert p["rms_relative"] > 2 * _period(summary, 60.0)["predicted"]["rms_relative"]


@pytest.mark.slow
def test_activation_rises_at_phi_a_and_decays_after_phi_b(tmp_path):
    import numpy as np

    from hybridloop.core.trace import Trace

    raw = _raw(periods=[60.0], small_amplitude=0.0)
    folder = run_scenario(validate(raw), tmp_path / "run")
    loops = Trace.from_csv(folder / "traces" / "T60_loops.csv")
    phase = np.degrees(loops.t * 2 * math.pi / 60.0)
    a = loops.extra["activation"]
    assert a[(phase > 30) & (phase < 44)].max() < 0.2  # before φ_A = 45°
    assert a[(phase > 70) & (phase < 180)].min() > 0.85  # rises within ~1/k_a
    after = a[(phase > 190) & (phase < 330)]
    assert after[0] > after[-1] + 0.5  # decays over tens of 1/k_a after φ_B


@pytest.mark.parametrize("section, key, value, where", [
    ("stimulus", "type", "constant", "stimulus.type"),
    ("length", "type", "isometric", "length.type"),
    ("analysis", "small_amplitude", 1.5, "analysis.small_amplitude"),
])
def test_flowchart_scenario_errors(section, key, value, where):
    raw = _raw()
    raw[section] = {**raw[section], key: value}
    if section == "stimulus":
        raw["stimulus"] = {"type": "constant", "value": 0.15}
    if section == "length":
        raw["length"] = {"type": "isometric"}
    with pytest.raises(ScenarioError) as err:
        validate(raw)
    assert err.value.key == where
