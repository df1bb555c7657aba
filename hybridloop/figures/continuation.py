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
        ax.plot(s.point.p, getattr(s.point, attr), marker, color=color, ms=7, zorder=4,
                label=f"{s.kind} at {s.point.p:.6g}")


def branch_figure(branch: Branch, second: Branch | None, title: str):
    """1×3: net work and mean power against the parameter; multipliers in the complex plane."""
    fig, axes = figs.subplots(1, 3, size=3.6)
    key = branch.parameter
    for ax, attr, label in ((axes[0, 0], "work", "net work W per cycle (force·length)"),
                            (axes[0, 1], "mean_power", "mean power W·ω/2π (force·length/time)")):
        _styled(ax, branch, [getattr(pt, attr) for pt in branch.points], "period 1", "k")
        if second is not None and second.points:
            _styled(ax, second, [getattr(pt, attr) for pt in second.points], "period 2",
                    "#1f77b4")
            _specials(ax, second, attr)
        _specials(ax, branch, attr)
        ax.axhline(0.0, color="0.7", lw=0.6)
        ax.set_xlabel(key)
        ax.set_ylabel(label)
        ax.legend(fontsize=6)
    ax = axes[0, 2]
    theta = np.linspace(0, 2 * np.pi, 361)
    ax.plot(np.cos(theta), np.sin(theta), color="0.6", lw=0.8, label="unit circle")
    p = np.array([pt.p for pt in branch.points])
    for i in range(max(pt.multipliers.size for pt in branch.points)):
        mu = np.array([pt.multipliers[i] for pt in branch.points])
        sc = ax.scatter(mu.real, mu.imag, c=p, s=9, cmap="viridis")
    for s in branch.special:
        marker, color = _MARK[s.kind]
        ax.plot(s.point.multipliers.real, s.point.multipliers.imag, marker, color=color,
                mfc="none", ms=8)
    fig.colorbar(sc, ax=ax, shrink=0.8, label=key)
    ax.set_aspect("equal")
    ax.set_xlabel("Re μ")
    ax.set_ylabel("Im μ")
    ax.set_title("Floquet multipliers along the branch", fontsize=9)
    fig.suptitle(f"{title}: {branch.stop_reason}", fontsize=9)
    return fig


def loops_figure(loops, key: str, title: str):
    """The work loops at a few branch points, shaded by the sign of the enclosed work."""
    fig, axes = figs.subplots(1, max(1, len(loops)), size=3.0)
    for ax, (pt, L, F) in zip(axes[0], loops, strict=False):
        figs.plot_loop(ax, L, F, shade=True, color="k", lw=1.2)
        figs.label_loop_axes(ax, note=False)
        state = "stable" if pt.stable else "unstable"
        ax.set_title(f"{key} = {pt.p:.4g}: W = {pt.work:.3g}\n({state}, max|μ| = "
                     f"{pt.max_abs_multiplier:.2g})", fontsize=8)
    fig.suptitle(f"{title}: work loops along the branch (green: W > 0)", fontsize=9)
    figs.footnote(fig)
    return fig
