"""Figure of the recorded flow chart: per work loop, the basis loops, a(φ) with the stimulus
window, and the work loop with its spliced and predicted loops, in the recording's units.

``basis_a``, ``basis_b`` and each of ``works`` are the workflow's phase-averaged cycles
(``length``, ``force``, ``name``, ``rec``); ``curves`` and ``results`` its per-loop curves and
comparisons.
"""

from __future__ import annotations

import numpy as np

from ..core.phase import phase_grid
from . import axes as figs


def recorded_flowchart_figure(name: str, basis_a, basis_b, works: list, curves: list[dict],
                              results: dict):
    """Per work loop: basis loops; a(φ) with the stimulus window; work, spliced, predicted."""
    fig, axes = figs.subplots(3, len(works), size=3.3)
    units = basis_a.rec.units
    for col, (work, cur) in enumerate(zip(works, curves, strict=True)):
        deg = np.degrees(phase_grid(work.force.size))
        ax = axes[0, col]
        figs.plot_loop(ax, basis_a.length, basis_a.force, color="tab:blue", label="A")
        figs.plot_loop(ax, basis_b.length, basis_b.force, color="tab:orange", label="B")
        figs.label_loop_axes(ax, units["length"], units["force"], note=False)
        ax.set_title(f"{work.name}: basis loops", fontsize=8)
        ax.legend(fontsize=6)
        ax = axes[1, col]
        on, off = np.degrees(cur["window"][1:]) % 360
        for lo, hi in ([(on, off)] if on < off else [(on, 360.0), (0.0, off)]):
            ax.axvspan(lo, hi, color="0.9")
        ax.plot(deg, cur["activation"], color="k", label="a(φ): range → 0..1")
        if "activation_levels" in cur:
            ax.plot(deg, cur["activation_levels"], color="0.5", ls="--",
                    label="a(φ): isometric levels")
        ax.set_xlim(0, 360)
        ax.set_xlabel("phase φ (degrees; 0 = rest length, lengthening)")
        ax.set_ylabel("a (normalised isometric force)")
        ax.legend(fontsize=6)
        ax = axes[2, col]
        res = results[work.name]
        figs.plot_loop(ax, work.length, work.force, shade=True, color="k", lw=1.4,
                       label="work loop")
        for kind, color, ls in (("spliced", "tab:green", "--"), ("predicted", "tab:red", "-"),
                                ("predicted_levels", "tab:purple", ":")):
            if kind in res:
                figs.plot_loop(ax, work.length, cur[kind], color=color, ls=ls, lw=1.0,
                               label=f"{kind} (r = {res[kind]['r']:.3f}, W/W = "
                                     f"{res[kind]['work_ratio']:.2f})")
        figs.label_loop_axes(ax, units["length"], units["force"], note=False)
        ax.legend(fontsize=6)
    fig.suptitle(f"{name}: recorded flow chart", fontsize=9)
    figs.footnote(fig)
    return fig
