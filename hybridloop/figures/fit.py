"""Figures of the `fit` analysis: every target against the fitted model with its residuals,
and the parameters' correlation.
"""

from __future__ import annotations

import numpy as np

from ..fitting.calibrate import RCOND
from .axes import SMALL, figure_legend, subplots

FONT = 9  # points


def fit_figure(title: str, curves: list[tuple[str, np.ndarray, np.ndarray, np.ndarray, str]],
               units: dict[str, str]):
    """One column per protocol ``(name, t, target, model, role)``: force of the target
    (points) and of the fitted model (line) over the compared cycles, the residual below."""
    n = len(curves)
    cols = min(n, 3)
    rows = -(-n // cols)
    fig, axes = subplots(2 * rows, cols, size=3.0,
                         height_ratios=[r for _ in range(rows) for r in (2.2, 1.0)])
    for k, (name, t, target, model, role) in enumerate(curves):
        top, bottom = axes[2 * (k // cols), k % cols], axes[2 * (k // cols) + 1, k % cols]
        top.plot(t, target, ".", ms=2.5, color="0.35", label="target")
        top.plot(t, model, "-", lw=1.2, color="C0" if role == "target" else "C2",
                 label="fitted model" if role == "target" else "predicted (held out)")
        top.set_title(f"{name} ({'fitted' if role == 'target' else 'held out'})",
                      fontsize=FONT)
        top.set_ylabel(f"force ({units['force']})", fontsize=FONT)
        bottom.plot(t, model - target, "-", lw=0.8, color="C3")
        bottom.axhline(0.0, color="0.6", lw=0.6)
        bottom.set_xlabel(f"t from the compared cycles' start ({units['time']})",
                          fontsize=FONT)
        bottom.set_ylabel(f"model − target ({units['force']})", fontsize=FONT)
        top.set_xlabel(f"t ({units['time']})", fontsize=FONT)
        for ax in (top, bottom):
            ax.tick_params(labelsize=SMALL)
    for k in range(n, rows * cols):
        axes[2 * (k // cols), k % cols].set_visible(False)
        axes[2 * (k // cols) + 1, k % cols].set_visible(False)
    figure_legend(fig, axes, note=None)
    fig.suptitle(title, fontsize=FONT + 1)
    return fig


def correlation_figure(title: str, result):
    """The parameters' correlation matrix, or, where some direction is undetermined, the
    singular values of the scaled Jacobian with the near-null ones marked."""
    keys = [e.key for e in result.parameters]
    fig, axes = subplots(1, 1, size=max(3.2, 0.9 * len(keys) + 2.0))
    ax = axes[0, 0]
    if result.correlation is not None:
        c = np.nan_to_num(result.correlation)
        image = ax.imshow(c, vmin=-1.0, vmax=1.0, cmap="RdBu_r")
        for i in range(len(keys)):
            for j in range(len(keys)):
                ax.text(j, i, f"{c[i, j]:+.3f}", ha="center", va="center", fontsize=SMALL,
                        color="w" if abs(c[i, j]) > 0.6 else "k")
        ax.set_xticks(range(len(keys)), keys, rotation=30, ha="right", fontsize=SMALL)
        ax.set_yticks(range(len(keys)), keys, fontsize=SMALL)
        bar = fig.colorbar(image, ax=ax, shrink=0.8)
        bar.set_label("correlation of the estimates (dimensionless)", fontsize=FONT)
        ax.set_xlabel("parameter (scenario key)", fontsize=FONT)
        ax.set_ylabel("parameter (scenario key)", fontsize=FONT)
        bar.ax.tick_params(labelsize=SMALL)
        ax.set_title(f"{title}: parameter correlation", fontsize=FONT)
    else:
        sv = np.asarray(result.singular_values, dtype=float)
        rel = sv / sv[0] if sv.size and sv[0] > 0 else np.zeros_like(sv)
        floor = 1e-17
        ax.semilogy(np.arange(1, sv.size + 1), np.maximum(rel, floor), "o-", color="k",
                    label="σ_i / σ_max")
        ax.axhline(RCOND, color="C3", ls=":", label="near zero (undetermined)")
        ax.set_xticks(range(1, sv.size + 1))
        ax.set_xlabel("singular value (index, 1 = largest)", fontsize=FONT)
        ax.set_ylabel("relative singular value (σ_i / σ_max)", fontsize=FONT)
        ax.legend(fontsize=SMALL, loc="best")
        names = "; ".join(" ".join(f"{v:+.2f}·{k}" for k, v in d.components.items()
                                   if abs(v) > 1e-3) for d in result.undetermined)
        ax.set_title(f"{title}: undetermined {names}", fontsize=SMALL, wrap=True)
        ax.tick_params(labelsize=SMALL)
    return fig

