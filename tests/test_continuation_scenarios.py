"""The continuation analysis, `hybridloop continue` and `hybridloop bench continuation`."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from hybridloop import ScenarioError, load_scenario
from hybridloop.cli.main import cli
from hybridloop.models.viscoelastic import exact_cycle_work
from hybridloop.workflows.runner import run_scenario

ROOT = Path(__file__).resolve().parents[1]
PHASE = ROOT / "scenarios" / "examples" / "continuation_phase.toml"
MAXWELL = ROOT / "scenarios" / "examples" / "workmap_maxwell.toml"


def test_run_writes_the_branch_table_metrics_and_figures(tmp_path):
    scenario = load_scenario(PHASE, ["analysis.stop=120.0", "analysis.step=30.0",
                                     "analysis.loops=2"])
    folder = run_scenario(scenario, tmp_path / "run")
    summary = json.loads((folder / "summary.json").read_text())
    metrics = summary["metrics"]
    assert metrics["stop_reason"] == "reached stop (stimulus.on = 120)"
    assert metrics["special_points"] == []
    rows = list(csv.DictReader((folder / "tables" / "branch.csv").open()))
    assert len(rows) == len(metrics["branch_points"]) >= 4
    assert list(rows[0])[:4] == ["stimulus.on", "net_work", "mean_power", "max_abs_multiplier"]
    for row, point in zip(rows, metrics["branch_points"], strict=True):
        assert float(row["net_work"]) == pytest.approx(point["net_work"], rel=1e-10)
        # mean power = work × cycles per second (ω = 1.5π rad/s)
        assert float(row["mean_power"]) == pytest.approx(point["net_work"] * 0.75, rel=1e-9)
        assert row["stable"] == "1"
    assert summary["figures"] == ["figures/branch.png", "figures/work_loops.png"]
    assert all((folder / f).stat().st_size > 10000 for f in summary["figures"])


def test_continue_command_json_matches_the_closed_form(tmp_path, capsys):
    code = cli(["continue", str(MAXWELL), "--parameter", "stimulus.off", "--from", "200",
                "--to", "260", "--step", "20", "--set", "run.dt=0.002", "--json"])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert out["parameter"] == "stimulus.off" and out["stop_reason"].startswith("reached stop")
    scenario = load_scenario(MAXWELL)
    for point in out["branch_points"]:
        sc = scenario.replace(**{"stimulus.off": point["parameter"]})
        exact = exact_cycle_work(sc.model(), sc.length_protocol(), sc.stimulus_protocol())
        assert point["net_work"] == pytest.approx(exact, abs=1e-8)


@pytest.mark.parametrize("args, words", [
    (["--parameter", "model.type", "--from", "0", "--to", "1"], "numeric scenario key"),
    (["--parameter", "length.omega", "--from", "1", "--to", "1"], "expected a range"),
    (["--parameter", "length.omega", "--from", "1", "--to", "2", "--step", "-1"],
     "--step: expected a finite number > 0, got '-1'"),
])
def test_continue_command_rejects_bad_arguments_in_one_line(args, words, capsys):
    try:
        status = cli(["continue", str(MAXWELL), *args])
    except SystemExit as exc:  # options are checked when parsed (argparse's one line)
        status = exc.code
    assert status == 2
    err = capsys.readouterr().err.strip()
    assert words in err and "\n" not in err


@pytest.mark.parametrize("overrides, key", [
    (["analysis.parameter=\"model.jump\""], "analysis.parameter"),
    (["analysis.parameter=\"length.omega\"", "analysis.fixed_duty=true"], "analysis.fixed_duty"),
    (["analysis.start=2.0", "analysis.stop=2.0"], "analysis.stop"),
])
def test_bad_continuation_scenarios_name_the_key(overrides, key):
    with pytest.raises(ScenarioError, match=f"key '{key}'"):
        load_scenario(PHASE, overrides)


def test_bench_continuation_agrees_with_brute_force(capsys):
    assert cli(["bench", "continuation", "--points", "4", "--brute-points", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["points"] == 4
    assert out["max_abs_work_difference"] < 1e-8
    assert out["ratio"] == pytest.approx(out["brute_s"] / out["continuation_s"])
