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
    # docs/reliability.md states "about 7.6 s" for this file (motor-steps dominate)
    assert out["seconds"] == pytest.approx(7.6, abs=0.1)
    assert out["work"]["cycle loops"] == pytest.approx(3 * 6)  # 3 replicas × 6 cycles
    assert {"memory_bytes", "keys", "machine_memory_bytes"} <= set(out)
    assert cli(["validate", "--estimate", str(BASIS), "--set", "run.cycles=1000000000"]) == 2
    out, err = capsys.readouterr()
    assert "motor-steps" in out and "pass --force" in err  # the estimate, then the refusal
