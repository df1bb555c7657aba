"""Bootstrap over the kept cycles of recordings: whole cycles resampled with replacement,
seeded, so a result computed from phase averages gets a standard error and an interval.

A record enters as its kept cycles on the phase grid (cycles × phases,
``data.cycles.phase_rows``). One bootstrap draw takes as many cycles as the record has, with
replacement, and averages them: the draw's phase average. A result is recomputed on every
draw (``draws`` rows, one per draw, so the row-by-row code of ``loops.prediction`` takes them
as it takes Monte Carlo replicas); its standard error is the standard deviation of the draws
(ddof = 1) and its interval the central ``level`` quantiles of the draws (percentile
interval).

Records are resampled independently of one another (they are separate recordings); the
draws of record ``stream`` come from NumPy's generator seeded with ``(seed, stream)``, so a
result depends only on the seed, the count and the order in which records are given. With k
cycles the bootstrap's variance is (k − 1)/k of the plain standard error's square: three
cycles understate the standard error by 18 %, ten by 5 %; a record of one cycle contributes
no spread at all.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

LEVEL = 0.95
BAND = 0.68  # the central fraction of the draws a figure shades about a curve


def draws(cycles: ArrayLike, count: int, seed: int, stream: int) -> np.ndarray:
    """``count`` bootstrap phase averages (count × phases) of ``cycles`` (cycles × phases):
    each the mean of as many cycles as there are, drawn with replacement."""
    rows = np.atleast_2d(np.asarray(cycles, dtype=float))
    rng = np.random.default_rng([seed, stream])
    pick = rng.integers(0, rows.shape[0], size=(count, rows.shape[0]))
    return rows[pick].mean(axis=1)


@dataclass(frozen=True)
class Spread:
    """The spread of one result over the bootstrap draws: ``sem`` (standard deviation of
    the draws) and the percentile interval [``low``, ``high``] at ``level``."""

    sem: float
    low: float
    high: float
    level: float = LEVEL

    def covers(self, value: float) -> bool:
        return self.low <= value <= self.high


def band(draws_by_phase: ArrayLike, level: float = BAND) -> np.ndarray:
    """The central ``level`` of a curve's draws, phase by phase: draws × phases → 2 × phases
    (low, high), the figures' shaded band."""
    tail = 0.5 * (1.0 - level)
    return np.quantile(np.asarray(draws_by_phase, dtype=float), [tail, 1.0 - tail], axis=0)


def spread(values: ArrayLike, level: float = LEVEL) -> Spread:
    """The ``Spread`` of a result's values over the draws (at least two)."""
    v = np.asarray(values, dtype=float)
    if v.size < 2:
        raise ValueError(f"a bootstrap spread needs at least two draws, got {v.size}")
    tail = 0.5 * (1.0 - level)
    low, high = np.quantile(v, [tail, 1.0 - tail])
    return Spread(float(v.std(ddof=1)), float(low), float(high), level)

