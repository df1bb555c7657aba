"""A process that is about to end skips the interpreter's last garbage collection.

When Python exits it collects the cyclic garbage of the whole heap once more. After a run
that heap holds Taichi's, matplotlib's and SciPy's objects, and the collection frees only
memory that the operating system is about to take back anyway. On the project's 2-core
machine it was 0.27 s of every ``hybridloop`` command's exit and 0.4 s of a Dask worker's
(a local cluster's close went from 0.47 s to 0.07 s). ``gc.freeze`` moves every live
object out of the collector's reach, so the exit has nothing to traverse. Objects that
reference counting frees are freed as before; files are closed and run folders renamed
before this is called, and ``atexit`` handlers still run.

Call it only when nothing more will run in the process: frozen objects are never
collected, so cyclic garbage made from them later would stay until the process ends.
"""

from __future__ import annotations

import gc


def skip_final_collection() -> None:
    """Freeze the heap: the interpreter's exit then has no garbage to collect."""
    gc.freeze()
