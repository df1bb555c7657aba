"""``hybridloop run --workers/--scheduler``: the flow chart's protocols as Dask tasks give the
run folder of the serial run, file for file; a cluster that cannot be reached, or a
scenario without tasks, is exit status 2 with one line and nothing written."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from helpers.dask_cluster import dask_cluster
from helpers.scenario_text import PROTOCOL

from hybridloop.cli.main import cli

TINY = """
name = "tiny_flowchart"
description = "test: a tiny flow chart, two replicas of two sub-ensembles"
[model]
type = "crossbridge"
n = 600
groups = 2
equilibrate = 6.0
""" + PROTOCOL + """
[run]
dt = 0.05
replicas = 2
[analysis]
type = "flowchart"
periods = [10.0, 20.0]
small_amplitude = 0.25
max_cycles = 4
"""
TIMING = ("seconds_per_period", "seconds_total")
TINY_MEANFIELD = """
name = "tiny_meanfield_flowchart"
description = "test: a flow chart on a coarse mean-field lattice"
[model]
type = "crossbridge-meanfield"
exact = 12
ratio = 1.5
max_cluster = 40
""" + PROTOCOL + """
[run]
replicas = 1
[analysis]
type = "flowchart"
periods = [10.0]
small_amplitude = 0.25
max_cycles = 4
"""

def _files(folder: Path) -> dict[str, bytes]:
    return {p.relative_to(folder).as_posix(): p.read_bytes()
            for p in sorted(folder.rglob("*")) if p.is_file() and p.suffix == ".csv"}


def _results(folder: Path) -> dict:
    summary = json.loads((folder / "summary.json").read_text())
    metrics = {k: v for k, v in summary["metrics"].items() if k not in TIMING}
    return {"runs": summary["runs"], "comparisons": summary["comparisons"],
            "metrics": metrics, "figures": summary["figures"]}


def _children() -> list:
    import psutil

    return [c for c in psutil.Process().children(recursive=True)
            if "spawn_main" in " ".join(c.cmdline())]


def _serial_and_dask(tmp_path: Path, text: str) -> tuple[dict, dict]:
    """The CSV files of one scenario run serially and on 2 local workers."""
    path = tmp_path / "scenario.toml"
    path.write_text(text)
    assert cli(["run", str(path), "--out", str(tmp_path / "serial"), "--quiet"]) == 0
    assert cli(["run", str(path), "--out", str(tmp_path / "dask"), "--quiet",
                "--workers", "2", "--threads", "1"]) == 0
    return _files(tmp_path / "serial"), _files(tmp_path / "dask")


@pytest.mark.slow
def test_two_local_workers_give_the_serial_run(tmp_path: Path):
    serial, dask = _serial_and_dask(tmp_path, TINY)
    assert len(serial) == 2 * 7 and serial == dask, "every trace and loop table, byte for byte"
    assert _results(tmp_path / "serial") == _results(tmp_path / "dask")
    cluster = json.loads((tmp_path / "dask" / "summary.json").read_text())["executor"]
    assert cluster["kind"] == "local" and cluster["workers"] == 2
    assert "executor" not in json.loads((tmp_path / "serial" / "summary.json").read_text())
    assert _children() == [], "the local cluster stops when the command ends"


@pytest.mark.slow
def test_the_mean_field_flow_chart_on_workers_is_the_serial_one(tmp_path: Path):
    """Deterministic model, bitwise: the host's BLAS runs on one thread in both (a Dask
    worker's default and ``hybridloop``'s), so no last bit depends on where a task ran."""
    serial, dask = _serial_and_dask(tmp_path, TINY_MEANFIELD)
    assert len(serial) == 7 and serial == dask
    assert _results(tmp_path / "serial") == _results(tmp_path / "dask")


@pytest.mark.slow
def test_an_external_cluster_gives_the_serial_run(tmp_path: Path):
    """``--scheduler`` with a scheduler file, and with its address."""
    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    assert cli(["run", str(path), "--out", str(tmp_path / "serial"), "--quiet"]) == 0
    with dask_cluster(tmp_path) as scheduler_file:
        address = json.loads(scheduler_file.read_text())["address"]
        for name, where in (("file", str(scheduler_file)), ("address", address)):
            assert cli(["run", str(path), "--out", str(tmp_path / name), "--quiet",
                        "--scheduler", where]) == 0
            assert _files(tmp_path / name) == _files(tmp_path / "serial")
            assert _results(tmp_path / name) == _results(tmp_path / "serial")
            executor = json.loads((tmp_path / name / "summary.json").read_text())["executor"]
            assert executor["kind"] == "external" and executor["workers"] == 2
            assert executor["address"] == address


@pytest.mark.parametrize("address", ["foo://nowhere", "no-such-scheduler.json"])
def test_an_unreachable_scheduler_is_exit_2_and_nothing_is_written(tmp_path: Path, capsys,
                                                                    monkeypatch, address):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "tiny.toml").write_text(TINY)
    assert cli(["run", "tiny.toml", "--scheduler", address]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"hybridloop: --scheduler {address}: cannot connect") and (
        "\n" not in err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tiny.toml"], "no run folder"


def test_workers_need_a_flowchart_and_exclude_a_scheduler(tmp_path: Path, capsys):
    root = Path(__file__).resolve().parents[1]
    loops = root / "scenarios" / "examples" / "tunable_material_loops.toml"
    out = tmp_path / "out"
    assert cli(["run", str(loops), "--workers", "2", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert ("--workers: only analysis.type = 'flowchart', 'characterize' or 'fit' runs as "
            "tasks") in err
    (tmp_path / "tiny.toml").write_text(TINY)
    assert cli(["run", str(tmp_path / "tiny.toml"), "--workers", "2", "--scheduler",
                "tcp://127.0.0.1:8786", "--out", str(out)]) == 2
    assert "--workers sizes a local cluster" in capsys.readouterr().err
    assert not out.exists()
