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
from .bands import band_label, curve_band, loop_band

_CANDIDATES = (("spliced", "tab:green", "--", "spliced: basis loops switched at φ_A, φ_B"),
               ("predicted", "tab:red", "-", "predicted: bases mixed by a(φ)"),
               ("predicted_levels", "tab:purple", ":", "predicted, a(φ) by isometric levels"))


def recorded_flowchart_figure(name: str, basis_a, basis_b, works: list, curves: list[dict],
                              results: dict, bands: list[dict] | None = None,
                              level: float = 0.68):
    """Per work loop: basis loops; a(φ) with the stimulus window; work, spliced, predicted.

    One work loop: a 2 × 2 grid whose fourth cell names the files each curve came from;
    several: one column per work loop. Curve styles are one legend below the panels.
    ``bands``: per work loop, the bootstrap's central ``level`` of each curve's draws
    (``curve name → (low, high)``), shaded about a(φ) and the predicted loop.
    """
    bands = bands or [{} for _ in works]
    units = basis_a.rec.units
    if len(works) == 1:
        fig, grid = figs.subplots(2, 2, size=4.0)
        cells = [(grid[0, 0], grid[0, 1], grid[1, 0])]
        _sources(grid[1, 1], basis_a, basis_b, works)
    else:
        fig, grid = figs.subplots(3, len(works), size=3.6)
        cells = [tuple(grid[:, col]) for col in range(len(works))]
    for (top, middle, bottom), work, cur, band in zip(cells, works, curves, bands,
                                                      strict=True):
        _basis(top, basis_a, basis_b, units)
        _activation(middle, work, cur, band, level)
        _work_loop(bottom, work, cur, results[work.name], units, band, level)
    fig.suptitle(f"{name}: flow chart on recordings", fontsize=10)
    figs.figure_legend(fig, grid, ncol=3, note=figs.SIGN_NOTE + "; W_pred/W_loop: net work "
                       "of a prediction over that of the work loop")
    return fig


def _sources(ax, basis_a, basis_b, works) -> None:
    ax.axis("off")
    lines = ["recordings", f"basis loop A: {basis_a.name}", f"basis loop B: {basis_b.name}"]
    lines += [f"work loop: {w.name}" for w in works]
    ax.text(0.0, 1.0, "\n".join(lines), va="top", ha="left", fontsize=figs.TITLE,
            transform=ax.transAxes, linespacing=1.6)


def _basis(ax, basis_a, basis_b, units) -> None:
    figs.plot_loop(ax, basis_a.length, basis_a.force, color="tab:blue",
                   label="basis loop A (stimulated)")
    figs.plot_loop(ax, basis_b.length, basis_b.force, color="tab:orange",
                   label="basis loop B (unstimulated)")
    figs.label_loop_axes(ax, units["length"], units["force"], note=False)
    ax.set_title(f"basis loops: A from {basis_a.name},\nB from {basis_b.name}",
                 fontsize=figs.TITLE)


def _activation(ax, work, cur, band: dict, level: float) -> None:
    deg = np.degrees(phase_grid(work.force.size))
    on, off = np.degrees(cur["window"][1:]) % 360
    for k, (lo, hi) in enumerate([(on, off)] if on < off else [(on, 360.0), (0.0, off)]):
        ax.axvspan(lo, hi, color="0.9", label="stimulus on" if k == 0 else None)
    ax.plot(deg, cur["activation"], color="k", label="a(φ): isometric force, range → 0..1")
    if "activation" in band:
        curve_band(ax, deg, *band["activation"], color="k",
                   label=f"a(φ): {band_label(level)}")
    if "activation_levels" in cur:
        ax.plot(deg, cur["activation_levels"], color="0.5", ls="--",
                label="a(φ): isometric levels of B, A → 0, 1")
    ax.set_xlim(0, 360)
    ax.margins(y=0.05)
    ax.set_xlabel("phase φ (degrees; 0 = rest length, lengthening)")
    ax.set_ylabel("activation a (normalised isometric force)")
    ax.set_title(f"isometric response a(φ) for {work.name}", fontsize=figs.TITLE)


def _work_loop(ax, work, cur, res: dict, units, band: dict, level: float) -> None:
    figs.plot_loop(ax, work.length, work.force, shade=True, color="k", lw=1.4,
                   label="work loop (shaded by the sign of its work)")
    rs, ratios = [], []
    for kind, color, ls, label in _CANDIDATES:
        if kind in res:
            figs.plot_loop(ax, work.length, cur[kind], color=color, ls=ls, lw=1.0, label=label)
            if kind == "predicted" and kind in band:
                loop_band(ax, work.length, *band[kind], color=color,
                          label=f"predicted: {band_label(level)}")
            short = {"predicted_levels": "levels"}.get(kind, kind)
            rs.append(f"{short} {res[kind]['r']:.3f}")
            if kind != "spliced":
                ratios.append(f"{short} {res[kind]['work_ratio']:.2f}")
    figs.label_loop_axes(ax, units["length"], units["force"], note=False)
    ax.set_title(f"work loop {work.name}\nr: {', '.join(rs)}\nW_pred/W_loop: "
                 f"{', '.join(ratios)}", fontsize=figs.SMALL)
