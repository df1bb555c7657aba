"""Figures of the Fig 6 flow chart: per period, the basis loops, the activation a(φ) and the
work loop with its spliced and predicted loops; and the small-amplitude variant.

``setup`` is the flow chart's ``Setup`` (stimulus levels ``high``/``low``, junctions
``phi_a``/``phi_b`` in radians, ``n_phase``, ``amplitude``, ``dt``); each column is one
period's ``{"period", "measured", "curves", "summary"}`` as the workflow computed them.
"""

from __future__ import annotations

import numpy as np

from ..core.phase import phase_grid
from ..core.work import net_work
from ..loops.fourier import fourier_moduli
from . import axes as figs


def flowchart_figure(name: str, setup, columns: list[dict], n: int, replicas: int):
    """Fig 6c: per period, basis loops; a(φ) with the pulse; work, spliced, predicted loops.

    The curves' styles are one legend below the panels; each panel's numbers (r, and the
    work ratio W_pred/W_loop of a prediction to the work loop) are in its title.
    """
    if len(columns) == 1:  # one period: a 2 × 2 grid, not a tall strip
        fig, axes = figs.subplots(2, 2, size=4.0)
        cells = [(axes[0, 0], axes[0, 1], axes[1, 0])]
        axes[1, 1].set_visible(False)
    else:
        fig, axes = figs.subplots(3, len(columns), size=3.6)
        cells = [tuple(axes[:, col]) for col in range(len(columns))]
    drawn = _SeamCloser(setup)
    for (top, middle, bottom), c in zip(cells, columns, strict=True):
        _basis_panel(top, setup, c, drawn)
        _activation_panel(middle, setup, c)
        _work_loop_panel(bottom, c, drawn)
    seam = (f"; drift across the averaged cycles (≤ {max(drawn.steps):.2g} at φ = 0) spread "
            "over each cycle" if drawn.steps else "")
    size = f"N = {n:,}" if n else "mean field (N → ∞)"
    fig.suptitle(f"{name}: flow chart, {size}, dt = {setup.dt:g}/k_a, {replicas} "
                 f"replica{'s' if replicas != 1 else ''} (bands ±2 SEM){seam}", fontsize=10)
    figs.figure_legend(fig, axes, ncol=3, note=figs.SIGN_NOTE + "; W_pred/W_loop: net work "
                       "of a prediction over that of the work loop")
    return fig


class _SeamCloser:
    """Phase-averaged curves with their seam drift spread over the cycle (display only;
    not where φ = 0 is a switching junction, whose jump is real)."""

    def __init__(self, setup):
        self.off = bool(np.isclose(np.cos(setup.phi_a), 1.0)
                        or np.isclose(np.cos(setup.phi_b), 1.0))
        self.steps: list[float] = []

    def __call__(self, force) -> np.ndarray:
        if self.off:
            return np.asarray(force)
        closed, step = figs.close_seam(force)
        self.steps.append(abs(step))
        return closed


def _basis_panel(ax, setup, c: dict, drawn) -> None:
    m = c["measured"]
    for key, color, label in (("basis_A", "tab:blue", f"A: ε = {setup.high:.3g}"),
                              ("basis_B", "tab:orange", f"B: ε = {setup.low:.3g}")):
        _band(ax, m[key].length, drawn(m[key].mean), m[key].sem, color, label)
    ax.set_title(f"T = {c['period']:g}/k_a: basis loops A, B", fontsize=figs.TITLE)
    figs.label_loop_axes(ax, figs.XB_LENGTH, figs.XB_FORCE, note=False)


def _activation_panel(ax, setup, c: dict) -> None:
    cur = c["curves"]
    phase_deg = np.degrees(phase_grid(setup.n_phase))
    _shade_window(ax, *(np.degrees([setup.phi_a, setup.phi_b]) % 360))
    ax.plot(phase_deg, cur["activation"].mean(axis=0), color="k", lw=1.2,
            label="a(φ): isometric force, range → 0..1")
    ax.plot(phase_deg, cur["activation_levels"].mean(axis=0), color="0.5", lw=0.9,
            ls="--", label="a(φ): isometric levels of B, A → 0, 1")
    ax.set_xlabel("phase φ = ωt (degrees)")
    ax.set_ylabel("activation a (normalised isometric force)")
    ax.set_title(f"T = {c['period']:g}/k_a: isometric response a(φ)", fontsize=figs.TITLE)
    ax.margins(y=0.05)


def _work_loop_panel(ax, c: dict, drawn) -> None:
    m, cur, s = c["measured"], c["curves"], c["summary"]
    L, work = m["work_loop"].length, m["work_loop"]
    figs.plot_loop(ax, L, drawn(work.mean), shade=True, color="k", lw=1.4,
                   label="work loop (shaded by the sign of its work)")
    figs.plot_loop(ax, L, drawn(cur["spliced"].mean(axis=0)), color="tab:green", ls="--",
                   lw=1.0, label="spliced: basis loops switched at φ_A, φ_B")
    figs.plot_loop(ax, L, drawn(cur["predicted"].mean(axis=0)), color="tab:red", lw=1.0,
                   label="predicted: bases mixed by a(φ)")
    pl, pr = s["predicted_levels"], s["predicted"]
    figs.plot_loop(ax, L, drawn(cur["predicted_levels"].mean(axis=0)), color="tab:purple",
                   lw=0.8, ls=":", arrow=False, label="predicted, a(φ) by isometric levels")
    figs.label_loop_axes(ax, figs.XB_LENGTH, figs.XB_FORCE, note=False)
    ax.set_title(f"T = {c['period']:g}/k_a: W_loop = {net_work(L, work.mean):.3g} "
                 f"{figs.XB_WORK}\nr: spliced {s['spliced']['r']:.3f}, predicted "
                 f"{pr['r']:.3f}, levels {pl['r']:.3f}\nW_pred/W_loop: predicted "
                 f"{pr['work_ratio']:.2f}, levels {pl['work_ratio']:.2f}", fontsize=figs.SMALL)


def small_amplitude_figure(setup, spec: dict, columns: list[dict]):
    """Fig 6 supplement: small-amplitude basis loops scaled up, and their prediction."""
    fig, axes = figs.subplots(2, len(columns), size=3.6)
    phase = phase_grid(setup.n_phase)
    for col, c in enumerate(columns):
        m, cur, s = c["measured"], c["curves"], c["summary"]
        L = m["work_loop"].length
        ax = axes[0, col]
        for key, color in (("A", "tab:blue"), ("B", "tab:orange")):
            big = m[f"basis_{key}"]
            ax.plot(np.append(big.length, big.length[0]), np.append(big.mean, big.mean[0]),
                    color=color, lw=1.2, label=f"{key} at ΔL = {setup.amplitude:g}")
            mod = fourier_moduli(phase, m[f"small_{key}"].mean, spec["small_amplitude"],
                                 spec["harmonics"]).scaled(setup.amplitude)
            f = mod.force(phase)
            ax.plot(np.append(L, L[0]), np.append(f, f[0]), color=color, ls=":", lw=1.2,
                    label=f"{key} from ΔL = {spec['small_amplitude']:g}, scaled")
        ax.set_title(f"T = {c['period']:g}/k_a: basis loops A, B", fontsize=figs.TITLE)
        figs.label_loop_axes(ax, figs.XB_LENGTH, figs.XB_FORCE, note=False)
        ax = axes[1, col]
        figs.plot_loop(ax, L, m["work_loop"].mean, shade=True, color="k", lw=1.4,
                       label="work loop")
        figs.plot_loop(ax, L, cur["predicted"].mean(axis=0), color="tab:red", lw=1.0,
                       label=f"predicted from the ΔL = {setup.amplitude:g} bases")
        figs.plot_loop(ax, L, cur["predicted_small"].mean(axis=0), color="tab:purple",
                       ls="--", lw=1.0,
                       label=f"predicted from the ΔL = {spec['small_amplitude']:g} bases")
        figs.label_loop_axes(ax, figs.XB_LENGTH, figs.XB_FORCE, note=False)
        ax.set_title(f"T = {c['period']:g}/k_a: r of the predictions\nlarge ΔL "
                     f"{s['predicted']['r']:.3f}, small ΔL {s['predicted_small']['r']:.3f}",
                     fontsize=figs.TITLE)
    fig.suptitle("flow chart, small-amplitude variant: basis loops measured at a small "
                 "amplitude and scaled up", fontsize=10)
    figs.figure_legend(fig, axes, ncol=3)
    return fig


def _band(ax, length, force, sem, color, label) -> None:
    figs.plot_loop(ax, length, force, color=color, lw=1.2, label=label)
    for sign in (-2, 2):
        ax.plot(np.append(length, length[0]), np.append(force + sign * sem, force[0]
                + sign * sem[0]), color=color, lw=0.4, alpha=0.6)


def _shade_window(ax, on: float, off: float) -> None:
    if on < off:
        ax.axvspan(on, off, color="0.9", label="ε = high (pulse)")
    else:
        ax.axvspan(on, 360, color="0.9", label="ε = high (pulse)")
        ax.axvspan(0, off, color="0.9")
    ax.set_xlim(0, 360)
