"""Cost models of ``scenario.estimate``: what each analysis simulates, on the resolved
scenario dict.

Each function adds to an ``Estimate``: bytes held at once, work by unit, the largest step
count of one simulation and the keys that drive them. How one simulation is costed is the
model's registered cost model (``Variant.cost``, ``scenario.catalog``): closed-form
samples, switched integration steps (per state copy), mean-field lattice steps (time
steps × the state's components, ``Variant.state_dim``) or Monte Carlo motor-steps.
Counts follow the workflows: the ``loops`` analysis runs ``replicas`` simulations of
``cycles + discard`` length cycles at ``run.dt`` and resamples every cycle on
``samples_per_cycle`` phases; the flow chart runs each protocol until the steady-state
detection at the section stops it (``expected_cycles``), at most ``max_cycles``; the work
map solves one periodic orbit per grid point and sweep frequency from ``dim + 2`` state
copies. A Monte Carlo run also pays a host cost per time step, whatever N (one kernel
launch and its sums), and every run a fixed time (``fixed_seconds``): start-up, Taichi's
kernel load and the figures.
"""

from __future__ import annotations

import math

from .catalog import model_variant
from .specs.flowchart import averaged_cycles

F64 = 8

# Seconds a run spends outside the simulation on the 2-core reference machine: the
# interpreter, imports, figures and files (START_UP), and Taichi's initialisation and
# cached-kernel load for a model on a Taichi kernel (TAICHI_LOAD). Measured as the CPU time
# of the shipped crossbridge scenarios at N = 1,000, less their per-step cost
# (docs/validation.md, "Estimates against measured runs").
START_UP = 2.5
TAICHI_LOAD = 1.5
# A mean-field run also builds its lattice's tables, loads its kernels' transfer groups and
# solves its isometric steady states (Newton) before it integrates: measured on
# paper/fig6_meanfield at one period (T = 100: 5.7 CPU-s in all, 2026-12-21, load 2.5) less
# START_UP and TAICHI_LOAD.
MEANFIELD_SETUP = 2.0
# Return-map iterations a mean-field work-map orbit takes to its tolerance (1e-9): chosen
# so that the estimate of examples/meanfield_workmap matches its measured batch (35 s).
MEANFIELD_MAP_CYCLES = 25
MEANFIELD_VECTORS = 32  # state-length vectors held per column (an upper bound, not measured)


def fixed_seconds(data: dict) -> float:
    """The run's time outside the simulation (see ``START_UP``)."""
    return START_UP + process_seconds(data)


def process_seconds(data: dict) -> float:
    """The part of ``fixed_seconds`` a process pays once, whatever the runs it makes: Taichi's
    kernel load and the mean field's tables. A sweep's worker keeps them for all its points
    (measured on paper/fig6_validity_map_meanfield: about 5.5 CPU-s per worker and 1.0–1.6
    CPU-s per point in one process, docs/sweeps.md)."""
    model = data.get("model") or {}
    seconds = TAICHI_LOAD if model.get("engine") == "taichi" else 0.0
    # the characterisation counts its mean-field lattices and steady states itself
    if model and _cost(model) == "mean-field" and (
            (data.get("analysis") or {}).get("type") != "characterize"):
        seconds += MEANFIELD_SETUP
    return seconds


def expected_cycles(spec: dict) -> int:
    """Cycles a flow-chart protocol runs: the detection (``loops.steady``) needs
    ``2·steady_cycles`` section samples before it can call a state steady, and a protocol
    started from the equilibrated state stops at that first chance (measured: 17 of the 18
    protocols of fig6_sarcomere at N = 50,000 after 4 cycles, one after 5; all 18 of
    fig6_meanfield after 4), at most ``max_cycles``; with an export of more cycles, twice
    those (``averaged_cycles``)."""
    return min(spec["max_cycles"], 2 * averaged_cycles(spec))


def analysis_cost(data: dict, est) -> None:
    kind = data["analysis"]["type"]
    cost = _COSTS.get(kind)
    if cost is not None:
        cost(data, est)
    elif data.get("model"):  # it simulates, but nothing here counts what: say so
        est.uncosted = kind
    est.add("fixed seconds", fixed_seconds(data))


def _period(data: dict) -> float | None:
    omega = (data.get("length") or {}).get("omega") or 0.0
    return 2 * math.pi / omega if omega > 0 else None


def _cost(model: dict) -> str:
    return model_variant(model["type"]).cost or "closed-form"


def _dim(data: dict) -> int:
    """The model's state dimension, from its registered ``Variant.state_dim``."""
    state_dim = model_variant(data["model"]["type"]).state_dim
    return max(1, state_dim(data)) if state_dim else 1


def _trace_columns(data: dict) -> int:
    model = data["model"]
    cost = _cost(model)
    if cost == "monte-carlo":
        return 5 + 2 * model["groups"]
    if cost == "switched":
        return 6 + _dim(data)
    if cost == "mean-field":
        return 7  # the observables, not the lattice
    return 4


def simulation(data: dict, est, t_stop: float, copies: float = 1.0, keep_trace: bool = True,
               keys: tuple[str, ...] = ()) -> float:
    """Add ``copies`` simulations of ``t_stop`` model time; returns the time simulated."""
    model, dt = data["model"], data["run"]["dt"]
    steps = math.ceil(t_stop / dt - 1e-9) if t_stop / dt < 1e300 else float("inf")
    steps = max(steps, 1)
    t_end = steps * dt  # the protocol time the trace covers (without the pre-run)
    est.drive(*keys, "run.dt")
    cost = _cost(model)
    if cost == "monte-carlo":
        if model["initial"] == "equilibrated":
            steps += model["equilibrate"] / dt
            est.drive("model.equilibrate")
        unit = "motor-steps" if model["engine"] == "taichi" else "motor-steps (numpy)"
        est.add(unit, model["n"] * steps * copies)
        est.add("time steps", steps * copies)  # the host's work per step, whatever n
        est.memory_bytes += model["n"] * 48  # one ensemble at a time
        est.drive("model.n")
        rows = steps / model["decimate"]
    elif cost == "mean-field":
        unit = "lattice steps" if model["engine"] == "taichi" else "lattice steps (numpy)"
        est.add(unit, steps * copies * _dim(data))
        est.add("mean-field steps", steps * copies)  # the host's work per step and column
        # held per column: the state, its RK4 stages and Lawson factors, the event tables
        est.memory_bytes = max(est.memory_bytes, MEANFIELD_VECTORS * _dim(data) * F64 * copies)
        est.drive("model.max_gap", "length.amplitude", "model.strain_step")
        rows = steps
    elif cost == "switched":
        est.add("integration steps", steps * copies)
        rows = steps
    else:
        est.add("samples", steps * copies)
        rows = steps
    est.steps = max(est.steps, steps)
    if keep_trace:
        est.memory_bytes += 3 * rows * _trace_columns(data) * F64 * copies  # + temporaries
    return t_end


def _loops(data: dict, est, copies: float = 1.0) -> None:
    run, period = data["run"], _period(data)
    if period is None:
        return
    cycles = run["cycles"] + (0 if run["discard"] == "auto" else run["discard"])
    replicas = run["replicas"] * copies
    t_end = simulation(data, est, cycles * period, replicas,
                       keys=("run.cycles", "run.replicas", "length.omega"))
    seen = t_end / period  # every cycle the trace covers is resampled (a cycle < dt: many)
    grid = replicas * seen * run["samples_per_cycle"]
    est.add("samples", grid)
    est.add("cycle loops", replicas * seen)
    est.memory_bytes += grid * (6 + _trace_columns(data)) * F64
    est.drive("run.samples_per_cycle")


def _paper_panels(data: dict, est) -> None:
    _loops(data, est, copies=4.0)  # switched material and the element panels, as loops


def _shape_grid(data: dict, est) -> None:
    an = data["analysis"]
    count = an.get("n", 0) ** 2 + an.get("frequencies", 0)
    grid = count * data["run"]["samples_per_cycle"]
    est.add("samples", grid)
    est.memory_bytes += 8 * grid * F64
    est.drive("run.samples_per_cycle")


def _orbit(data: dict, est) -> None:
    an, period = data["analysis"], _period(data)
    if period is None:
        return
    cycles = an["max_cycles"] + an["transient"] + 12  # iterates, Newton, the shown cycles
    simulation(data, est, cycles * period, copies=_dim(data) + 2,
               keys=("analysis.max_cycles", "length.omega"))


def _work_map(data: dict, est) -> None:
    an = data["analysis"]
    orbits = an["grid"] * (an["grid"] - 1) + an["frequencies"]
    dim = _dim(data)
    copies = dim + 2
    if _cost(data["model"]) == "mean-field":
        _meanfield_work_map(data, est, orbits, dim)
    else:
        est.add("integration steps", orbits * copies * 2 * an["steps_per_cycle"])
    est.memory_bytes += orbits * (20e3 + copies * 64 * F64)  # systems and kernel tables
    est.steps = max(est.steps, 2 * an["steps_per_cycle"])
    est.drive("analysis.steps_per_cycle", "analysis.grid", "analysis.frequencies")


def _meanfield_work_map(data: dict, est, orbits: int, dim: int) -> None:
    """Plain return-map iterations of the whole batch (``models.meanfield.orbit.
    periodic_orbits``): ``MEANFIELD_MAP_CYCLES`` cycles per orbit, each of period/dt steps
    (dt at most period/steps_per_cycle), every step one batched launch."""
    an, period = data["analysis"], _period(data) or 1.0
    steps = math.ceil(period / min(data["run"]["dt"], period / an["steps_per_cycle"]))
    est.add("lattice steps", orbits * MEANFIELD_MAP_CYCLES * steps * dim)
    est.add("mean-field steps", MEANFIELD_MAP_CYCLES * steps)
    est.drive("run.dt", "model.max_gap")


def _flowchart(data: dict, est) -> None:
    an, model, run = data["analysis"], data["model"], data["run"]
    protocols = 4 + (2 if an["small_amplitude"] > 0 else 0)
    replicas = run["replicas"]
    levels = {**data, "model": {**model, "initial": "rest"}}
    if _cost(model) == "monte-carlo":  # the mean field solves its isometric states
        simulation(levels, est, model["equilibrate"], copies=2 * replicas, keep_trace=False,
                   keys=("model.equilibrate", "run.replicas"))
    cycles = expected_cycles(an)
    for period in an["periods"]:
        simulation(levels, est, cycles * period, copies=protocols * replicas,
                   keep_trace=False, keys=("analysis.periods", "analysis.steady_cycles",
                                           "analysis.max_cycles"))
    longest = an["max_cycles"] * max(an["periods"]) / run["dt"]
    est.memory_bytes += 2 * longest * _trace_columns(data) * F64  # one joined trace
    est.memory_bytes += 2 * replicas * model.get("n", 0) * 9  # the Monte Carlo states kept


def _characterize(data: dict, est) -> None:
    """Every point of every protocol is one simulation per replica (``workflows.
    characterize``; the Monte Carlo runs ``run.replicas``, the others one), each from the
    model's initial state. The isotonic clamp advances one step per call
    (``fitting.isotonic``): ``clamp steps`` count that call's host work (the linear modes'
    exact clamp is one ODE solve: its steps are the simulation's). The mean field
    steps one column on the NumPy engine (``mean-field column steps``) and solves an
    isometric steady state per distinct lattice and level (``steady states``: each level of
    force-stimulus, each ramp and step, whose lengths set the lattice, and one for each of
    ktr, the sinusoids and the clamps), which a process keeps for the tasks that share it."""
    an, run = data["analysis"], data["run"]
    replicas = run["replicas"] if data["model"]["type"] == "crossbridge" else 1
    dt, settle, average = run["dt"], an["settle"], an["average"]
    protocols = an["protocols"]
    fv, ls, ktr, fr = (an[k] for k in ("force_velocity", "length_steps", "ktr",
                                       "frequency_response"))
    runs: list[tuple[float, int, dict, float]] = []  # (t_stop, copies, data, clamp)
    solves = 0
    if "force-stimulus" in protocols:
        runs.append((settle + average, len(an["force_stimulus"]["levels"]), data, 0.0))
        solves += len(an["force_stimulus"]["levels"])
    if "force-velocity" in protocols and fv["mode"] == "isotonic":
        runs.append((settle + average + fv["clamp"], len(fv["loads"]), data, fv["clamp"]))
        solves += 1
    elif "force-velocity" in protocols:
        runs.append((settle + fv["ramp"] + max(fv["average"] / 2, 2 * dt),
                     len(fv["velocities"]), data, 0.0))
        solves += len(fv["velocities"])
    if "length-steps" in protocols:
        runs.append((settle + ls["duration"] + ls["recovery"] + 2 * dt, len(ls["steps"]),
                     data, 0.0))
        solves += len(ls["steps"])
    if "ktr" in protocols:
        runs.append((settle + 2 * ktr["duration"] + ktr["hold"] + ktr["redevelop"], 1, data,
                     0.0))
        solves += 1
    if "frequency-response" in protocols:
        for omega in fr["omegas"]:
            period = 2 * math.pi / omega
            step = min(dt, period / run["samples_per_cycle"])
            t_stop = (math.ceil(settle / period - 1e-9) + fr["cycles"]) * period
            runs.append((t_stop, 1, {**data, "run": {**run, "dt": step}}, 0.0))
        solves += 1
    mean_field = _cost(data["model"]) == "mean-field"
    for t_stop, copies, scenario, clamp in runs:
        if mean_field:
            steps = math.ceil(t_stop / scenario["run"]["dt"] - 1e-9)
            est.add("mean-field column steps", steps * copies)
            est.steps = max(est.steps, steps)
            est.memory_bytes = max(est.memory_bytes, MEANFIELD_VECTORS * _dim(data) * F64)
        else:
            simulation(scenario, est, t_stop, copies * replicas)
        if clamp:
            unit = "clamp steps (mean field)" if mean_field else "clamp steps (Monte Carlo)"
            est.add(unit, math.ceil(clamp / dt - 1e-9) * copies * replicas)
    if mean_field:
        est.add("steady states", solves)
    est.drive("analysis.protocols", "run.dt", "analysis.settle", "run.replicas")


def _leave_one_out(data: dict, est) -> None:
    sets = data.get("data", {})
    loops = len(sets.get("files", [])) or sets.get("phases", 0)
    est.add("samples", 1e5 * max(loops, 1))  # recordings are read, not simulated
    # one least-squares fit per fold, again on every bootstrap draw of recorded loops (a
    # generated set has one cycle per loop and is not bootstrapped)
    draws = data.get("analysis", {}).get("bootstrap", 0) if sets.get("files") else 0
    est.add("fold fits", max(loops, 1) * (1 + draws))


_COSTS = {"loops": _loops, "splice": _paper_panels, "elements": _paper_panels,
          "shape-grid": _shape_grid, "maxwell-traversal": _shape_grid, "orbit": _orbit,
          "work-map": _work_map, "flowchart": _flowchart, "leave-one-out": _leave_one_out,
          "characterize": _characterize}


def default_of(data: dict, dotted: str):
    """The schema default of ``section.key`` for the scenario's variant (None if none)."""
    from .catalog import sections
    from .schema import RUN_FIELDS

    section, _, name = dotted.rpartition(".")
    if section == "run":
        model = data.get("model")
        if model is not None:
            from .schema import run_default

            variant = sections()["model"].variants[model["type"]]
            if name in variant.run_defaults:
                return run_default(variant, name, model)
        spec = RUN_FIELDS.get(name)
    else:
        variant = sections()[section].variants[data[section]["type"]]
        spec = variant.fields.get(name)
    return None if spec is None or spec.required else spec.default
