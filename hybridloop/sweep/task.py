"""What a Dask worker runs for one sweep point: an ordinary run, returned as an archive.

The worker builds the run folder in its own temporary directory (``run_scenario``, atomic as
always) and returns it as a gzip'd tar with the summary, so workers need no file system in
common with the client; the client alone writes under ``points/``. A point whose scenario
fails returns its one-line error instead of raising, so the other points go on; a worker
that dies mid-point is a Dask matter (the scheduler reruns the task elsewhere).
"""

from __future__ import annotations

import io
import json
import os
import socket
import tarfile
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any


def run_point(task: dict[str, Any]) -> dict[str, Any]:
    """Run one point (``SweepPlan.task``) and return its status, summary and folder."""
    _as_worker()
    from ..workflows.runner import run_scenario
    from .plan import scenario_from_text

    started = time.perf_counter()
    where = {"host": socket.gethostname(), "pid": os.getpid()}
    try:
        scenario = scenario_from_text(task["text"], task["overrides"], task["base_dir"],
                                      task["name"])
        with tempfile.TemporaryDirectory(prefix="hybridloop-point-") as tmp:
            folder = run_scenario(scenario, Path(tmp) / "run", threads=_threads(task))
            seconds = time.perf_counter() - started  # the run's; its archive is the sweep's
            summary = json.loads((folder / "summary.json").read_text())
            archive = _archive(folder)
    except Exception as exc:  # any failure of the point is its recorded one-line error
        return {"index": task["index"], "status": "failed", "error": one_line(exc),
                "seconds": time.perf_counter() - started, **where}
    return {"index": task["index"], "status": "done", "summary": summary, "archive": archive,
            "seconds": seconds, **where}


def one_line(exc: BaseException) -> str:
    from ..core.errors import HybridloopError

    text = str(exc).strip().splitlines()
    first = text[0] if text else ""
    return first if isinstance(exc, HybridloopError) else f"{type(exc).__name__}: {first}"


def _threads(task: dict[str, Any]) -> int | None:
    """Taichi threads: the client's choice, else this host's cores shared among the Dask
    worker threads the scheduler knows on this host (``slots``)."""
    if task.get("threads"):
        return int(task["threads"])
    slots = (task.get("slots") or {}).get(_worker_host())
    return max(1, (os.cpu_count() or 1) // slots) if slots else None


def _worker_host() -> str | None:
    try:
        from distributed import get_worker

        return get_worker().address.rsplit(":", 1)[0]
    except (ImportError, ValueError):
        return None


def _archive(folder: Path) -> bytes:
    buffer = io.BytesIO()
    with tarfile.open(fileobj=buffer, mode="w:gz", compresslevel=3) as tar:
        for path in sorted(folder.rglob("*")):
            tar.add(path, arcname=path.relative_to(folder).as_posix(), recursive=False)
    return buffer.getvalue()


def unpack(archive: bytes, folder: Path) -> None:
    """Extract a point's archive into ``folder`` (a fresh temporary folder)."""
    with tarfile.open(fileobj=io.BytesIO(archive), mode="r:gz") as tar:
        for member in tar.getmembers():
            if member.name.startswith(("/", "..")) or ".." in Path(member.name).parts:
                raise ValueError(f"unsafe path in a point archive: {member.name}")
        safe = {"filter": "data"} if hasattr(tarfile, "data_filter") else {}
        tar.extractall(folder, **safe)


def run_task(fn: Callable[..., Any], placement: dict[str, Any], *args: Any) -> Any:
    """A run's task on a worker (``cluster.DaskExecutor``): Taichi threads set as for sweep
    points (``placement``: the client's threads or the Dask threads per host), no banner."""
    from ..core.runtime import prefer

    _as_worker()
    prefer(threads=_threads(placement))
    return fn(*args)


def _as_worker() -> None:
    """Headless figures, and no Taichi banner (noise on the client's terminal)."""
    import matplotlib

    from ..core.runtime import quiet_banner

    matplotlib.use("Agg")
    quiet_banner()
