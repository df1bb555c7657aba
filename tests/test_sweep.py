"""Sweeps: the [sweep] table and --over, points validated before anything runs, and results
that do not depend on the cluster (1 worker, 2 workers, a `dask scheduler` with two `dask
worker` processes), on a killed worker, on failures of other points or on interruptions."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from helpers.dask_cluster import dask_cluster

from hybridloop import ScenarioError, load_scenario
from hybridloop.cli.main import cli
from hybridloop.sweep.cluster import open_cluster
from hybridloop.sweep.engine import run_sweep
from hybridloop.sweep.figures import optimum
from hybridloop.sweep.plan import plan_sweep
from hybridloop.sweep.spec import parse_over
from hybridloop.sweep.worker_exit import QuickExit
from hybridloop.workflows.runner import run_scenario

ROOT = Path(__file__).resolve().parents[1]
TUNABLE = ROOT / "scenarios" / "examples" / "tunable_material_loops.toml"

# The elements model (deterministic, ~0.1-1 s per point): onset x duration with a derived off.
SWEEP = """
[sweep]
"stimulus.on" = {{ start = 0, stop = 270, num = {n_on} }}
duration = [90.0, 180.0]
[sweep.set]
"stimulus.off" = "(stimulus.on + duration) % 360"
"""


class _Base:
    def format(self, n_on: int) -> str:
        return TUNABLE.read_text() + SWEEP.format(n_on=n_on)


BASE = _Base()
# A tiny crossbridge Monte Carlo: random, so identical results across clusters mean something.
RANDOM = """
name = "tiny_crossbridge"
description = "test"
[model]
type = "crossbridge"
n = 240
initial = "equilibrated"
equilibrate = 2.0
[length]
type = "sine"
omega = 1.0
[stimulus]
type = "pulse-train"
high = 0.15
low = 0.0067
on = 0.0
off = 120.0
[run]
dt = 0.05
cycles = 2
replicas = 2
[analysis]
type = "loops"
[sweep]
seeds = "independent"
"stimulus.on" = [0.0, 90.0, 180.0, 270.0]
"""


def write(tmp_path: Path, text: str, name: str = "sweep.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def works(folder: Path) -> list[float]:
    """net_work of every metrics row of sweep.csv, in point order."""
    with (folder / "sweep.csv").open() as handle:
        return [float(r["net_work"]) for r in csv.DictReader(handle) if r["record"] == "metrics"]


def test_grid_is_the_product_first_axis_slowest_and_zip_pairs(tmp_path: Path):
    plan = plan_sweep(load_scenario(write(tmp_path, BASE.format(n_on=4))))
    assert len(plan.points) == 8
    assert [p.values["stimulus.on"] for p in plan.points[:3]] == [0, 0, 90]
    assert [p.overrides["stimulus.off"] for p in plan.points[:4]] == [90.0, 180.0, 180.0, 270.0]
    assert plan.points[7].overrides == {"stimulus.on": 270, "stimulus.off": 90.0}
    text = BASE.format(n_on=2).replace("[sweep]\n", "[sweep]\nmode = \"zip\"\n")
    zipped = plan_sweep(load_scenario(write(tmp_path, text)))
    assert [(p.values["stimulus.on"], p.values["duration"]) for p in zipped.points] == [
        (0, 90.0), (270, 180.0)]
    with pytest.raises(ScenarioError, match="zip needs axes of equal length"):
        plan_sweep(load_scenario(write(tmp_path, text)), ["length.omega=1,2,3"])


def test_over_parses_ranges_and_lists():
    assert parse_over("stimulus.on=0:330:12")[1][:3] == (0, 30, 60)
    assert parse_over("length.omega=0.1,0.3,1") == ("length.omega", (0.1, 0.3, 1))
    assert parse_over("analysis.periods=[10.0],[40.0]")[1] == ([10.0], [40.0])
    assert parse_over("model.distance=lattice,uniform")[1] == ("lattice", "uniform")
    with pytest.raises(ScenarioError, match="--over expects"):
        parse_over("stimulus.on")


@pytest.mark.parametrize("over, fragment", [
    ("stimulus.onn=1,2", "sweep point 0 (stimulus.on = 0, duration = 90, stimulus.onn = 1)"),
    ("stimulus.on=0,400", "key 'stimulus.on': sweep point 2 (stimulus.on = 400, duration = "
                          "90): expected a finite number >= 0 and < 360, got 400"),
])
def test_bad_axis_key_or_value_exits_2_before_any_run(tmp_path: Path, capsys, over, fragment):
    out = tmp_path / "out"
    assert cli(["sweep", str(write(tmp_path, BASE.format(n_on=2))), "--over", over,
                "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert fragment in err and err.count("\n") == 1
    assert not out.exists(), "nothing ran"


def test_variable_without_expression_and_plain_run_are_refused(tmp_path: Path, capsys):
    path = write(tmp_path, TUNABLE.read_text() + "[sweep]\nduration = [1.0]\n")
    with pytest.raises(ScenarioError, match="key 'sweep.duration': not a scenario key"):
        plan_sweep(load_scenario(path))
    assert cli(["run", str(write(tmp_path, BASE.format(n_on=2), "b.toml")), "--out",
                str(tmp_path / "r")]) == 2
    assert "hybridloop sweep" in capsys.readouterr().err and not (tmp_path / "r").exists()


@pytest.mark.slow
def test_a_point_is_the_run_with_its_overrides_and_the_csv_holds_it(tmp_path: Path):
    plan = plan_sweep(load_scenario(write(tmp_path, BASE.format(n_on=2))))
    result = run_sweep(plan, tmp_path / "sw", workers=1, threads=1)
    assert result["status"] == "complete"
    plain = run_scenario(load_scenario(TUNABLE, ["stimulus.on=270", "stimulus.off=0.0"]),
                         tmp_path / "plain")
    point = tmp_path / "sw" / "points" / "p0002"  # on = 270, duration = 90
    assert (point / "traces" / "replica0.csv").read_bytes() == (
        plain / "traces" / "replica0.csv").read_bytes()
    expected = json.loads((plain / "summary.json").read_text())["metrics"]["net_work_mean"]
    assert works(tmp_path / "sw")[2] == expected
    manifest = json.loads((tmp_path / "sw" / "sweep.json").read_text())
    assert manifest["counts"] == {"done": 4, "failed": 0, "missing": 0}
    assert manifest["cluster"]["kind"] == "local" and manifest["cluster"]["workers"] == 1
    timing = manifest["timing"]
    seconds = [p["seconds"] for p in manifest["points"]]
    assert min(seconds) > 0
    assert timing["cluster_start_s"] > 0 and timing["cluster_close_s"] > 0
    outside = timing["cluster_start_s"] + timing["cluster_close_s"] + timing["points_s"]
    assert outside < timing["wall_s"], "one worker: the parts fit in the wall time"
    assert (tmp_path / "sw" / "figures" / "sweep_net_work.png").is_file()
    assert result["figures"] == manifest["figures"] and "figures/sweep_net_work.png" in (
        result["figures"])


@pytest.mark.slow
def test_one_worker_two_workers_and_an_external_cluster_agree(tmp_path: Path):
    plan = plan_sweep(load_scenario(write(tmp_path, RANDOM)))
    seeds = [p.seed for p in plan.points]
    assert len(set(seeds)) == 4, "independent seeds differ between points"
    run_sweep(plan, tmp_path / "w1", workers=1)
    run_sweep(plan, tmp_path / "w2", workers=2)
    with dask_cluster(tmp_path) as scheduler_file:
        run_sweep(plan, tmp_path / "ext", scheduler=str(scheduler_file), threads=2)
        assert json.loads((tmp_path / "ext" / "sweep.json").read_text())["cluster"][
            "workers"] == 2
        summary = json.loads((tmp_path / "ext" / "points" / plan.folder(plan.points[0])
                              / "summary.json").read_text())
        assert summary["threads"] == 2, "--threads reaches the points on a running cluster"
        with open_cluster(None, str(scheduler_file), None) as (client, _, _):
            assert not any(QuickExit.name in names for names in _plugins(client)), (
                "a cluster the user runs keeps its workers as they are")
    reference = works(tmp_path / "w1")
    assert len(set(reference)) == 4
    assert works(tmp_path / "w2") == reference == works(tmp_path / "ext")
    for p in plan.points:
        names = [f"points/{plan.folder(p)}/traces/replica1.csv" for _ in range(3)]
        blobs = {(tmp_path / d / n).read_bytes() for d, n in zip(("w1", "w2", "ext"), names,
                                                                 strict=True)}
        assert len(blobs) == 1


def _plugins(client) -> list[list[str]]:
    return list(client.run(lambda dask_worker: sorted(dask_worker.plugins)).values())


def test_local_workers_skip_their_last_garbage_collection():
    """``QuickExit`` on every worker of a local cluster; its close freezes the heap."""
    with open_cluster(2, None, 1) as (client, info, _):
        assert info["kind"] == "local"
        assert [QuickExit.name in names for names in _plugins(client)] == [True, True]
    probe = ("import gc; from hybridloop.sweep.worker_exit import QuickExit; "
             "before = gc.get_freeze_count(); QuickExit().teardown(None); "
             "print(before == 0, gc.get_freeze_count() > 1000)")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["True", "True"]


def slow_sweep(tmp_path: Path, n_on: int = 4) -> Path:
    """The same sweep with points of ~1 s: long enough to kill a worker or interrupt."""
    return write(tmp_path, BASE.format(n_on=n_on).replace("cycles = 3", "cycles = 8")
                 .replace("dt = 0.005", "dt = 0.002"), "slow.toml")


def start_sweep(path: Path, out: Path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "hybridloop", "sweep", str(path), "--out",
                             str(out), "--workers", "2", "--threads", "1"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def journal_done(out: Path) -> int:
    """Points the journal records as done (sweep.json is rewritten only every 30 s)."""
    try:
        lines = (out / "journal.jsonl").read_text().splitlines()
    except OSError:
        return 0
    return sum(json.loads(line)["status"] == "done" for line in lines if line.endswith("}"))


def wait_done(out: Path, count: int, proc: subprocess.Popen, timeout: float = 240) -> int:
    deadline = time.time() + timeout
    while time.time() < deadline and proc.poll() is None:
        done = journal_done(out)
        if done >= count:
            return done
        time.sleep(0.1)
    raise AssertionError(f"sweep did not reach {count} points: {proc.poll()}")


def serial_works(path: Path, tmp_path: Path) -> list[float]:
    """The points run one by one in this process, without Dask: the reference."""
    plan = plan_sweep(load_scenario(path))
    return [json.loads((run_scenario(plan.scenario(p), tmp_path / "serial" / plan.folder(p),
                                     overwrite=True) / "summary.json").read_text())[
                                         "metrics"]["net_work_mean"] for p in plan.points]


@pytest.mark.slow
def test_killed_worker_is_retried_with_identical_results(tmp_path: Path):
    import psutil

    path = slow_sweep(tmp_path)
    proc = start_sweep(path, tmp_path / "killed")
    wait_done(tmp_path / "killed", 1, proc)
    workers = [c for c in psutil.Process(proc.pid).children(recursive=True)
               if "spawn_main" in " ".join(c.cmdline())]
    assert len(workers) == 2
    workers[0].kill()
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    assert works(tmp_path / "killed") == serial_works(path, tmp_path)
    pids = {p["pid"] for p in json.loads((tmp_path / "killed" / "sweep.json").read_text())[
        "points"]}
    assert workers[0].pid not in pids or len(pids) > 2, "a restarted worker took over"


@pytest.mark.slow
def test_interrupted_sweep_keeps_finished_points_and_resume_runs_the_rest(tmp_path: Path):
    path = slow_sweep(tmp_path)
    out = tmp_path / "out"
    proc = start_sweep(path, out)
    wait_done(out, 2, proc)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signal.SIGTERM, err
    manifest = json.loads((out / "sweep.json").read_text())
    assert manifest["status"] == "interrupted"
    done = {p["folder"] for p in manifest["points"] if p["status"] == "done"}
    assert 2 <= len(done) < 8
    assert sorted(p.name for p in (out / "points").iterdir()) == sorted(
        Path(f).name for f in done), "finished points only, no temporary folders"
    stamps = {f: os.stat(out / f / "summary.json").st_mtime_ns for f in done}
    assert cli(["sweep", str(path), "--out", str(out), "--resume", "--quiet",
                "--workers", "2", "--threads", "1"]) == 0
    assert {f: os.stat(out / f / "summary.json").st_mtime_ns for f in done} == stamps
    assert works(out) == serial_works(path, tmp_path)
    changed = ["stimulus.on=0:270:4", "--set", "model.A.force=2.0"]
    assert cli(["sweep", str(path), "--out", str(out), "--resume", "--quiet",
                "--over", *changed]) == 2, "a changed sweep is not resumed into old points"


def test_failing_point_is_recorded_and_the_others_go_on(tmp_path: Path, capsys):
    (tmp_path / "good.csv").write_text("t,length\n0,0\n1,0.5\n2,0\n")
    text = TUNABLE.read_text().replace(
        'type = "sine"\namplitude = 1.0\nomega = 2.0',
        'type = "sampled"\nfile = "good.csv"\nomega = 3.14159')
    path = write(tmp_path, text + '[sweep]\n"length.file" = ["good.csv", "absent.csv", '
                 '"good.csv"]\n')
    assert cli(["sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "1",
                "--quiet"]) == 1
    manifest = json.loads((tmp_path / "out" / "sweep.json").read_text())
    status = [p["status"] for p in manifest["points"]]
    assert status == ["done", "failed", "done"] and manifest["status"] == "failed points"
    error = manifest["points"][1]["error"]
    assert "absent.csv" in error and "length.file" in error and "\n" not in error
    assert works(tmp_path / "out")[0] == works(tmp_path / "out")[1]
    with (tmp_path / "out" / "sweep.csv").open() as handle:
        failed = [r for r in csv.DictReader(handle) if r["status"] == "failed"]
    assert len(failed) == 1 and failed[0]["error"] == error


def test_optimum_is_the_largest_or_the_closest_to_one():
    assert optimum([0.1, float("nan"), 0.7, 0.3], "max") == 2
    assert optimum([0.4, 1.3, 0.95, 2.0], "one") == 2
    assert optimum([float("nan")], "max") is None


@pytest.mark.slow
def test_bench_sweep_accounts_for_the_sweeps_time():
    """``bench sweep`` on tiny points: the same results four ways, and the cluster's start
    and close lie inside the one-worker sweep's time outside its points."""
    from hybridloop.cli.bench.sweep import measure

    result = measure(points=2, n=200, cycles=1, repeat=1)
    assert result["identical_to_serial"] is True
    (one,) = result["rounds"]
    outside = one["sweep_1_worker_s"] - one["sweep_1_worker_points_s"]
    assert 0 < result["cluster_start_s"] + result["cluster_close_s"] < outside

