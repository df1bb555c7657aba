"""The one place that calls ``ti.init``: lazily, once, with arch, threads and precision."""

from __future__ import annotations

import contextlib
import os
import sys
from dataclasses import dataclass

_STATE: dict[str, object] = {}


@dataclass(frozen=True)
class TaichiConfig:
    arch: str = "cpu"
    threads: int | None = None
    default_fp: str = "f64"


def init_taichi(arch: str | None = None, threads: int | None = None, default_fp: str = "f64"):
    """Initialise Taichi on first use and return the ``taichi`` module.

    Later calls with the same settings are free. Asking for different settings after
    initialisation resets Taichi (fields made before become invalid), which only
    tests and benchmarks that compare thread counts need.
    The arch may also come from ``HYBRIDLOOP_ARCH`` (``cpu``, ``cuda``, ``vulkan``, ``gpu``).
    """
    import taichi as ti

    config = TaichiConfig(
        arch=arch or os.environ.get("HYBRIDLOOP_ARCH", "cpu"),
        threads=threads,
        default_fp=default_fp,
    )
    if _STATE.get("config") == config:
        return ti
    if "config" in _STATE:
        ti.reset()
    kwargs: dict[str, object] = {
        "arch": getattr(ti, config.arch),
        "default_fp": getattr(ti, config.default_fp),
        "default_ip": ti.i32,
        "log_level": ti.WARN,
        "offline_cache": True,
        "random_seed": 0,
    }
    if config.threads is not None:
        kwargs["cpu_max_num_threads"] = int(config.threads)
    with contextlib.redirect_stdout(sys.stderr):  # keep stdout clean for --json output
        ti.init(**kwargs)
    _STATE["config"] = config
    return ti


def taichi_config() -> TaichiConfig | None:
    """The settings Taichi was initialised with, or None before first use."""
    return _STATE.get("config")  # type: ignore[return-value]
