"""Figures of the leave-one-out analysis: Fig 5c, its supplement, activations, shape space.

Each returns a matplotlib figure (the runner saves it). Loops are drawn with the project's
sign convention: length positive when lengthening, force positive when contracting, work
``W = −∮F dL`` shaded green where positive and red where negative (measured loop).
"""

from __future__ import annotations

import numpy as np

from ..fitting import loo
from . import axes as figs

MEASURED, PREDICTED, BASIS = "k", "#1f77b4", "0.6"


def _grid(n: int) -> tuple[int, int]:
    cols = min(n, 4)
    return int(np.ceil(n / cols)), cols


def loops_figure(data: loo.LoopSet, folds: list[loo.Fold], options: loo.FitOptions):
    """Each held-out loop: measured (black, work shaded), predicted (blue dashed) and the
    stimulated basis ellipse of its fold (grey), like Fig 5c."""
    rows, cols = _grid(len(folds))
    fig, axes = figs.subplots(rows, cols, size=2.9)
    for ax in axes.ravel()[len(folds):]:
        ax.set_visible(False)
    for ax, fold in zip(axes.ravel(), folds, strict=False):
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
        ax.set_title(f"{lp.name}: r = {fold.r:.3f}\nW = {1e3 * fold.work_measured:.3g} mJ "
                     f"(pred. {1e3 * fold.work_predicted:.3g})", fontsize=7)
        figs.label_loop_axes(ax, data.length_unit, data.force_unit, note=False)
        ax.tick_params(labelsize=6)
    axes[0, 0].legend(fontsize=6, loc="best")
    figs.footnote(fig)
    return fig


def _positions(data: loo.LoopSet) -> tuple[np.ndarray, str, list[str] | None]:
    phases = np.degrees([lp.stimulus_phase for lp in data.loops])
    if np.ptp(phases) > 5.0:
        return phases, "stimulus phase of the first spike (degrees)", None
    return np.arange(len(data.loops)), "loop", [lp.name for lp in data.loops]


def scores_figure(data: loo.LoopSet, folds: list[loo.Fold]):
    """Pearson r (top) and net work (bottom) of each held-out loop against stimulus timing,
    with the two naive baselines (Fig 5 supplement)."""
    x, xlabel, ticks = _positions(data)
    fig, axes = figs.subplots(2, 1, size=3.6)
    fig.set_size_inches(6.0, 6.0)
    top, bottom = axes[:, 0]
    r = [f.r for f in folds]
    top.plot(x, r, "o-", color=PREDICTED, label="splice (leave-one-out)")
    top.plot(x, [f.baseline["mean"]["r"] for f in folds], "s:", color="0.4",
             label="mean of other loops")
    top.plot(x, [f.baseline["shifted"]["r"] for f in folds], "^:", color="#ff7f0e",
             label="others shifted by stimulus phase")
    top.set_ylabel("Pearson r (measured, predicted)")
    top.axhline(0.0, color="0.8", lw=0.6)
    top.legend(fontsize=6)
    bottom.plot(x, [1e3 * f.work_measured for f in folds], "ko-", label="measured")
    bottom.plot(x, [1e3 * f.work_predicted for f in folds], "o--", color=PREDICTED,
                label="predicted")
    bottom.plot(x, [1e3 * f.baseline["mean"]["work"] for f in folds], "s:", color="0.4",
                label="mean of other loops")
    bottom.plot(x, [1e3 * f.baseline["shifted"]["work"] for f in folds], "^:", color="#ff7f0e",
                label="others shifted")
    bottom.axhline(0.0, color="0.8", lw=0.6)
    bottom.set_ylabel("net work W = −∮F dL (mJ)")
    bottom.set_xlabel(xlabel)
    bottom.legend(fontsize=6)
    for ax in (top, bottom):
        if ticks:
            ax.set_xticks(x, ticks, fontsize=6)
    return fig


def activation_figure(data: loo.LoopSet, full: loo.Fit, twitch_fit=None):
    """a(φ) of every loop (all-loop fit) with its spikes; the twitch and its fit if recorded."""
    fig, axes = figs.subplots(1, 2 if twitch_fit else 1, size=3.6)
    ax = axes[0, 0]
    omega = 2 * np.pi / data.period
    for lp, a in zip(data.loops, full.activation, strict=True):
        (line,) = ax.plot(np.degrees(lp.phase), a, lw=1, label=lp.name)
        ax.plot(np.degrees(np.mod(omega * lp.spikes, 2 * np.pi)), np.zeros(lp.spikes.size),
                "|", color=line.get_color(), ms=8)
    ax.set_xlabel("phase of the length cycle φ (degrees; L = L0 + ΔL sin φ)")
    ax.set_ylabel("activation a (common peak = 1)")
    ax.set_title(f"periodic: {data.method}; delay {1e3 * full.params['delay']:.2f} ms",
                 fontsize=7)
    if len(data.loops) <= 12:
        ax.legend(fontsize=5, ncol=2)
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
        ax2.set_ylabel("twitch force, (F − baseline)/peak")
        ax2.set_title(f"fit RMS {100 * twitch_fit.rms:.1f} % of peak", fontsize=7)
        ax2.legend(fontsize=6)
    return fig


def shape_figure(data: loo.LoopSet, full: loo.Fit, points: list[dict]):
    """Left: the loops at (w′/w0, w″/w0), joined in order of stimulus timing; the line
    x + y = −1 is w_n = 0 for every protocol (w_n = w0·(1 + x + y)). Right: their
    normalised spliced loops (ℓ = sin φ, f of eq. 4)."""
    import matplotlib.pyplot as plt

    from ..loops.shape import nondimensional_loop

    fig, axes = figs.subplots(1, 2, size=4.2)
    ax, right = axes[0]
    placed = [p for p in points if "x" in p]
    xs, ys = np.array([p["x"] for p in placed]), np.array([p["y"] for p in placed])
    colours = plt.get_cmap("twilight")(np.linspace(0.0, 1.0, len(placed), endpoint=False))
    ax.plot(xs, ys, color="0.8", lw=0.8, zorder=1)
    for p, colour in zip(placed, colours, strict=True):
        ax.plot(p["x"], p["y"], "o", color=colour, mec="k", mew=0.4, ms=5, zorder=2)
        ax.annotate(p["loop"], (p["x"], p["y"]), fontsize=6, xytext=(4, 3),
                    textcoords="offset points")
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
        ax.legend(fontsize=6)
    else:
        ax.text(0.02, 0.02, "w_n > 0 for every loop shown (w_n = 0 on x + y = −1)"
                if np.all(np.array([p["w_net"] for p in placed]) > 0) else
                "w_n = 0 on x + y = −1 (outside the view)", transform=ax.transAxes, fontsize=6)
    ax.set_ylim(*ylim)
    ax.set_xlabel("w′/w0 (storage-modulus work / ideal-force work)")
    ax.set_ylabel("w″/w0 (loss-modulus work / ideal-force work)")
    ax.set_title("fit on all loops, first harmonic; φ_A, φ_B where a = ½ max a", fontsize=7)
    right.set_xlabel("ℓ = sin φ (length / ΔL)")
    right.set_ylabel("f = (F − F_B)/(F_A0 − F_B0)")
    right.set_title(figs.SIGN_NOTE, fontsize=6, loc="left")
    if len(placed) <= 12:
        right.legend(fontsize=5, ncol=2)
    return fig
