"""The one place that calls ``ti.init`` (lazily, once, with arch, threads and precision),
and ``KernelCache``, the one cache of compiled Taichi objects."""

from __future__ import annotations

import contextlib
import io
import os
import sys
from dataclasses import dataclass

import numpy as np

_STATE: dict[str, object] = {}
_PREFERRED: dict[str, object] = {}


@dataclass(frozen=True)
class TaichiConfig:
    arch: str = "cpu"
    threads: int | None = None
    default_fp: str = "f64"


def prefer(arch: str | None = None, threads: int | None = None) -> None:
    """Settings for the next initialisation (the CLI's ``--threads``, a scenario's ``run.arch``).

    Nothing is initialised here, so runs that never touch Taichi pay nothing.
    """
    if arch is not None:
        _PREFERRED["arch"] = arch
    if threads is not None:
        _PREFERRED["threads"] = threads


ARCHES = ("cpu", "gpu", "cuda", "vulkan")  # the choices of run.arch


def env_arch() -> str | None:
    """``HYBRIDLOOP_ARCH`` if set (checked: one of ``ARCHES``), else None."""
    value = os.environ.get("HYBRIDLOOP_ARCH", "").strip()
    if not value:
        return None
    if value not in ARCHES:
        from .errors import HybridloopError

        raise HybridloopError(f"environment variable HYBRIDLOOP_ARCH: expected one of "
                              f"{', '.join(ARCHES)}, got {value!r}")
    return value


def scenario_arch(scenario) -> str:
    """The backend a run uses: ``HYBRIDLOOP_ARCH`` when set (the machine's choice wins over
    the portable file), else the scenario's ``run.arch`` (default ``cpu``)."""
    return env_arch() or scenario["run"]["arch"]


def quiet_banner() -> None:
    """No Taichi banner at import or initialisation (``--quiet``)."""
    os.environ["ENABLE_TAICHI_HEADER_PRINT"] = "False"
    _PREFERRED["quiet"] = True


def init_taichi(arch: str | None = None, threads: int | None = None, default_fp: str = "f64"):
    """Initialise Taichi on first use and return the ``taichi`` module.

    ``None`` means "as now" once initialised, else the preferred setting (``prefer``), else
    the default (``cpu``, or ``HYBRIDLOOP_ARCH``; all threads). Asking for different settings
    after initialisation resets Taichi (fields made before become invalid), which only
    tests and benchmarks that compare thread counts need.
    """
    sink = io.StringIO() if _PREFERRED.get("quiet") else sys.stderr
    with contextlib.redirect_stdout(sink):  # Taichi prints its banner on stdout at import
        import taichi as ti

    current: TaichiConfig | None = _STATE.get("config")  # type: ignore[assignment]
    config = TaichiConfig(
        arch=arch or (current.arch if current else None) or _PREFERRED.get("arch")
        or env_arch() or "cpu",
        threads=threads or (current.threads if current else _PREFERRED.get("threads")),
        default_fp=default_fp,
    )
    if config.arch not in ARCHES:
        from .errors import HybridloopError

        raise HybridloopError(f"Taichi arch: expected one of {', '.join(ARCHES)}, got "
                              f"{config.arch!r}")
    if current == config:
        return ti
    if current is not None:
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
    with contextlib.redirect_stdout(sink):  # keep stdout clean for --json output
        ti.init(**kwargs)
    _STATE["config"] = config
    _STATE["backend"] = _backend_name(ti)
    _STATE["generation"] = int(_STATE.get("generation", 0)) + 1
    return ti


def release_taichi() -> None:
    """Destroy Taichi's program, if it was initialised, before the process ends: Taichi
    writes the kernels it compiled to its offline cache then. (At exit it does so only when
    the program is garbage-collected, which ``system.shutdown`` skips.) Kernel objects made
    before are invalid afterwards (``KernelCache`` empties itself)."""
    if _STATE.get("config") is None:
        return
    import taichi as ti

    ti.reset()
    _STATE.pop("config")
    _STATE.pop("backend", None)
    _STATE["generation"] = int(_STATE.get("generation", 0)) + 1


class KernelCache:
    """Compiled Taichi objects (kernels and their fields) keyed by their frozen config.

    Building one compiles kernels and allocates fields, so objects are reused; the ``keep``
    most recently used stay. Fields do not survive a re-initialisation of Taichi
    (``ti.reset``), so the cache empties itself on first use after one. The one cache type
    for every kernel family (crossbridge engines, switched batches).
    """

    def __init__(self, keep: int = 4):
        self.keep = keep
        self._items: dict = {}
        self._generation: object = None

    def get(self, config, build):
        """The object for ``config``, built by ``build(config)`` if absent."""
        generation = _STATE.get("generation")
        if generation != self._generation:
            self._items.clear()  # Taichi was (re)initialised: old fields are gone
            self._generation = generation
        if config not in self._items:
            if len(self._items) >= self.keep:
                self._items.pop(next(iter(self._items)))
            self._items[config] = build(config)
        item = self._items.pop(config)
        self._items[config] = item  # most recently used last
        return item

    def clear(self) -> None:
        self._items.clear()


def padded(values, shape: tuple[int, ...]) -> np.ndarray:
    """``values`` in the leading corner of a zero array of ``shape`` (its dtype kept): host
    tables sized up to a compiled kernel's capacity."""
    values = np.asarray(values)
    out = np.zeros(shape, dtype=values.dtype)
    out[tuple(slice(0, k) for k in values.shape)] = values
    return out


def _backend_name(ti) -> str:
    """The backend Taichi really runs on ("cpu" when it fell back from an absent GPU)."""
    actual = str(ti.lang.impl.current_cfg().arch).rsplit(".", 1)[-1]
    return "cpu" if actual in ("x64", "arm64") else actual


def taichi_backend() -> str | None:
    """The backend in use after initialisation (may differ from the requested arch)."""
    return _STATE.get("backend")  # type: ignore[return-value]


def taichi_config() -> TaichiConfig | None:
    """The settings Taichi was initialised with, or None before first use."""
    return _STATE.get("config")  # type: ignore[return-value]
