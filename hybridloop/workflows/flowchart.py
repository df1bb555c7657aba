"""The paper's Fig 6 flow chart on the crossbridge Monte Carlo: predict work loops from basis
loops and the isometric response, using only what an experiment could measure.

Per period T (ω = 2π/T), each replica runs, from equilibrated isometric states:
1. basis loops A and B: the sinusoid at constant ε = high and ε = low;
2. the isometric response to the pulse train, phase-averaged over steady cycles and
   normalised to 0..1: the interpolation variable a(φ);
3. the work loop: the same pulse train with the sinusoid;
4. the instantaneous splice of A and B at φ_A, φ_B, and the predicted loop
   F = a·F_A + (1 − a)·F_B (eq. 10);
5. with ``small_amplitude`` > 0, basis loops at that amplitude reduced to moduli and scaled
   to the large amplitude, used for the same predictions (Fig 6 supplement).
Steps 2 (the normalisation), 4 and 5 and the comparisons are ``loops.prediction``, which the
flow chart on recordings (``workflows.recorded_flowchart``) shares.
Every run stops once the periodic steady state is detected at the Poincaré section φ = 0
(``loops.steady``) and ``steady_cycles`` stationary cycles are in. Replicas are the model's
independent sub-ensembles (``model.groups``) times the scenario's ``run.replicas`` seeds;
each replica goes through the whole chart, so every comparison has an error bar.
The experiments are independent tasks (``workflows.flowchart_tasks``) that the run's
executor runs here one by one or, with ``hybridloop run --scheduler/--workers``, on Dask;
the results are the same.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..core.phase import phase_grid
from ..core.trace import Trace
from ..core.work import net_work
from ..figures.flowchart import flowchart_figure, small_amplitude_figure
from ..loops.prediction import SmallAmplitude, compare, predict
from ..scenario.load import Scenario
from .flowchart_tasks import (
    Measured,
    Setup,
    equilibrate_task,
    force_levels,
    measure_task,
    protocols,
    scenario_model,
)
from .runner import RunContext


def flowchart(scenario: Scenario, ctx: RunContext) -> None:
    """Workflow of ``[analysis] type = "flowchart"``."""
    setup, spec = Setup.from_scenario(scenario), scenario["analysis"]
    text, source = scenario.to_toml(), str(scenario.source) if scenario.source else None
    model = scenario_model(text, source)[1]  # the one the serial tasks use
    started = time.perf_counter()
    pending = _submit(scenario, ctx, setup, model.params.n, text, source)
    levels = dict(zip(pending["keys"], ctx.executor.gather(pending["levels"]), strict=True))
    columns, timing = [], []
    for period, handles in pending["periods"].items():
        done = ctx.executor.gather(handles)
        timing.append(round(sum(d.seconds for d in done), 1))
        if not ctx.executor.in_process:  # a worker's notes, shown once its results are in
            for d in done:
                for note in d.notes:
                    ctx.progress.note(note)
        measured = dict(zip(protocols(setup, spec, period), (d.measured for d in done),
                            strict=True))
        columns.append(_frequency(ctx, setup, spec, levels, period, measured))
    ctx.metrics.update({
        "n": model.params.n, "dt": setup.dt, "replicas": len(setup.seeds) * model.params.groups,
        "frequencies": [c["summary"] for c in columns], "seconds_per_period": timing,
        "equilibrate": model.params.equilibrate,
        "seconds_total": round(time.perf_counter() - started, 1)})
    ctx.save_figure("flowchart", flowchart_figure(scenario.name, setup, columns,
                                                  ctx.metrics["n"], ctx.metrics["replicas"]))
    if spec["small_amplitude"] > 0:
        ctx.save_figure("flowchart_small_amplitude",
                        small_amplitude_figure(setup, spec, columns))


def _submit(scenario: Scenario, ctx: RunContext, setup: Setup, n: int, text: str,
            source: str | None) -> dict:
    """Every experiment of the chart as a task (``ctx.executor``): the equilibrated states
    per replica seed and stimulus level, then each period's protocols, which start from
    them. Serially they run here and now, in this order; on a cluster all at once. Only
    the states' force levels come back (a state stays where it was made)."""
    ex = ctx.executor
    progress = ctx.progress if ex.in_process else None  # a worker has no display
    keys = [(seed, eps) for seed in setup.seeds for eps in (setup.high, setup.low)]
    states = [ex.submit(equilibrate_task, text, source, seed, eps, progress)
              for seed, eps in keys]
    by_key = dict(zip(keys, states, strict=True))
    periods = {}
    for period in scenario["analysis"]["periods"]:
        ctx.progress.note(f"period T = {period:g} (N = {n:,})")
        periods[period] = []
        for label, (_, stimulus) in protocols(setup, scenario["analysis"], period).items():
            start = {seed: by_key[(seed, float(stimulus(0.0)))] for seed in setup.seeds}
            periods[period].append(ex.submit(measure_task, text, source, period, label,
                                             start, progress))
    levels = [ex.submit(force_levels, state) for state in states]
    return {"keys": keys, "levels": levels, "periods": periods}


def _frequency(ctx: RunContext, setup: Setup, spec: dict, levels: dict, period: float,
               measured: dict[str, Measured]) -> dict:
    omega = 2 * math.pi / period
    for name, m in measured.items():
        ctx.write_trace(f"T{period:g}_{name}", m.trace, net_work=net_work(m.length, m.mean),
                        transient_cycles=m.transient, steady_reached=m.reached)
    levels = {eps: np.concatenate([levels[(seed, eps)] for seed in setup.seeds])
              for eps in (setup.high, setup.low)}
    curves = _predictions(setup, spec, period, measured, levels)
    order = curves.pop("activation_order", None)
    summary = {"period": period, "omega": omega,
               "transient_cycles": {k: m.transient for k, m in measured.items()},
               "steady_reached": {k: m.reached for k, m in measured.items()}}
    if order is not None:  # per replica: the Fourier order of the smoothed response
        summary["activation_fourier_order"] = [int(k) for k in order]
    summary.update(_compare(ctx, period, measured["work_loop"], curves))
    _write_loops(ctx, period, setup, measured, curves)
    from .flowchart_export import export_recordings  # analysis.export.recordings

    export_recordings(ctx, spec["export"], setup, period, measured, levels)
    return {"period": period, "measured": measured, "curves": curves, "summary": summary}


def _predictions(setup: Setup, spec: dict, period: float, m: dict[str, Measured],
                 levels: dict[float, np.ndarray]) -> dict[str, np.ndarray]:
    """Per-replica curves (replicas × phases) of ``loops.prediction``: each replica uses
    only its own measurements, and the level-normalised a(φ) its own force levels."""
    small = None
    if spec["small_amplitude"] > 0:
        small = SmallAmplitude(m["small_A"].force, m["small_B"].force,
                               spec["small_amplitude"], spec["harmonics"])
    return predict(m["basis_A"].force, m["basis_B"].force, m["isometric"].force,
                   setup.amplitude, (setup.phi_a, setup.phi_b),
                   where=f"T = {period:g}: the isometric protocol",
                   levels=(levels[setup.high], levels[setup.low]),
                   levels_from="the states equilibrated at stimulus.high and .low",
                   small=small, range_estimate=spec["activation_range"])


def _compare(ctx: RunContext, period: float, work: Measured, curves: dict) -> dict:
    """Each candidate against the work loop: on the replica-mean loops, with standard errors
    from the replica-by-replica values."""
    out = {}
    for kind, c in compare(work.length, work.force, curves).items():
        row = {"period": period, "candidate": kind,
               "pearson_r_of_means": c.r,
               "pearson_r_replicas": c.r_replicas, "pearson_r_sem": c.r_sem,
               "net_work_reference_sem": c.work_reference_sem,
               "net_work_predicted_sem": c.work_sem,
               "work_ratio": c.work_ratio,
               "work_ratio_replicas": c.work_ratio_replicas, "work_ratio_sem": c.work_ratio_sem,
               "rms_relative": c.rms_relative,
               "rms_relative_replicas": c.rms_relative_replicas}
        ctx.compare(f"T{period:g} {kind} vs work loop", c.r, c.work_reference, c.work,
                    **{k: v for k, v in row.items() if k != "pearson_r_of_means"})
        out[kind] = {"r": c.r, "r_sem": c.r_sem,
                     "work_ratio": c.work_ratio, "work_ratio_sem": c.work_ratio_sem,
                     "rms_relative": c.rms_relative, "net_work": c.work_replicas,
                     "net_work_sem": c.work_sem}
        out["work_loop_net_work"] = c.work_reference_replicas
        out["work_loop_net_work_sem"] = c.work_reference_sem
    return out


def _write_loops(ctx: RunContext, period: float, setup: Setup, m: dict, curves: dict) -> None:
    """The phase-averaged curves of this period as one CSV (t = phase/ω within a cycle)."""
    phase = phase_grid(setup.n_phase)
    omega = 2 * math.pi / period
    extra = {f"{k}_force": v.mean for k, v in m.items() if k != "work_loop"}
    extra.update({f"{k}_sem": v.sem for k, v in m.items()})
    extra.update({k: v.mean(axis=0) for k, v in curves.items()})
    trace = Trace(phase / omega, m["work_loop"].length, curves["activation"].mean(axis=0),
                  m["work_loop"].mean, extra=extra)
    ctx.write_trace(f"T{period:g}_loops", trace, net_work=net_work(trace.length, trace.force),
                    columns_note="stimulus column = a(φ); force = work loop")


