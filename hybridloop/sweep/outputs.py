"""What a sweep leaves beside ``points/``: ``sweep.json`` (the manifest), ``sweep.csv`` and
``journal.jsonl`` (one line per finished point, appended as it finishes).

``sweep.csv`` is tidy: one row per point × record, where a record is one comparison, one run
(trace) or the run's scalar metrics of the point's summary; the swept values are columns,
then the metrics. Failed and missing points keep one row with their status (and error).
"""

from __future__ import annotations

import csv
import json
import platform
import time
from pathlib import Path
from typing import Any

from .._version import __version__
from ..system.atomic import replaced, write_text
from .plan import SweepPlan
from .spec import Axis

LEADING = ("net_work", "net_work_sem", "pearson_r", "pearson_r_sem", "work_ratio",
           "work_ratio_sem")
MANIFEST_VERSION = 1
JOURNAL = "journal.jsonl"
MANIFEST_INTERVAL_S = 30.0  # while running, sweep.json is rewritten at most this often


RECORD_KEYS = ("status", "error", "seconds", "host", "pid")  # of a point, in both files


def manifest(plan: SweepPlan, records: dict[int, dict[str, Any]], extra: dict[str, Any]) -> dict:
    """The sweep's manifest: axes, points with status and seed, versions, cluster, timing;
    a sampled sweep's ``design`` (points, seed) and each axis's bounds and scale."""
    import distributed

    points = []
    for p in plan.points:
        rec = records.get(p.index, {"status": "missing"})
        points.append({"index": p.index, "folder": f"points/{plan.folder(p)}",
                       "values": p.values, "overrides": p.overrides, "seed": p.seed,
                       **{k: rec[k] for k in RECORD_KEYS if k in rec}})
    counts = {s: sum(q["status"] == s for q in points) for s in ("done", "failed", "missing")}
    return {"manifest_version": MANIFEST_VERSION, "scenario": plan.name,
            "source": str(plan.source) if plan.source else None, "mode": plan.mode,
            "seeds": plan.seeds,
            **({"design": plan.design} if plan.design else {}),
            "axes": [_axis(a) for a in plan.axes],
            "set": plan.derived, "counts": counts,
            "versions": {"hybridloop": __version__, "distributed": distributed.__version__,
                         "python": platform.python_version()},
            **extra, "points": points}


def _axis(axis: Axis) -> dict[str, Any]:
    """An axis in the manifest; a sampled one also says what it was drawn between."""
    out: dict[str, Any] = {"key": axis.key, "values": list(axis.values),
                           "variable": axis.is_variable}
    if axis.bounds is not None:
        out.update({"min": axis.bounds[0], "max": axis.bounds[1], "scale": axis.scale})
    return out


def write_manifest(out: Path, plan: SweepPlan, records: dict, extra: dict) -> None:
    text = json.dumps(manifest(plan, records, extra), indent=1, allow_nan=False,
                      default=_plain)
    write_text(out / "sweep.json", text + "\n")


def append_journal(out: Path, index: int, record: dict[str, Any]) -> None:
    """One line per finished point (status, error, seconds, host, pid, time), appended and
    flushed; a resumed sweep appends to it, and the last line of an index is its latest."""
    line = {"index": index, **{k: record[k] for k in RECORD_KEYS if k in record},
            "time": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
    with open(out / JOURNAL, "a") as handle:
        handle.write(json.dumps(line, allow_nan=False, default=_plain) + "\n")


def _plain(value: Any) -> Any:
    import numpy as np

    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"cannot write {type(value).__name__} to JSON")


def tidy_rows(plan: SweepPlan, records: dict[int, dict[str, Any]], out: Path) -> list[dict]:
    rows = []
    for p in plan.points:
        rec = records.get(p.index, {"status": "missing"})
        head = {"point": p.index, "status": rec["status"],
                **{a.key: _cell(p.values[a.key]) for a in plan.axes}, "seed": p.seed}
        summary_path = out / "points" / plan.folder(p) / "summary.json"
        if rec["status"] != "done" or not summary_path.is_file():
            rows.append({**head, "record": "", "name": "", "error": rec.get("error", "")})
            continue
        rows.extend({**head, **r} for r in summary_records(json.loads(summary_path.read_text())))
    return rows


def summary_records(summary: dict[str, Any]) -> list[dict[str, Any]]:
    """A run summary as tidy records: comparisons, runs, then the scalar metrics."""
    out = []
    for c in summary.get("comparisons", []):
        out.append({"record": "comparison", **_scalars(c)})
    for r in summary.get("runs", []):
        out.append({"record": "run", **_scalars({k: v for k, v in r.items() if k != "csv"})})
    metrics = _scalars(summary.get("metrics", {}))
    if metrics:
        if "net_work_mean" in metrics:  # the loops workflow's mean over replicas
            metrics["net_work"] = metrics.pop("net_work_mean")
        out.append({"record": "metrics", "name": "metrics", **metrics})
    return out


def _scalars(table: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in table.items()
            if v is None or isinstance(v, int | float | str | bool)}


def _cell(value: Any) -> Any:
    """A swept value in a CSV cell: a one-element list as its element (periods = [10.0])."""
    if isinstance(value, list):
        return value[0] if len(value) == 1 else json.dumps(value)
    return value


def write_csv(out: Path, plan: SweepPlan, records: dict) -> list[dict]:
    rows = tidy_rows(plan, records, out)
    fixed = ["point", "status", *(a.key for a in plan.axes), "seed", "record", "name"]
    seen = {k for row in rows for k in row if k not in fixed}
    columns = fixed + [k for k in LEADING if k in seen] + sorted(seen - set(LEADING)
                                                                  - {"error"})
    if "error" in seen:
        columns.append("error")
    with replaced(out / "sweep.csv") as tmp, tmp.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns, restval="")
        writer.writeheader()
        writer.writerows({k: ("" if v is None else v) for k, v in row.items()} for row in rows)
    return rows
