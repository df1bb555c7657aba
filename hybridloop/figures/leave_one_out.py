"""Figures of the leave-one-out analysis: Fig 5c, its supplement, activations, shape space.

Each returns a matplotlib figure (the runner saves it). Loops are drawn with the project's
sign convention: length positive when lengthening, force positive when contracting, work
``W = −∮F dL`` shaded green where positive and red where negative (measured loop).
"""

from __future__ import annotations

import numpy as np

from ..data.bootstrap import BAND
from ..fitting import loo
from . import axes as figs
from .bands import band_label, loop_band

MEASURED, PREDICTED, BASIS = "k", "#1f77b4", "0.6"


def loops_figure(data: loo.LoopSet, folds: list[loo.Fold], options: loo.FitOptions,
                 spreads: list[loo.FoldSpread | None] | None = None):
    """Each held-out loop: measured (black, work shaded), predicted (blue dashed) with the
    bootstrap band of its prediction (``spreads``, when given) and the stimulated basis
    ellipse of its fold (grey), like Fig 5c."""
    rows, cols = figs.grid_shape(len(folds))
    fig, axes = figs.subplots(rows, cols, size=3.4)
    figs.hide_unused(axes, len(folds))
    spreads = spreads or [None] * len(folds)
    for k, (ax, fold) in enumerate(zip(axes.ravel(), folds, strict=False)):
        lp = data.loops[fold.held_out]
        p = fold.fit.params
        centre = lp.length.mean()
        ellipse = p["F_A0"] + lp.amplitude * sum(
            p[f"E_storage_A{k}"] * np.sin(k * lp.phase) + p[f"E_loss_A{k}"] * np.cos(k * lp.phase)
            for k in range(1, options.harmonics + 1))
        x = centre + lp.amplitude * np.sin(lp.phase)
        figs.plot_loop(ax, lp.length, lp.force, shade=True, color=MEASURED, lw=1.1,
                       label="measured")
        ax.fill(x, ellipse, color=BASIS, alpha=0.35, lw=0, zorder=1.5,
                label="basis A (fold fit)")
        figs.plot_loop(ax, lp.length, fold.predicted, color=PREDICTED, lw=1.1, ls="--",
                       label="predicted")
        sp = spreads[k]
        if sp is not None:
            loop_band(ax, lp.length, *sp.band, color=PREDICTED,
                      label=f"predicted: {band_label(BAND)}")
        ax.set_title(f"{lp.name}: r = {fold.r:.3f}{_pm(sp and sp.r.sem, '.3f')}\n"
                     f"W = {1e3 * fold.work_measured:.3g} mJ (predicted "
                     f"{1e3 * fold.work_predicted:.3g}{_pm(sp and 1e3 * sp.work_predicted.sem)}"
                     " mJ)", fontsize=figs.TITLE)
        figs.label_loop_axes(ax, data.length_unit, data.force_unit, note=False)
        ax.tick_params(labelsize=figs.SMALL)
    fig.suptitle(f"leave-one-out (Fig 5c): each loop predicted from a fit to the other "
                 f"{len(data.loops) - 1}", fontsize=10)
    figs.figure_legend(fig, axes, ncol=3)
    return fig


def _pm(sem: float | None, spec: str = ".2g") -> str:
    """" ± sem" (the bootstrap standard error) or nothing."""
    return "" if sem is None else f" ± {format(sem, spec)}"


def _positions(data: loo.LoopSet) -> tuple[np.ndarray, str, list[str] | None]:
    phases = np.degrees([lp.stimulus_phase for lp in data.loops])
    if np.ptp(phases) > 5.0:
        return phases, "stimulus phase of the first spike (degrees)", None
    return np.arange(len(data.loops)), "loop (recording)", [lp.name for lp in data.loops]


def scores_figure(data: loo.LoopSet, folds: list[loo.Fold],
                  spreads: list[loo.FoldSpread | None] | None = None):
    """Pearson r (top) and net work (bottom) of each held-out loop against stimulus timing,
    with the two naive baselines (Fig 5 supplement); with ``spreads``, the bootstrap's
    standard errors as error bars."""
    x, xlabel, ticks = _positions(data)
    spreads = spreads or [None] * len(folds)
    # lines join the loops in the order of their stimulus phase, not of their files (a
    # first spike at 0° is drawn at 360° after the others)
    order = np.argsort(x, kind="stable")
    x = x[order]
    folds = [folds[i] for i in order]
    spreads = [spreads[i] for i in order]
    ticks = None if ticks is None else [ticks[i] for i in order]
    boot = all(sp is not None for sp in spreads)
    fig, axes = figs.subplots(2, 1, size=3.6)
    fig.set_size_inches(8.6, 6.4)  # the legends beside the panels
    top, bottom = axes[:, 0]
    r = [f.r for f in folds]
    top.plot(x, r, "o-", color=PREDICTED, label="splice (leave-one-out)")
    if boot:
        top.errorbar(x, r, yerr=[sp.r.sem for sp in spreads], fmt="none", ecolor=PREDICTED,
                     capsize=3, lw=0.9, label="± bootstrap SE (whole cycles)")
    top.plot(x, [f.baseline["mean"]["r"] for f in folds], "s:", color="0.4",
             label="mean of other loops")
    top.plot(x, [f.baseline["shifted"]["r"] for f in folds], "^:", color="#ff7f0e",
             label="others shifted by stimulus phase")
    top.set_ylabel("Pearson r, measured vs predicted (dimensionless)")
    top.set_xlabel(xlabel)
    top.axhline(0.0, color="0.8", lw=0.6)
    top.set_title("shape: correlation of the held-out loop with its prediction",
                  fontsize=figs.TITLE)
    figs.legend_outside(top)
    bottom.plot(x, [1e3 * f.work_measured for f in folds], "ko-", label="measured")
    bottom.plot(x, [1e3 * f.work_predicted for f in folds], "o--", color=PREDICTED,
                label="predicted")
    if boot:
        for values, spread, colour in (
                ([f.work_measured for f in folds], [sp.work_measured for sp in spreads], "k"),
                ([f.work_predicted for f in folds], [sp.work_predicted for sp in spreads],
                 PREDICTED)):
            bottom.errorbar(x, 1e3 * np.array(values), yerr=[1e3 * s.sem for s in spread],
                            fmt="none", ecolor=colour, capsize=3, lw=0.9)
    bottom.plot(x, [1e3 * f.baseline["mean"]["work"] for f in folds], "s:", color="0.4",
                label="mean of other loops")
    bottom.plot(x, [1e3 * f.baseline["shifted"]["work"] for f in folds], "^:", color="#ff7f0e",
                label="others shifted")
    bottom.axhline(0.0, color="0.8", lw=0.6)
    bottom.set_ylabel("net work W = −∮F dL (mJ)")
    bottom.set_xlabel(xlabel)
    bottom.set_title("net work of the held-out loop", fontsize=figs.TITLE)
    figs.legend_outside(bottom)
    for ax in (top, bottom):
        ax.margins(x=0.12 if ticks else 0.06, y=0.08)  # room for the slanted names
        if ticks:
            ax.set_xticks(x, ticks, fontsize=figs.SMALL, rotation=20, ha="right")
    fig.suptitle("leave-one-out scores against stimulus timing, with two naive baselines",
                 fontsize=10)
    return fig


def activation_figure(data: loo.LoopSet, full: loo.Fit, twitch_fit=None):
    """a(φ) of every loop (all-loop fit) with its spikes; the twitch and its fit if recorded."""
    fig, axes = figs.subplots(1, 2 if twitch_fit else 1, size=4.4)
    fig.set_size_inches(4.4 * (2 if twitch_fit else 1) + 2.2, 4.4)  # legend beside
    ax = axes[0, 0]
    omega = 2 * np.pi / data.period
    for lp, a in zip(data.loops, full.activation, strict=True):
        (line,) = ax.plot(np.degrees(lp.phase), a, lw=1, label=lp.name)
        ax.plot(np.degrees(np.mod(omega * lp.spikes, 2 * np.pi)), np.zeros(lp.spikes.size),
                "|", color=line.get_color(), ms=8)
    ax.set_xlim(0, 360)
    ax.margins(y=0.05)
    ax.set_xlabel("phase of the length cycle φ (degrees; L = L0 + ΔL sin φ)")
    ax.set_ylabel("activation a (dimensionless, common peak = 1)")
    ax.set_title(f"a(φ) of each loop (ticks: spikes); periodic: {data.method}, delay "
                 f"{1e3 * full.params['delay']:.2f} ms", fontsize=figs.TITLE)
    if len(data.loops) <= 12:
        figs.legend_outside(ax, ncol=1 if len(data.loops) <= 6 else 2)
    if twitch_fit:
        ax2 = axes[0, 1]
        t = np.linspace(0.0, 8 * twitch_fit.twitch.peak_time, 400)
        if twitch_fit.samples is not None:
            ts, ys = twitch_fit.samples
            keep = ts <= t[-1]
            ax2.plot(1e3 * ts[keep], ys[keep], color="0.6", lw=0.8, label="recorded twitch")
        ax2.plot(1e3 * t, twitch_fit.twitch(t), color=PREDICTED,
                 label=f"c·t^k·e^(−t/τ): k = {twitch_fit.twitch.k:.2f}, "
                       f"τ = {1e3 * twitch_fit.twitch.tau:.2f} ms")
        ax2.set_xlabel("time after the stimulus (ms)")
        ax2.set_ylabel("twitch force (F − baseline)/peak (dimensionless)")
        ax2.set_title(f"twitch and its fit: RMS {100 * twitch_fit.rms:.1f} % of peak",
                      fontsize=figs.TITLE)
        figs.headroom_legend(ax2, loc="upper right")
    fig.suptitle("activation of the loop set (fit on all loops)", fontsize=10)
    return fig


def shape_figure(data: loo.LoopSet, full: loo.Fit, points: list[dict]):
    """Left: the loops at (w′/w0, w″/w0), joined in order of stimulus timing; the line
    x + y = −1 is w_n = 0 for every protocol (w_n = w0·(1 + x + y)). Right: their
    normalised spliced loops (ℓ = sin φ, f of eq. 4)."""
    import matplotlib.pyplot as plt

    from ..loops.shape import nondimensional_loop

    fig, axes = figs.subplots(1, 2, size=4.4)
    fig.set_size_inches(11.0, 4.8)  # the legend beside the loops
    ax, right = axes[0]
    placed = [p for p in points if "x" in p]
    xs, ys = np.array([p["x"] for p in placed]), np.array([p["y"] for p in placed])
    colours = plt.get_cmap("twilight")(np.linspace(0.0, 1.0, len(placed), endpoint=False))
    ax.plot(xs, ys, color="0.8", lw=0.8, zorder=1)
    for p, colour in zip(placed, colours, strict=True):
        ax.plot(p["x"], p["y"], "o", color=colour, mec="k", mew=0.4, ms=5, zorder=2)
        glyph = nondimensional_loop(p["de_storage"], p["de_loss"], np.radians(p["phi_a_deg"]),
                                    np.radians(p["phi_b_deg"]), 256)
        figs.plot_loop(right, glyph.length, glyph.force, color=colour, lw=0.9,
                       label=p["loop"])
    pad = 0.1 * max(np.ptp(xs), np.ptp(ys), 0.5)
    lims = np.array([xs.min() - pad, xs.max() + pad])
    ylim = (ys.min() - pad, ys.max() + pad)
    if np.any((-1.0 - lims >= ylim[0]) & (-1.0 - lims <= ylim[1])) or (
            (-1.0 - lims[0] - ylim[1]) * (-1.0 - lims[1] - ylim[0]) < 0):
        ax.plot(lims, -1.0 - lims, color="0.5", lw=0.8, ls="--", label="w_n = 0 (x + y = −1)")
        figs.headroom_legend(ax)
        w_zero = ""
    else:
        w_zero = ("\nw_n > 0 for every loop shown (w_n = 0 on x + y = −1)"
                  if np.all(np.array([p["w_net"] for p in placed]) > 0) else
                  "\nw_n = 0 on x + y = −1 (outside the view)")
        ax.set_ylim(*ylim)
    ax.margins(x=0.12)
    figs.annotate_clear(ax, xs, ys, [p["loop"] for p in placed])
    ax.set_xlabel("w′/w0 (storage-modulus work / ideal-force work)")
    ax.set_ylabel("w″/w0 (loss-modulus work / ideal-force work)")
    ax.set_title("the loops in the shape space, joined by stimulus timing" + w_zero,
                 fontsize=figs.TITLE)
    right.set_xlabel("ℓ = sin φ (length / ΔL)")
    right.set_ylabel("f = (F − F_B)/(F_A0 − F_B0) (dimensionless)")
    right.set_title("normalised spliced loops (eq. 4)", fontsize=figs.TITLE)
    if len(placed) <= 12:
        figs.legend_outside(right, ncol=1 if len(placed) <= 6 else 2)
    fig.suptitle("shape space of the loop set: fit on all loops, first harmonic; φ_A, φ_B "
                 "where a = ½ max a", fontsize=10)
    figs.footnote(fig)
    return fig
