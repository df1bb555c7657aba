"""Figures of the paper's Figs 2–3: the splice with its decomposition, the gallery of tunable
elements, the shape-space grid of normalised loops, and the Maxwell body's traversal."""

from __future__ import annotations

import math

import numpy as np

from . import axes as figs


def splice_figure(basis_a, basis_b, spliced, phi_a: float, phi_b: float, offset: float,
                  n: int, *, decompose: bool):
    """Fig 2b–c: state A as line + ellipse + ideal force, and the splice of A and B."""
    fig, axes = figs.subplots(1, 2 if decompose else 1, size=3.6)
    if decompose:
        _draw_decomposition(axes[0, 0], basis_a, offset)
    ax = axes[0, -1]
    for basis, style, label in ((basis_a, "--", "basis A"), (basis_b, ":", "basis B")):
        lp = basis.loop(n, offset)
        figs.plot_loop(ax, lp.length, lp.force, ls=style, color="0.4", lw=1, label=label)
    figs.plot_loop(ax, spliced.length, spliced.force, shade=True, color="k", lw=1.4,
                   label=f"spliced, W = {spliced.net_work:.3g}")
    _mark_junctions(ax, spliced, phi_a, phi_b, basis_a, basis_b, offset)
    figs.label_loop_axes(ax, note=False)
    ax.set_title("c: splice of A and B", fontsize=figs.TITLE)
    figs.headroom_legend(ax)
    fig.suptitle("Fig 2b–c: a sheared-ellipse basis loop and the splice of two" if decompose
                 else "Fig 2c: the splice of two basis loops", fontsize=10)
    figs.footnote(fig)
    return fig


def elements_figure(panels: list[dict], phi_a: float, phi_b: float, offset: float, n: int):
    """Fig 2a: one panel per element set (``title``, ``bases``, ``spliced``, ``net_work``)."""
    rows, cols = figs.grid_shape(len(panels))
    fig, axes = figs.subplots(rows, cols, size=3.8)
    figs.hide_unused(axes, len(panels))
    for ax, panel in zip(axes.ravel(), panels, strict=False):
        basis_a, basis_b = panel["bases"]
        for basis, style, name in ((basis_a, "--", "basis A"), (basis_b, ":", "basis B")):
            lp = basis.loop(n, offset)
            figs.plot_loop(ax, lp.length, lp.force, ls=style, color="0.5", lw=0.9, arrow=False,
                           label=name)
        spliced = panel["spliced"]
        figs.plot_loop(ax, spliced.length, spliced.force, shade=True, color="k", lw=1.3,
                       label="spliced")
        _mark_junctions(ax, spliced, phi_a, phi_b, basis_a, basis_b, offset)
        ax.set_title(f"{panel['title']}\nW = {panel['net_work']:.3g} (model force·length)",
                     fontsize=figs.TITLE)
        figs.label_loop_axes(ax, note=False)
    fig.suptitle("Fig 2a: idealized tunable elements switched between A (dashed) and B (dotted)",
                 fontsize=10)
    figs.figure_legend(fig, axes, ncol=5)
    return fig


def shape_grid_figure(xs: np.ndarray, ys: np.ndarray, glyphs: list, w0: float, phi_a: float,
                      phi_b: float):
    """Fig 3b: normalised spliced loops ``glyphs`` = [(x, y, loop)] with w_n contours.

    Every glyph is drawn inside its cell and the axes are widened by half a cell so that
    the loops of the outer rows and columns are not clipped.
    """
    fig, axes = figs.subplots(1, 1, size=7.0)
    ax = axes[0, 0]
    cell = min(np.diff(xs)[0], np.diff(ys)[0])
    half = 0.42 * cell
    margin = 1.15 * half
    band = 0.75 * cell  # above and right of the glyphs: where the contour labels go
    lo_x, hi_x = xs[0] - margin, xs[-1] + half + band
    lo_y, hi_y = ys[0] - margin, ys[-1] + half + band
    gx, gy = np.meshgrid(np.linspace(lo_x, hi_x, 200), np.linspace(lo_y, hi_y, 200))
    cs = ax.contour(gx, gy, w0 * (1 + gx + gy), levels=11, colors="0.6", linewidths=0.7)
    ax.clabel(cs, fontsize=figs.SMALL, fmt="w_n=%.2g",
              manual=_label_spots(cs.levels / w0 - 1.0, xs[-1] + half + band / 2,
                                  ys[-1] + half + band / 2, (lo_x, hi_x), (lo_y, hi_y)))
    for x, y, loop in glyphs:
        _draw_glyph(ax, loop, x, y, half)
    ax.set_xlim(lo_x, hi_x)
    ax.set_ylim(lo_y, hi_y)
    ax.set_xlabel("w′/w0: work by switching the storage modulus (per ideal work w0)")
    ax.set_ylabel("w″/w0: work by switching the loss modulus (per ideal work w0)")
    ax.set_title(f"Fig 3b: normalised spliced loops over the shape space, φ_A = "
                 f"{math.degrees(phi_a):.0f}°, φ_B = {math.degrees(phi_b):.0f}°\n(loops scaled "
                 "to equal width and height; grey lines: equal w_n, dashed where w_n < 0)",
                 fontsize=figs.TITLE)
    figs.footnote(fig)
    return fig


def _draw_decomposition(ax, basis, offset: float) -> None:
    phi = np.linspace(0, 2 * np.pi, 256, endpoint=False)
    L = offset + basis.amplitude * np.sin(phi)
    elastic, viscous, ideal = basis.parts(phi)
    ax.plot(L, elastic, color="tab:blue", label="elastic line ΔL E′ sin φ")
    figs.plot_loop(ax, L, viscous, color="tab:orange", label="viscous ellipse ΔL E″ cos φ")
    ax.axhline(ideal, color="tab:green", label="ideal force F0")
    figs.plot_loop(ax, L, elastic + viscous + ideal, color="k", lw=1.4, label="sum: basis A")
    figs.label_loop_axes(ax, note=False)
    ax.set_title("b: sheared ellipse = line + ellipse + force", fontsize=figs.TITLE)
    figs.headroom_legend(ax)


def _mark_junctions(ax, loop, phi_a, phi_b, basis_a, basis_b, offset) -> None:
    for phi, src, dst, name in ((phi_a, basis_b, basis_a, "φ_A"), (phi_b, basis_a, basis_b,
                                                                    "φ_B")):
        L = offset + basis_a.amplitude * np.sin(phi)
        f0, f1 = float(src.force(phi)), float(dst.force(phi))
        ax.annotate("", xy=(L, f1), xytext=(L, f0),
                    arrowprops={"arrowstyle": "->", "color": "tab:purple", "lw": 1.2})
        # told apart by marker in the legend: a text label here sat on the loops
        ax.plot([L], [f1], "o" if name == "φ_A" else "s", color="gold", ms=6, mec="k",
                zorder=5, ls="", label=f"junction {name}: switch to {name[-1]}")


def _label_spots(offsets, x_band: float, y_band: float, xlim, ylim) -> list:
    """Where the label of each contour line x + y = c goes: on the band above the glyphs
    (or, for lines that leave through the right edge, the band right of them), so that no
    label hides behind a loop."""
    spots = []
    room_x, room_y = 0.06 * (xlim[1] - xlim[0]), 0.06 * (ylim[1] - ylim[0])
    for c in offsets:  # not in a corner, where the rotated label would meet the frame
        if xlim[0] + room_x < c - y_band < x_band - room_x:
            spots.append((c - y_band, y_band))
        elif ylim[0] + room_y < c - x_band < y_band - room_y:
            spots.append((x_band, c - x_band))
    return spots


def _draw_glyph(ax, loop, x: float, y: float, half: float) -> None:
    L, f = loop.length, loop.force
    sx = half / (0.5 * np.ptp(L) or 1.0)
    sy = half / (0.5 * np.ptp(f) or 1.0)
    gl = x + sx * (L - 0.5 * (L.max() + L.min()))
    gf = y + sy * (f - 0.5 * (f.max() + f.min()))
    figs.shade_work(ax, gl, gf, resolution=50, alpha=0.45)
    figs.plot_loop(ax, gl, gf, color="k", lw=0.7, arrow=False)


def _draw_nyquist(ax, omegas, e_s, e_l, stiffness) -> None:
    """The Maxwell body's moduli on its semicircle, each labelled outside the circle."""
    theta = np.linspace(0, np.pi, 200)
    ax.plot(stiffness * (0.5 + 0.5 * np.cos(theta)), stiffness * 0.5 * np.sin(theta), color="0.7")
    ax.scatter(e_s, e_l, c=range(len(e_s)), cmap="viridis", zorder=3)
    centre = np.array([0.5 * stiffness, 0.0])
    for w, s, lo in zip(omegas, e_s, e_l, strict=True):
        out = np.array([s, lo]) - centre  # outside the semicircle: off the curve and points
        out = 14 * out / (np.hypot(*out) or 1.0)
        ax.annotate(f"ω={w:.2g}", (s, lo), fontsize=figs.SMALL, xytext=tuple(out),
                    textcoords="offset points", ha="left" if out[0] >= 0 else "right",
                    va="bottom")
    ax.margins(0.18)
    ax.set_xlabel("storage modulus E′ (stiffness units)")
    ax.set_ylabel("loss modulus E″ (stiffness units)")
    ax.set_title("Nyquist plot of the Maxwell body", fontsize=figs.TITLE)
    ax.set_aspect("equal")


def traversal_figure(omegas, e_s, e_l, points, stiffness):
    import matplotlib.pyplot as plt

    n = len(points)
    fig = plt.figure(figsize=(max(2.0 * n, figs.MIN_SHORT), max(7.0, figs.MIN_SHORT)),
                     constrained_layout=True)
    grid = fig.add_gridspec(2, n)
    _draw_nyquist(fig.add_subplot(grid[0, : n // 2]), omegas, e_s, e_l, stiffness)
    ax = fig.add_subplot(grid[0, n // 2:])
    xs, ys = [p.x for p in points], [p.y for p in points]
    gx, gy = np.meshgrid(np.linspace(min(xs) - 0.2, max(xs) + 0.2, 100),
                         np.linspace(min(ys) - 0.2, max(ys) + 0.2, 100))
    cs = ax.contour(gx, gy, points[0].w0 * (1 + gx + gy), levels=8, colors="0.7",
                    linewidths=0.7)
    path_x = np.interp(np.linspace(0, len(xs) - 1, 50 * len(xs)), np.arange(len(xs)), xs)
    path_y = np.interp(np.linspace(0, len(ys) - 1, 50 * len(ys)), np.arange(len(ys)), ys)
    ax.clabel(cs, fontsize=figs.SMALL, fmt="w_n=%.2g",
              manual=figs.clear_spots(cs, path_x, path_y, (gx.min(), gx.max()),
                                      (gy.min(), gy.max())))
    ax.plot(xs, ys, "-", color="0.5")
    ax.scatter(xs, ys, c=range(n), cmap="viridis", zorder=3)
    ax.set_xlabel("w′/w0 (per ideal work w0)")
    ax.set_ylabel("w″/w0 (per ideal work w0)")
    ax.set_title("path through the shape space as ω grows", fontsize=figs.TITLE)
    for k, p in enumerate(points):
        ax = fig.add_subplot(grid[1, k])
        lp = p.loop(512)
        figs.plot_loop(ax, lp.length, lp.force, shade=True, color="k", lw=1)
        ax.set_title(f"ω = {omegas[k]:.2g}\nw_n = {p.w_net:.3g}", fontsize=figs.TITLE)
        ax.set_xlabel("ℓ = L/ΔL (dimensionless)")
        ax.set_ylabel("f = (F − F_B)/(F_A0 − F_B0) (dimensionless)" if k == 0 else
                      "f (dimensionless)")
    fig.suptitle("Fig 3c: a tunable Maxwell body with an ideal force generator across "
                 "frequency ω (rad per model time)", fontsize=10)
    figs.footnote(fig)
    return fig
