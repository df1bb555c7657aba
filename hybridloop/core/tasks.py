"""Where the independent pieces of one run are computed: here, one after the other
(``SERIAL``, the default), or as tasks on a cluster (``hybridloop.sweep.cluster``).

``hybridloop run --scheduler/--workers`` chooses the cluster.

A workflow submits a module-level function with plain, picklable arguments (numbers,
strings, arrays) and gathers the results in the order it submitted them; a handle may be
an argument of a later submit (the cluster then runs that task after the first). A task's
result must depend only on its arguments, never on where or when it runs, so every
executor gives the same run.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, Protocol


class Executor(Protocol):
    """``submit`` a task, ``gather`` results; ``in_process``: tasks run in this process
    (they may then report progress on the run's display)."""

    in_process: bool

    def submit(self, fn: Callable[..., Any], *args: Any) -> Any: ...

    def gather(self, handles: Sequence[Any]) -> list[Any]: ...

    def describe(self) -> dict[str, Any]: ...


class Serial:
    """Each task runs at once, here; its handle is its result."""

    in_process = True

    def submit(self, fn: Callable[..., Any], *args: Any) -> Any:
        return fn(*args)

    def gather(self, handles: Sequence[Any]) -> list[Any]:
        return list(handles)

    def describe(self) -> dict[str, Any]:
        return {"kind": "serial"}


SERIAL: Executor = Serial()
