"""Time series (``Trace``) and single cycles (``Loop``) of a work-loop experiment."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from .phase import phase_grid
from .work import net_work

_CORE = ("t", "length", "stimulus", "force")


@dataclass
class Trace:
    """Samples of one run: time, imposed length, stimulus, force and extra observables.

    All arrays are 1-D of one size; ``extra`` maps a name (a CSV column) to an array.
    """

    t: np.ndarray
    length: np.ndarray
    stimulus: np.ndarray
    force: np.ndarray
    extra: dict[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.t = np.asarray(self.t, dtype=float)
        n = self.t.size
        for name in _CORE[1:]:
            setattr(self, name, _column(getattr(self, name), n, name))
        self.extra = {k: _column(v, n, k) for k, v in self.extra.items()}

    def __len__(self) -> int:
        return self.t.size

    def columns(self) -> dict[str, np.ndarray]:
        """Every column by name, core columns first."""
        cols = {name: getattr(self, name) for name in _CORE}
        cols.update(self.extra)
        return cols

    def window(self, t_start: float, t_stop: float) -> Trace:
        """The samples with ``t_start <= t < t_stop``."""
        keep = (self.t >= t_start) & (self.t < t_stop)
        return Trace(**{k: v[keep] for k, v in self.columns().items() if k in _CORE},
                     extra={k: v[keep] for k, v in self.extra.items()})

    def to_csv(self, path: str | Path) -> None:
        cols = self.columns()
        np.savetxt(path, np.column_stack(list(cols.values())), delimiter=",", fmt="%.10g",
                   header=",".join(cols), comments="")

    @classmethod
    def from_csv(cls, path: str | Path) -> Trace:
        data = np.genfromtxt(path, delimiter=",", names=True)
        names = data.dtype.names or ()
        missing = [c for c in _CORE if c not in names]
        if missing:
            raise ValueError(f"{path}: missing columns {missing}")
        return cls(*(data[c] for c in _CORE),
                   extra={c: data[c] for c in names if c not in _CORE})

    def loop(self, omega: float, cycle: int, n_phase: int = 256) -> Loop:
        """Cycle ``cycle`` (0-based, phase ``omega·t`` in ``[2πc, 2π(c+1))``) resampled on phase."""
        return Loop.from_samples(self.t * omega - 2 * np.pi * cycle,
                                 self.length, self.force, n_phase=n_phase,
                                 extra={"stimulus": self.stimulus, **self.extra})

    def n_cycles(self, omega: float) -> int:
        """Number of whole cycles covered by the samples."""
        return int(np.floor((self.t[-1] * omega + 1e-9) / (2 * np.pi)))


def _column(values: ArrayLike, n: int, name: str) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ValueError(f"column '{name}' has shape {arr.shape}, expected ({n},)")
    return arr


@dataclass
class Loop:
    """One cycle on a uniform phase grid ``phase[k] = 2πk/n`` (radians, end point excluded)."""

    phase: np.ndarray
    length: np.ndarray
    force: np.ndarray
    extra: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def net_work(self) -> float:
        return net_work(self.length, self.force)

    @classmethod
    def from_samples(cls, phase: ArrayLike, length: ArrayLike, force: ArrayLike,
                     n_phase: int = 256, extra: dict[str, ArrayLike] | None = None) -> Loop:
        """Resample the samples whose phase lies in [0, 2π) onto a uniform grid.

        Linear interpolation; samples just outside the cycle are used at its ends so the
        grid needs no extrapolation when the data cover them.
        """
        phase = np.asarray(phase, dtype=float)
        grid = phase_grid(n_phase)
        lo, hi = np.searchsorted(phase, [0.0, 2 * np.pi])
        lo, hi = max(lo - 1, 0), min(hi + 1, phase.size)
        if hi - lo < 2 or phase[lo] > grid[0] + 1e-9 or phase[hi - 1] < grid[-1] - 1e-9:
            raise ValueError("the samples do not cover the requested cycle")
        sl = slice(lo, hi)

        def resample(y: ArrayLike) -> np.ndarray:
            return np.interp(grid, phase[sl], np.asarray(y, dtype=float)[sl])

        return cls(grid, resample(length), resample(force),
                   {k: resample(v) for k, v in (extra or {}).items()})

    @classmethod
    def mean(cls, loops: list[Loop]) -> tuple[Loop, Loop]:
        """The mean loop (force, length and extras) and the standard errors of the mean force."""
        if not loops:
            raise ValueError("no loops to average")
        stack = np.stack([lp.force for lp in loops])
        sem = stack.std(axis=0, ddof=1) / np.sqrt(len(loops)) if len(loops) > 1 else 0 * stack[0]
        keys = loops[0].extra.keys()
        mean_extra = {k: np.mean([lp.extra[k] for lp in loops], axis=0) for k in keys}
        return (cls(loops[0].phase, np.mean([lp.length for lp in loops], axis=0),
                    stack.mean(axis=0), mean_extra),
                cls(loops[0].phase, 0 * loops[0].length, sem, {}))
