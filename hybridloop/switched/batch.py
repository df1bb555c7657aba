"""Run many switched systems at once on the Taichi batch kernel (``hybridloop.kernels.switched``).

Accepted systems: every mode a ``LinearMode`` (same state dimension and output kind),
affine jumps (identity, affine, impulse, projection), no state guards, a sinusoidal or
isometric length with the cycle of the switches. One cycle from ``t_start`` is planned
once (``cycle_plan``) and repeated: the switches are ``T``-periodic.

``TaichiCycles`` is the batch as a ``poincare.CycleBatch``: these return maps are affine,
``P(x) = M x + p``, so ``periodic_orbits`` (``poincare.batch_orbits``) finds each system's
periodic orbit exactly from ``n + 1`` copies in one batch, whatever the transient's length.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..core.errors import HybridloopError
from ..core.phase import sample_count, steps_for
from ..core.protocol import IsometricLength, SineLength
from ..core.runtime import KernelCache, padded
from .modes import LinearMode
from .poincare import CycleBatch, batch_orbits
from .system import SwitchedSystem


@dataclass(frozen=True)
class Segment:
    start: float  # after the cycle start
    length: float
    steps: int
    mode: str
    J: np.ndarray
    c: np.ndarray


def cycle_plan(system: SwitchedSystem, t_start: float, dt: float) -> list[Segment]:
    """Segments of the cycle [t_start, t_start + T): known switches are their boundaries.

    The first segment starts with the jumps scheduled at ``t_start`` itself; its mode is the
    one active just before ``t_start`` updated by those switches.
    """
    n, T = system.dim, system.period
    groups = system.schedule(t_start, t_start + T)
    if not groups or groups[0][0] > t_start + 1e-12 * max(1.0, abs(t_start)):
        groups.insert(0, (t_start, []))
    mode = system.mode_before(t_start)
    segments = []
    for k, (t, switches) in enumerate(groups):
        J, c = np.eye(n), np.zeros(n)
        for sw in switches:
            affine = sw.jump.affine(t, n)
            if affine is None:
                raise HybridloopError(f"switch {sw.name!r}: the Taichi batch needs affine jumps")
            J, c = affine[0] @ J, affine[0] @ c + affine[1]
            mode = sw.target or mode
        t_end = groups[k + 1][0] if k + 1 < len(groups) else t_start + T
        seg_len = t_end - t
        segments.append(Segment(t - t_start, seg_len, steps_for(seg_len, dt), mode, J, c))
    return segments


@dataclass
class BatchResult:
    x: np.ndarray  # (batch, n) final states
    work: np.ndarray  # (batch, cycles) net work of each cycle
    t: np.ndarray | None = None  # (batch, samples)
    force: np.ndarray | None = None
    states: np.ndarray | None = None  # (batch, samples, n)
    mode: np.ndarray | None = None  # (batch, samples) mode names' indices
    mode_names: tuple[str, ...] = ()


# compiled batches kept (each compiles once: sizes are rounded up to reuse them)
_KERNELS = KernelCache(keep=4)


def _capacity(k: int, least: int = 1) -> int:
    return max(least, 1 << max(0, int(k) - 1).bit_length())


def _kernel(config, arch, threads):
    """A compiled batch at least as large as ``config`` (same dims, modes, output)."""
    from dataclasses import replace

    from ..core.runtime import init_taichi

    init_taichi(arch=arch, threads=threads, default_fp="f64")
    from ..kernels.switched import SwitchedBatch

    config = replace(config, batch=_capacity(config.batch, 16),
                     cycles=_capacity(config.cycles),
                     samples=_capacity(config.samples) if config.samples else 0,
                     segments=_capacity(config.segments, 4))
    return _KERNELS.get(config, SwitchedBatch)


def _check(system: SwitchedSystem) -> tuple[float, float, float]:
    if system.guards:
        raise HybridloopError("the Taichi batch has no state guards: use the reference "
                              "integrator (hybridloop.switched.integrate.integrate)")
    if not all(isinstance(m, LinearMode) for m in system.modes.values()):
        raise HybridloopError("the Taichi batch needs linear-state modes (LinearMode)")
    length = system.length
    if isinstance(length, SineLength):
        amp, offset = length.amplitude, length.offset
    elif isinstance(length, IsometricLength):
        amp, offset = 0.0, length.offset
    else:
        raise HybridloopError("the Taichi batch needs a sinusoidal or isometric length")
    if isinstance(length, SineLength) and not math.isclose(length.omega, system.omega,
                                                           rel_tol=1e-12):
        raise HybridloopError("the switches and the length must share one cycle (omega)")
    return amp, offset, system.omega


def tables(systems: list[SwitchedSystem], t_start: np.ndarray, dt: np.ndarray) -> dict:
    """NumPy arrays for the kernel's fields, plus its static sizes."""
    nb = len(systems)
    n = systems[0].dim
    kinds = {m.output_kind for s in systems for m in s.modes.values()}
    if len(kinds) != 1 or any(s.dim != n for s in systems):
        raise HybridloopError("a batch needs one state dimension and one output kind")
    names = sorted({name for s in systems for name in s.modes})
    cache: dict = {}
    plans = []
    for s, t0, h in zip(systems, t_start, dt, strict=True):
        key = (id(s), float(t0), float(h))
        if key not in cache:
            cache[key] = cycle_plan(s, float(t0), float(h))
        plans.append(cache[key])
    nm, ns = len(names), max(len(p) for p in plans)
    out = {k: np.zeros(shape) for k, shape in {
        "A": (nb, nm, n, n), "B": (nb, nm, n, 3), "C": (nb, nm, n), "D": (nb, nm, 3),
        "J": (nb, ns, n, n), "j": (nb, ns, n), "seg_start": (nb, ns), "seg_len": (nb, ns),
        "amp": nb, "omega": nb, "offset": nb}.items()}
    out["seg_steps"] = np.zeros((nb, ns), dtype=np.int32)
    out["seg_mode"] = np.zeros((nb, ns), dtype=np.int32)
    out["n_seg"] = np.array([len(p) for p in plans], dtype=np.int32)
    for b, (system, plan) in enumerate(zip(systems, plans, strict=True)):
        out["amp"][b], out["offset"][b], out["omega"][b] = _check(system)
        for name, mode in system.modes.items():
            m = names.index(name)
            out["A"][b, m], out["B"][b, m] = mode.A, mode.B
            out["C"][b, m], out["D"][b, m] = mode.C, mode.D
        for s, seg in enumerate(plan):
            out["J"][b, s], out["j"][b, s] = seg.J, seg.c
            out["seg_start"][b, s], out["seg_len"][b, s] = seg.start, seg.length
            out["seg_steps"][b, s], out["seg_mode"][b, s] = seg.steps, names.index(seg.mode)
    out["t_start"] = np.asarray(t_start, dtype=float)
    constants = {m.output_constants for s in systems for m in s.modes.values()}
    if len(constants) != 1:
        raise HybridloopError("a batch needs one set of output-map constants")
    return {"fields": out, "dim": n, "modes": nm, "segments": ns, "output": kinds.pop(),
            "constants": constants.pop(), "names": tuple(names)}


def run_batch(systems: list[SwitchedSystem], x0, t_start=0.0, cycles: int = 1, *,
              dt=None, steps_per_cycle: int | None = None, samples: int = 0,
              sample_dt: float | None = None, arch: str | None = None,
              threads: int | None = None, prepared: dict | None = None) -> BatchResult:
    """Integrate each system ``cycles`` cycles from ``x0[b]`` at ``t_start[b]``.

    The step is ``dt`` (scalar or per system) or ``T/steps_per_cycle``; with ``samples``
    the force and state are recorded at ``t_start + k·sample_dt``. ``prepared`` reuses the
    output of ``tables`` (the same systems and steps).
    """
    nb = len(systems)
    t_start = np.broadcast_to(np.asarray(t_start, dtype=float), (nb,))
    if dt is None:
        if steps_per_cycle is None:
            raise HybridloopError("give dt or steps_per_cycle")
        dt = np.array([s.period / steps_per_cycle for s in systems])
    dt = np.broadcast_to(np.asarray(dt, dtype=float), (nb,))
    tab = prepared or tables(systems, t_start, dt)
    from ..kernels.switched import BatchConfig

    config = BatchConfig(batch=nb, dim=tab["dim"], modes=tab["modes"],
                         segments=tab["segments"], cycles=cycles, samples=samples,
                         output=tab["output"], hill=tab["constants"])
    kernel = _kernel(config, arch, threads)
    for name, arr in tab["fields"].items():
        field = getattr(kernel, name)
        field.from_numpy(padded(arr, field.shape))
    x0 = np.broadcast_to(np.asarray(x0, dtype=float), (nb, tab["dim"]))
    kernel.x.from_numpy(padded(x0, kernel.x.shape))
    kernel.n_samples.from_numpy(padded(np.full(nb, samples, dtype=np.int32),
                                        kernel.n_samples.shape))
    if samples:
        kernel.sample_dt.from_numpy(padded(np.full(nb, float(sample_dt)),
                                            kernel.sample_dt.shape))
    kernel.run(cycles, nb)
    result = BatchResult(kernel.x.to_numpy()[:nb], kernel.work.to_numpy()[:nb, :cycles],
                         mode_names=tab["names"])
    if samples:
        result.t = t_start[:, None] + sample_dt * np.arange(samples)[None, :]
        result.force = kernel.rec_force.to_numpy()[:nb, :samples]
        result.states = kernel.rec_x.to_numpy()[:nb, :samples]
        result.mode = kernel.rec_mode.to_numpy()[:nb, :samples]
    return result


class TaichiCycles(CycleBatch):
    """Cycles of linear-state switched systems on the Taichi batch kernel: their return maps
    are affine, so ``batch_orbits`` solves each fixed point exactly. The kernel's tables are
    built once; a cycle of some rows takes those rows of them."""

    affine = True

    def __init__(self, systems: list[SwitchedSystem], t_section=0.0, *, dt=None,
                 steps_per_cycle: int | None = None, arch: str | None = None,
                 threads: int | None = None):
        super().__init__(systems, t_section)
        if dt is None:
            dt = np.array([s.period / steps_per_cycle for s in self.systems])
        self.dt = np.broadcast_to(np.asarray(dt, dtype=float), (len(self.systems),))
        self.arch, self.threads = arch, threads
        self.tables = tables(self.systems, self.t_section, self.dt)

    def cycle(self, X, rows):
        tab = {**self.tables, "fields": {name: arr[rows]
                                         for name, arr in self.tables["fields"].items()}}
        res = run_batch([self.systems[i] for i in rows], X, self.t_section[rows], 1,
                        dt=self.dt[rows], arch=self.arch, threads=self.threads, prepared=tab)
        return res.x, res.work[:, 0]


def periodic_orbits(systems: list[SwitchedSystem], t_section=0.0, *, dt=None,
                    steps_per_cycle: int | None = None, arch: str | None = None,
                    threads: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(x*, W): state at the section and net work per cycle of each periodic orbit
    (``poincare.batch_orbits`` on the Taichi batch: exact for these affine return maps)."""
    return batch_orbits(TaichiCycles(systems, t_section, dt=dt, steps_per_cycle=steps_per_cycle,
                                     arch=arch, threads=threads))


class SampledRun(NamedTuple):
    """One trajectory of the batch sampled every step of the output grid."""

    t: np.ndarray
    force: np.ndarray
    states: np.ndarray  # (samples, n)
    mode: np.ndarray  # the mode's name at each sample


def simulate_system(system: SwitchedSystem, x0, t_stop: float, dt: float, *,
                    arch: str | None = None, threads: int | None = None):
    """One trajectory from t = 0 sampled every ``dt`` up to ``t_stop``: (t, F, x, mode names).

    Steps are at most ``dt`` and end exactly on the switching times; samples between step
    ends come from partial RK4 steps, so they are as accurate as the steps themselves.
    """
    samples = sample_count(t_stop, dt)  # the last sample at or just past t_stop
    period = system.period if system.omega else max(t_stop, dt)
    if not system.omega:  # no cycle: one "cycle" spanning the run
        system = SwitchedSystem(system.modes, system.length, system.switches, system.guards,
                                system.default_mode, omega=2 * np.pi / (period + dt))
        period = system.period
    cycles = max(1, math.ceil((samples * dt) / period + 1e-9))
    res = run_batch([system], np.asarray(x0, dtype=float)[None, :], 0.0, cycles, dt=dt,
                    samples=samples, sample_dt=dt, arch=arch, threads=threads)
    names = np.array(res.mode_names)
    return SampledRun(res.t[0], res.force[0], res.states[0], names[res.mode[0]])
