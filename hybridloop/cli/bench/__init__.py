"""The benchmarks of `hybridloop bench`, one module each, and what they share."""

from __future__ import annotations

import subprocess
import sys


def python_child(args: list[str], what: str, env: dict | None = None) -> str:
    """The standard output of ``python ARGS`` in a fresh process (Taichi's threads and
    offline cache are fixed when a process starts); a failure is one line with its last
    error, naming ``what`` failed."""
    done = subprocess.run([sys.executable, *args], capture_output=True, text=True, env=env)
    if done.returncode:
        from ...core.errors import HybridloopError

        last = (done.stderr.strip().splitlines() or ["no message"])[-1]
        raise HybridloopError(f"{what} failed ({last})")
    return done.stdout
