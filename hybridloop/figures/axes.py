"""Shared figure helpers: loop axes with units and sign note, work shading as in the paper.

Positive work (counter-clockwise, winding number > 0) is shaded green, negative work red,
like the paper's figures. The CLI selects the Agg backend; nothing here needs a screen.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

SIGN_NOTE = "L>0 lengthening, F>0 contracting; W = −∮F dL (green +, red −)"
POSITIVE = "#2ca02c"
NEGATIVE = "#d62728"
WORK_CMAP = "RdYlGn"  # heat maps of net work: red negative, green positive, centred at 0
SMALL = 8  # points: the smallest text of a figure (legends, notes, tick labels of dense axes)
TITLE = 9  # points: panel titles
SAVE_DPI = 130  # the runner saves at this
MIN_SHORT = 7.7  # inches: a figure of three or more panels is >= 1000 px a side at SAVE_DPI
# Model units (docs/crossbridge.md): time 1/k_a, length one power stroke d, force the
# tension k·d per crossbridge, so work per cycle is k·d² per crossbridge.
XB_LENGTH, XB_FORCE, XB_WORK = "d", "k·d per crossbridge", "k·d² per crossbridge"


class Units(NamedTuple):
    """How a figure names a model's units of length, force, time and work."""

    length: str
    force: str
    time: str
    work: str


MODEL_UNITS = Units("model length", "model force", "model time", "model force × length")
CROSSBRIDGE_UNITS = Units(XB_LENGTH, XB_FORCE, "1/k_a", XB_WORK)


def subplots(nrows: int = 1, ncols: int = 1, size: float = 3.2, **kwargs):
    """A grid of ``size``-inch panels; three or more panels are enlarged together (their
    shape kept) until the figure's short side is ``MIN_SHORT``."""
    import matplotlib.pyplot as plt

    width, height = size * ncols, size * nrows
    if nrows * ncols >= 3 and min(width, height) < MIN_SHORT:
        scale = MIN_SHORT / min(width, height)
        width, height = width * scale, height * scale
    fig, axes = plt.subplots(nrows, ncols, figsize=(width, height), squeeze=False,
                             constrained_layout=True, **kwargs)
    return fig, axes


def grid_shape(n: int, max_cols: int = 4) -> tuple[int, int]:
    """Rows and columns for ``n`` panels: near square (2 × 2 for 3 or 4), at most
    ``max_cols`` wide, so that a few panels do not make a long thin strip."""
    cols = min(max_cols, max(1, int(np.ceil(np.sqrt(n)))))
    return int(np.ceil(n / cols)), cols


def hide_unused(axes, used: int) -> None:
    for ax in np.ravel(axes)[used:]:
        ax.set_visible(False)


def laid_out(fig):
    """Lay the figure out as it will be saved (no pixels are written) and return the
    renderer, so that sizes of texts and legends can be measured on whatever canvas the
    figure has."""
    fig.draw_without_rendering()
    get = getattr(fig.canvas, "get_renderer", None)
    return get() if get is not None else fig._get_renderer()


def legend_outside(ax, **kwargs):
    """The legend to the right of the panel, where it covers nothing."""
    kwargs.setdefault("fontsize", SMALL)
    return ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
                     **kwargs)


def figure_legend(fig, axes, ncol: int = 4, note: str | None = SIGN_NOTE, **kwargs):
    """One legend for the labelled lines of ``axes`` (each label once), below the panels,
    with ``note`` (the sign convention) as its title: a footnote would sit on it."""
    handles: dict[str, object] = {}
    for ax in np.ravel(axes):
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(label, handle)
    if not handles:
        return None
    kwargs.setdefault("fontsize", SMALL)
    if note:
        kwargs.setdefault("title", note)
        kwargs.setdefault("title_fontsize", SMALL)
    return fig.legend(list(handles.values()), list(handles), loc="outside lower center",
                      ncol=min(ncol, len(handles)), **kwargs)


def headroom_legend(ax, loc: str = "upper left", **kwargs):
    """A legend in a band added above the data: the y axis grows by the legend's height,
    so the legend sits over empty space and every curve stays visible below it."""
    kwargs.setdefault("fontsize", SMALL)
    legend = ax.legend(loc=loc, **kwargs)
    renderer = laid_out(ax.figure)
    box = legend.get_window_extent(renderer)
    frac = min(0.6, (box.height + 6) / max(ax.get_window_extent(renderer).height, 1.0))
    y0, y1 = ax.get_ylim()
    ax.set_ylim(y0, y0 + (y1 - y0) / (1.0 - frac))
    return legend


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


_OFFSETS = ((5, 5, "left", "bottom"), (-5, 5, "right", "bottom"), (5, -5, "left", "top"),
            (-5, -5, "right", "top"), (0, 9, "center", "bottom"), (0, -9, "center", "top"))


def annotate_clear(ax, xs: ArrayLike, ys: ArrayLike, texts: list[str],
                   fontsize: float = SMALL) -> list:
    """Label the points (xs, ys) with ``texts``, each on the side (of six around its point)
    whose box covers the fewest drawn points and no earlier label. Call it after the lines."""
    renderer = laid_out(ax.figure)
    drawn = _display_points(ax)
    placed, boxes = [], []
    for x, y, text in zip(np.ravel(xs), np.ravel(ys), texts, strict=True):
        best = None
        for dx, dy, ha, va in _OFFSETS:
            label = ax.annotate(text, (x, y), xytext=(dx, dy), textcoords="offset points",
                                ha=ha, va=va, fontsize=fontsize)
            box = label.get_window_extent(renderer)
            inside = ((drawn[:, 0] > box.x0) & (drawn[:, 0] < box.x1)
                      & (drawn[:, 1] > box.y0) & (drawn[:, 1] < box.y1)).sum()
            frame = ax.get_window_extent(renderer)
            outside = not (frame.x0 <= box.x0 and box.x1 <= frame.x1
                           and frame.y0 <= box.y0 and box.y1 <= frame.y1)
            cost = int(inside) + 1000 * sum(box.overlaps(b) for b in boxes) + 500 * outside
            if best is None or cost < best[0]:
                if best is not None:
                    best[1].remove()
                best = (cost, label, box)
            else:
                label.remove()
        placed.append(best[1])
        boxes.append(best[2])
    return placed


def _display_points(ax) -> np.ndarray:
    """Display coordinates along every data line of ``ax`` (every 3 pixels) and its markers."""
    pts = [np.zeros((0, 2))]
    for line in ax.get_lines():
        xy = np.column_stack([np.asarray(line.get_xdata(), float),
                              np.asarray(line.get_ydata(), float)])
        xy = ax.transData.transform(xy[np.all(np.isfinite(xy), axis=1)])
        if len(xy) > 1:
            seg = np.diff(xy, axis=0)
            n = np.maximum(1, np.ceil(np.hypot(seg[:, 0], seg[:, 1]) / 3.0)).astype(int)
            xy = np.concatenate([np.linspace(a, b, k, endpoint=False)
                                 for a, b, k in zip(xy[:-1], xy[1:], n, strict=True)])
        pts.append(xy)
    return np.concatenate(pts)


def clear_spots(cs, avoid_x: ArrayLike, avoid_y: ArrayLike, xlim, ylim) -> list:
    """For each line of the contour set ``cs``, its point farthest (in axes fractions)
    from the points to avoid: where ``clabel(cs, manual=...)`` puts a label that covers
    no data."""
    ax_ = np.asarray(avoid_x, dtype=float).ravel()
    ay_ = np.asarray(avoid_y, dtype=float).ravel()
    sx, sy = (xlim[1] - xlim[0]) or 1.0, (ylim[1] - ylim[0]) or 1.0
    spots = []
    for path in cs.get_paths():
        v = path.vertices
        if not len(v):
            continue
        inner = ((v[:, 0] > xlim[0] + 0.08 * sx) & (v[:, 0] < xlim[1] - 0.08 * sx)
                 & (v[:, 1] > ylim[0] + 0.08 * sy) & (v[:, 1] < ylim[1] - 0.08 * sy))
        v = v[inner]
        if not len(v):
            continue
        d = np.hypot((v[:, None, 0] - ax_[None]) / sx, (v[:, None, 1] - ay_[None]) / sy)
        spots.append(tuple(v[int(np.argmax(d.min(axis=1)))]))
    return spots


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
    shading = ax.contourf(gx, gy, w, levels=[-1e9, -0.5, 0.5, 1e9],
                          colors=[NEGATIVE, (1.0, 1.0, 1.0, 0.0), POSITIVE], alpha=alpha)
    # a filled contour pins the view to its grid (sticky edges): the loop's peaks would
    # touch the frame; let the axes keep their margins around the lines instead
    shading.sticky_edges.x.clear()
    shading.sticky_edges.y.clear()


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
        ax.set_title(SIGN_NOTE, fontsize=SMALL, loc="left")


def footnote(fig, text: str = SIGN_NOTE) -> None:
    fig.text(0.01, -0.02, text, fontsize=SMALL, ha="left", va="top")
