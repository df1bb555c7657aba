"""Workflows of the switched models: the spliced periodic orbit (Fig 1 supplement) and work maps.

``orbit``: the Poincaré return map at a section gives the spliced orbit's fixed point,
multipliers and transient; the orbit is drawn in the phase space (L, dL/dt, F) with the
basis orbits of states A and B, the switching planes P_A, P_B and the jumps, beside the
loops and the convergence of the return-map iterates. The spliced orbit is compared with
the instantaneous splice of the two basis orbits.

``work_map``: the net work of the periodic orbit over a (φ_A, φ_B) grid and over a
frequency sweep, every orbit in one Taichi batch (``periodic_orbits``), beside the
instantaneous-splice prediction from the basis loops' moduli (eq. 9, Methods A).
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..core.errors import HybridloopError
from ..core.phase import TWO_PI, phase_grid
from ..core.protocol import PulseTrain, SineLength
from ..core.work import pearson_r
from ..figures.switched import orbit_figure, work_map_figure
from ..loops.basis import SampledBasis
from ..loops.shape import splice_net_work
from ..loops.splice import splice
from ..models.base import SwitchedModel
from ..scenario.load import Scenario
from .runner import RunContext


def section_phase(scenario: Scenario, degrees: float | None = None) -> float:
    """The section in radians: ``degrees`` if given, else the analysis's choice, else φ_A."""
    if degrees is not None:
        return math.radians(degrees % 360.0)
    stim = scenario["stimulus"]
    an = scenario["analysis"] if scenario["analysis"]["type"] == "orbit" else {"section": "on"}
    if an["section"] == "phase":
        return math.radians(an["section_phase"])
    if stim["type"] != "pulse-train":
        return 0.0
    return math.radians(stim["on"] if an["section"] == "on" else stim["off"])


def orbit(scenario: Scenario, ctx: RunContext) -> None:
    """The ``orbit`` analysis: metrics of the return map, the orbit's trace, one figure."""
    an = scenario["analysis"]
    study = scenario.model().orbit_study(scenario.length_protocol(),
                        scenario.stimulus_protocol(), section_phase(scenario),
                        dt=scenario["run"]["dt"], n=scenario["run"]["samples_per_cycle"],
                        tolerance=an["tolerance"], max_cycles=an["max_cycles"],
                        transient=an["transient"])
    ctx.metrics.update(study.result.to_json())
    ctx.metrics["jumps"] = [{"plane": ev.name, "phase_deg": math.degrees(
        float(np.mod(ev.t * study.system.omega, TWO_PI))), "force_before": f0,
        "force_after": f1, "state_before": ev.x_minus.tolist(),
        "state_after": ev.x_plus.tolist()} for ev, f0, f1 in study.jumps]
    ctx.write_trace("periodic_orbit", study.trace, net_work=study.loop.net_work)
    if set(study.bases) == {"A", "B"}:
        stim = scenario.stimulus_protocol()
        amp = getattr(scenario.length_protocol(), "amplitude", 1.0) or 1.0
        basis_a, basis_b = (SampledBasis.from_loop(study.bases[k], amp) for k in "AB")
        spliced = splice(basis_a, basis_b, stim.phi_on, stim.phi_off,
                         n=study.loop.phase.size, offset=study.loop.length.mean())
        ctx.compare("periodic orbit vs instantaneous splice of the basis orbits",
                    pearson_r(study.loop.force, spliced.force), study.loop.net_work,
                    spliced.net_work)
        for name, lp in study.bases.items():
            ctx.metrics[f"basis_{name}_net_work"] = lp.net_work
    ctx.save_figure("orbit", orbit_figure(study, scenario.name))


# ------------------------------------------------------------------ work maps


def work_map(scenario: Scenario, ctx: RunContext) -> None:
    """The ``work-map`` analysis: one batch for the grid and the sweep; CSVs, metrics, a figure."""
    an, model = scenario["analysis"], scenario.model()
    length, stim = scenario.length_protocol(), scenario.stimulus_protocol()
    n = an["grid"]
    phases = phase_grid(n)
    pa, pb = (g.ravel() for g in np.meshgrid(phases, phases, indexing="ij"))
    off_diag = pa != pb
    pa, pb = pa[off_diag], pb[off_diag]
    omegas = np.geomspace(an["omega_min"], an["omega_max"], an["frequencies"])
    sweep_lengths = [SineLength(length.amplitude, w, length.offset) for w in omegas]
    works, batch_s, count = _work_map_orbits(scenario, ctx, model, pa, pb, sweep_lengths)
    K = an["harmonics"]
    ma, mb = (b.moduli(K) for b in model.level_bases(length, stim.high, stim.low))
    pred = np.array([splice_net_work(ma, mb, a, b) for a, b in zip(pa, pb, strict=True)])
    sweep_pred = []
    for sl in sweep_lengths:
        ma_w, mb_w = (b.moduli(K) for b in model.level_bases(sl, stim.high, stim.low))
        sweep_pred.append(splice_net_work(ma_w, mb_w, stim.phi_on, stim.phi_off))
    grid_sim = np.full((n, n), np.nan)
    grid_pred = np.full((n, n), np.nan)
    idx = np.flatnonzero(off_diag)
    grid_sim.ravel()[idx], grid_pred.ravel()[idx] = works[:pa.size], pred
    sweep_sim = works[pa.size:]
    _write_csvs(ctx, pa, pb, works[:pa.size], pred, omegas, sweep_sim, np.array(sweep_pred))
    diff = works[:pa.size] - pred
    best = int(np.argmax(works[:pa.size]))
    ctx.metrics.update({
        "grid": n, "orbits": count, "steps_per_cycle": an["steps_per_cycle"],
        "batch_seconds": round(batch_s, 3),
        "net_work_max": float(works[best]), "phi_a_deg_at_max": math.degrees(pa[best]),
        "phi_b_deg_at_max": math.degrees(pb[best]), "net_work_min": float(works[:pa.size].min()),
        "max_abs_difference_vs_splice": float(np.abs(diff).max()),
        "rms_difference_vs_splice": float(np.sqrt(np.mean(diff**2))),
        "frequency_sweep": {"omega": omegas.tolist(), "net_work": sweep_sim.tolist(),
                            "net_work_splice": sweep_pred},
    })
    fig = work_map_figure(phases, grid_sim, grid_pred, omegas, sweep_sim, sweep_pred,
                          scenario, stim)
    ctx.save_figure("work_map", fig)


def _work_map_orbits(scenario: Scenario, ctx: RunContext, model: SwitchedModel, pa, pb,
                     sweep_lengths) -> tuple[np.ndarray, float, int]:
    """Net work of every grid and sweep orbit in one Taichi batch: (works, seconds, count)."""
    length, stim = scenario.length_protocol(), scenario.stimulus_protocol()
    systems = [model.system(length, PulseTrain(stim.high, stim.low, a, b, length.omega))
               for a, b in zip(pa, pb, strict=True)]
    systems += [model.system(sl, PulseTrain(stim.high, stim.low, stim.phi_on, stim.phi_off,
                                            sl.omega)) for sl in sweep_lengths]
    ctx.progress.note(f"work map: {len(systems)} periodic orbits in one Taichi batch")
    started = time.perf_counter()
    try:
        _, works = model.periodic_orbits(systems, 0.0, steps_per_cycle=scenario["analysis"][
            "steps_per_cycle"], arch=scenario.taichi_arch, threads=ctx.threads)
    except np.linalg.LinAlgError as exc:  # a singular return map (multiplier exactly 1)
        raise HybridloopError(f"work map: a periodic orbit could not be solved ({exc})") from None
    return works, time.perf_counter() - started, len(systems)



def _write_csvs(ctx, pa, pb, sim, pred, omegas, sweep_sim, sweep_pred) -> None:
    def rows(*columns):
        return ([f"{v:.10g}" for v in row] for row in np.column_stack(columns))

    ctx.write_table("work_map.csv", ["phi_a_deg", "phi_b_deg", "net_work", "net_work_splice"],
                    rows(np.degrees(pa), np.degrees(pb), sim, pred), line_end="\n")
    ctx.write_table("frequency_sweep.csv", ["omega", "net_work", "net_work_splice"],
                    rows(omegas, sweep_sim, sweep_pred), line_end="\n")
    ctx.metrics["files"] = ["work_map.csv", "frequency_sweep.csv"]


