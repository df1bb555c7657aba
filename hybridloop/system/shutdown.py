"""A process that is about to end releases Taichi (so its offline kernel cache is written)
and skips the interpreter's last garbage collection.

When Python exits it collects the cyclic garbage of the whole heap once more. After a run
that heap holds Taichi's, matplotlib's and SciPy's objects, and the collection frees only
memory that the operating system is about to take back anyway. On the project's 2-core
machine it was 0.25 s of a command's exit after a small run (0.06 s now) and 0.4 s of a
Dask worker's (a local cluster's close went from 0.47 s to 0.07 s). ``gc.freeze`` moves
every live object out of the collector's reach, so the exit has nothing to traverse.

Taichi's program is destroyed first (``core.runtime.release_taichi``, 0.02 s): Taichi
writes its offline kernel cache only when that object is destroyed, and a frozen heap would
never destroy it (every command would then compile its kernels afresh). Objects that
reference counting frees are freed as before; files are closed and run folders renamed
before this is called, and ``atexit`` handlers still run.

Call it only when nothing more will run in the process: frozen objects are never
collected, so cyclic garbage made from them later would stay until the process ends.
"""

from __future__ import annotations

import gc


def skip_final_collection() -> None:
    """Release Taichi (its offline cache is written), then freeze the heap: the
    interpreter's exit then has no garbage to collect."""
    from ..core.runtime import release_taichi

    release_taichi()
    gc.freeze()
