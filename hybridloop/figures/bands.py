"""Shaded bootstrap bands about a loop or a curve: the central fraction of the draws of a
prediction, phase by phase.

A loop's band is filled separately over its lengthening and its shortening half (from the
shortest to the longest length and back), where the length is a function of the phase that
``fill_between`` can follow; the band is the vertical spread of the draws at each length.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

BAND_ALPHA = 0.25


def band_label(level: float) -> str:
    """The legend entry of a band: e.g. "68 % bootstrap band"."""
    return f"{100 * level:.0f} % bootstrap band"


def loop_band(ax, length: ArrayLike, low: ArrayLike, high: ArrayLike, *, color: str,
              label: str | None = None, alpha: float = BAND_ALPHA) -> None:
    """Shade between ``low`` and ``high`` (forces on the phase grid of ``length``) along the
    loop's two halves, edged by thin lines so that it shows over a work loop's shading;
    one legend entry ``label``."""
    x, lo, hi = (np.asarray(v, dtype=float) for v in (length, low, high))
    n = x.size
    start, turn = int(np.argmin(x)), int(np.argmax(x))
    for k, (a, b) in enumerate(((start, turn), (turn, start))):
        idx = np.arange(a, a + (b - a) % n + 1) % n  # a..b around the cycle, both ends in
        ax.fill_between(x[idx], lo[idx], hi[idx], color=color, alpha=alpha, lw=0,
                        zorder=1.2, label=label if k == 0 else None)
    for edge in (lo, hi):
        ax.plot(np.append(x, x[0]), np.append(edge, edge[0]), color=color, lw=0.5,
                alpha=0.8, zorder=1.3)


def curve_band(ax, x: ArrayLike, low: ArrayLike, high: ArrayLike, *, color: str,
               label: str | None = None, alpha: float = BAND_ALPHA) -> None:
    """Shade between ``low`` and ``high`` over ``x`` (a curve against phase or position)."""
    ax.fill_between(np.asarray(x, dtype=float), np.asarray(low, dtype=float),
                    np.asarray(high, dtype=float), color=color, alpha=alpha, lw=0,
                    zorder=1.2, label=label)
