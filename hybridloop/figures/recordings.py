"""Figure of ``hybridloop analyze``: a recording's cycles as work loops, work shaded."""

from __future__ import annotations

import numpy as np

from . import axes as figs

FIGURE_CYCLES = 6  # long recordings: this many loops spread over the run


def recording_figure(rec, cycles, definition: str):
    """One panel: the kept cycles of ``rec`` (``CycleResult``s) in its own units."""
    import matplotlib.pyplot as plt

    fig, axes = figs.subplots(1, 1, size=4.6)
    fig.set_size_inches(6.8, 4.6)  # the legend beside the loops
    ax = axes[0, 0]
    shown = cycles
    if len(cycles) > FIGURE_CYCLES:  # thousands of loops: draw a few spread over the run
        shown = [cycles[int(k)] for k in np.linspace(0, len(cycles) - 1, FIGURE_CYCLES)]
    colours = plt.get_cmap("viridis")(np.linspace(0.0, 0.9, max(len(shown), 1)))
    for c, colour in zip(shown, colours, strict=False):
        x, F = rec.length[c.start:c.stop], rec.force[c.start:c.stop]
        figs.shade_work(ax, x, F, alpha=0.6 / len(shown))
        figs.plot_loop(ax, x, F, color=colour, lw=0.9,
                       label=f"cycle {c.index}: W = {1e3 * c.work:.3f} mJ")
    figs.label_loop_axes(ax, rec.units["length"], rec.units["force"], note=False)
    ax.margins(0.06)
    figs.legend_outside(ax, title=f"{definition} cycles, gear ratio {rec.gear_ratio:g}",
                        title_fontsize=figs.SMALL)
    which = (f"{len(shown)} of {len(cycles)} kept cycles" if len(shown) < len(cycles)
             else f"{len(cycles)} kept cycle{'s' if len(cycles) != 1 else ''}")
    ax.set_title(f"{rec.name}: {which} as work loops", fontsize=figs.TITLE)
    figs.footnote(fig)
    return fig
