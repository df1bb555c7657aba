"""The generic "loops" analysis: simulate the model under the protocol, write traces and loops.

Cycle accounting: with an integer ``run.discard`` the model runs ``discard + cycles`` length
cycles and the first ``discard`` are dropped; with ``discard = "auto"`` it runs ``cycles``
cycles and drops the transient detected at the Poincaré section (``_steady``).
"""

from __future__ import annotations

import numpy as np

from ..core.errors import HybridloopError
from ..core.random import replica_seed
from ..core.trace import Loop, Trace
from ..figures import axes as figs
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
    _loops_figure(scenario, ctx, traces, mean_loop, sem_loop, kept)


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


def _loops_figure(scenario: Scenario, ctx: RunContext, traces: list[Trace], mean_loop: Loop,
                  sem_loop: Loop, kept: list[int]) -> None:
    extra_names = [k for k in traces[0].extra if k != "stimulus"]
    fig, axes = figs.subplots(1, 2 + len(extra_names), size=3.4)
    ax = axes[0, 0]
    figs.plot_loop(ax, mean_loop.length, mean_loop.force, shade=True, color="k", lw=1.2,
                   label="mean loop")
    band = 2 * sem_loop.force
    for sign in (-1, 1):
        figs.plot_loop(ax, mean_loop.length, mean_loop.force + sign * band, arrow=False,
                       color="0.5", lw=0.6, label="±2 SEM" if sign > 0 else None)
    figs.label_loop_axes(ax)
    ax.legend(fontsize=7)
    ax = axes[0, 1]
    phase_deg = np.degrees(mean_loop.phase)
    ax.plot(phase_deg, mean_loop.force, color="k", lw=1.0, label="mean over cycles")
    ax.fill_between(phase_deg, mean_loop.force - band, mean_loop.force + band, color="0.6",
                    alpha=0.5, lw=0, label="±2 SEM")
    ax.set_xlabel("phase ωt (degrees)")
    ax.set_ylabel("force F (model force)")
    ax.legend(fontsize=7)
    period = 2 * np.pi / scenario.length_protocol().omega
    show = traces[0].window(0.0, (kept[-1] + 1) * period)
    for ax, name in zip(axes[0, 2:], extra_names, strict=True):
        ax.plot(show.t, show.extra[name], lw=0.8)
        if kept[0] > 0:
            ax.axvspan(0, kept[0] * period, color="0.9", label="transient (dropped)")
            ax.legend(fontsize=7)
        ax.set_xlabel("time t (model time)")
        ax.set_ylabel(name)
    fig.suptitle(f"{scenario.name}: W = {ctx.metrics['net_work_mean']:.4g} per cycle")
    ctx.save_figure("loops", fig)
