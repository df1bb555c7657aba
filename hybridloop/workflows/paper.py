"""Workflows of the paper's Figs 2–3: idealized elements, sheared-ellipse splice, shape space.

Every figure is computed from the same functions the library exports (``splice``,
``shape_coordinates``, ...) and each workflow records in ``summary.json`` the numbers that
check it: closed-form net work against the numerically integrated loop.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.work import net_work, pearson_r
from ..figures import axes as figs
from ..loops.shape import (
    Protocol,
    from_coordinates,
    shape_coordinates,
    shape_from_moduli,
    splice_net_work,
)
from ..loops.splice import splice
from ..models.materials import ElementState, TunableMaterial, maxwell_moduli, nyquist_frequencies
from ..scenario.load import Scenario
from .runner import RunContext

FINE = 8192  # phase samples for numeric work checks (error O(1/FINE) at the jumps)


def _phases(scenario: Scenario) -> tuple[float, float]:
    stim = scenario["stimulus"]
    if stim["type"] != "pulse-train":
        from ..core.errors import ScenarioError

        raise ScenarioError("this analysis needs a pulse-train stimulus (its on/off phases are "
                            "the junctions φ_A, φ_B)", key="stimulus.type",
                            file=str(scenario.source) if scenario.source else None)
    return math.radians(stim["on"]), math.radians(stim["off"])


def _simulated_cycle(ctx: RunContext, name: str, model: TunableMaterial, scenario: Scenario):
    """Run the material in the time domain for two cycles; record and return the last one."""
    length, stimulus = scenario.length_protocol(), scenario.stimulus_protocol()
    n = scenario["run"]["samples_per_cycle"]
    trace = model.simulate(length, stimulus, t_stop=2 * length.period, dt=length.period / n)
    loop = trace.loop(length.omega, 1, n)
    ctx.write_trace(name, trace, net_work=loop.net_work)
    return loop


def splice_figure(scenario: Scenario, ctx: RunContext) -> None:
    """Fig 2b–c: state A as line + ellipse + ideal force, and the splice of A and B."""
    model, length = scenario.model(), scenario.length_protocol()
    phi_a, phi_b = _phases(scenario)
    basis_a, basis_b = model.bases(length)
    n = scenario["run"]["samples_per_cycle"]
    spliced = splice(basis_a, basis_b, phi_a, phi_b, n=n, offset=length.offset)
    simulated = _simulated_cycle(ctx, "switched_material", model, scenario)
    fine = splice(basis_a, basis_b, phi_a, phi_b, n=FINE)
    ctx.compare("time-domain switching vs instantaneous splice",
                pearson_r(simulated.force, spliced.force), simulated.net_work, spliced.net_work)
    _record_closed_form(ctx, basis_a, basis_b, phi_a, phi_b, net_work(fine.length, fine.force))
    decompose = scenario["analysis"]["decompose"]
    fig, axes = figs.subplots(1, 2 if decompose else 1, size=3.6)
    if decompose:
        _draw_decomposition(axes[0, 0], basis_a, length.offset)
    ax = axes[0, -1]
    for basis, style, label in ((basis_a, "--", "basis A"), (basis_b, ":", "basis B")):
        lp = basis.loop(n, length.offset)
        figs.plot_loop(ax, lp.length, lp.force, ls=style, color="0.4", lw=1, label=label)
    figs.plot_loop(ax, spliced.length, spliced.force, shade=True, color="k", lw=1.4,
                   label=f"spliced, W = {spliced.net_work:.3g}")
    _mark_junctions(ax, spliced, phi_a, phi_b, basis_a, basis_b, length.offset)
    figs.label_loop_axes(ax, note=False)
    ax.set_title("c: splice of A and B", fontsize=9)
    ax.legend(fontsize=7)
    figs.footnote(fig)
    ctx.save_figure("splice", fig)


def _record_closed_form(ctx: RunContext, basis_a, basis_b, phi_a, phi_b, numeric: float) -> None:
    record = {"W_n_closed_form": splice_net_work(basis_a.moduli(), basis_b.moduli(), phi_a,
                                                 phi_b), "W_n_numeric": numeric}
    try:
        c = shape_from_moduli(basis_a.f0, basis_b.f0, basis_a.storage, basis_b.storage,
                              basis_a.loss, basis_b.loss, basis_a.amplitude, phi_a,
                              phi_b).coordinates
        record.update({"x": c.x, "y": c.y, "w_net": c.w_net})
    except ValueError as exc:  # degenerate protocol: say why there are no coordinates
        record["coordinates"] = str(exc)
    ctx.metrics["shape_space"] = record


def _draw_decomposition(ax, basis, offset: float) -> None:
    phi = np.linspace(0, 2 * np.pi, 256, endpoint=False)
    L = offset + basis.amplitude * np.sin(phi)
    elastic, viscous, ideal = basis.parts(phi)
    ax.plot(L, elastic, color="tab:blue", label="elastic line ΔL E′ sin φ")
    figs.plot_loop(ax, L, viscous, color="tab:orange", label="viscous ellipse ΔL E″ cos φ")
    ax.axhline(ideal, color="tab:green", label="ideal force F0")
    figs.plot_loop(ax, L, elastic + viscous + ideal, color="k", lw=1.4, label="sum: basis A")
    figs.label_loop_axes(ax, note=False)
    ax.set_title("b: sheared ellipse = line + ellipse + force", fontsize=9)
    ax.legend(fontsize=6)


def _mark_junctions(ax, loop, phi_a, phi_b, basis_a, basis_b, offset) -> None:
    for phi, src, dst, name in ((phi_a, basis_b, basis_a, "φ_A"), (phi_b, basis_a, basis_b,
                                                                    "φ_B")):
        L = offset + basis_a.amplitude * np.sin(phi)
        f0, f1 = float(src.force(phi)), float(dst.force(phi))
        ax.annotate("", xy=(L, f1), xytext=(L, f0),
                    arrowprops={"arrowstyle": "->", "color": "tab:purple", "lw": 1.2})
        ax.plot([L], [f1], "o", color="gold", ms=5, mec="k", zorder=5)
        ax.text(L, f1, f" {name}", fontsize=7, color="tab:purple")


_ELEMENT_PANELS = (
    ("spring: stiffness and neutral length", ("stiffness", "neutral_length")),
    ("damper: viscosity", ("viscosity",)),
    ("ideal force generator", ("force",)),
    ("all three in parallel", ("stiffness", "neutral_length", "viscosity", "force")),
)


def elements_gallery(scenario: Scenario, ctx: RunContext) -> None:
    """Fig 2a: each idealized tunable element switched alone, then all together."""
    m, length = scenario["model"], scenario.length_protocol()
    phi_a, phi_b = _phases(scenario)
    n = scenario["run"]["samples_per_cycle"]
    fig, axes = figs.subplots(1, len(_ELEMENT_PANELS), size=3.0)
    for k, (title, keys) in enumerate(_ELEMENT_PANELS):
        a = ElementState(**{key: m["A"][key] for key in keys})
        b = ElementState(**{key: m["B"][key] for key in keys})
        material = TunableMaterial(a, b)
        basis_a, basis_b = material.bases(length)
        spliced = splice(basis_a, basis_b, phi_a, phi_b, n=n, offset=length.offset)
        simulated = _simulated_cycle(ctx, f"panel{k}", material, scenario)
        fine = splice(basis_a, basis_b, phi_a, phi_b, n=FINE)
        closed = splice_net_work(basis_a.moduli(), basis_b.moduli(), phi_a, phi_b)
        ctx.compare(title, _safe_r(simulated.force, spliced.force), simulated.net_work,
                    spliced.net_work, W_n_closed_form=closed,
                    W_numeric_fine=net_work(fine.length, fine.force))
        ax = axes[0, k]
        for basis, style in ((basis_a, "--"), (basis_b, ":")):
            lp = basis.loop(n, length.offset)
            figs.plot_loop(ax, lp.length, lp.force, ls=style, color="0.5", lw=0.9, arrow=False)
        figs.plot_loop(ax, spliced.length, spliced.force, shade=True, color="k", lw=1.3)
        _mark_junctions(ax, spliced, phi_a, phi_b, basis_a, basis_b, length.offset)
        ax.set_title(f"{title}\nW = {fine.net_work:.3g}", fontsize=8)
        figs.label_loop_axes(ax, note=False)
    fig.suptitle("Fig 2a: idealized tunable elements switched between A (dashed) and B (dotted)",
                 fontsize=9)
    figs.footnote(fig)
    ctx.save_figure("elements", fig)


def _safe_r(a, b) -> float | None:
    return None if np.ptp(a) == 0 or np.ptp(b) == 0 else pearson_r(a, b)


def shape_grid(scenario: Scenario, ctx: RunContext) -> None:
    """Fig 3b: normalised spliced loops on a grid of (w′/w0, w″/w0), with w_n contours."""
    an = scenario["analysis"]
    phi_a, phi_b = _phases(scenario)
    xs = np.linspace(an["x_min"], an["x_max"], an["n"])
    ys = np.linspace(an["y_min"], an["y_max"], an["n"])
    fig, axes = figs.subplots(1, 1, size=6.5)
    ax = axes[0, 0]
    gx, gy = np.meshgrid(np.linspace(xs[0], xs[-1], 200), np.linspace(ys[0], ys[-1], 200))
    w0 = shape_coordinates(0.0, 0.0, phi_a, phi_b).w0
    cs = ax.contour(gx, gy, w0 * (1 + gx + gy), levels=11, colors="0.6", linewidths=0.7)
    ax.clabel(cs, fontsize=6, fmt="w_n=%.2g")
    cell = 0.42 * min(np.diff(xs)[0], np.diff(ys)[0])
    errors = []
    for x in xs:
        for y in ys:
            point = from_coordinates(x, y, phi_a, phi_b)
            lp = point.loop(FINE)
            errors.append(abs(net_work(lp.length, lp.force) - point.w_net))
            _draw_glyph(ax, point.loop(256), x, y, cell)
    ctx.metrics["max_abs_w_net_error"] = float(max(errors))
    ctx.metrics["w0"] = w0
    ax.set_xlabel("w′/w0: work by switching the storage modulus (per ideal work)")
    ax.set_ylabel("w″/w0: work by switching the loss modulus (per ideal work)")
    ax.set_title(f"Fig 3b: φ_A = {math.degrees(phi_a):.0f}°, φ_B = {math.degrees(phi_b):.0f}°; "
                 "loops scaled to equal width and height", fontsize=9)
    figs.footnote(fig)
    ctx.save_figure("shape_grid", fig)


def _draw_glyph(ax, loop, x: float, y: float, half: float) -> None:
    L, f = loop.length, loop.force
    sx = half / (0.5 * np.ptp(L) or 1.0)
    sy = half / (0.5 * np.ptp(f) or 1.0)
    gl = x + sx * (L - 0.5 * (L.max() + L.min()))
    gf = y + sy * (f - 0.5 * (f.max() + f.min()))
    figs.shade_work(ax, gl, gf, resolution=50, alpha=0.45)
    figs.plot_loop(ax, gl, gf, color="k", lw=0.7, arrow=False)


def maxwell_traversal(scenario: Scenario, ctx: RunContext) -> None:
    """Fig 3c: a tunable Maxwell body ∥ ideal force generator across frequency."""
    an, length = scenario["analysis"], scenario.length_protocol()
    phi_a, phi_b = _phases(scenario)
    omegas = nyquist_frequencies(an["frequencies"], an["stiffness"], an["viscosity"])
    e_s, e_l = maxwell_moduli(omegas, an["stiffness"], an["viscosity"])
    w0 = Protocol.of(phi_a, phi_b).w0  # validation ensured w0 != 0
    force_scale = an["ideal_work"] / (length.amplitude * w0)
    points = [shape_coordinates(length.amplitude * s / force_scale,
                                length.amplitude * lo / force_scale, phi_a, phi_b)
              for s, lo in zip(e_s, e_l, strict=True)]
    ctx.metrics["frequencies"] = [
        {"omega": float(w), "E_storage": float(s), "E_loss": float(lo), "x": p.x, "y": p.y,
         "w_net": p.w_net, "W_n": p.w_net * length.amplitude * force_scale}
        for w, s, lo, p in zip(omegas, e_s, e_l, points, strict=True)]
    ctx.metrics["force_scale"] = force_scale
    fig = _traversal_figure(omegas, e_s, e_l, points, an["stiffness"])
    ctx.save_figure("maxwell_traversal", fig)


def _traversal_figure(omegas, e_s, e_l, points, stiffness):
    import matplotlib.pyplot as plt

    n = len(points)
    fig = plt.figure(figsize=(2.0 * n, 7.0), constrained_layout=True)
    grid = fig.add_gridspec(2, n)
    ax = fig.add_subplot(grid[0, : n // 2])
    theta = np.linspace(0, np.pi, 200)
    ax.plot(stiffness * (0.5 + 0.5 * np.cos(theta)), stiffness * 0.5 * np.sin(theta), color="0.7")
    ax.scatter(e_s, e_l, c=range(n), cmap="viridis", zorder=3)
    for w, s, lo in zip(omegas, e_s, e_l, strict=True):
        ax.annotate(f"ω={w:.2g}", (s, lo), fontsize=7, xytext=(3, 3), textcoords="offset points")
    ax.set_xlabel("storage modulus E′ (stiffness units)")
    ax.set_ylabel("loss modulus E″ (stiffness units)")
    ax.set_title("Nyquist plot of the Maxwell body", fontsize=9)
    ax.set_aspect("equal")
    ax = fig.add_subplot(grid[0, n // 2:])
    xs, ys = [p.x for p in points], [p.y for p in points]
    gx, gy = np.meshgrid(np.linspace(min(xs) - 0.2, max(xs) + 0.2, 100),
                         np.linspace(min(ys) - 0.2, max(ys) + 0.2, 100))
    cs = ax.contour(gx, gy, points[0].w0 * (1 + gx + gy), levels=8, colors="0.7",
                    linewidths=0.7)
    ax.clabel(cs, fontsize=6, fmt="w_n=%.2g")
    ax.plot(xs, ys, "-", color="0.5")
    ax.scatter(xs, ys, c=range(n), cmap="viridis", zorder=3)
    ax.set_xlabel("w′/w0")
    ax.set_ylabel("w″/w0")
    ax.set_title("path through the shape space as ω grows", fontsize=9)
    for k, p in enumerate(points):
        ax = fig.add_subplot(grid[1, k])
        lp = p.loop(512)
        figs.plot_loop(ax, lp.length, lp.force, shade=True, color="k", lw=1)
        ax.set_title(f"ω = {omegas[k]:.2g}\nw_n = {p.w_net:.3g}", fontsize=8)
        ax.set_xlabel("ℓ = L/ΔL")
        if k == 0:
            ax.set_ylabel("f = (F − F_B)/(F_A0 − F_B0)")
    figs.footnote(fig)
    return fig
