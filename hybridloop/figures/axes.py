"""Shared figure helpers: loop axes with units and sign note, work shading as in the paper.

Positive work (counter-clockwise, winding number > 0) is shaded green, negative work red,
like the paper's figures. The CLI selects the Agg backend; nothing here needs a screen.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

SIGN_NOTE = "L>0 lengthening, F>0 contracting; W = −∮F dL (green +, red −)"
POSITIVE = "#2ca02c"
NEGATIVE = "#d62728"


def subplots(nrows: int = 1, ncols: int = 1, size: float = 3.2, **kwargs):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(nrows, ncols, figsize=(size * ncols, size * nrows), squeeze=False,
                             constrained_layout=True, **kwargs)
    return fig, axes


def winding_number(length: ArrayLike, force: ArrayLike, px: np.ndarray,
                   py: np.ndarray) -> np.ndarray:
    """Winding number of the closed polygon (length, force) around each point (px, py).

    Counted by crossings of the ray to +x (an edge crossing it upwards adds 1, downwards
    subtracts 1; half-open in y, so a vertex on the ray counts once), one scan line per
    distinct py: a shading grid of 160 rows costs 160 small sorts instead of the
    rows × columns × vertices angles of the textbook sum (0.27 s per shaded loop, measured).
    """
    x = np.asarray(length, dtype=float)
    y = np.asarray(force, dtype=float)
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    qx, qy = np.asarray(px, dtype=float).ravel(), np.asarray(py, dtype=float).ravel()
    out = np.zeros(qx.size)
    levels, row = np.unique(qy, return_inverse=True)
    order = np.argsort(row, kind="stable")
    bounds = np.searchsorted(row[order], np.arange(levels.size + 1))
    for k, level in enumerate(levels):
        members = order[bounds[k]:bounds[k + 1]]
        out[members] = _crossings_right(x, y, x1, y1, level, qx[members])
    return out.reshape(np.shape(px))


def _crossings_right(x, y, x1, y1, level: float, qx: np.ndarray) -> np.ndarray:
    """Signed count of the polygon's crossings of the line y = level right of each qx."""
    up = (y <= level) & (y1 > level)
    down = (y1 <= level) & (y > level)
    crossing = up | down
    if not crossing.any():
        return np.zeros(qx.size)
    xa, ya, xb, yb = x[crossing], y[crossing], x1[crossing], y1[crossing]
    at = xa + (level - ya) / (yb - ya) * (xb - xa)
    order = np.argsort(at)
    sign = np.where(up[crossing], 1.0, -1.0)[order]
    from_here = np.append(np.cumsum(sign[::-1])[::-1], 0.0)  # signs of crossings i, i+1, ...
    return from_here[np.searchsorted(at[order], qx, side="right")]


def shade_work(ax, length: ArrayLike, force: ArrayLike, resolution: int = 160,
               alpha: float = 0.35) -> None:
    """Shade regions of positive (green) and negative (red) work enclosed by the loop."""
    x = np.asarray(length, dtype=float)
    y = np.asarray(force, dtype=float)
    if x.size > 400:  # the winding number is smooth enough on a subsample
        idx = np.linspace(0, x.size, 400, endpoint=False).astype(int)
        x, y = x[idx], y[idx]
    pad_x = 0.02 * (np.ptp(x) or 1.0)
    pad_y = 0.02 * (np.ptp(y) or 1.0)
    gx, gy = np.meshgrid(np.linspace(x.min() - pad_x, x.max() + pad_x, resolution),
                         np.linspace(y.min() - pad_y, y.max() + pad_y, resolution))
    w = winding_number(x, y, gx, gy)
    ax.contourf(gx, gy, w, levels=[-1e9, -0.5, 0.5, 1e9],
                colors=[NEGATIVE, (1.0, 1.0, 1.0, 0.0), POSITIVE], alpha=alpha)


def plot_loop(ax, length: ArrayLike, force: ArrayLike, *, shade: bool = False,
              arrow: bool = True, **kwargs) -> None:
    """Draw a closed loop (the first point repeated at the end) with a direction arrow."""
    x = np.append(np.asarray(length, dtype=float), np.asarray(length)[0])
    y = np.append(np.asarray(force, dtype=float), np.asarray(force)[0])
    if shade:
        shade_work(ax, x[:-1], y[:-1])
    (line,) = ax.plot(x, y, **kwargs)
    if arrow and x.size > 4:
        k = arrow_index(x, y)
        ax.annotate("", xy=(x[k + 1], y[k + 1]), xytext=(x[k], y[k]),
                    arrowprops={"arrowstyle": "->", "color": line.get_color(), "lw": 1.2,
                                "shrinkA": 0, "shrinkB": 0})


def arrow_index(x: np.ndarray, y: np.ndarray) -> int:
    """Where a loop's direction arrow goes: a segment of typical length near the first
    eighth of the cycle, so that it never sits on a jump (a switch at φ = 45° put it
    exactly on the steep rise, hiding the line there)."""
    step = np.hypot(np.diff(x) / (np.ptp(x) or 1.0), np.diff(y) / (np.ptp(y) or 1.0))
    n = step.size
    candidates = np.arange(n // 16, max(3 * n // 16, n // 16 + 1))
    return int(candidates[np.argmin(np.abs(step[candidates] - np.median(step)))])


def close_seam(force: ArrayLike) -> tuple[np.ndarray, float]:
    """A phase-averaged loop with the step at its phase-0 seam spread over the cycle.

    Averaging a few steady cycles of a slowly drifting ensemble leaves ``F(2π⁻)`` and
    ``F(0)`` apart by the drift; drawn closed, that is a kink at φ = 0. The step ``s`` is
    ``F(0)`` minus the linear extrapolation of the last two samples to 2π, and the force is
    corrected by ``s·k/n`` (display only). Returns the corrected force and ``s``.
    """
    f = np.asarray(force, dtype=float)
    step = float(f[0] - (2 * f[-1] - f[-2]))
    return f + step * np.arange(f.size) / f.size, step


def label_loop_axes(ax, length_unit: str = "model length", force_unit: str = "model force",
                    note: bool = True) -> None:
    ax.set_xlabel(f"length L ({length_unit})")
    ax.set_ylabel(f"force F ({force_unit})")
    if note:
        ax.set_title(SIGN_NOTE, fontsize=6, loc="left")


def footnote(fig, text: str = SIGN_NOTE) -> None:
    fig.text(0.01, -0.02, text, fontsize=7, ha="left", va="top")
