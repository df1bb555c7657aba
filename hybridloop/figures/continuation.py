"""Figures of a continuation: work and power against the parameter, multipliers, work loops."""

from __future__ import annotations

import numpy as np

from ..switched.branch import Branch
from . import axes as figs

_MARK = {"fold": ("s", "#d62728"), "branch-point": ("D", "#9467bd"),
         "period-doubling": ("^", "#2ca02c"), "neimark-sacker": ("o", "#ff7f0e")}


def _styled(ax, branch: Branch, values, label: str, color: str) -> None:
    """Stable stretches solid, unstable dashed; special points marked."""
    p = np.array([pt.p for pt in branch.points])
    y = np.array(values)
    stable = np.array([pt.stable for pt in branch.points])
    for k in range(len(p) - 1):
        ok = stable[k] and stable[k + 1]
        ax.plot(p[k:k + 2], y[k:k + 2], color=color, lw=1.6 if ok else 1.0,
                ls="-" if ok else "--")
    ax.plot([], [], color=color, lw=1.6, label=f"{label}, stable")
    ax.plot([], [], color=color, lw=1.0, ls="--", label=f"{label}, unstable")


def _specials(ax, branch: Branch, attr: str) -> None:
    for s in branch.special:
        marker, color = _MARK[s.kind]
        ax.plot(s.point.p, getattr(s.point, attr), marker, color=color, ms=7, zorder=4, ls="",
                label=f"{s.kind} at {s.point.p:.6g}")


def branch_figure(branch: Branch, second: Branch | None, title: str, unit: str = ""):
    """2 × 2: net work and mean power against the parameter; log10 of the Floquet
    multipliers' moduli against it (stability at a glance: below 0 is stable, however
    small the multipliers); the multipliers in the complex plane. ``unit`` is the
    parameter's (the scenario key's)."""
    fig, axes = figs.subplots(2, 2, size=4.0)
    key = branch.parameter
    xlabel = f"{key} ({unit or 'no unit'})"
    for ax, attr, label in ((axes[0, 0], "work", "net work W per cycle (model force·length)"),
                            (axes[0, 1], "mean_power",
                             "mean power W·ω/2π (model force·length/time)")):
        _styled(ax, branch, [getattr(pt, attr) for pt in branch.points], "period 1", "k")
        if second is not None and second.points:
            _styled(ax, second, [getattr(pt, attr) for pt in second.points], "period 2",
                    "#1f77b4")
            _specials(ax, second, attr)
        _specials(ax, branch, attr)
        ax.axhline(0.0, color="0.7", lw=0.6)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(label)
        ax.set_title("net work per cycle" if attr == "work" else "mean power",
                     fontsize=figs.TITLE)
        figs.headroom_legend(ax)
    _moduli(axes[1, 0], branch, second, xlabel)
    _complex_plane(fig, axes[1, 1], branch, key, xlabel)
    fig.suptitle(f"{title}: branch of periodic orbits in {key}; {branch.stop_reason}",
                 fontsize=10)
    return fig


def _moduli(ax, branch: Branch, second: Branch | None, xlabel: str) -> None:
    """log10|μ| of every multiplier against the parameter; 0 is the stability boundary."""
    tiny = 1e-300  # a zero multiplier (a reset that forgets the state) drawn at the floor
    for br, color, name in ((branch, "k", "period 1"), (second, "#1f77b4", "period 2")):
        if br is None or not br.points:
            continue
        p = np.array([pt.p for pt in br.points])
        width = max(pt.multipliers.size for pt in br.points)
        for i in range(width):
            mu = np.array([abs(pt.multipliers[i]) if i < pt.multipliers.size else np.nan
                           for pt in br.points])
            ax.plot(p, np.log10(np.maximum(mu, tiny)), ".-", color=color, lw=0.8, ms=3,
                    label=f"{name}: log10|μ_k|" if i == 0 else None)
    ax.axhline(0.0, color="#d62728", lw=0.8, ls="--", label="|μ| = 1 (stability boundary)")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("log10 |μ| (dimensionless)")
    ax.set_title("Floquet multipliers: moduli", fontsize=figs.TITLE)
    figs.headroom_legend(ax)


def _complex_plane(fig, ax, branch: Branch, key: str, xlabel: str) -> None:
    theta = np.linspace(0, 2 * np.pi, 361)
    ax.plot(np.cos(theta), np.sin(theta), color="0.6", lw=0.8, label="unit circle")
    p = np.array([pt.p for pt in branch.points])
    sc = None
    for i in range(max(pt.multipliers.size for pt in branch.points)):
        mu = np.array([pt.multipliers[i] for pt in branch.points])
        sc = ax.scatter(mu.real, mu.imag, c=p, s=9, cmap="viridis")
    for s in branch.special:
        marker, color = _MARK[s.kind]
        ax.plot(s.point.multipliers.real, s.point.multipliers.imag, marker, color=color,
                mfc="none", ms=8)
    if sc is not None:
        fig.colorbar(sc, ax=ax, shrink=0.8, label=xlabel)
    ax.set_aspect("equal")
    ax.margins(0.05)
    ax.set_xlabel("Re μ (dimensionless)")
    ax.set_ylabel("Im μ (dimensionless)")
    ax.set_title("Floquet multipliers in the complex plane", fontsize=figs.TITLE)


def loops_figure(loops, key: str, title: str, unit: str = ""):
    """The work loops at a few branch points, shaded by the sign of the enclosed work."""
    rows, cols = figs.grid_shape(max(1, len(loops)))
    fig, axes = figs.subplots(rows, cols, size=3.6)
    figs.hide_unused(axes, len(loops))
    for ax, (pt, L, F) in zip(axes.ravel(), loops, strict=False):
        figs.plot_loop(ax, L, F, shade=True, color="k", lw=1.2)
        figs.label_loop_axes(ax, note=False)
        state = "stable" if pt.stable else "unstable"
        ax.set_title(f"{key} = {pt.p:.4g} {unit}: W = {pt.work:.3g}\n({state}, max|μ| = "
                     f"{pt.max_abs_multiplier:.2g})", fontsize=figs.TITLE)
    fig.suptitle(f"{title}: work loops along the branch (green: W > 0)", fontsize=10)
    figs.footnote(fig)
    return fig
