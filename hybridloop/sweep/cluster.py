"""The Dask cluster that sweep points and a run's tasks go to, and ``DaskExecutor``, the
``core.tasks`` executor of ``hybridloop run --scheduler/--workers``.

The cluster is an embedded ``LocalCluster`` (worker processes on 127.0.0.1, started here
and closed when the block ends, however it ends) or a running one (``--scheduler
tcp://host:8786`` or a scheduler file).
"""

from __future__ import annotations

import contextlib
import logging
import os
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

from ..core.errors import HybridloopError
from ..system import signals as _signals

# Local workers run long numerical tasks: no statistical profiler sampling their stacks
# every 10 ms (a dashboard feature that takes the GIL from the task), no GIL monitor.
LOCAL_WORKER_CONFIG = {"distributed.worker.profile.enabled": False,
                       "distributed.admin.system-monitor.gil.enabled": False}


@contextlib.contextmanager
def open_cluster(workers: int | None, scheduler: str | None,
                 threads: int | None) -> Iterator[tuple[Any, dict[str, Any], dict]]:
    """(client, description, placement) of the cluster the points run on. The placement
    says how many Taichi threads a task takes (``sweep.task._threads``): ``threads`` (the
    client's ``--threads``; local default: cores / workers), else, on a running cluster,
    the host's cores over the Dask threads the scheduler knows there (``slots``)."""
    from distributed import Client

    if scheduler:
        with _external(Client, scheduler) as (client, info, slots):
            yield client, info, {"threads": threads, "slots": slots}
        return
    import dask
    from distributed import LocalCluster

    cores = os.cpu_count() or 1
    n = workers or cores
    taichi = threads or max(1, cores // n)
    with _signals.sigint_ignored_by_children(), dask.config.set(LOCAL_WORKER_CONFIG):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               host="127.0.0.1", dashboard_address="127.0.0.1:0",
                               silence_logs=logging.ERROR)
    try:
        client = Client(cluster)
        try:
            from .worker_exit import QuickExit

            client.register_plugin(QuickExit())  # its close: 0.47 s -> 0.08-0.10 s (measured)
            yield client, {"kind": "local", "workers": n, "dask_threads_per_worker": 1,
                           "taichi_threads": taichi, "cores": cores}, {"threads": taichi,
                                                                       "slots": None}
        finally:
            with _signals.deferred():  # a second signal does not leave workers behind
                client.close()
    finally:
        with _signals.deferred():
            cluster.close()


@contextlib.contextmanager
def _external(client_type, scheduler: str) -> Iterator[tuple[Any, dict[str, Any],
                                                          dict[str, int]]]:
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
                                           for w in workers.values())}, slots
    finally:
        client.close()


def _workers(client) -> dict[str, dict]:
    try:
        return client.scheduler_info(n_workers=-1)["workers"]
    except TypeError:  # older distributed: every worker by default
        return client.scheduler_info()["workers"]


class DaskExecutor:
    """``core.tasks`` executor on a Dask client: each task a future (``pure=False``: a task
    is never merged with an equal one), run by ``sweep.task.run_task`` on a worker, which
    sets the worker's Taichi threads as for sweep points."""

    in_process = False

    def __init__(self, client, info: dict[str, Any], placement: dict[str, Any]):
        self.client, self.info, self.placement = client, info, placement

    def submit(self, fn: Callable[..., Any], *args: Any) -> Any:
        from .task import run_task

        return self.client.submit(run_task, fn, self.placement, *args, pure=False)

    def gather(self, handles: Sequence[Any]) -> list[Any]:
        return list(self.client.gather(list(handles)))

    def describe(self) -> dict[str, Any]:
        return dict(self.info)


@contextlib.contextmanager
def open_executor(workers: int | None, scheduler: str | None,
                  threads: int | None) -> Iterator[DaskExecutor]:
    """A ``DaskExecutor`` on a local cluster of ``workers`` or on ``scheduler``; a cluster
    that cannot be reached is a ``HybridloopError`` before anything runs."""
    with open_cluster(workers, scheduler, threads) as (client, info, placement):
        yield DaskExecutor(client, info, placement)
