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
    """Winding number of the closed polygon (length, force) around each point (px, py)."""
    x = np.asarray(length, dtype=float)
    y = np.asarray(force, dtype=float)
    qx, qy = px.ravel(), py.ravel()
    out = np.empty(qx.size)
    chunk = max(1, 2**20 // max(x.size, 1))  # ~8 MB per temporary array
    for lo in range(0, qx.size, chunk):
        dx0 = x[None, :] - qx[lo:lo + chunk, None]
        dy0 = y[None, :] - qy[lo:lo + chunk, None]
        dx1, dy1 = np.roll(dx0, -1, axis=1), np.roll(dy0, -1, axis=1)
        angle = np.arctan2(dx0 * dy1 - dy0 * dx1, dx0 * dx1 + dy0 * dy1)
        out[lo:lo + chunk] = angle.sum(axis=1) / (2 * np.pi)
    return out.reshape(px.shape)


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
