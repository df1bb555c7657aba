"""A running sweep's records: one journal line per finished point (O(1) each) and a manifest
rewritten only every ``interval`` seconds, so N points cost O(N) writes, not O(N²)."""

from __future__ import annotations

import json
import math
from pathlib import Path

from hybridloop import load_scenario
from hybridloop.sweep import engine
from hybridloop.sweep.engine import ManifestWriter
from hybridloop.sweep.plan import plan_sweep

ROOT = Path(__file__).resolve().parents[1]
TUNABLE = ROOT / "scenarios" / "examples" / "tunable_material_loops.toml"


def _plan():
    return plan_sweep(load_scenario(TUNABLE), ["stimulus.on=0:270:10"])


def _count_writes(monkeypatch) -> list[int]:
    calls: list[int] = []
    original = engine.write_manifest

    def counted(*args):
        calls.append(1)
        original(*args)

    monkeypatch.setattr(engine, "write_manifest", counted)
    return calls


def test_points_go_to_the_journal_and_the_manifest_is_not_rewritten_each_time(
        tmp_path: Path, monkeypatch):
    plan, calls = _plan(), _count_writes(monkeypatch)
    writer = ManifestWriter(tmp_path, plan, {}, {"status": "running"}, interval=math.inf)
    for point in plan.points:
        writer.add(point.index, {"status": "done", "seconds": 1.5, "host": "h", "pid": 7,
                                 "summary": {"dropped": True}})
    assert len(calls) == 1, "written once when the sweep starts, not once per point"
    lines = [json.loads(x) for x in (tmp_path / "journal.jsonl").read_text().splitlines()]
    assert [x["index"] for x in lines] == [p.index for p in plan.points]
    assert all(x["status"] == "done" and x["seconds"] == 1.5 and "summary" not in x
               for x in lines)
    before = json.loads((tmp_path / "sweep.json").read_text())
    assert before["counts"]["done"] == 0
    writer.write()  # what the end of a sweep does, once
    after = json.loads((tmp_path / "sweep.json").read_text())
    assert after["counts"]["done"] == len(plan.points)


def test_with_no_interval_every_point_rewrites_the_manifest(tmp_path: Path, monkeypatch):
    plan, calls = _plan(), _count_writes(monkeypatch)
    writer = ManifestWriter(tmp_path, plan, {}, {"status": "running"}, interval=0.0)
    writer.add(0, {"status": "failed", "error": "bad point"})
    assert len(calls) == 2
    manifest = json.loads((tmp_path / "sweep.json").read_text())
    assert manifest["points"][0]["error"] == "bad point"
    assert manifest["counts"] == {"done": 0, "failed": 1, "missing": len(plan.points) - 1}
