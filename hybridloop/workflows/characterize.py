"""The `characterize` analysis: a model's standard protocols as tasks on the run's executor,
written as tables, fitted summaries and figures.

Each point of a protocol (a stimulus level, a frequency, a replica) is one task of the
scenario's resolved text, so ``hybridloop run --workers`` spreads them and every executor
gives the same run. The Monte Carlo runs ``run.replicas`` seeds per point (its error bars);
the other models are deterministic and run once.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.trace import Trace
from ..figures.characterize import (
    force_stimulus_figure,
    force_velocity_figure,
    frequency_response_figure,
    ktr_figure,
    length_steps_figure,
)
from ..fitting.characterize import (
    Redevelopment,
    fit_hill_equation,
    fit_hill_hyperbola,
    isometric_force,
    ramp_force,
    release_restretch,
    sinusoid_response,
    step_response,
)
from ..scenario.load import Scenario
from .flowchart_tasks import scenario_model
from .runner import RunContext

# the models whose stimulus is the coupling strength ε (their ε = 1 closed form applies)
_LATTICES = ("crossbridge", "crossbridge-meanfield")
_UNITS = {
    "lattice": {"stimulus": "ε", "force": "k·d per crossbridge", "length": "d",
                "omega": "rad per 1/k_a", "time": "1/k_a"},
    "hill": {"stimulus": "state mix s", "force": "F_max", "length": "optimal length",
             "omega": "rad/s", "time": "s"},
    "linear": {"stimulus": "state mix s", "force": "model force", "length": "model length",
               "omega": "rad per model time", "time": "model time"},
}


def units_of(model_type: str) -> dict[str, str]:
    """Axis units of a model type's characterisation."""
    if model_type in _LATTICES:
        return _UNITS["lattice"]
    return _UNITS["hill" if model_type == "hill" else "linear"]


def characterize(scenario: Scenario, ctx: RunContext) -> None:
    """Workflow of ``[analysis] type = "characterize"``."""
    spec = scenario["analysis"]
    text, source = scenario.to_toml(), str(scenario.source) if scenario.source else None
    seeds = _seeds(scenario)
    pending = {}
    if "force-stimulus" in spec["protocols"]:
        pending["force-stimulus"] = [
            [ctx.executor.submit(force_stimulus_task, text, source, level, seed)
             for seed in seeds] for level in spec["force_stimulus"]["levels"]]
    if "frequency-response" in spec["protocols"]:
        pending["frequency-response"] = [
            [ctx.executor.submit(frequency_task, text, source, omega, seed) for seed in seeds]
            for omega in spec["frequency_response"]["omegas"]]
    isotonic = spec["force_velocity"]["mode"] == "isotonic"
    if "force-velocity" in spec["protocols"]:
        task, points = ((isotonic_task, spec["force_velocity"]["loads"]) if isotonic else
                        (force_velocity_task, spec["force_velocity"]["velocities"]))
        pending["force-velocity"] = [
            [ctx.executor.submit(task, text, source, x, seed) for seed in seeds]
            for x in points]
    if "length-steps" in spec["protocols"]:
        pending["length-steps"] = [
            [ctx.executor.submit(length_step_task, text, source, step, seed) for seed in seeds]
            for step in spec["length_steps"]["steps"]]
    if "ktr" in spec["protocols"]:
        pending["ktr"] = [ctx.executor.submit(ktr_task, text, source, seed) for seed in seeds]
    ctx.metrics["replicas"] = len(seeds)
    if "force-stimulus" in pending:
        ctx.progress.note(f"force-stimulus: {len(spec['force_stimulus']['levels'])} levels")
        forces = np.array([ctx.executor.gather(row) for row in pending["force-stimulus"]])
        _write_force_stimulus(scenario, ctx, np.array(spec["force_stimulus"]["levels"]),
                              forces)
    if "frequency-response" in pending:
        ctx.progress.note(f"frequency-response: {len(spec['frequency_response']['omegas'])} "
                          "frequencies")
        moduli = np.array([ctx.executor.gather(row) for row in pending["frequency-response"]])
        _write_frequency_response(scenario, ctx, np.array(spec["frequency_response"]["omegas"]),
                                  moduli)
    if "force-velocity" in pending and isotonic:
        ctx.progress.note(f"force-velocity: {len(spec['force_velocity']['loads'])} force "
                          "clamps")
        readings = np.array([ctx.executor.gather(row) for row in pending["force-velocity"]])
        _write_isotonic(scenario, ctx, readings)
    elif "force-velocity" in pending:
        ctx.progress.note(f"force-velocity: {len(spec['force_velocity']['velocities'])} ramps")
        forces = np.array([ctx.executor.gather(row) for row in pending["force-velocity"]])
        _write_force_velocity(scenario, ctx, np.array(spec["force_velocity"]["velocities"]),
                              forces)
    if "length-steps" in pending:
        ctx.progress.note(f"length-steps: {len(spec['length_steps']['steps'])} steps")
        t12 = np.array([ctx.executor.gather(row) for row in pending["length-steps"]])
        _write_length_steps(scenario, ctx, np.array(spec["length_steps"]["steps"]), t12)
    if "ktr" in pending:
        ctx.progress.note("ktr: release-restretch")
        _write_ktr(scenario, ctx, ctx.executor.gather(pending["ktr"]))


def _seeds(scenario: Scenario) -> list[int]:
    from ..core.random import replica_seed

    count = scenario["run"]["replicas"] if scenario["model"]["type"] == "crossbridge" else 1
    return [replica_seed(scenario.seed, k) for k in range(count)]


# ------------------------------------------------------------------ tasks


def force_stimulus_task(text: str, source: str | None, level: float, seed: int) -> float:
    """The steady isometric force at one stimulus level (one replica)."""
    scenario, model = scenario_model(text, source)
    spec = scenario["analysis"]
    return isometric_force(model, level, scenario["length"]["offset"], settle=spec["settle"],
                           average=spec["average"], dt=scenario["run"]["dt"], seed=seed)


def frequency_task(text: str, source: str | None, omega: float,
                   seed: int) -> tuple[float, float]:
    """(storage, loss) of the small sinusoid at ``omega`` (one replica)."""
    scenario, model = scenario_model(text, source)
    spec, run = scenario["analysis"], scenario["run"]
    fr = spec["frequency_response"]
    r = sinusoid_response(model, scenario["stimulus"]["value"], scenario["length"]["offset"],
                          fr["amplitude"], omega, settle=spec["settle"], cycles=fr["cycles"],
                          samples_per_cycle=run["samples_per_cycle"], dt=run["dt"], seed=seed)
    return r.storage, r.loss


def force_velocity_task(text: str, source: str | None, velocity: float, seed: int) -> float:
    """The force of the ramp at ``velocity`` as it passes the operating length."""
    scenario, model = scenario_model(text, source)
    spec = scenario["analysis"]
    fv = spec["force_velocity"]
    return ramp_force(model, scenario["stimulus"]["value"], scenario["length"]["offset"],
                      velocity, settle=spec["settle"], ramp=fv["ramp"], average=fv["average"],
                      dt=scenario["run"]["dt"], seed=seed)


def isotonic_task(text: str, source: str | None, load: float,
                  seed: int) -> tuple[float, float]:
    """(shortening velocity, force) read at the end of the force clamp at ``load`` × the
    isometric force (one replica)."""
    from ..fitting.isotonic import isotonic_release

    scenario, model = scenario_model(text, source)
    spec = scenario["analysis"]
    fv = spec["force_velocity"]
    r = isotonic_release(model, scenario["stimulus"]["value"], scenario["length"]["offset"],
                         load, settle=spec["settle"], average=spec["average"],
                         clamp=fv["clamp"], window=fv["average"], dt=scenario["run"]["dt"],
                         seed=seed)
    return r.velocity, r.force_read


def length_step_task(text: str, source: str | None, step: float,
                     seed: int) -> tuple[float, float]:
    """(T1, T2) of the quick step of size ``step`` from isometric."""
    scenario, model = scenario_model(text, source)
    spec = scenario["analysis"]
    ls = spec["length_steps"]
    return step_response(model, scenario["stimulus"]["value"], scenario["length"]["offset"],
                         step, settle=spec["settle"], duration=ls["duration"],
                         recovery=ls["recovery"], dt=scenario["run"]["dt"], seed=seed)


def ktr_task(text: str, source: str | None, seed: int) -> Redevelopment:
    """The release-restretch run and its fitted redevelopment (one replica)."""
    scenario, model = scenario_model(text, source)
    spec = scenario["analysis"]
    k = spec["ktr"]
    return release_restretch(model, scenario["stimulus"]["value"],
                             scenario["length"]["offset"], k["release"],
                             settle=spec["settle"], duration=k["duration"], hold=k["hold"],
                             redevelop=k["redevelop"], dt=scenario["run"]["dt"], seed=seed)


# ------------------------------------------------------------------ write and plot


def _mean_sem(values: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    """Mean over replicas (the last axis) and its standard error (None for one replica)."""
    n = values.shape[-1]
    mean = values.mean(axis=-1)
    return mean, (values.std(axis=-1, ddof=1) / math.sqrt(n) if n > 1 else None)


def _fmt(x: float) -> str:
    return repr(float(x))


def _write_force_stimulus(scenario: Scenario, ctx: RunContext, levels: np.ndarray,
                          forces: np.ndarray) -> None:
    force, sem = _mean_sem(forces)
    header = ["stimulus", "force"] + (["force_sem"] if sem is not None else [])
    rows = [[_fmt(s), _fmt(f)] + ([_fmt(e)] if sem is not None else [])
            for s, f, e in zip(levels, force, sem if sem is not None else force, strict=True)]
    ctx.write_table("tables/force_stimulus.csv", header, rows)
    fit = fit_hill_equation(levels, force)
    ctx.metrics["force_stimulus"] = {
        "force_max_measured": float(force.max()),
        "hill_f_max": fit.f_max if fit else None,
        "hill_half": fit.half if fit else None,
        "hill_coefficient": fit.coefficient if fit else None,
    }
    model_type = scenario["model"]["type"]
    reference = None
    if model_type in _LATTICES and levels.max() >= 1.0:
        from ..models.meanfield.rhs import MeanfieldParams, huxley_closed_form

        m = scenario["model"]
        reference = huxley_closed_form(MeanfieldParams(D=m["D"], E=m["E"], K=m["K"]))["tension"]
        ctx.metrics["force_stimulus"]["closed_form_eps1"] = reference
    ctx.save_figure("force_stimulus", force_stimulus_figure(
        scenario.name, levels, force, sem, fit, units_of(model_type), reference))


def _write_columns(ctx: RunContext, rel: str, x_name: str, x: np.ndarray,
                   columns: list[tuple[str, np.ndarray, np.ndarray | None]],
                   x_sem: np.ndarray | None = None) -> None:
    """One table of a protocol: x, each column's mean, then the SEM of those that have one
    (replicas; x's first where x is measured too)."""
    sems = [(f"{name}_sem", sem) for name, _, sem in columns if sem is not None]
    if x_sem is not None:
        sems.insert(0, (f"{x_name}_sem", x_sem))
    header = [x_name, *(name for name, _, _ in columns), *(name for name, _ in sems)]
    rows = [[_fmt(v), *(_fmt(mean[i]) for _, mean, _ in columns),
             *(_fmt(sem[i]) for _, sem in sems)] for i, v in enumerate(x)]
    ctx.write_table(rel, header, rows)


def _write_frequency_response(scenario: Scenario, ctx: RunContext, omegas: np.ndarray,
                              moduli: np.ndarray) -> None:
    storage, storage_sem = _mean_sem(moduli[:, :, 0])
    loss, loss_sem = _mean_sem(moduli[:, :, 1])
    _write_columns(ctx, "tables/frequency_response.csv", "omega", omegas,
                   [("storage", storage, storage_sem), ("loss", loss, loss_sem)])
    peak = int(np.argmax(loss))
    ctx.metrics["frequency_response"] = {
        "stimulus": scenario["stimulus"]["value"],
        "amplitude": scenario["analysis"]["frequency_response"]["amplitude"],
        "omega_loss_peak": float(omegas[peak]),
        "loss_peak": float(loss[peak]),
    }
    marks = {}
    length = scenario["length"]
    if length["type"] == "sine":  # the work loop's cycle: where its basis loops sit
        marks["work-loop ω"] = float(length["omega"])
        ctx.metrics["frequency_response"]["work_loop_omega"] = float(length["omega"])
    ctx.save_figure("frequency_response", frequency_response_figure(
        scenario.name, omegas, storage, loss, storage_sem, loss_sem,
        units_of(scenario["model"]["type"]), marks))


def _hyperbola_metrics(power: np.ndarray, fit) -> dict:
    """The force–velocity summary both modes report: the largest measured power and the
    fitted Hill hyperbola's parameters (None where the fit failed)."""
    return {
        "power_max_measured": float(power.max()),
        "hill_f0": fit.f0 if fit else None,
        "hill_a_over_f0": fit.a / fit.f0 if fit and fit.f0 else None,
        "hill_b": fit.b if fit else None,
        "hill_v_max": fit.v_max if fit else None,
    }


def _write_force_velocity(scenario: Scenario, ctx: RunContext, velocities: np.ndarray,
                          forces: np.ndarray) -> None:
    force, sem = _mean_sem(forces)
    power = force * velocities
    _write_columns(ctx, "tables/force_velocity.csv", "velocity", velocities,
                   [("force", force, sem), ("power", power, None)])
    fit = fit_hill_hyperbola(velocities, force)
    ctx.metrics["force_velocity"] = {
        "stimulus": scenario["stimulus"]["value"], **_hyperbola_metrics(power, fit)}
    ctx.save_figure("force_velocity", force_velocity_figure(
        scenario.name, velocities, force, sem, fit, units_of(scenario["model"]["type"])))


def _write_isotonic(scenario: Scenario, ctx: RunContext, readings: np.ndarray) -> None:
    """``readings``: loads × replicas × (velocity, force)."""
    velocity, velocity_sem = _mean_sem(readings[:, :, 0])
    force, force_sem = _mean_sem(readings[:, :, 1])
    power = force * velocity
    _write_columns(ctx, "tables/force_velocity.csv", "velocity", velocity,
                   [("force", force, force_sem), ("power", power, None)], velocity_sem)
    fit = fit_hill_hyperbola(velocity, force)
    fv = scenario["analysis"]["force_velocity"]
    ctx.metrics["force_velocity"] = {
        "stimulus": scenario["stimulus"]["value"], "mode": "isotonic",
        "loads": list(fv["loads"]), **_hyperbola_metrics(power, fit)}
    ctx.save_figure("force_velocity", force_velocity_figure(
        scenario.name, velocity, force, force_sem, fit, units_of(scenario["model"]["type"]),
        velocity_sem=velocity_sem, isotonic=True))


def _write_length_steps(scenario: Scenario, ctx: RunContext, steps: np.ndarray,
                        t12: np.ndarray) -> None:
    """``t12``: steps × replicas × (T1, T2)."""
    t1, t1_sem = _mean_sem(t12[:, :, 0])
    t2, t2_sem = _mean_sem(t12[:, :, 1])
    _write_columns(ctx, "tables/length_steps.csv", "step", steps,
                   [("T1", t1, t1_sem), ("T2", t2, t2_sem)])
    slope = np.polyfit(steps, t1, 1)
    ctx.metrics["length_steps"] = {
        "stimulus": scenario["stimulus"]["value"],
        "T1_slope": float(slope[0]),
        "T1_intercept": float(slope[1]),
    }
    ctx.save_figure("length_steps", length_steps_figure(
        scenario.name, steps, t1, t2, t1_sem, t2_sem, units_of(scenario["model"]["type"])))


def _write_ktr(scenario: Scenario, ctx: RunContext, runs: list[Redevelopment]) -> None:
    rates = [r.ktr for r in runs]
    first = runs[0]
    stim = np.full(first.t.shape, scenario["stimulus"]["value"])
    for k, r in enumerate(runs):
        ctx.write_trace(f"ktr_replica{k}" if len(runs) > 1 else "ktr",
                        Trace(r.t, r.length, stim, r.force), ktr=r.ktr)
    fitted = [x for x in rates if x is not None]
    ctx.metrics["ktr"] = {
        "stimulus": scenario["stimulus"]["value"],
        "ktr": float(np.mean(fitted)) if len(fitted) == len(rates) else None,
        "ktr_sem": (float(np.std(fitted, ddof=1) / math.sqrt(len(fitted)))
                    if len(fitted) == len(rates) > 1 else None),
        "restretched_at": first.restretched,
    }
    ctx.save_figure("ktr", ktr_figure(scenario.name, runs, units_of(scenario["model"]["type"])))
