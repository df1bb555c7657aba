"""Run a sweep's points on ``dask.distributed``: an embedded local cluster or an existing one.

The client submits one task per missing point (``sweep.task.run_point``: base scenario text
and overrides in, summary and folder archive out) and writes each finished point as an
ordinary run folder ``points/pNNNN`` (temporary sibling, then a rename) and appends its line
to ``journal.jsonl`` (``sweep.json`` is rewritten at most every 30 s while running, and once
at the end); so an interrupted sweep keeps every finished point and ``--resume`` runs only
the others (it reads the point folders, not the journal). A point's result depends only on
its scenario and seed, never on the worker, the number of workers or the order of completion.
"""

from __future__ import annotations

import signal
import time
from pathlib import Path
from typing import Any

from ..core.errors import HybridloopError
from ..system import signals as _signals
from .cluster import open_cluster
from .outputs import MANIFEST_INTERVAL_S, append_journal, write_csv, write_manifest
from .plan import SweepPlan
from .progress import SweepProgress


class SweepInterrupted(HybridloopError):
    """SIGINT, SIGTERM or SIGHUP arrived (``system.signals``): finished points are kept;
    exit status 128 + signal."""

    def __init__(self, signum: int):
        self.signum = signum
        super().__init__(f"interrupted by {signal.Signals(signum).name}")


def prepare_out(plan: SweepPlan, out: Path, resume: bool) -> dict[int, dict[str, Any]]:
    """Records of the points already done in ``out`` (``--resume``), else a fresh folder."""
    if out.exists() and any(out.iterdir()) and not resume:
        raise HybridloopError(f"{out}: the sweep folder exists (pass --resume to run only its "
                              "missing points, or choose another --out)")
    (out / "points").mkdir(parents=True, exist_ok=True)
    records: dict[int, dict[str, Any]] = {}
    for point in plan.points:
        folder = out / "points" / plan.folder(point)
        if not (folder / "summary.json").is_file():
            continue
        if (folder / "scenario.toml").read_text() != plan.scenario(point).to_toml():
            raise HybridloopError(f"{folder}: --resume: this run is not point {point.index} "
                                  f"({point.describe()}) of the sweep (the sweep changed: "
                                  "choose another --out)")
        import json

        seconds = json.loads((folder / "summary.json").read_text())["timing"]["seconds"]
        records[point.index] = {"status": "done", "seconds": seconds, "resumed": True}
    return records


def run_sweep(plan: SweepPlan, out: str | Path, *, workers: int | None = None,
              scheduler: str | None = None, resume: bool = False, threads: int | None = None,
              progress: SweepProgress | None = None, command: list[str] | None = None,
              figures: bool = True) -> dict[str, Any]:
    """Run every missing point and write ``sweep.json``, ``sweep.csv`` and the figures.

    Returns the manifest's summary: ``status`` ("complete", "failed points" or
    "interrupted"), ``folder``, ``counts`` and ``figures`` (paths relative to the folder).
    Raises ``SweepInterrupted`` after writing.
    """
    out = Path(out)
    records = prepare_out(plan, out, resume)
    todo = [p for p in plan.points if p.index not in records]
    progress = progress or SweepProgress(len(plan.points), quiet=True)
    progress.start(done=len(records), todo=len(todo))
    extra: dict[str, Any] = {"status": "running", "command": command, "cluster": None,
                             "timing": {"started": time.strftime("%Y-%m-%dT%H:%M:%S%z")}}
    manifest = ManifestWriter(out, plan, records, extra)
    started, interrupted = time.perf_counter(), None
    try:
        if todo:
            _run_points(plan, out, todo, manifest, progress, (workers, scheduler, threads))
    except KeyboardInterrupt as exc:  # SIGINT, and SIGTERM/SIGHUP as signals.Terminated
        interrupted = _signals.signum(exc)
    finally:
        with _signals.deferred():  # a second signal does not cut the outputs short
            progress.finish()
            _finish(plan, out, manifest, bool(interrupted), started, figures)
    if interrupted:
        raise SweepInterrupted(interrupted)
    return {"status": extra["status"], "folder": str(out),
            "counts": {s: sum(r["status"] == s for r in records.values())
                       for s in ("done", "failed")},
            "figures": list(extra.get("figures", []))}


def _finish(plan: SweepPlan, out: Path, manifest: ManifestWriter, interrupted: bool,
            started: float, figures: bool) -> None:
    """The final ``sweep.csv``, maps and ``sweep.json`` (written once, whole)."""
    records, extra = manifest.records, manifest.extra
    failed = any(r["status"] == "failed" for r in records.values())
    extra["status"] = ("interrupted" if interrupted or len(records) < len(plan.points)
                       else "failed points" if failed else "complete")
    extra["timing"]["wall_s"] = round(time.perf_counter() - started, 3)
    extra["timing"]["points_s"] = round(sum(r.get("seconds", 0.0) for r in records.values()
                                            if not r.get("resumed")), 3)
    rows = write_csv(out, plan, records)
    if figures and any(r["status"] == "done" for r in records.values()):
        from .figures import sweep_figures

        extra["figures"] = sweep_figures(out, plan, rows)
    manifest.write()


class ManifestWriter:
    """``sweep.json`` while a sweep runs: each finished point is one line appended to the
    journal (``journal.jsonl``, O(1)); the whole manifest is rewritten at most every
    ``interval`` seconds (O(points) each time), so a sweep of N points costs O(N), not
    O(N²), and the manifest is never more than ``interval`` behind the journal."""

    def __init__(self, out: Path, plan: SweepPlan, records: dict[int, dict[str, Any]],
                 extra: dict[str, Any], interval: float = MANIFEST_INTERVAL_S):
        self.out, self.plan, self.records, self.extra = out, plan, records, extra
        self.interval = interval
        self.write()

    def write(self) -> None:
        write_manifest(self.out, self.plan, self.records, self.extra)
        self._written = time.monotonic()

    def add(self, index: int, record: dict[str, Any]) -> None:
        self.records[index] = record
        append_journal(self.out, index, record)
        if time.monotonic() - self._written >= self.interval:
            self.write()


def _run_points(plan, out, todo, manifest: ManifestWriter, progress, cluster_args) -> None:
    from distributed import as_completed

    from .task import run_point

    timing = manifest.extra["timing"]
    opening, closing = time.perf_counter(), None
    try:
        with open_cluster(*cluster_args) as (client, info, placement):
            timing["cluster_start_s"] = round(time.perf_counter() - opening, 3)
            manifest.extra["cluster"] = info
            manifest.write()  # once: the cluster used, before the first point is in
            futures = {client.submit(run_point, {**plan.task(p, placement["threads"]),
                                                 "slots": placement["slots"]},
                                     pure=False): p for p in todo}
            for future in as_completed(futures):
                point = futures[future]
                record = _result(future)
                if record["status"] == "done":
                    store_point(out / "points" / plan.folder(point), record.pop("archive"))
                record.pop("summary", None)
                manifest.add(point.index, record)
                progress.update(record, running=_running(client))
            closing = time.perf_counter()
    finally:
        if closing is not None:  # every point is in: how long the cluster took to stop
            timing["cluster_close_s"] = round(time.perf_counter() - closing, 3)


def _result(future) -> dict[str, Any]:
    from distributed import KilledWorker

    try:
        return future.result()
    except KilledWorker as exc:
        return {"status": "failed", "error": f"its worker died repeatedly ({exc})"}
    except Exception as exc:  # a task that raised despite run_point's guard (e.g. unpickling)
        from .task import one_line

        return {"status": "failed", "error": one_line(exc)}


def _running(client) -> int:
    try:
        # tasks assigned to a worker beyond its threads are queued there, not running
        threads = client.nthreads()
        return sum(min(len(v), threads.get(w, 1)) for w, v in client.processing().items())
    except Exception:  # progress only: never fail a sweep over a display count
        return 0


def store_point(folder: Path, archive: bytes) -> None:
    """Unpack a point's run folder into a reserved temporary and rename it into place (the
    run folder rules of ``system.outdir``: an earlier run of the point is replaced)."""
    from ..system.outdir import reserve
    from .task import unpack

    reservation = reserve(folder, overwrite=True)
    try:
        unpack(archive, reservation.tmp)
        reservation.commit()
    except BaseException:
        reservation.abandon()
        raise
