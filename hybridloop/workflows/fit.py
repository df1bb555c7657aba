"""The `fit` analysis: a model's parameters fitted to work loops, with errors,
identifiability, and held-out protocols predicted by the calibrated model.

Each protocol (a target or a holdout) is the scenario with the protocol's ``set``
overrides; the model runs ``run.cycles`` length cycles from its documented initial state
and the last ``analysis.cycles`` are compared: the target's ``t`` is measured from the start
of those cycles, and the model's force is interpolated linearly onto it (``np.interp``). A
recording target instead drives the model with its own sampled length and stimulus
(``run_recording``) and is compared over its kept cycles; an isometric target compares the
steady isometric force (``run_isometric``). A residual row is every target's
√weight·(model − target), forces first, then the net works and isometric forces.

Where the parameter vectors run: the switched models of the Taichi batch (Maxwell, SLS,
Hill) run every protocol of every vector of one call in one batch (``switched.batch``:
the finite-difference Jacobian is one launch); the mean field's Taichi kernel holds one
lattice's tables (its E, K) per launch, so its vectors run one task each on the run's
executor (``hybridloop run --workers`` spreads them over Dask), as do the Monte Carlo's.

Common random numbers: every run of every parameter vector uses the scenario's seed, so
the Monte Carlo's counter-based draws (``core.random``) are the same across vectors and a
difference of two runs is the parameters' effect, not noise; its Jacobian step is larger
(``scenario.specs.fit.STEPS``) so that a difference spans many motors' decisions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.errors import DataFileError, HybridloopError
from ..core.work import net_work, pearson_r
from ..fitting.calibrate import FitResult, Parameter, calibrate
from ..fitting.targets import RecordedTarget, is_recording, load_target
from ..scenario.load import Scenario, scenario_from_text
from ..scenario.specs.fit import DEFAULT_STEP, STEPS, check_recording_model
from .runner import RunContext

BATCHED = ("maxwell", "sls", "hill")  # models whose simulate is one row of switched.batch


@dataclass(frozen=True)
class Protocol:
    """One target or holdout: overrides, weight, and the CSV's samples (a recording's kept
    samples, with the recording that drives the model), a net work or an isometric force."""

    name: str
    overrides: dict
    weight: float
    t: np.ndarray | None = None
    force: np.ndarray | None = None
    work: float | None = None
    isometric: float | None = None
    recording: RecordedTarget | None = None

    @property
    def kind(self) -> str:
        """"loop" (a CSV or a net work), "recording" or "isometric": how the model runs it."""
        if self.recording is not None:
            return "recording"
        return "loop" if self.isometric is None else "isometric"


@dataclass(frozen=True)
class Response:
    """The model's compared cycles under one protocol: t from their start."""

    t: np.ndarray
    length: np.ndarray
    force: np.ndarray
    omega: float
    cycles: int

    def at(self, t: np.ndarray) -> np.ndarray:
        return np.interp(t, self.t, self.force)

    @property
    def work(self) -> float:
        """Mean net work per compared cycle."""
        return float(np.mean(cycle_works(self.omega, self.t, self.length, self.force,
                                         self.cycles)))


def cycle_works(omega: float, t: np.ndarray, length: np.ndarray, force: np.ndarray,
                cycles: int) -> list[float]:
    """Net work (``core.work.net_work``, the closed trapezoid) of each cycle whose phase ωt
    covers [2πc, 2π(c + 1)) with at least 8 samples; cycles with fewer are skipped."""
    phase = omega * np.asarray(t)
    works = []
    for c in range(cycles):
        inside = (phase >= 2 * np.pi * c - 1e-9) & (phase < 2 * np.pi * (c + 1) - 1e-9)
        if np.count_nonzero(inside) >= 8:
            works.append(net_work(length[inside], force[inside]))
    return works


# ------------------------------------------------------------------ targets


def protocols(scenario: Scenario, group: str) -> list[Protocol]:
    """The targets (``group = "targets"``) or holdouts, their files read and checked."""
    spec = scenario["analysis"]
    out = []
    for i, item in enumerate(spec[group]):
        if "file" in item:
            window = spec["cycles"] * scenario.replace(**item["set"]).length_protocol().period
            path = scenario.base_dir / item["file"]
            if is_recording(path, item):
                check_recording_model(scenario["model"]["type"], f"analysis.{group}[{i}].file")
            data = load_target(path, item)
            if isinstance(data, RecordedTarget):
                kept = data.kept
                out.append(Protocol(Path(item["file"]).stem, item["set"], item["weight"],
                                    data.time[kept], data.force[kept], recording=data))
                continue
            t, force = data
            if t[0] < -1e-9 * window or t[-1] > window * (1 + 1e-9):
                raise DataFileError(f"t spans [{t[0]:g}, {t[-1]:g}], outside the compared "
                                    f"cycles [0, {window:g}] (analysis.cycles = "
                                    f"{spec['cycles']} of period "
                                    f"{window / spec['cycles']:g})", file=str(path))
            out.append(Protocol(Path(item["file"]).stem, item["set"], item["weight"], t, force))
        elif "work" in item:
            out.append(Protocol(f"{group}{i}_work", item["set"], item["weight"],
                                work=item["work"]))
        else:
            out.append(Protocol(f"{group}{i}_isometric", item["set"], item["weight"],
                                isometric=item["isometric"]))
    return out


# ------------------------------------------------------------------ the model's runs


def protocol_task(text: str, source: str | None, overrides: dict, kind: str = "loop",
                  recording: RecordedTarget | None = None) -> Response:
    """One protocol of one parameter vector, run as a task (any executor); ``kind`` as
    ``Protocol.kind``."""
    scenario = scenario_from_text(text, source=Path(source) if source else None,
                                  resources=False).replace(**overrides)
    if kind == "recording":
        return run_recording(scenario, recording)  # type: ignore[arg-type]
    if kind == "isometric":
        return run_isometric(scenario)
    return run_protocol(scenario)


def _levels(scenario: Scenario) -> tuple[float, float]:
    """(high, low) stimulus levels of a pulse-train or constant [stimulus] (low 0)."""
    from ..core.protocol import ConstantStimulus, PulseTrain

    stim = scenario.stimulus_protocol()
    if isinstance(stim, PulseTrain):
        return stim.high, stim.low
    if isinstance(stim, ConstantStimulus):
        return stim.value, 0.0
    raise HybridloopError(f"a {type(stim).__name__} has no high and low levels: recording "
                          "and isometric targets need a pulse-train or constant [stimulus]")


def run_recording(scenario: Scenario, rec: RecordedTarget) -> Response:
    """The model driven by a recording's own samples from t = 0 to its last kept sample:
    the length interpolated linearly, the stimulus channel (on where > 0.5) held between
    samples at the [stimulus]'s high and low levels."""
    from ..core.protocol import SampledLength, SampledStimulus

    high, low = _levels(scenario)
    level = np.where(rec.stimulus > 0.5, high, low)
    edges = np.flatnonzero(np.diff(level)) + 1  # a step at each change: times repeated
    times = np.insert(rec.time, edges, rec.time[edges])
    values = np.insert(level, edges, level[edges - 1])
    length = SampledLength(tuple(rec.time.tolist()), tuple(rec.length.tolist()))
    stimulus = SampledStimulus(tuple(times.tolist()), tuple(values.tolist()))
    t_stop = float(rec.time[rec.cycles[-1][1] - 1])
    run = scenario["run"]
    trace = scenario.model().simulate(length, stimulus, t_stop=t_stop, dt=run["dt"],
                                      seed=scenario.seed)
    return Response(np.asarray(trace.t), np.asarray(trace.length), np.asarray(trace.force),
                    float(scenario.length_protocol().omega or 0.0), len(rec.cycles))


def run_isometric(scenario: Scenario) -> Response:
    """The steady isometric force at the [stimulus]'s high level and ``length.offset``: the
    mean over one length period after ``run.cycles`` periods held (``fitting.characterize``)."""
    from ..fitting.characterize import isometric_force

    high, _ = _levels(scenario)
    period = scenario.length_protocol().period
    force = isometric_force(scenario.model(), high, scenario["length"]["offset"],
                            settle=scenario["run"]["cycles"] * period, average=period,
                            dt=scenario["run"]["dt"], seed=scenario.seed)
    return Response(np.zeros(1), np.zeros(1), np.array([force]), 2 * np.pi / period, 0)


def run_protocol(scenario: Scenario) -> Response:
    """The model's compared cycles under this (overridden) scenario."""
    length, stimulus = scenario.length_protocol(), scenario.stimulus_protocol()
    run, cycles = scenario["run"], scenario["analysis"]["cycles"]
    trace = scenario.model().simulate(length, stimulus, t_stop=run["cycles"] * length.period,
                                      dt=run["dt"], seed=scenario.seed)
    return compared_cycles(trace.t, trace.length, trace.force, length, run["cycles"], cycles)


def compared_cycles(t, L, F, length, total: int, cycles: int) -> Response:
    """The last ``cycles`` of a run of ``total`` cycles (samples t, L, F), t from their start
    (one sample before it kept, for the interpolation)."""
    t0 = (total - cycles) * length.period
    keep = t >= t0 - 1e-9 * length.period
    first = max(int(np.flatnonzero(keep)[0]) - 1, 0)  # one sample before, for interpolation
    return Response(np.asarray(t[first:] - t0), np.asarray(L[first:]), np.asarray(F[first:]),
                    float(length.omega), cycles)


def run_batch_protocols(scenarios: list[Scenario]) -> list[Response]:
    """The switched models' protocols in one Taichi batch per (step, duration)
    (``switched.batch.run_batch``: each row integrates as ``simulate`` does)."""
    from ..core.phase import sample_count
    from ..switched.batch import run_batch

    groups: dict[tuple, list[int]] = {}
    items = []
    for k, sc in enumerate(scenarios):
        model, length = sc.model(), sc.length_protocol()
        system = model.system(length, sc.stimulus_protocol())
        dt, t_stop = sc["run"]["dt"], sc["run"]["cycles"] * length.period
        samples = sample_count(t_stop, dt)
        n_cycles = max(1, math.ceil(samples * dt / system.period + 1e-9))
        items.append((system, model.initial_state(system), length))
        groups.setdefault((dt, samples, n_cycles, sc.taichi_arch), []).append(k)
    out: list[Response | None] = [None] * len(scenarios)
    for (dt, samples, n_cycles, arch), rows in groups.items():
        res = run_batch([items[k][0] for k in rows], np.array([items[k][1] for k in rows]),
                        0.0, n_cycles, dt=dt, samples=samples, sample_dt=dt, arch=arch)
        for j, k in enumerate(rows):
            sc, length = scenarios[k], items[k][2]
            t = res.t[j]
            out[k] = compared_cycles(t, length(t), res.force[j], length, sc["run"]["cycles"],
                               sc["analysis"]["cycles"])
    return out  # type: ignore[return-value]


class Evaluator:
    """The batch residual function of ``fitting.calibrate``, and the runs behind it."""

    def __init__(self, scenario: Scenario, ctx: RunContext, keys: list[str],
                 targets: list[Protocol]):
        self.scenario, self.ctx, self.keys, self.targets = scenario, ctx, keys, targets
        self.text = scenario.to_toml()
        self.source = str(scenario.source) if scenario.source else None
        self.batched = scenario["model"]["type"] in BATCHED
        self.runs = 0

    def responses(self, X: np.ndarray, group: list[Protocol]) -> list[list[Response]]:
        """The model's responses to every protocol of ``group`` for each row of ``X``."""
        pairs = [({**dict(zip(self.keys, map(float, x), strict=True)), **p.overrides}, p)
                 for x in X for p in group]
        self.runs += len(pairs)
        ex = self.ctx.executor
        batch = [k for k, (_, p) in enumerate(pairs) if self.batched and p.kind == "loop"]
        tasks = [k for k in range(len(pairs)) if k not in set(batch)]
        flat: list[Response | None] = [None] * len(pairs)
        if batch:
            for k, r in zip(batch, run_batch_protocols([self.scenario.replace(**pairs[k][0])
                                                        for k in batch]), strict=True):
                flat[k] = r
        if tasks:
            done = ex.gather([ex.submit(protocol_task, self.text, self.source, pairs[k][0],
                                        pairs[k][1].kind, pairs[k][1].recording)
                              for k in tasks])
            for k, r in zip(tasks, done, strict=True):
                flat[k] = r
        n = len(group)
        return [flat[i * n:(i + 1) * n] for i in range(len(X))]

    def __call__(self, X: np.ndarray) -> np.ndarray:
        R = np.array([residual(self.targets, rs) for rs in self.responses(X, self.targets)])
        bad = ~np.all(np.isfinite(R), axis=1)
        if bad.any():
            x = X[int(np.flatnonzero(bad)[0])]
            raise HybridloopError("the model's force is not finite at "
                                  + ", ".join(f"{k} = {v:g}" for k, v in zip(self.keys, x,
                                                                             strict=True))
                                  + ": narrow the bounds in [analysis.parameters]")
        return R


def residual(targets: list[Protocol], responses: list[Response]) -> np.ndarray:
    """√weight·(model − target): every CSV target's samples, then every net-work and
    isometric target."""
    forces, works = [], []
    for p, r in zip(targets, responses, strict=True):
        if p.t is not None:
            forces.append(math.sqrt(p.weight) * (r.at(p.t) - p.force))
        elif p.isometric is not None:
            works.append(math.sqrt(p.weight) * (r.force[0] - p.isometric))
        else:
            works.append(math.sqrt(p.weight) * (r.work - p.work))
    return np.concatenate([*forces, np.array(works)])


# ------------------------------------------------------------------ the workflow


def fit(scenario: Scenario, ctx: RunContext) -> None:
    """Workflow of ``[analysis] type = "fit"``."""
    spec = scenario["analysis"]
    targets, holdout = protocols(scenario, "targets"), protocols(scenario, "holdout")
    params = [Parameter(k, b["start"], b["min"], b["max"]) for k, b in spec["parameters"].items()]
    evaluator = Evaluator(scenario, ctx, [p.key for p in params], targets)
    n_res = sum(p.t.size if p.t is not None else 1 for p in targets)
    ctx.progress.note(f"fit: {len(params)} parameters to {n_res} residuals, "
                      f"{spec['starts']} start(s)")
    step = spec["step"] or STEPS.get(scenario["model"]["type"], DEFAULT_STEP)
    result = calibrate(evaluator, params, starts=spec["starts"], seed=spec["seed"],
                       max_evaluations=spec["max_evaluations"], step=step,
                       on_start=lambda k: ctx.progress.note(f"fit: start {k + 1}"))
    best = np.array([[e.value for e in result.parameters]])
    fitted = evaluator.responses(best, targets)[0]
    predicted = evaluator.responses(best, holdout)[0] if holdout else []
    splices = [splice_prediction(scenario.replace(**{**result.values, **p.overrides}), p)
               for p in holdout]
    write_fit(scenario, ctx, params, result, targets, fitted, holdout, predicted,
              evaluator.runs, splices)


def splice_prediction(scenario: Scenario, p: Protocol) -> dict | None:
    """The instantaneous splice (``loops.splice``) of the calibrated model's two basis loops
    at this protocol's pulse, compared with its target (Pearson r and net work per cycle,
    both on the target's samples); None where the model is not switched or the stimulus
    not a pulse train. The basis-loop prediction beside the model's own."""
    from ..core.protocol import PulseTrain
    from ..loops.splice import splice
    from ..models.base import SwitchedModel

    model, stim, length = scenario.model(), scenario.stimulus_protocol(), \
        scenario.length_protocol()
    if (p.t is None or p.recording is not None or not isinstance(model, SwitchedModel)
            or not isinstance(stim, PulseTrain)):
        return None
    a, b = model.level_bases(length, stim.high, stim.low)
    loop = splice(a, b, stim.phi_on, stim.phi_off, n=512, offset=length.offset)
    force = np.interp(np.mod(length.omega * p.t, 2 * np.pi), loop.phase, loop.force,
                      period=2 * np.pi)
    works = cycle_works(length.omega, p.t, length(p.t), force,
                        scenario["analysis"]["cycles"])
    return {"splice_pearson_r": pearson_r(p.force, force),
            "splice_net_work": float(np.mean(works))}


def _comparison(p: Protocol, r: Response) -> dict:
    if p.isometric is not None:
        return {"net_work_reference": None, "net_work_predicted": None, "pearson_r": None,
                "isometric_reference": p.isometric, "isometric_predicted": float(r.force[0])}
    if p.recording is not None:  # net work of each kept cycle, on the recording's samples
        rec, model = p.recording, np.interp(p.recording.time, r.t, r.force)
        return {"net_work_reference": float(np.mean([net_work(rec.length[a:b], rec.force[a:b])
                                                     for a, b in rec.cycles])),
                "net_work_predicted": float(np.mean([net_work(rec.length[a:b], model[a:b])
                                                     for a, b in rec.cycles])),
                "pearson_r": pearson_r(p.force, r.at(p.t))}
    if p.t is None:
        return {"net_work_reference": p.work, "net_work_predicted": r.work, "pearson_r": None}
    length = np.interp(p.t, r.t, r.length)
    cycles = cycle_works(r.omega, p.t, length, p.force, r.cycles)
    model = cycle_works(r.omega, p.t, length, r.at(p.t), r.cycles)  # on the same samples
    if not cycles:
        raise HybridloopError(f"target {p.name!r}: its samples cover no whole compared cycle, "
                              "so its net work is undefined")
    return {"net_work_reference": float(np.mean(cycles)), "net_work_predicted":
            float(np.mean(model)), "pearson_r": pearson_r(p.force, r.at(p.t))}


def _num(x) -> str:
    return "" if x is None else repr(float(x))


def write_fit(scenario: Scenario, ctx: RunContext, params: list[Parameter], result: FitResult,
              targets: list[Protocol], fitted: list[Response], holdout: list[Protocol],
              predicted: list[Response], runs: int,
              splices: list[dict | None] | None = None) -> None:
    from ..figures.fit import correlation_figure, fit_figure

    ctx.write_table("tables/fit_parameters.csv",
                    ["key", "start", "min", "max", "value", "stderr", "ci95_lo", "ci95_hi",
                     "at_bound", "determined"],
                    [[p.key, _num(p.start), _num(p.lo), _num(p.hi), _num(e.value),
                      _num(e.stderr), _num(e.ci95[0] if e.ci95 else None),
                      _num(e.ci95[1] if e.ci95 else None), str(e.at_bound).lower(),
                      str(e.determined).lower()]
                     for p, e in zip(params, result.parameters, strict=True)])
    ctx.write_table("tables/fit_history.csv",
                    ["evaluation", "start", "kind", "cost", *(p.key for p in params)],
                    [[h.index, h.start, "jacobian" if h.jacobian else "iterate", _num(h.cost),
                      *map(_num, h.values)] for h in result.history])
    rows = []
    for group, items, responses in (("target", targets, fitted),
                                    ("holdout", holdout, predicted)):
        extras = (splices or [None] * len(items)) if group == "holdout" else [None] * len(items)
        for p, r, extra in zip(items, responses, extras, strict=True):
            if p.t is not None:
                rows += [[group, p.name, _num(t), _num(f), _num(m), _num(m - f)]
                         for t, f, m in zip(p.t, p.force, r.at(p.t), strict=True)]
            cmp = _comparison(p, r)
            more = {k: v for k, v in cmp.items() if k.startswith("isometric")}
            ctx.compare(p.name, cmp["pearson_r"], cmp["net_work_reference"],
                        cmp["net_work_predicted"], role=group, **more, **(extra or {}))
    ctx.write_table("tables/fit_curves.csv",
                    ["role", "protocol", "t", "force_target", "force_model", "residual"], rows)
    ctx.metrics["fit"] = {
        "parameters": {e.key: {"value": e.value, "stderr": e.stderr,
                               "ci95": list(e.ci95) if e.ci95 else None,
                               "at_bound": e.at_bound} for e in result.parameters},
        "cost": result.cost,
        "evaluations": result.evaluations,
        "model_runs": runs,
        "converged": result.converged,
        "correlation": (None if result.correlation is None
                        else [[_finite(v) for v in row] for row in result.correlation]),
        "singular_values": [float(s) for s in result.singular_values],
        "undetermined": [{"relative_singular_value": d.relative_singular_value,
                          "direction": d.components} for d in result.undetermined],
        "residual_variance": result.s2,
        "residuals": int(result.residuals.size),
        "start_costs": result.start_costs,
        "message": result.message,
    }
    curves = [(p.name, p.t, p.force, r.at(p.t), role)
              for role, items, responses in (("target", targets, fitted),
                                             ("holdout", holdout, predicted))
              for p, r in zip(items, responses, strict=True) if p.t is not None]
    if curves:
        ctx.save_figure("fit", fit_figure(scenario.name, curves, _units(scenario)))
    ctx.save_figure("fit_correlation", correlation_figure(scenario.name, result))


def _finite(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


def _units(scenario: Scenario) -> dict[str, str]:
    from .characterize import units_of

    return units_of(scenario["model"]["type"])


def model_targets(scenario: Scenario, values: dict[str, float], *, group: str = "targets",
                  noise: float = 0.0, seed: int = 0, samples: int | None = None
                  ) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """Targets made by the model itself: (file, t, force) of every CSV protocol of
    ``group`` run with the hidden ``values``, sampled ``samples`` times per cycle (default
    ``run.samples_per_cycle``) over the compared cycles, plus Gaussian noise of s.d.
    ``noise`` (seeded). What the checks and the shipped example recover parameters from."""
    spec = scenario["analysis"]
    n = samples or scenario["run"]["samples_per_cycle"]
    rng = np.random.default_rng(seed)
    out = []
    for item in spec[group]:
        if "file" not in item:
            continue
        sc = scenario.replace(**{**values, **item["set"]})
        period = sc.length_protocol().period
        t = period * np.arange(spec["cycles"] * n) / n
        force = run_protocol(sc).at(t)
        out.append((item["file"], t, force + noise * rng.standard_normal(t.size)))
    return out


def write_targets(folder: Path, targets: list[tuple[str, np.ndarray, np.ndarray]]) -> None:
    """Write ``model_targets`` as CSV files ``t,force`` (repr precision) under ``folder``."""
    for name, t, force in targets:
        lines = ["t,force", *(f"{a!r},{b!r}" for a, b in zip(t.tolist(), force.tolist(),
                                                              strict=True))]
        (folder / name).write_text("\n".join(lines) + "\n")
