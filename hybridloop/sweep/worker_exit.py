"""The plugin that lets a local cluster's workers end quickly (``system.shutdown``).

Registered on the workers that ``sweep.cluster`` starts itself, never on a cluster the
user runs: a worker there may go on serving other clients after this one leaves.
"""

from __future__ import annotations

from distributed.diagnostics.plugin import WorkerPlugin

from ..system.shutdown import skip_final_collection


class QuickExit(WorkerPlugin):
    """At the worker's close, release Taichi (its kernel cache is written) and freeze the
    heap: the exit then collects no garbage."""

    name = "hybridloop-quick-exit"

    def teardown(self, worker) -> None:
        skip_final_collection()
