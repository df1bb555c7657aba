"""Resource estimates: exact counts of the work a run does, and the refusal rule."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from hybridloop import ScenarioError, load_scenario
from hybridloop.cli.main import cli
from hybridloop.scenario import estimate as E

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted((ROOT / "scenarios").rglob("*.toml"))
BASIS = ROOT / "scenarios" / "examples" / "crossbridge_basis.toml"


def test_crossbridge_motor_steps_are_counted_exactly():
    s = load_scenario(BASIS)
    n, dt, eq = s["model"]["n"], s["run"]["dt"], s["model"]["equilibrate"]
    period = 2 * math.pi / s["length"]["omega"]
    steps = math.ceil(s["run"]["cycles"] * period / dt - 1e-9) + eq / dt
    est = E.estimate(s)
    assert est.work["motor-steps"] == pytest.approx(n * steps * s["run"]["replicas"], rel=1e-12)
    assert est.work["motor-steps"] == pytest.approx(50_000 * 7000 * 3, rel=1e-12)


def test_material_samples_match_the_trace_a_run_makes():
    s = load_scenario(ROOT / "scenarios" / "examples" / "tunable_material_loops.toml")
    run, length = s["run"], s.length_protocol()
    cycles = run["cycles"] + (0 if run["discard"] == "auto" else run["discard"])
    trace = s.model().simulate(length, s.stimulus_protocol(), t_stop=cycles * length.period,
                               dt=run["dt"])
    est = E.estimate(s)
    # one sample per time step after t = 0, per replica, plus the phase grid of every cycle
    grid = run["replicas"] * trace.t[-1] / length.period * run["samples_per_cycle"]
    assert est.work["samples"] == pytest.approx(run["replicas"] * (trace.t.size - 1) + grid,
                                                rel=1e-9)


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_shipped_scenarios_are_far_within_the_limits(path):
    est = E.check_resources(load_scenario(path))
    assert est.seconds < E.MAX_SECONDS / 100
    assert est.memory_bytes < 2**31


def test_memory_rule_names_the_key_and_force_lifts_it(monkeypatch):
    monkeypatch.setattr(E, "machine_memory", lambda: 2.0**30)  # a 1 GiB machine
    with pytest.raises(ScenarioError, match=r"key 'model.n': the run would hold .* more than "
                       r"this machine's 1 GiB \(driven by model.n;"):
        load_scenario(BASIS, ["model.n=30000000"])
    assert load_scenario(BASIS, ["model.n=30000000"], force=True)["model"]["n"] == 30_000_000


def test_hard_limits_hold_even_with_force():
    with pytest.raises(ScenarioError, match="exceed the 2,147,483,647 a Taichi field"):
        load_scenario(BASIS, ["model.n=3000000000"], force=True)


def test_validate_estimate_prints_memory_work_and_time(capsys):
    assert cli(["validate", "--estimate", "--json", str(BASIS)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["work"]["motor-steps"] == pytest.approx(1.05e9)
    # docs/reliability.md states "about 11 s" for this file: 1.05e9 motor-steps at 2e8/s,
    # 21,000 time steps at 1.5e4/s, 4 s of start-up and kernel load, the cycles and grids
    assert out["seconds"] == pytest.approx(5.25 + 1.4 + 4.0 + 4608 / 5e6 + 18 / 115, rel=1e-9)
    assert "about 11 s" in (ROOT / "docs" / "reliability.md").read_text()
    assert out["work"]["cycle loops"] == pytest.approx(3 * 6)  # 3 replicas × 6 cycles
    assert {"memory_bytes", "keys", "machine_memory_bytes"} <= set(out)
    assert cli(["validate", "--estimate", str(BASIS), "--set", "run.cycles=1000000000"]) == 2
    out, err = capsys.readouterr()
    assert "motor-steps" in out and "pass --force" in err  # the estimate, then the refusal


FIG6 = ROOT / "scenarios" / "paper" / "fig6_sarcomere.toml"


def test_flowchart_protocols_are_costed_until_the_steady_state_stops_them():
    s = load_scenario(FIG6)
    an, dt, n = s["analysis"], s["run"]["dt"], s["model"]["n"]
    # 6 protocols (4 + the two small-amplitude bases), each 2·steady_cycles = 4 cycles of
    # every period (not max_cycles = 12), and the isometric pre-runs at the two levels
    steps = 6 * 4 * sum(an["periods"]) / dt + 2 * s["model"]["equilibrate"] / dt
    est = E.estimate(s)
    assert est.work["motor-steps"] == pytest.approx(n * steps, rel=1e-12)
    assert est.work["time steps"] == pytest.approx(steps, rel=1e-12)
    assert est.keys == list(dict.fromkeys(est.keys))  # each key once


def test_expected_cycles_follow_the_detection_and_the_cap():
    from hybridloop.scenario.cost_models import expected_cycles

    off = {"recordings": False, "cycles": 9}
    assert expected_cycles({"steady_cycles": 2, "max_cycles": 12, "export": off}) == 4
    assert expected_cycles({"steady_cycles": 1, "max_cycles": 12, "export": off}) == 2
    assert expected_cycles({"steady_cycles": 5, "max_cycles": 6, "export": off}) == 6
    # an export of more cycles than steady_cycles is run and averaged too
    on = {"recordings": True, "cycles": 3}
    assert expected_cycles({"steady_cycles": 2, "max_cycles": 12, "export": on}) == 6


CHAR = ROOT / "scenarios" / "examples" / "characterize_sarcomere.toml"
CHAR_MC = ROOT / "scenarios" / "examples" / "characterize_sarcomere_mc.toml"

# Wall times measured on the 2-core machine class (docs/validation.md, "Estimates against
# measured runs"): the estimate must lie within a factor 1.5 of each.
MEASURED = [
    (FIG6, [], 340.0),                   # 5 min 40 s, 2026-12-15
    (FIG6, [], 551.0),                   # 9 min 11 s, 2026-12-13 (README)
    (FIG6, ["model.n=50000"], 71.0),     # the quick version (README)
    (FIG6, ["model.n=50000"], 66.0),     # from its CPU time, 2026-12-21
    (ROOT / "scenarios" / "examples" / "crossbridge_basis.toml", [], 12.3),
    (ROOT / "scenarios" / "examples" / "flowchart_export.toml", [], 5.3),
    (ROOT / "scenarios" / "paper" / "fig6_meanfield.toml", [], 8.7),  # CPU-s, load 1.2
    (ROOT / "scenarios" / "examples" / "meanfield_workmap.toml", [], 47.5),  # CPU-s, load 2-3
    (ROOT / "scenarios" / "examples" / "meanfield_workmap.toml", [], 41.0),
    (ROOT / "scenarios" / "examples" / "recorded_flowchart.toml", [], 3.1),
    # leave-one-out with its bootstrap of 200 draws, CPU-s (2026-12-21, load ~1)
    (ROOT / "scenarios" / "examples" / "own_recordings" / "leave_one_out.toml", [], 8.6),
    (ROOT / "scenarios" / "examples" / "workloopR_duration.toml", [], 6.0),
    # the characterisation, CPU seconds (docs/characterize.md, "Cost estimate")
    (CHAR, [], 41.1),
    (CHAR_MC, [], 27.5),
    (CHAR, ['analysis.protocols=["force-velocity"]', 'analysis.force_velocity={mode = '
            '"isotonic", loads = [1.0, 0.8, 0.6, 0.4, 0.3, 0.2, 0.1], clamp = 10.0}'], 11.4),
    (CHAR_MC, ['analysis.protocols=["force-velocity"]', "run.replicas=2",
               'analysis.force_velocity={mode = "isotonic", loads = [0.8, 0.5, 0.2], '
               "clamp = 10.0, average = 4.0}"], 15.5),
    (ROOT / "scenarios" / "examples" / "characterize_isotonic.toml", [], 15.7),
]


@pytest.mark.parametrize("path, sets, seconds", MEASURED,
                         ids=[f"{p.stem}-{s[0] if s else 'default'}-{t:g}s"
                              for p, s, t in MEASURED])
def test_estimates_lie_within_a_factor_1_5_of_measured_runs(path, sets, seconds):
    est = E.estimate(load_scenario(path, sets))
    assert 1 / 1.5 <= est.seconds / seconds <= 1.5


def test_a_sweep_estimate_gives_the_total_and_the_time_per_point(capsys):
    sweep = ROOT / "scenarios" / "examples" / "crossbridge_phase_duration.toml"
    assert cli(["validate", "--estimate", "--json", str(sweep)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["sweep"]["points"] == 48
    assert out["sweep"]["seconds_total"] == pytest.approx(48 * out["sweep"]["seconds_per_point"])
    # every point simulates the same steps (only the pulse phases move): each point costs the
    # base run less the kernel load, which one worker pays once for all 48
    from hybridloop.scenario.cost_models import process_seconds

    once = process_seconds(load_scenario(sweep).data)
    assert once > 0  # a Taichi engine
    assert out["sweep"]["seconds_total"] == pytest.approx(48 * out["seconds"] - 47 * once,
                                                          rel=1e-9)
    assert cli(["validate", "--estimate", str(sweep)]) == 0
    line = capsys.readouterr().out
    assert "sweep of 48 points" in line and "in all" in line and "per point" in line


def test_the_mean_field_state_dimension_is_the_lattice_s():
    from hybridloop.scenario.catalog import model_variant

    s = load_scenario(ROOT / "scenarios" / "paper" / "fig6_meanfield.toml",
                      ["length.offset=0.3", 'model.closure="gaps"', "model.strain_step=0.03"])
    lo, hi = s["length"]["offset"] - s["length"]["amplitude"], s["length"]["offset"] + 1.0
    assert model_variant("crossbridge-meanfield").state_dim(s.data) == s.model().lattice(
        lo, hi).dim


def test_an_analysis_without_a_cost_model_says_its_time_is_not_estimated(capsys):
    """A continuation simulates a model but has no cost model: the estimate names it
    instead of a time that counts only start-up; a costed analysis is not flagged."""
    branch = ROOT / "scenarios" / "examples" / "continuation_phase.toml"
    assert E.estimate(load_scenario(branch)).uncosted == "continuation"
    assert cli(["validate", "--estimate", str(branch)]) == 0
    line = capsys.readouterr().out
    assert "no cost model for [analysis] type = 'continuation'" in line and "about" not in (
        line.split("(start-up")[0])
    assert cli(["validate", "--estimate", "--json", str(branch)]) == 0
    assert json.loads(capsys.readouterr().out)["uncosted"] == "continuation"
    costed = E.estimate(load_scenario(ROOT / "scenarios" / "examples" / "crossbridge_basis.toml"))
    assert costed.uncosted is None and costed.work.get("motor-steps", 0) > 0
