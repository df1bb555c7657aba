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
Every run stops once the periodic steady state is detected at the Poincaré section φ = 0
(``loops.steady``) and ``steady_cycles`` stationary cycles are in. Replicas are the model's
independent sub-ensembles (``model.groups``) times the scenario's ``run.replicas`` seeds;
each replica goes through the whole chart, so every comparison has an error bar.
"""

from __future__ import annotations

import math
import time
import zlib
from dataclasses import dataclass

import numpy as np

from ..core.phase import phase_grid
from ..core.protocol import ConstantStimulus, IsometricLength, PulseTrain, SineLength
from ..core.random import replica_seed
from ..core.trace import Trace
from ..core.work import net_work, pearson_r, relative_rms_error
from ..figures.flowchart import flowchart_figure, small_amplitude_figure
from ..loops.basis import HarmonicBasis, SampledBasis
from ..loops.fourier import fourier_moduli
from ..loops.splice import interpolated_splice, splice
from ..loops.steady import detect_steady
from ..scenario.load import Scenario
from .runner import RunContext


@dataclass(frozen=True)
class Setup:
    high: float
    low: float
    phi_a: float
    phi_b: float
    amplitude: float
    offset: float
    dt: float
    n_phase: int
    seeds: tuple[int, ...]

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> Setup:
        stim, length, run = scenario["stimulus"], scenario["length"], scenario["run"]
        seeds = tuple(replica_seed(scenario.seed, r) for r in range(run["replicas"]))
        return cls(stim["high"], stim["low"], math.radians(stim["on"]),
                   math.radians(stim["off"]), length["amplitude"], length["offset"],
                   run["dt"], run["samples_per_cycle"], seeds)


@dataclass
class Measured:
    """One protocol: per-replica phase-averaged force (replicas × phases) and its trace."""

    force: np.ndarray
    length: np.ndarray
    attached: np.ndarray
    transient: int
    reached: bool
    trace: Trace

    @property
    def mean(self) -> np.ndarray:
        return self.force.mean(axis=0)

    @property
    def sem(self) -> np.ndarray:
        r = self.force.shape[0]
        return self.force.std(axis=0, ddof=1) / math.sqrt(r) if r > 1 else 0 * self.mean


def flowchart(scenario: Scenario, ctx: RunContext) -> None:
    """Workflow of ``[analysis] type = "flowchart"``."""
    setup, spec = Setup.from_scenario(scenario), scenario["analysis"]
    model = scenario.model()
    started = time.perf_counter()
    states = {seed: _equilibrated(model, setup, seed, ctx) for seed in setup.seeds}
    columns, timing = [], []
    for period in spec["periods"]:
        ctx.progress.note(f"period T = {period:g} (N = {model.params.n:,})")
        t0 = time.perf_counter()
        columns.append(_frequency(ctx, model, setup, spec, states, period))
        timing.append(round(time.perf_counter() - t0, 1))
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


def _equilibrated(model, setup: Setup, seed: int, ctx: RunContext) -> dict:
    """Isometric states at L = offset after ``model.equilibrate`` at each stimulus level, and
    the isometric force levels per sub-ensemble (mean over the pre-run's last third)."""
    states: dict = {"levels": {}}
    for eps in (setup.high, setup.low):
        run = model.new_run(seed, setup.dt)
        trace = run.equilibrate(setup.offset, eps, model.params.equilibrate,
                                progress=ctx.progress)
        states[eps] = run.state()
        late = trace.t >= trace.t[-1] * 2 / 3
        names = sorted(k for k in trace.extra if k.startswith("force_g")) or [None]
        states["levels"][eps] = np.array([(trace.extra[g] if g else trace.force)[late].mean()
                                          for g in names])
    return states


def _measure(ctx: RunContext, model, setup: Setup, spec: dict, states, length, stimulus,
             label: str) -> Measured:
    """Run every replica until steady; phase-average its steady cycles."""
    omega, period = length.omega, length.period
    start_eps = float(stimulus(0.0))
    rows, attached, lengths, transients, reached, first = [], [], [], [], [], None
    for seed in setup.seeds:
        run = model.new_run(seed, setup.dt)
        run.load(*states[seed][start_eps])
        # each protocol is a separate experiment: its own random stream, not a shared one
        run.use_stream(purpose=2 + zlib.crc32(f"{period:.12g}:{label}".encode()))
        pieces = []
        with ctx.progress.task(f"T = {period:g}: {label}", total=spec["max_cycles"]) as adv:
            for cycle in range(1, spec["max_cycles"] + 1):
                pieces.append(run.advance(length, stimulus, cycle * period))
                adv(1)
                trace = _join(pieces)
                # force only: the attached fraction is not measurable in an experiment
                steady = detect_steady(trace, omega, ("force",), min_tail=spec["steady_cycles"])
                if steady.reached and cycle >= steady.transient + spec["steady_cycles"]:
                    break
        if steady.reached:
            ctx.progress.note(f"T = {period:g} {label}: steady after {cycle} of at most "
                              f"{spec['max_cycles']} cycles")
        else:
            ctx.progress.note(f"T = {period:g} {label}: no steady state within "
                              f"{spec['max_cycles']} cycles; the last cycles are used")
        use = range(min(steady.transient, trace.n_cycles(omega) - spec["steady_cycles"]),
                    trace.n_cycles(omega))
        loops = [trace.loop(omega, c, setup.n_phase) for c in use]
        names = sorted(k for k in trace.extra if k.startswith("force_g")) or [None]
        rows.extend(np.mean([lp.extra[g] if g else lp.force for lp in loops], axis=0)
                    for g in names)
        attached.append(np.mean([lp.extra["attached"] for lp in loops], axis=0))
        lengths.append(np.mean([lp.length for lp in loops], axis=0))
        transients.append(int(use[0]))
        reached.append(steady.reached)
        first = trace if first is None else first
    stride = max(1, round(period / setup.dt / spec["trace_samples"]))
    return Measured(np.array(rows), np.mean(lengths, axis=0), np.mean(attached, axis=0),
                    max(transients), all(reached), _decimated(first, stride))


def _join(pieces: list[Trace]) -> Trace:
    """One trace from consecutive ``advance`` results (each repeats its first sample)."""
    first, rest = pieces[0], pieces[1:]
    cols = {k: np.concatenate([first.columns()[k], *(p.columns()[k][1:] for p in rest)])
            for k in first.columns()}
    return Trace(cols.pop("t"), cols.pop("length"), cols.pop("stimulus"), cols.pop("force"),
                 extra=cols)


def _decimated(trace: Trace, stride: int) -> Trace:
    cols = {k: v[::stride] for k, v in trace.columns().items()}
    return Trace(cols.pop("t"), cols.pop("length"), cols.pop("stimulus"), cols.pop("force"),
                 extra=cols)


def _frequency(ctx: RunContext, model, setup: Setup, spec: dict, states,
               period: float) -> dict:
    omega = 2 * math.pi / period
    sine = SineLength(setup.amplitude, omega, setup.offset)
    pulse = PulseTrain(setup.high, setup.low, setup.phi_a, setup.phi_b, omega)
    runs = {
        "basis_A": (sine, ConstantStimulus(setup.high)),
        "basis_B": (sine, ConstantStimulus(setup.low)),
        "isometric": (IsometricLength(setup.offset, omega), pulse),
        "work_loop": (sine, pulse),
    }
    if spec["small_amplitude"] > 0:
        small = SineLength(spec["small_amplitude"], omega, setup.offset)
        runs["small_A"] = (small, ConstantStimulus(setup.high))
        runs["small_B"] = (small, ConstantStimulus(setup.low))
    measured = {}
    for name, (length, stimulus) in runs.items():
        measured[name] = _measure(ctx, model, setup, spec, states, length, stimulus, name)
        m = measured[name]
        ctx.write_trace(f"T{period:g}_{name}", m.trace, net_work=net_work(m.length, m.mean),
                        transient_cycles=m.transient, steady_reached=m.reached)
    levels = {eps: np.concatenate([states[seed]["levels"][eps] for seed in setup.seeds])
              for eps in (setup.high, setup.low)}
    curves = _predictions(setup, spec, measured, levels)
    summary = {"period": period, "omega": omega,
               "transient_cycles": {k: m.transient for k, m in measured.items()},
               "steady_reached": {k: m.reached for k, m in measured.items()}}
    summary.update(_compare(ctx, period, measured["work_loop"], curves))
    _write_loops(ctx, period, setup, measured, curves)
    from .flowchart_export import export_recordings  # analysis.export.recordings

    export_recordings(ctx, spec["export"], setup, period, measured, levels)
    return {"period": period, "measured": measured, "curves": curves, "summary": summary}


def _activation(isometric: np.ndarray) -> np.ndarray:
    """a(φ): the phase-averaged isometric force normalised to 0..1 (per replica row)."""
    lo = isometric.min(axis=-1, keepdims=True)
    hi = isometric.max(axis=-1, keepdims=True)
    return (isometric - lo) / (hi - lo)


def _predictions(setup: Setup, spec: dict, m: dict[str, Measured],
                 levels: dict[float, np.ndarray]) -> dict[str, np.ndarray]:
    """Per-replica curves (replicas × phases): a, spliced, predicted, and the small-amplitude
    versions; each replica uses only its own measurements.

    ``predicted`` normalises the isometric response by its own range (the paper's "between
    zero and one"); ``predicted_levels`` by the isometric force levels at constant high
    and low stimulus instead, a = (F_iso − F_B,iso) / (F_A,iso − F_B,iso), which also an
    experiment can measure and which does not force a full swing when the state cannot
    follow the pulses.
    """
    phase = phase_grid(setup.n_phase)
    a = _activation(m["isometric"].force)
    f_b, f_a = levels[setup.low][:, None], levels[setup.high][:, None]
    a_levels = (m["isometric"].force - f_b) / (f_a - f_b)
    out = {"activation": a, "activation_levels": a_levels, "spliced": [], "predicted": [],
           "predicted_levels": [], "basis_A_alone": []}
    small = spec["small_amplitude"] > 0
    if small:
        out.update({"spliced_small": [], "predicted_small": []})
    for r in range(a.shape[0]):
        ba = SampledBasis(tuple(phase), tuple(m["basis_A"].force[r]), setup.amplitude)
        bb = SampledBasis(tuple(phase), tuple(m["basis_B"].force[r]), setup.amplitude)
        out["spliced"].append(splice(ba, bb, setup.phi_a, setup.phi_b, setup.n_phase).force)
        out["predicted"].append(interpolated_splice(ba, bb, a[r]).force)
        out["predicted_levels"].append(interpolated_splice(ba, bb, a_levels[r]).force)
        out["basis_A_alone"].append(ba.force(phase))
        if small:
            sa, sb = (HarmonicBasis.from_moduli(
                fourier_moduli(phase, m[k].force[r], spec["small_amplitude"],
                               spec["harmonics"]).scaled(setup.amplitude))
                for k in ("small_A", "small_B"))
            out["spliced_small"].append(
                splice(sa, sb, setup.phi_a, setup.phi_b, setup.n_phase).force)
            out["predicted_small"].append(interpolated_splice(sa, sb, a[r]).force)
    return {k: np.asarray(v) for k, v in out.items()}


def _stats(values: list[float]) -> tuple[float, float | None]:
    v = np.asarray(values, dtype=float)
    return float(v.mean()), (float(v.std(ddof=1) / math.sqrt(v.size)) if v.size > 1 else None)


def _compare(ctx: RunContext, period: float, work: Measured, curves: dict) -> dict:
    """Each candidate against the work loop: on the replica-mean loops, with standard errors
    from the replica-by-replica values."""
    L = work.length
    out = {}
    for kind in ("predicted", "predicted_levels", "spliced", "basis_A_alone",
                 "predicted_small", "spliced_small"):
        if kind not in curves:
            continue
        cand = curves[kind]
        r_each = [pearson_r(work.force[i], cand[i]) for i in range(cand.shape[0])]
        w_ref = [net_work(L, f) for f in work.force]
        w_pred = [net_work(L, f) for f in cand]
        rms_each = [relative_rms_error(work.force[i], cand[i]) for i in range(cand.shape[0])]
        mean_cand = cand.mean(axis=0)
        r, r_se = _stats(r_each)
        w0, w0_se = _stats(w_ref)
        w1, w1_se = _stats(w_pred)
        ratio = _stats([p / q for p, q in zip(w_pred, w_ref, strict=True)])
        row = {"period": period, "candidate": kind,
               "pearson_r_of_means": pearson_r(work.mean, mean_cand),
               "pearson_r_replicas": r, "pearson_r_sem": r_se,
               "net_work_reference_sem": w0_se, "net_work_predicted_sem": w1_se,
               "work_ratio": net_work(L, mean_cand) / net_work(L, work.mean),
               "work_ratio_replicas": ratio[0], "work_ratio_sem": ratio[1],
               "rms_relative": relative_rms_error(work.mean, mean_cand),
               "rms_relative_replicas": _stats(rms_each)[0]}
        ctx.compare(f"T{period:g} {kind} vs work loop", row["pearson_r_of_means"],
                    net_work(L, work.mean), net_work(L, mean_cand),
                    **{k: v for k, v in row.items() if k != "pearson_r_of_means"})
        out[kind] = {"r": row["pearson_r_of_means"], "r_sem": r_se,
                     "work_ratio": row["work_ratio"], "work_ratio_sem": ratio[1],
                     "rms_relative": row["rms_relative"], "net_work": w1, "net_work_sem": w1_se}
        out["work_loop_net_work"], out["work_loop_net_work_sem"] = w0, w0_se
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


