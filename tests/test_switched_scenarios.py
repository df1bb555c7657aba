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


def test_the_instant_fig_s1_orbit_is_the_splice_of_the_basis_orbits(tmp_path):
    scenario = load_scenario(FIG_S1, ["run.samples_per_cycle=256", "run.dt=0.005",
                                      'model.dynamics="instant"'])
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


def _first_order_fixed_point(phi_a, phi_b, omega, taus, levels):
    """Activation on P_A of the periodic orbit, in closed form (two exponential relaxations)."""
    t_a = (phi_b - phi_a) / omega
    t_b = 2 * math.pi / omega - t_a
    decay_a, decay_b = math.exp(-t_a / taus[0]), math.exp(-t_b / taus[1])
    # a0 = lb + (la + (a0 - la) da - lb) db  =>  a0 (1 - da db) = lb (1 - db) + la (1 - da) db
    la, lb = levels
    return (lb * (1 - decay_b) + la * (1 - decay_a) * decay_b) / (1 - decay_a * decay_b), \
        decay_a * decay_b


@pytest.mark.slow
def test_the_fig_s1_orbit_has_a_transient_and_its_closed_form_multiplier(tmp_path):
    scenario = load_scenario(FIG_S1, ["run.samples_per_cycle=256"])
    folder = run_scenario(scenario, tmp_path / "figS1")
    m = json.loads((folder / "summary.json").read_text())["metrics"]
    stim, omega = scenario["stimulus"], scenario["length"]["omega"]
    a0, mu = _first_order_fixed_point(math.radians(stim["on"]), math.radians(stim["off"]),
                                      omega, (0.25, 0.4), (1.0, 0.5))
    assert m["fixed_point"] == [pytest.approx(a0, abs=1e-8)]
    (multiplier,) = m["multipliers"]
    assert complex(*multiplier) == pytest.approx(mu, rel=1e-6)
    assert m["cycles_to_converge"] >= 3, "the figure must show a real transient"


def test_the_orbit_figure_shows_the_transient(tmp_path):
    from hybridloop.figures.switched import orbit_figure
    from hybridloop.workflows.switched import section_phase

    scenario = load_scenario(FIG_S1, ["run.samples_per_cycle=128"])
    an = scenario["analysis"]
    study = scenario.model().orbit_study(scenario.length_protocol(),
                        scenario.stimulus_protocol(), section_phase(scenario),
                        dt=scenario["run"]["dt"], n=128, tolerance=an["tolerance"],
                        max_cycles=an["max_cycles"], transient=an["transient"])
    fig = orbit_figure(study, "figS1")
    convergence = fig.axes[-1]
    (distances, *_) = convergence.get_lines()
    assert len(distances.get_xdata()) >= 4, "convergence panel: more than one iterate"
    state = fig.axes[-2]
    orbit_line = next(ln for ln in state.get_lines() if ln.get_label() == "periodic orbit")
    values = np.asarray(orbit_line.get_ydata())
    assert np.unique(np.round(values, 6)).size > 20, "the state varies smoothly, not 2 levels"
    loops = fig.axes[1]
    assert len(loops.get_lines()) >= 3  # two basis orbits and the spliced orbit


@pytest.mark.slow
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
