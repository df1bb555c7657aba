"""Workflows of the paper's Figs 2–3: idealized elements, sheared-ellipse splice, shape space.

Every figure is computed from the same functions the library exports (``splice``,
``shape_coordinates``, ...) and each workflow records in ``summary.json`` the numbers that
check it: closed-form net work against the numerically integrated loop.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.work import net_work, pearson_r
from ..figures import paper as paper_figs
from ..loops.shape import (
    SwitchingWindow,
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
    ctx.save_figure("splice", paper_figs.splice_figure(
        basis_a, basis_b, spliced, phi_a, phi_b, length.offset, n,
        decompose=scenario["analysis"]["decompose"]))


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
    panels = []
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
        panels.append({"title": title, "bases": (basis_a, basis_b), "spliced": spliced,
                       "net_work": fine.net_work})
    ctx.save_figure("elements", paper_figs.elements_figure(panels, phi_a, phi_b,
                                                           length.offset, n))


def _safe_r(a, b) -> float | None:
    return None if np.ptp(a) == 0 or np.ptp(b) == 0 else pearson_r(a, b)


def shape_grid(scenario: Scenario, ctx: RunContext) -> None:
    """Fig 3b: normalised spliced loops on a grid of (w′/w0, w″/w0), with w_n contours."""
    an = scenario["analysis"]
    phi_a, phi_b = _phases(scenario)
    xs = np.linspace(an["x_min"], an["x_max"], an["n"])
    ys = np.linspace(an["y_min"], an["y_max"], an["n"])
    w0 = shape_coordinates(0.0, 0.0, phi_a, phi_b).w0
    errors, glyphs = [], []
    for x in xs:
        for y in ys:
            point = from_coordinates(x, y, phi_a, phi_b)
            lp = point.loop(FINE)
            errors.append(abs(net_work(lp.length, lp.force) - point.w_net))
            glyphs.append((x, y, point.loop(256)))
    ctx.metrics["max_abs_w_net_error"] = float(max(errors))
    ctx.metrics["w0"] = w0
    ctx.save_figure("shape_grid", paper_figs.shape_grid_figure(xs, ys, glyphs, w0, phi_a,
                                                               phi_b))


def maxwell_traversal(scenario: Scenario, ctx: RunContext) -> None:
    """Fig 3c: a tunable Maxwell body ∥ ideal force generator across frequency."""
    an, length = scenario["analysis"], scenario.length_protocol()
    phi_a, phi_b = _phases(scenario)
    omegas = nyquist_frequencies(an["frequencies"], an["stiffness"], an["viscosity"])
    e_s, e_l = maxwell_moduli(omegas, an["stiffness"], an["viscosity"])
    w0 = SwitchingWindow.of(phi_a, phi_b).w0  # validation ensured w0 != 0
    force_scale = an["ideal_work"] / (length.amplitude * w0)
    points = [shape_coordinates(length.amplitude * s / force_scale,
                                length.amplitude * lo / force_scale, phi_a, phi_b)
              for s, lo in zip(e_s, e_l, strict=True)]
    ctx.metrics["frequencies"] = [
        {"omega": float(w), "E_storage": float(s), "E_loss": float(lo), "x": p.x, "y": p.y,
         "w_net": p.w_net, "W_n": p.w_net * length.amplitude * force_scale}
        for w, s, lo, p in zip(omegas, e_s, e_l, points, strict=True)]
    ctx.metrics["force_scale"] = force_scale
    fig = paper_figs.traversal_figure(omegas, e_s, e_l, points, an["stiffness"])
    ctx.save_figure("maxwell_traversal", fig)


