"""Frozen modules known to ``inspect``'s module cache, so Taichi's import is not O(modules²).

Taichi decides whether each ``@ti.func``/``@ti.kernel`` sits in a class by calling
``inspect.getframeinfo`` on the frame three levels up; for the ~190 decorations in Taichi's
own package that frame belongs to the import system (``<frozen importlib._bootstrap>``).
No module's ``__file__`` is that name, so ``inspect.getmodule`` misses its cache and walks
all of ``sys.modules`` (twice per decoration). Measured on the project's 2-core machine:
0.14 s of a process's first run, 0.21 s in a Dask worker (1,200 modules loaded), 0.05 s
with the frozen modules mapped. The mapping is the truth (those frames do come from those
modules), so every later ``getmodule`` answers as before, only sooner.
"""

from __future__ import annotations

import inspect
import sys


def map_frozen_modules() -> int:
    """Add ``<frozen NAME>`` -> ``NAME`` to ``inspect``'s cache for every frozen module
    loaded; returns how many were added."""
    added = 0
    for name, module in list(sys.modules.items()):
        spec = getattr(module, "__spec__", None)
        if spec is None or spec.origin != "frozen":
            continue
        key = f"<frozen {name}>"
        if key not in inspect.modulesbyfile:
            inspect.modulesbyfile[key] = name
            added += 1
    return added
