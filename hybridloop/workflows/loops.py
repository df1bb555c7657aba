"""The generic "loops" analysis: simulate the model under the protocol, write traces and loops.

Cycle accounting: with an integer ``run.discard`` the model runs ``discard + cycles`` length
cycles and the first ``discard`` are dropped; with ``discard = "auto"`` it runs ``cycles``
cycles and drops the transient detected at the Poincaré section (``loops.steady``).
"""

from __future__ import annotations

import numpy as np

from ..core.errors import HybridloopError
from ..core.random import replica_seed
from ..core.trace import Loop, Trace
from ..figures.axes import CROSSBRIDGE_UNITS, MODEL_UNITS
from ..figures.loops import loops_figure
from ..scenario.load import Scenario
from .runner import RunContext


def loops(scenario: Scenario, ctx: RunContext) -> None:
    traces = simulate_replicas(scenario, ctx)
    omega = scenario.length_protocol().omega
    kept, transient = steady_cycles(scenario, traces)
    n_phase = scenario["run"]["samples_per_cycle"]
    per_replica = [[tr.loop(omega, c, n_phase) for c in kept] for tr in traces]
    works = np.array([[lp.net_work for lp in reps] for reps in per_replica])
    for k, trace in enumerate(traces):
        ctx.write_trace(f"replica{k}", trace, net_work=float(works[k].mean()))
    mean_loop, sem_loop = Loop.mean([lp for reps in per_replica for lp in reps])
    replica_means = works.mean(axis=1)
    ctx.metrics.update({
        "transient_cycles": transient,
        "cycles_used": len(kept),
        "net_work_mean": float(replica_means.mean()),
        "net_work_sem": float(replica_means.std(ddof=1) / np.sqrt(replica_means.size))
        if replica_means.size > 1 else None,
    })
    crossbridge = str(scenario["model"]["type"]).startswith("crossbridge")
    ctx.save_figure("loops", loops_figure(scenario.name, scenario.length_protocol().omega,
                                          traces, mean_loop, sem_loop, kept,
                                          ctx.metrics["net_work_mean"],
                                          CROSSBRIDGE_UNITS if crossbridge else MODEL_UNITS))


def simulate_replicas(scenario: Scenario, ctx: RunContext) -> list[Trace]:
    """One trace per replica, seeds derived from the scenario seed."""
    model = scenario.model()
    length, stimulus = scenario.length_protocol(), scenario.stimulus_protocol()
    run = scenario["run"]
    total = run["cycles"] + (0 if run["discard"] == "auto" else run["discard"])
    t_stop = total * length.period
    traces = []
    for k in range(run["replicas"]):
        ctx.progress.note(f"replica {k + 1}/{run['replicas']}: {total} cycles")
        traces.append(model.simulate(length, stimulus, t_stop=t_stop, dt=run["dt"],
                                     seed=replica_seed(scenario.seed, k), progress=ctx.progress))
    return traces


def steady_cycles(scenario: Scenario, traces: list[Trace]) -> tuple[list[int], int]:
    """Indices of the cycles kept for loops, and the number of transient cycles dropped."""
    omega = scenario.length_protocol().omega
    available = min(tr.n_cycles(omega) for tr in traces)
    run = scenario["run"]
    discard = run["discard"]
    wanted = run["cycles"] + (0 if discard == "auto" else discard)
    if available < wanted:
        raise HybridloopError(f"the model returned {available} whole cycles, {wanted} were "
                              "asked for (its trace ends early)")
    if discard == "auto":
        from ..loops.steady import transient_cycles

        discard = max(transient_cycles(tr, omega) for tr in traces)
        discard = min(discard, available - 1)
    return list(range(discard, available)), int(discard)


