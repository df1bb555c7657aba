"""Figures of the switched-system workflows: the spliced periodic orbit and the work map.

The orbit figure takes an ``OrbitStudy`` (``workflows.switched``): the system, the return
map's result, the orbit as a loop and a trace, the jumps, the basis orbits and the
transient from the initial state.
"""

from __future__ import annotations

import math

import numpy as np

from ..switched.poincare import OrbitStudy
from . import axes as figs

_COLORS = {"A": "#1f77b4", "B": "#ff7f0e"}


def orbit_figure(study: OrbitStudy, title: str):
    """2×2: phase space (L, dL/dt, F); loops; state vs phase with iterates; convergence."""
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(10.5, 8.6), constrained_layout=True)
    ax3 = fig.add_subplot(2, 2, 1, projection="3d")
    _draw_phase_space(ax3, study)
    _draw_loops(fig.add_subplot(2, 2, 2), study)
    _draw_state(fig.add_subplot(2, 2, 3), study)
    _draw_convergence(fig.add_subplot(2, 2, 4), study)
    r = study.result
    fig.suptitle(f"{title}: spliced periodic orbit, W = {r.work:.4g} per cycle (model "
                 "force·length); "
                 f"max|μ| = {r.max_abs_multiplier:.3g}, slowest τ = "
                 f"{r.slowest_time_constant:.3g} (model time)", fontsize=10)
    figs.footnote(fig)
    return fig


def _draw_phase_space(ax, study: OrbitStudy) -> None:
    lp = study.loop
    for name, basis in study.bases.items():
        ax.plot(*_closed(basis.length, basis.extra["velocity"], basis.force), ls="--", lw=1.0,
                color=_COLORS.get(name, "0.5"), label=f"basis orbit {name}")
    ax.plot(*_closed(lp.length, lp.extra["velocity"], lp.force), color="k", lw=1.6,
            label="spliced orbit")
    length = study.system.length
    amp = getattr(length, "amplitude", 0.0)
    center, vmax = float(getattr(length, "offset", 0.0)), amp * study.system.omega
    forces = [lp.force] + [b.force for b in study.bases.values()]
    zlo, zhi = min(f.min() for f in forces), max(f.max() for f in forces)
    r = np.array([0.0, 1.2])
    for name, phi in study.switch_phases.items():
        xs = center + amp * r * np.sin(phi)
        ys = vmax * r * np.cos(phi)
        X, Z = np.meshgrid(xs, [zlo, zhi])
        Y, _ = np.meshgrid(ys, [zlo, zhi])
        ax.plot_surface(X, Y, Z, alpha=0.15, color="0.4")
        ax.text(xs[1], ys[1], zhi, f"plane {name}: φ = {math.degrees(phi):.1f}°",
                fontsize=figs.TITLE, bbox={"fc": "white", "ec": "none", "alpha": 0.7})
    for ev, f0, f1 in study.jumps:
        L, v = float(length(ev.t)), float(length.velocity(ev.t))
        ax.plot([L, L], [v, v], [f0, f1], color="#d62728", lw=2.0)
        ax.scatter([L], [v], [f1], color="#d62728", s=12)
    ax.set_xlabel("L (model length)", fontsize=figs.SMALL)
    ax.set_ylabel("dL/dt (model length/time)", fontsize=figs.SMALL)
    ax.set_zlabel("F (model force)", fontsize=figs.SMALL)
    ax.tick_params(labelsize=figs.SMALL)
    ax.set_title("phase space: switching planes (grey), jumps (red)", fontsize=figs.TITLE)
    ax.legend(fontsize=figs.SMALL, loc="upper left")


def _closed(*arrays):
    return [np.append(a, a[0]) for a in arrays]


def _draw_loops(ax, study: OrbitStudy) -> None:
    for name, basis in study.bases.items():
        figs.plot_loop(ax, basis.length, basis.force, ls="--", lw=1.0,
                       color=_COLORS.get(name, "0.5"), label=f"basis {name}: W = "
                       f"{basis.net_work:.3g}")
    lp = study.loop
    figs.plot_loop(ax, lp.length, lp.force, shade=True, color="k", lw=1.5,
                   label=f"spliced: W = {study.result.work:.3g}")
    names = []
    for ev, f0, f1 in study.jumps:
        L = float(study.system.length(ev.t))
        ax.plot([L, L], [f0, f1], color="#d62728", lw=2.0,
                label="jumps at the switching planes" if not names else None)
        names.append(f"{ev.name} at L = {L:.3g}")
    figs.label_loop_axes(ax, note=False)
    title = "work loops (green: W > 0, red: W < 0)"
    if names:  # named in the title: a label beside a jump sat on the loops
        title += "\njumps (red): " + ", ".join(names)
    ax.set_title(title, fontsize=figs.TITLE)
    figs.headroom_legend(ax)


def _draw_state(ax, study: OrbitStudy) -> None:
    phase, x = study.transient
    r = study.result
    deg = np.degrees(phase - phase[0]) + math.degrees(r.section_phase)
    ax.plot(deg, x, color="0.6", lw=0.8, label="from the initial state")
    cycles = int(np.ceil((deg[-1] - deg[0]) / 360.0)) + 1
    base = math.degrees(r.section_phase) // 360 * 360
    it = r.iterates[:, 0]
    at_section = math.degrees(r.section_phase) + 360 * np.arange(it.size)
    lo, hi = min(deg[0], at_section.min()), max(deg[-1], at_section.max())
    labelled: set[str] = set()
    for k in range(cycles):
        ph = np.degrees(study.loop.phase) + base + 360 * k
        inside = (ph >= lo) & (ph <= hi)  # the orbit drawn over the window only
        ax.plot(ph[inside], study.loop.extra["state_1"][inside], color="k", lw=1.0,
                label="periodic orbit" if k == 0 else None)
        for (name, phi), style in zip(study.switch_phases.items(), (":", "-."),
                                      strict=False):
            at = math.degrees(phi) + base + 360 * k
            if lo <= at <= hi:  # told apart by style in the legend: labels here overlapped
                ax.axvline(at, color="0.4", ls=style, lw=0.8,
                           label=None if name in labelled else
                           f"plane {name} (φ = {math.degrees(phi):.1f}°)")
                labelled.add(name)
    ax.scatter(at_section, it, color="#d62728", s=14, zorder=3, label="return-map iterates")
    ax.set_xlim(lo - 0.02 * (hi - lo), hi + 0.02 * (hi - lo))
    ax.set_xlabel("phase ωt (degrees)")
    ax.set_ylabel("internal state x₁ (model units)")
    ax.set_title("state on the section: iterates converge to the fixed point",
                 fontsize=figs.TITLE)
    figs.headroom_legend(ax, ncol=2)


def _draw_convergence(ax, study: OrbitStudy) -> None:
    r = study.result
    k = np.arange(r.distances.size)
    scale = max(1.0, float(np.linalg.norm(r.fixed_point)))
    floor = 1e-17 * scale
    ax.semilogy(k, np.maximum(r.distances, floor), "o-", color="#d62728", ms=3,
                label="|x_k − x*|")
    mu = r.max_abs_multiplier
    if 0 < mu < 1 and r.distances[0] > 0:
        ax.semilogy(k, np.maximum(r.distances[0] * mu**k, floor), "--", color="0.4",
                    label=f"max|μ|^k, μ = {mu:.3g}")
    ax.axhline(r.tolerance * scale, color="0.6", ls=":", label="tolerance")
    ax.set_xlabel("cycle k (return-map iteration)")
    ax.set_ylabel("distance to the fixed point (model units)")
    conv = r.cycles_to_converge
    ax.set_title(f"converged after {conv if conv is not None else '>max'} cycles",
                 fontsize=figs.TITLE)
    ax.legend(fontsize=figs.SMALL, loc="lower left")


def work_map_figure(phases, grid_sim, grid_pred, omegas, sweep_sim, sweep_pred, scenario,
                     stim):
    from matplotlib.colors import TwoSlopeNorm

    fig, grid = figs.subplots(2, 2, size=4.0)
    axes = grid.ravel()
    lim = float(np.nanmax(np.abs(np.concatenate([grid_sim.ravel(), grid_pred.ravel()]))))
    norm = TwoSlopeNorm(vcenter=0.0, vmin=-lim, vmax=lim)  # lim > 0 unless all work is 0
    deg = np.degrees(phases)
    diff = grid_sim - grid_pred
    dlim = float(np.nanmax(np.abs(diff))) or 1e-16
    label = "net work W (model force·length)"
    panels = ((grid_sim, "simulated periodic orbit", norm, figs.WORK_CMAP, label),
              (grid_pred, "instantaneous splice (eq. 9)", norm, figs.WORK_CMAP, label),
              (diff, "simulated − splice", TwoSlopeNorm(0.0, -dlim, dlim), "PuOr",
               "W_simulated − W_splice (model force·length)"))
    for ax, (data, title, nrm, cmap, label) in zip(axes[:3], panels, strict=True):
        im = ax.pcolormesh(deg, deg, data.T, norm=nrm, cmap=cmap, shading="nearest")
        ax.plot(math.degrees(stim.phi_on), math.degrees(stim.phi_off), "o", ms=9, mfc="none",
                mec="k", mew=1.5)  # a ring: the cell under it stays visible
        ax.set_xlabel("φ_A, switch on (degrees)")
        ax.set_ylabel("φ_B, switch off (degrees)")
        ax.set_title(title + "\n(ring: the scenario's φ_A, φ_B)", fontsize=figs.TITLE)
        fig.colorbar(im, ax=ax, shrink=0.8, label=label)
    ax = axes[3]
    if omegas.size:
        ax.semilogx(omegas, sweep_sim, "k-", label="simulated")
        ax.semilogx(omegas, sweep_pred, "--", color="#1f77b4", label="splice (eq. 9)")
        ax.axhline(0.0, color="0.6", lw=0.6)
        figs.headroom_legend(ax)
    ax.set_xlabel("ω (rad per model time)")
    ax.set_ylabel("net work W (model force·length)")
    ax.set_title(f"against frequency at φ_A = {math.degrees(stim.phi_on):.1f}°, "
                 f"φ_B = {math.degrees(stim.phi_off):.1f}°", fontsize=figs.TITLE)
    fig.suptitle(f"{scenario.name}: net work per cycle (green: W > 0, the muscle does work)",
                 fontsize=10)
    figs.footnote(fig)
    return fig
