"""What a figure must show, checked on the matplotlib objects (not on the PNG's size)."""

from __future__ import annotations

import numpy as np


def drawn_lines(fig):
    """(axes, x, y) of every data line of the figure's 2-D axes."""
    for ax in fig.axes:
        if getattr(ax, "name", "") == "3d":
            continue
        for line in ax.get_lines():
            if line.get_transform() != ax.transData:
                continue  # axvline/axhline: one coordinate in axes units
            x = np.asarray(line.get_xdata(), dtype=float)
            y = np.asarray(line.get_ydata(), dtype=float)
            if x.size >= 2:
                yield ax, x, y


def assert_nothing_clipped(fig):
    """Every drawn line lies inside its axes' view limits (a loop cut by the frame fails)."""
    for ax, x, y in drawn_lines(fig):
        (x0, x1), (y0, y1) = sorted(ax.get_xlim()), sorted(ax.get_ylim())
        ok = np.isfinite(x) & np.isfinite(y)
        tol_x, tol_y = 1e-9 * (x1 - x0), 1e-9 * (y1 - y0)
        assert np.all((x[ok] >= x0 - tol_x) & (x[ok] <= x1 + tol_x)), ax.get_title()
        assert np.all((y[ok] >= y0 - tol_y) & (y[ok] <= y1 + tol_y)), ax.get_title()
