"""Scenario keys, cross-field checks and workflows of the switched models; the bench."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from hybridloop.cli.main import cli
from hybridloop.core.errors import ScenarioError
from hybridloop.scenario.load import load_scenario
from hybridloop.workflows.runner import run_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
FIG_S1 = SCENARIOS / "paper" / "figS1_hill_orbit.toml"
WORKMAP = SCENARIOS / "examples" / "workmap_maxwell.toml"


SLS = """
name = "sls"
[model]
type = "sls"
A = { force = 1.0, stiffness = 0.5, arm_stiffness = [1.0, 2.0], arm_viscosity = [1.0, 0.5] }
B = { arm_stiffness = [0.5, 0.5], arm_viscosity = [1.0, 1.0] }
[length]
omega = 1.0
[stimulus]
type = "pulse-train"
on = 10.0
off = 200.0
[analysis]
type = "orbit"
"""


@pytest.mark.parametrize(("overrides", "key", "words"), [
    (["model.A.arm_viscosity=[1.0]"], "model.A.arm_viscosity", "arm viscosities"),
    (["model.B.arm_stiffness=[1.0]", "model.B.arm_viscosity=[1.0]"], "model.B.arm_stiffness",
     "same number"),
    (["model.dynamics=\"twitch\""], "model.dynamics", "spikes"),
    (["model.A.tau=0.0"], "model.A.tau", "> 0"),
    (["model.jump=\"sideways\""], "model.jump", "one of"),
    (["analysis.section=\"middle\""], "analysis.section", "one of"),
])
def test_bad_switched_scenarios_name_the_key(overrides, key, words, tmp_path):
    base = FIG_S1
    if "arm" in key:
        base = tmp_path / "sls.toml"
        base.write_text(SLS)
        load_scenario(base)  # valid as written
    with pytest.raises(ScenarioError) as err:
        load_scenario(base, overrides)
    assert err.value.key == key
    assert words in str(err.value)
    assert "\n" not in str(err.value)


def test_work_map_needs_a_pulse_train_and_a_switched_model(tmp_path):
    path = tmp_path / "constant.toml"
    path.write_text(WORKMAP.read_text().replace('type = "pulse-train"', 'type = "constant"')
                    .replace("on = 30.0", "").replace("off = 225.0", ""))
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    assert err.value.key == "stimulus.type" and "pulse" in str(err.value)
    path.write_text(WORKMAP.read_text().replace('type = "maxwell"', 'type = "linear"')
                    .replace('jump = "identity"', ""))
    with pytest.raises(ScenarioError) as err:
        load_scenario(path, ["model.A={}", "model.B={}"])
    assert err.value.key == "model.type" and "switched model" in str(err.value)
    with pytest.raises(ScenarioError) as err:
        load_scenario(WORKMAP, ["analysis.omega_min=30.0"])
    assert err.value.key == "analysis.omega_max"


def test_the_fig_s1_orbit_is_the_splice_of_the_basis_orbits(tmp_path):
    scenario = load_scenario(FIG_S1, ["run.samples_per_cycle=256", "run.dt=0.005"])
    folder = run_scenario(scenario, tmp_path / "figS1")
    summary = json.loads((folder / "summary.json").read_text())
    m = summary["metrics"]
    assert m["fixed_point"] == [pytest.approx(0.5)]  # state B's activation on the plane P_A
    assert m["multipliers"] == [[0.0, 0.0]]
    phases = [j["phase_deg"] for j in m["jumps"]]
    assert phases == [pytest.approx(30.0), pytest.approx(math.degrees(math.asin(0.4)) + 180)]
    assert [j["state_after"] for j in m["jumps"]] == [[1.0], [0.5]]
    (cmp,) = summary["comparisons"]
    assert cmp["pearson_r"] == pytest.approx(1.0, abs=1e-12)
    (orbit_run,) = summary["runs"]
    assert cmp["net_work_reference"] == orbit_run["net_work"], "the orbit is the reference"
    assert cmp["net_work_predicted"] == pytest.approx(cmp["net_work_reference"], abs=1e-12)
    assert m["basis_A_net_work"] < m["basis_B_net_work"] < 0  # both basis loops dissipate
    assert (folder / "figures" / "orbit.png").stat().st_size > 20000


def test_small_work_map_with_projection_equals_the_splice(tmp_path):
    scenario = load_scenario(WORKMAP, ["analysis.grid=6", "analysis.frequencies=5",
                                       "model.jump=\"projection\"",
                                       "analysis.steps_per_cycle=1024"])
    folder = run_scenario(scenario, tmp_path / "wm")
    m = json.loads((folder / "summary.json").read_text())["metrics"]
    assert m["orbits"] == 6 * 5 + 5
    assert m["max_abs_difference_vs_splice"] < 1e-8
    sweep = m["frequency_sweep"]
    assert np.allclose(sweep["net_work"], sweep["net_work_splice"], atol=1e-8)
    table = np.loadtxt(folder / "work_map.csv", delimiter=",", skiprows=1)
    assert table.shape == (30, 4)
    assert np.ptp(table[:, 2]) > 1.0  # the phases matter


def test_bench_switched_agrees_with_scipy(capsys):
    assert cli(["bench", "switched", "--grid", "3", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) >= {"taichi_s", "scipy_s", "ratio", "grid", "max_abs_difference"}
    assert out["grid"] == 3 and out["points"] == 6
    assert out["max_abs_difference"] < 1e-7
    assert out["taichi_max_error"] <= out["scipy_max_error"] < 1e-7
