"""Figure of the ``loops`` workflow: the mean loop with its error band, force against phase,
and the model's observables in time with the dropped transient marked."""

from __future__ import annotations

import numpy as np

from ..core.trace import Loop, Trace
from . import axes as figs


def loops_figure(name: str, omega: float, traces: list[Trace], mean_loop: Loop,
                 sem_loop: Loop, kept: list[int], net_work_mean: float,
                 units: figs.Units = figs.MODEL_UNITS):
    """Mean loop, force over the cycle, observables in time; ``units`` name the model's."""
    extra_names = [k for k in traces[0].extra if k != "stimulus"]
    rows, cols = figs.grid_shape(2 + len(extra_names))
    fig, axes = figs.subplots(rows, cols, size=3.6)
    panels = axes.ravel()
    figs.hide_unused(panels, 2 + len(extra_names))
    ax = panels[0]
    figs.plot_loop(ax, mean_loop.length, mean_loop.force, shade=True, color="k", lw=1.2,
                   label="mean loop")
    band = 2 * sem_loop.force
    for sign in (-1, 1):
        figs.plot_loop(ax, mean_loop.length, mean_loop.force + sign * band, arrow=False,
                       color="0.5", lw=0.6, label="±2 SEM" if sign > 0 else None)
    figs.label_loop_axes(ax, units.length, units.force, note=False)
    ax.set_title("mean loop of the kept cycles", fontsize=figs.TITLE)
    figs.headroom_legend(ax, fontsize=figs.SMALL)
    ax = panels[1]
    phase_deg = np.degrees(mean_loop.phase)
    ax.plot(phase_deg, mean_loop.force, color="k", lw=1.0, label="mean over cycles")
    ax.fill_between(phase_deg, mean_loop.force - band, mean_loop.force + band, color="0.6",
                    alpha=0.5, lw=0, label="±2 SEM")
    ax.set_xlim(0, 360)
    ax.set_xlabel("phase ωt (degrees)")
    ax.set_ylabel(f"force F ({units.force})")
    ax.set_title("force over one cycle", fontsize=figs.TITLE)
    figs.headroom_legend(ax, fontsize=figs.SMALL)
    period = 2 * np.pi / omega
    show = traces[0].window(0.0, (kept[-1] + 1) * period)
    for ax, extra in zip(panels[2:], extra_names, strict=False):
        ax.plot(show.t, show.extra[extra], lw=0.8)
        if kept[0] > 0:
            ax.axvspan(0, kept[0] * period, color="0.9", label="transient (dropped)")
            figs.headroom_legend(ax, fontsize=figs.SMALL)
        ax.set_xlabel(f"time t ({units.time})")
        ax.set_ylabel(f"{extra} (model units)")
        ax.set_title(f"{extra}, replica 0", fontsize=figs.TITLE)
    fig.suptitle(f"{name}: cycles {kept[0]}–{kept[-1]} kept, W = {net_work_mean:.4g} per "
                 f"cycle ({units.work})", fontsize=10)
    figs.footnote(fig)
    return fig
