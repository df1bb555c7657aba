"""Cost models of ``scenario.estimate``: what each analysis simulates, on the resolved
scenario dict.

Each function adds to an ``Estimate``: bytes held at once, work by unit, the largest step
count of one simulation and the keys that drive them. Counts follow the workflows: the
``loops`` analysis runs ``replicas`` simulations of ``cycles + discard`` length cycles at
``run.dt`` and resamples every cycle on ``samples_per_cycle`` phases; the flow chart runs
each protocol up to ``max_cycles`` cycles of each period; the work map solves one
periodic orbit per grid point and sweep frequency from ``dim + 2`` state copies.
"""

from __future__ import annotations

import math

F64 = 8
_SWITCHED_DIM = {"maxwell": 1, "hill": 5}


def analysis_cost(data: dict, est) -> None:
    kind = data["analysis"]["type"]
    cost = _COSTS.get(kind)
    if cost is not None:
        cost(data, est)


def _period(data: dict) -> float | None:
    omega = (data.get("length") or {}).get("omega") or 0.0
    return 2 * math.pi / omega if omega > 0 else None


def _trace_columns(model: dict) -> int:
    if model["type"] == "crossbridge":
        return 5 + 2 * model["groups"]
    if model["type"] in ("maxwell", "sls", "hill", "crossbridge-meanfield"):
        return 6 + _dim(model)
    return 4


def _dim(model: dict) -> int:
    if model["type"] == "sls":
        return len(model["A"]["arm_stiffness"])
    return _SWITCHED_DIM.get(model["type"], 1)


def simulation(data: dict, est, t_stop: float, copies: float = 1.0, keep_trace: bool = True,
               keys: tuple[str, ...] = ()) -> float:
    """Add ``copies`` simulations of ``t_stop`` model time; returns the time simulated."""
    model, dt = data["model"], data["run"]["dt"]
    steps = math.ceil(t_stop / dt - 1e-9) if t_stop / dt < 1e300 else float("inf")
    steps = max(steps, 1)
    t_end = steps * dt  # the protocol time the trace covers (without the pre-run)
    est.keys.extend([*keys, "run.dt"])
    kind = model["type"]
    if kind == "crossbridge":
        if model["initial"] == "equilibrated":
            steps += model["equilibrate"] / dt
            est.keys.append("model.equilibrate")
        unit = "motor-steps" if model["engine"] == "taichi" else "motor-steps (numpy)"
        est.add(unit, model["n"] * steps * copies)
        est.memory_bytes += model["n"] * 48  # one ensemble at a time
        est.keys.append("model.n")
        rows = steps / model["decimate"]
    elif kind in ("maxwell", "sls", "hill", "crossbridge-meanfield"):
        est.add("integration steps", steps * copies)
        rows = steps
    else:
        est.add("samples", steps * copies)
        rows = steps
    est.steps = max(est.steps, steps)
    if keep_trace:
        est.memory_bytes += 3 * rows * _trace_columns(model) * F64 * copies  # + temporaries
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
    est.memory_bytes += grid * (6 + _trace_columns(data["model"])) * F64
    est.keys.append("run.samples_per_cycle")


def _paper_panels(data: dict, est) -> None:
    _loops(data, est, copies=4.0)  # switched material and the element panels, as loops


def _shape_grid(data: dict, est) -> None:
    an = data["analysis"]
    count = an.get("n", 0) ** 2 + an.get("frequencies", 0)
    grid = count * data["run"]["samples_per_cycle"]
    est.add("samples", grid)
    est.memory_bytes += 8 * grid * F64
    est.keys.append("run.samples_per_cycle")


def _orbit(data: dict, est) -> None:
    an, period = data["analysis"], _period(data)
    if period is None:
        return
    cycles = an["max_cycles"] + an["transient"] + 12  # iterates, Newton, the shown cycles
    simulation(data, est, cycles * period, copies=_dim(data["model"]) + 2,
               keys=("analysis.max_cycles", "length.omega"))


def _work_map(data: dict, est) -> None:
    an = data["analysis"]
    orbits = an["grid"] * (an["grid"] - 1) + an["frequencies"]
    copies = _dim(data["model"]) + 2
    est.add("integration steps", orbits * copies * 2 * an["steps_per_cycle"])
    est.memory_bytes += orbits * (20e3 + copies * 64 * F64)  # systems and kernel tables
    est.steps = max(est.steps, 2 * an["steps_per_cycle"])
    est.keys.extend(["analysis.steps_per_cycle", "analysis.grid", "analysis.frequencies"])


def _flowchart(data: dict, est) -> None:
    an, model, run = data["analysis"], data["model"], data["run"]
    protocols = 4 + (2 if an["small_amplitude"] > 0 else 0)
    replicas = run["replicas"]
    levels = {"model": {**model, "initial": "rest"}, "run": run}
    simulation(levels, est, model["equilibrate"], copies=2 * replicas, keep_trace=False,
               keys=("model.equilibrate", "run.replicas"))
    for period in an["periods"]:
        simulation(levels, est, an["max_cycles"] * period, copies=protocols * replicas,
                   keep_trace=False, keys=("analysis.periods", "analysis.max_cycles"))
    longest = an["max_cycles"] * max(an["periods"]) / run["dt"]
    est.memory_bytes += 2 * longest * _trace_columns(model) * F64  # one joined trace
    est.memory_bytes += 2 * replicas * model.get("n", 0) * 9  # the Monte Carlo states kept


def _leave_one_out(data: dict, est) -> None:
    sets = data.get("data", {})
    loops = len(sets.get("files", [])) or sets.get("phases", 0)
    est.add("samples", 1e5 * max(loops, 1))  # recordings are read, not simulated


_COSTS = {"loops": _loops, "splice": _paper_panels, "elements": _paper_panels,
          "shape-grid": _shape_grid, "maxwell-traversal": _shape_grid, "orbit": _orbit,
          "work-map": _work_map, "flowchart": _flowchart, "leave-one-out": _leave_one_out}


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
