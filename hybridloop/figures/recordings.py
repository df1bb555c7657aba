"""Figure of ``hybridloop analyze``: a recording's cycles as work loops, work shaded."""

from __future__ import annotations

import numpy as np

from . import axes as figs

FIGURE_CYCLES = 6  # long recordings: this many loops spread over the run


def recording_figure(rec, cycles, definition: str):
    """One panel: the kept cycles of ``rec`` (``CycleResult``s) in its own units."""
    import matplotlib.pyplot as plt

    fig, axes = figs.subplots(1, 1, size=4.2)
    ax = axes[0, 0]
    if len(cycles) > FIGURE_CYCLES:  # thousands of loops: draw a few spread over the run
        cycles = [cycles[int(k)] for k in np.linspace(0, len(cycles) - 1, FIGURE_CYCLES)]
    colours = plt.get_cmap("viridis")(range(0, 256, max(1, 256 // max(len(cycles), 1))))
    for c, colour in zip(cycles, colours, strict=False):
        x, F = rec.length[c.start:c.stop], rec.force[c.start:c.stop]
        figs.shade_work(ax, x, F, alpha=0.6 / len(cycles))
        figs.plot_loop(ax, x, F, color=colour, lw=0.9,
                       label=f"cycle {c.index}: W = {1e3 * c.work:.3f} mJ")
    figs.label_loop_axes(ax, rec.units["length"], rec.units["force"])
    ax.legend(fontsize=6, title=f"{rec.name} ({definition}, G = {rec.gear_ratio:g})",
              title_fontsize=6)
    return fig
