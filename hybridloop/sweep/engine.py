"""Run a sweep's points on ``dask.distributed``: an embedded local cluster or an existing one.

The client submits one task per missing point (``sweep.task.run_point``: base scenario text
and overrides in, summary and folder archive out) and writes each finished point as an
ordinary run folder ``points/pNNNN`` (temporary sibling, then a rename), then rewrites
``sweep.json``; so an interrupted sweep keeps every finished point and ``--resume`` runs only
the others. A point's result depends only on its scenario and seed, never on the worker,
the number of workers or the order of completion.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from ..core.errors import HybridloopError
from .outputs import write_csv, write_manifest
from .plan import SweepPlan
from .progress import SweepProgress


class SweepInterrupted(HybridloopError):
    """SIGINT or SIGTERM arrived: finished points are kept; exit status 128 + signal."""

    def __init__(self, signum: int):
        self.signum = signum
        super().__init__(f"interrupted by {signal.Signals(signum).name}")


@contextlib.contextmanager
def signals_interrupt() -> Iterator[None]:
    """Turn SIGINT and SIGTERM into ``SweepInterrupted`` (once: clean-up is not cut short)."""
    def handler(signum, frame):
        for s in (signal.SIGINT, signal.SIGTERM):
            signal.signal(s, signal.SIG_IGN)
        raise SweepInterrupted(signum)

    before = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in before.items():
            signal.signal(s, h)


@contextlib.contextmanager
def open_cluster(workers: int | None, scheduler: str | None,
                 threads: int | None) -> Iterator[tuple[Any, dict[str, Any], dict]]:
    """(client, description, Dask threads per host) of the cluster the points run on."""
    from distributed import Client

    if scheduler:
        with _external(Client, scheduler) as found:
            yield found
        return
    from distributed import LocalCluster

    cores = os.cpu_count() or 1
    n = workers or cores
    taichi = threads or max(1, cores // n)
    # Children inherit an ignored SIGINT: Ctrl-C reaches the client, which shuts them down.
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               host="127.0.0.1", dashboard_address="127.0.0.1:0",
                               silence_logs=logging.ERROR)
    finally:
        signal.signal(signal.SIGINT, previous)
    try:
        client = Client(cluster)
        try:
            yield client, {"kind": "local", "workers": n, "dask_threads_per_worker": 1,
                           "taichi_threads": taichi, "cores": cores}, {"threads": taichi}
        finally:
            client.close()
    finally:
        cluster.close()


@contextlib.contextmanager
def _external(client_type, scheduler: str) -> Iterator[tuple[Any, dict[str, Any], dict]]:
    try:
        if Path(scheduler).is_file():
            client = client_type(scheduler_file=scheduler, timeout="30s")
        else:
            client = client_type(scheduler, timeout="30s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise HybridloopError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
    try:
        try:
            client.wait_for_workers(1, timeout=120)
        except TimeoutError:
            raise HybridloopError(f"--scheduler {scheduler}: no worker joined within "
                                  "120 s") from None
        workers = _workers(client)
        slots: dict[str, int] = {}
        for address, info in workers.items():  # keyed as _sweep_task._worker_host reads it
            host = address.rsplit(":", 1)[0]
            slots[host] = slots.get(host, 0) + int(info.get("nthreads", 1))
        yield client, {"kind": "external", "address": client.scheduler.address,
                       "workers": len(workers),
                       "dask_threads": sum(int(w.get("nthreads", 1))
                                           for w in workers.values())}, {"slots": slots}
    finally:
        client.close()


def _workers(client) -> dict[str, dict]:
    try:
        return client.scheduler_info(n_workers=-1)["workers"]
    except TypeError:  # older distributed: every worker by default
        return client.scheduler_info()["workers"]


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
    "interrupted"), ``counts``, ``signal``. Raises ``SweepInterrupted`` after writing.
    """
    out = Path(out)
    records = prepare_out(plan, out, resume)
    todo = [p for p in plan.points if p.index not in records]
    progress = progress or SweepProgress(len(plan.points), quiet=True)
    progress.start(done=len(records), todo=len(todo))
    extra: dict[str, Any] = {"status": "running", "command": command, "cluster": None,
                             "timing": {"started": time.strftime("%Y-%m-%dT%H:%M:%S%z")}}
    write_manifest(out, plan, records, extra)
    started, interrupted = time.perf_counter(), None
    try:
        if todo:
            _run_points(plan, out, todo, records, extra, progress,
                        (workers, scheduler, threads))
    except (SweepInterrupted, KeyboardInterrupt) as exc:
        interrupted = getattr(exc, "signum", signal.SIGINT)
    finally:
        progress.finish()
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
        write_manifest(out, plan, records, extra)
    if interrupted:
        raise SweepInterrupted(int(interrupted))
    return {"status": extra["status"], "folder": str(out),
            "counts": {s: sum(r["status"] == s for r in records.values())
                       for s in ("done", "failed")}}


def _run_points(plan, out, todo, records, extra, progress, cluster_args) -> None:
    from distributed import as_completed

    from .task import run_point

    with open_cluster(*cluster_args) as (client, info, placement):
        extra["cluster"] = info
        futures = {client.submit(run_point, {**plan.task(p, placement.get("threads")),
                                             "slots": placement.get("slots")},
                                 pure=False): p for p in todo}
        for future in as_completed(futures):
            point = futures[future]
            record = _result(future)
            if record["status"] == "done":
                store_point(out / "points" / plan.folder(point), record.pop("archive"))
            record.pop("summary", None)
            records[point.index] = record
            progress.update(record, running=_running(client))
            write_manifest(out, plan, records, extra)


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
