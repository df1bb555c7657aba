"""The figure checklist (docs/figures-checklist.md), checked on the matplotlib objects.

Each ``assert_*`` checks one item on a figure as it will be saved (the runner saves at
``SAVE_DPI`` with a tight bounding box, which crops but never rescales: a font's size in
points is its size at the saved scale). ``assert_checklist`` runs them all.
"""

from __future__ import annotations

import re

import numpy as np

SAVE_DPI = 130  # workflows/runner.py, system/figfile.py and sweep/figures.py save at this
MIN_FONT_PT = 8.0
MIN_SHORT_PX = 1000  # figures of three or more panels
_UNIT = re.compile(r"\([^()]*\S[^()]*\)|\[[^\[\]]*\S[^\[\]]*\]")


def panels(fig):
    """The figure's visible data axes (not colour bars, not hidden or empty cells)."""
    out = []
    for ax in fig.axes:
        if not ax.get_visible() or not ax.axison or _is_colorbar(ax):
            continue
        out.append(ax)
    return out


def _is_colorbar(ax) -> bool:
    return getattr(ax, "_colorbar", None) is not None or ax.get_label() == "<colorbar>"


def _colorbars(fig):
    for ax in fig.axes:
        cb = getattr(ax, "_colorbar", None)
        if cb is not None:
            yield cb


def drawn_lines(fig):
    """(axes, x, y) of every data line and marker of the figure's 2-D axes."""
    for ax in panels(fig):
        if getattr(ax, "name", "") == "3d":
            continue
        for line in ax.get_lines():
            if line.get_transform() != ax.transData or not line.get_visible():
                continue  # axvline/axhline: one coordinate in axes units
            x = np.asarray(line.get_xdata(), dtype=float)
            y = np.asarray(line.get_ydata(), dtype=float)
            if x.size >= 2 or (x.size == 1 and line.get_marker() not in (None, "", "None")):
                yield ax, x, y
        for coll in ax.collections:  # scatter markers and error bars
            if not coll.get_visible() or coll.get_transform() == ax.transAxes:
                continue
            offsets = np.asarray(coll.get_offsets(), dtype=float).reshape(-1, 2)
            if offsets.size and coll.get_offset_transform() == ax.transData \
                    and type(coll).__name__ == "PathCollection":
                yield ax, offsets[:, 0], offsets[:, 1]


def assert_nothing_clipped(fig):
    """Every drawn line and marker lies inside its axes' view limits."""
    for ax, x, y in drawn_lines(fig):
        (x0, x1), (y0, y1) = sorted(ax.get_xlim()), sorted(ax.get_ylim())
        if ax.get_xscale() == "log":
            x0, x1 = np.log10(x0), np.log10(x1)
            x = np.log10(np.where(x > 0, x, np.nan))
        if ax.get_yscale() == "log":
            y0, y1 = np.log10(y0), np.log10(y1)
            y = np.log10(np.where(y > 0, y, np.nan))
        ok = np.isfinite(x) & np.isfinite(y)
        tol_x, tol_y = 1e-9 * (x1 - x0), 1e-9 * (y1 - y0)
        where = _where(ax)
        assert np.all((x[ok] >= x0 - tol_x) & (x[ok] <= x1 + tol_x)), f"x clipped in {where}"
        assert np.all((y[ok] >= y0 - tol_y) & (y[ok] <= y1 + tol_y)), f"y clipped in {where}"


def _where(ax) -> str:
    return repr(ax.get_title() or ax.get_title(loc="left") or ax.get_ylabel())


def assert_axes_have_units(fig):
    """Every panel's x and y label (and every colour bar's) names a quantity and a unit,
    the unit in parentheses or brackets (``(degrees)``, ``(1/k_a)``, ``(dimensionless)``)."""
    for ax in panels(fig):
        names = ["xaxis", "yaxis"] + (["zaxis"] if getattr(ax, "name", "") == "3d" else [])
        for name in names:
            axis = getattr(ax, name)
            if not axis.get_visible() or not axis.get_ticklocs().size:
                continue
            label = axis.get_label().get_text()
            assert label and _UNIT.search(label), f"{name} of {_where(ax)}: {label!r} has no unit"
    for cb in _colorbars(fig):
        label = cb.ax.get_ylabel() or cb.ax.get_xlabel()
        assert label and _UNIT.search(label), f"colour bar {label!r} has no unit"


def assert_fonts_readable(fig, min_pt: float = MIN_FONT_PT):
    """Every visible, non-empty text (labels, ticks, legends, titles, notes) is >= min_pt."""
    from matplotlib.text import Text

    _draw(fig)  # tick labels exist only once drawn
    for text in fig.findobj(Text):
        if not text.get_visible() or not text.get_text().strip():
            continue
        if not _in_figure(text):
            continue
        assert text.get_fontsize() >= min_pt - 1e-9, \
            f"{text.get_text()!r} at {text.get_fontsize():g} pt < {min_pt:g} pt"


def _in_figure(text) -> bool:
    """Texts a figure keeps but does not show (a hidden axes' labels) are skipped."""
    ax = text.axes
    return ax is None or (ax.get_visible() and (ax.axison or text in ax.texts
                                                or text is ax.title))


def _draw(fig):
    """Draw the figure on an Agg canvas (a closed pyplot figure has lost its own) and
    return the renderer."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    if not isinstance(fig.canvas, FigureCanvasAgg):
        FigureCanvasAgg(fig)
    fig.canvas.draw()
    return fig.canvas.get_renderer()


def assert_size(fig, dpi: float = SAVE_DPI, min_px: float = MIN_SHORT_PX):
    """A figure of three or more panels is at least ``min_px`` on its short side."""
    if len(panels(fig)) < 3:
        return
    w, h = fig.get_size_inches() * dpi
    assert min(w, h) >= min_px, f"{len(panels(fig))} panels in {w:.0f} × {h:.0f} px"


def _data_points(ax) -> np.ndarray:
    """Display coordinates of the panel's line vertices and markers."""
    pts = []
    for line in ax.get_lines():
        if line.get_visible() and line.get_transform() == ax.transData:
            xy = np.column_stack([np.asarray(line.get_xdata(), float),
                                  np.asarray(line.get_ydata(), float)])
            xy = xy[np.all(np.isfinite(xy), axis=1)]
            if xy.size:
                pts.append(_densify(ax.transData.transform(xy)))
    for coll in ax.collections:
        if type(coll).__name__ == "PathCollection" and coll.get_visible():
            off = np.asarray(coll.get_offsets(), float).reshape(-1, 2)
            if off.size:
                pts.append(coll.get_offset_transform().transform(off))
    return np.concatenate(pts) if pts else np.zeros((0, 2))


def _densify(xy: np.ndarray, step: float = 3.0) -> np.ndarray:
    """Points every ``step`` display pixels along a polyline (a straight segment crossing
    a legend has no vertex inside it)."""
    if len(xy) < 2:
        return xy
    seg = np.diff(xy, axis=0)
    n = np.maximum(1, np.ceil(np.hypot(seg[:, 0], seg[:, 1]) / step)).astype(int)
    out = [xy[:-1] + seg * (k / n)[:, None] for k in range(int(n.max()))]
    parts = [o[k < n] for k, o in enumerate(out)]
    return np.concatenate(parts + [xy[-1:]])


def _overlap(box, pts: np.ndarray) -> int:
    inside = ((pts[:, 0] > box.x0) & (pts[:, 0] < box.x1)
              & (pts[:, 1] > box.y0) & (pts[:, 1] < box.y1))
    return int(inside.sum())


def assert_legends_clear(fig, max_points: int = 3):
    """No legend (and no text placed in a panel) covers more than ``max_points`` drawn
    points of its panel (lines sampled every 3 display pixels, and every marker)."""
    renderer = _draw(fig)
    for ax in panels(fig):
        if getattr(ax, "name", "") == "3d":
            continue
        pts = _data_points(ax)
        if not pts.size:
            continue
        legend = ax.get_legend()
        if legend is not None and legend.get_visible():
            box = legend.get_window_extent(renderer)
            n = _overlap(box, pts)
            assert n <= max_points, f"the legend of {_where(ax)} covers {n} drawn points"
        for text in ax.texts:
            if not text.get_visible() or not text.get_text().strip():
                continue
            n = _overlap(text.get_window_extent(renderer), pts)
            assert n <= max_points, f"{text.get_text()!r} in {_where(ax)} covers {n} points"


def assert_figure_texts_apart(fig):
    """Figure-level texts (titles, notes) and legends do not overlap one another."""
    renderer = _draw(fig)
    boxes = [(repr(t.get_text()[:30]), t.get_window_extent(renderer)) for t in fig.texts
             if t.get_visible() and t.get_text().strip()]
    boxes += [("a figure legend", leg.get_window_extent(renderer)) for leg in fig.legends]
    for i, (name_a, a) in enumerate(boxes):
        for name_b, b in boxes[i + 1:]:
            assert not a.overlaps(b), f"{name_a} overlaps {name_b}"


def assert_titled(fig):
    """A figure says what it shows: a figure title, or a title on its only panel."""
    title = fig._suptitle.get_text() if fig._suptitle is not None else ""
    if not title:
        axes = panels(fig)
        title = axes[0].get_title() if len(axes) == 1 else ""
    assert title.strip(), "the figure has no title"


def work_mappables(fig):
    """Colour-mapped images whose colour bar says they show net work."""
    for cb in _colorbars(fig):
        label = (cb.ax.get_ylabel() or cb.ax.get_xlabel()).lower()
        if label.startswith("net work"):
            yield cb.mappable, label


def assert_work_colours(fig):
    """Net work is coloured green where positive and red where negative, on a diverging
    map centred at 0 (TwoSlopeNorm or CenteredNorm with its centre at 0)."""
    from matplotlib.colors import CenteredNorm, TwoSlopeNorm, to_rgb

    for mappable, label in work_mappables(fig):
        norm = mappable.norm
        assert isinstance(norm, TwoSlopeNorm | CenteredNorm), f"{label}: {type(norm).__name__}"
        assert norm.vcenter == 0.0, f"{label}: centred at {norm.vcenter}"
        low, high = (np.array(to_rgb(mappable.cmap(v))) for v in (0.0, 1.0))
        assert high[1] > high[0] and low[0] > low[1], f"{label}: {mappable.cmap.name} is " \
            "not red (negative) to green (positive)"


def assert_checklist(fig):
    """Every mechanical item of docs/figures-checklist.md."""
    assert_titled(fig)
    assert_axes_have_units(fig)
    assert_nothing_clipped(fig)
    assert_fonts_readable(fig)
    assert_size(fig)
    assert_legends_clear(fig)
    assert_figure_texts_apart(fig)
    assert_work_colours(fig)


def synthetic_sweep_rows(plan, record: str) -> list[dict]:
    """Rows shaped like ``sweep.csv``'s for every point of ``plan``, with smooth made-up
    values of both signs: ``record`` "run" (a run's net work) or "comparison" (the flow
    chart's r, work ratio and work-loop work)."""
    rows = []
    for p in plan.points:
        vals = [float(v) if isinstance(v, int | float) else 0.0 for v in p.values.values()]
        s = float(np.sin(np.radians(vals[-1])) + np.cos(np.radians(sum(vals[:-1]))))
        if record == "run":
            rows.append({"point": p.index, "record": "metrics", "net_work": 0.4 * s - 0.1,
                         "net_work_sem": 0.02})
        else:
            rows.append({"point": p.index, "record": "comparison", "candidate": "predicted",
                         "pearson_r": 0.9 + 0.09 * s / 2, "work_ratio": 1.0 + 0.4 * s,
                         "net_work_reference": 0.5 * s - 0.2, "pearson_r_sem": 0.01,
                         "work_ratio_sem": 0.05, "net_work_reference_sem": 0.01})
    return rows
