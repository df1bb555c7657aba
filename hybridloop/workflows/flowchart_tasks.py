"""The flow chart's independent experiments as tasks: the equilibrated isometric states and,
per period, each protocol (basis A, basis B, isometric, work loop, small-amplitude bases).

A task gets the scenario as its resolved TOML text (never a Python object), so it means the
same in this process and on a Dask worker (``hybridloop run --scheduler/--workers``). Every
protocol starts from the equilibrated state and draws from its own counter-based stream
(``seed_key(seed, purpose)``, purpose from the period and the protocol's name), so its
result depends only on the scenario, the seed and that state: not on where it runs, the
number of workers or the order of completion.
"""

from __future__ import annotations

import functools
import math
import time
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..core.progress import QUIET, Progress
from ..core.protocol import ConstantStimulus, IsometricLength, PulseTrain, SineLength
from ..core.random import replica_seed
from ..core.trace import Trace
from ..loops.steady import detect_steady
from ..scenario.load import Scenario
from ..scenario.specs.flowchart import averaged_cycles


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
    """One protocol: per-replica phase-averaged force (replicas × phases) and its trace;
    ``cycles``: the replica-mean force of each averaged cycle (cycles × phases, the last
    ones every replica has), which the export writes."""

    force: np.ndarray
    length: np.ndarray
    attached: np.ndarray
    transient: int
    reached: bool
    trace: Trace
    cycles: np.ndarray | None = None

    @property
    def mean(self) -> np.ndarray:
        return self.force.mean(axis=0)

    @property
    def sem(self) -> np.ndarray:
        r = self.force.shape[0]
        return self.force.std(axis=0, ddof=1) / math.sqrt(r) if r > 1 else 0 * self.mean


def protocols(setup: Setup, spec: dict, period: float) -> dict[str, tuple]:
    """(length, stimulus) of each protocol at ``period``, in the order they are written."""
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
    return runs


@functools.lru_cache(maxsize=1)  # one run's tasks share one text; a model holds caches
def scenario_model(text: str, source: str | None):
    """The scenario and its model, built once per process (a worker runs many tasks)."""
    from ..core.runtime import prefer, scenario_arch
    from ..scenario.load import scenario_from_text

    # the client checked the resources before it sent the text
    scenario = scenario_from_text(text, source=Path(source) if source else None,
                                  resources=False)
    prefer(arch=scenario_arch(scenario))  # threads: the run's or the worker's setting
    return scenario, scenario.model()


class Equilibrated(NamedTuple):
    """An ``equilibrate_task`` result: the run's state (``EnsembleRun.state``, to ``load``)
    and the force level per sub-ensemble."""

    state: tuple
    levels: np.ndarray


class MeasureResult(NamedTuple):
    """A ``measure_task`` result: the protocol's measurement, the lines for the display
    (a worker has none of its own) and the compute seconds."""

    measured: Measured
    notes: list[str]
    seconds: float


def force_levels(equilibrated: Equilibrated) -> np.ndarray:
    """What the client needs of an ``equilibrate_task`` result: the force level per
    sub-ensemble (the state itself, N motors, goes only to the protocols' tasks)."""
    return equilibrated.levels


def equilibrate_task(text: str, source: str | None, seed: int, eps: float,
                     progress: Progress | None = None) -> Equilibrated:
    """The state at L = offset after ``model.equilibrate`` at stimulus ``eps``, and its
    force level per sub-ensemble (the mean over the pre-run's last third)."""
    scenario, model = scenario_model(text, source)
    setup = Setup.from_scenario(scenario)
    run = model.new_run(seed, setup.dt)
    trace = run.equilibrate(setup.offset, eps, model.params.equilibrate,
                            progress=progress or QUIET)
    late = trace.t >= trace.t[-1] * 2 / 3
    names = sorted(k for k in trace.extra if k.startswith("force_g")) or [None]
    level = np.array([(trace.extra[g] if g else trace.force)[late].mean() for g in names])
    return Equilibrated(run.state(), level)


def measure_task(text: str, source: str | None, period: float, label: str,
                 equilibrated: dict[int, Equilibrated], progress: Progress | None = None
                 ) -> MeasureResult:
    """Protocol ``label`` at ``period`` from ``equilibrated`` (per seed, the state at the
    protocol's starting stimulus): every replica until steady, its steady cycles
    phase-averaged."""
    started = time.perf_counter()
    scenario, model = scenario_model(text, source)
    setup, spec = Setup.from_scenario(scenario), scenario["analysis"]
    length, stimulus = protocols(setup, spec, period)[label]
    # the period each cycle advances by, 2π/ω of the protocol (it may differ from the
    # scenario's value in the last bit): the stream's purpose and the stride are keyed on it
    period = length.period
    progress = progress or QUIET
    rows, attached, lengths, transients, reached, notes, first = [], [], [], [], [], [], None
    cycles, averaged = [], averaged_cycles(spec)
    for seed in setup.seeds:
        run = model.new_run(seed, setup.dt)
        run.load(*equilibrated[seed].state)
        # each protocol is a separate experiment: its own random stream, not a shared one
        run.use_stream(purpose=2 + zlib.crc32(f"{period:.12g}:{label}".encode()))
        trace, steady, cycle = _until_steady(run, length, stimulus, spec, progress,
                                             f"T = {period:g}: {label}")
        notes.append(f"T = {period:g} {label}: steady after {cycle} of at most "
                     f"{spec['max_cycles']} cycles" if steady.reached else
                     f"T = {period:g} {label}: no steady state within {spec['max_cycles']} "
                     "cycles; the last cycles are used")
        progress.note(notes[-1])
        use = range(min(steady.transient, trace.n_cycles(length.omega) - averaged),
                    trace.n_cycles(length.omega))
        loops = [trace.loop(length.omega, c, setup.n_phase) for c in use]
        names = sorted(k for k in trace.extra if k.startswith("force_g")) or [None]
        per_cycle = np.array([[lp.extra[g] if g else lp.force for g in names] for lp in loops])
        rows.extend(np.mean(per_cycle[:, g], axis=0) for g in range(len(names)))
        cycles.append(per_cycle.mean(axis=1))  # cycles × phases: the mean of the groups
        attached.append(np.mean([lp.extra["attached"] for lp in loops], axis=0))
        lengths.append(np.mean([lp.length for lp in loops], axis=0))
        transients.append(int(use[0]))
        reached.append(steady.reached)
        first = trace if first is None else first
    stride = max(1, round(period / setup.dt / spec["trace_samples"]))
    last = min(c.shape[0] for c in cycles)  # the cycles every seed has, counted from the end
    measured = Measured(np.array(rows), np.mean(lengths, axis=0), np.mean(attached, axis=0),
                        max(transients), all(reached), _decimated(first, stride),
                        np.mean([c[-last:] for c in cycles], axis=0))
    return MeasureResult(measured, notes, time.perf_counter() - started)


def _until_steady(run, length, stimulus, spec: dict, progress: Progress, label: str):
    """Advance cycle by cycle until the steady state (force only: the attached fraction is
    not measurable in an experiment) and ``averaged_cycles`` stationary cycles are in."""
    pieces, averaged = [], averaged_cycles(spec)
    with progress.task(label, total=spec["max_cycles"]) as adv:
        for cycle in range(1, spec["max_cycles"] + 1):
            pieces.append(run.advance(length, stimulus, cycle * length.period))
            adv(1)
            trace = _join(pieces)
            steady = detect_steady(trace, length.omega, ("force",), min_tail=averaged)
            if steady.reached and cycle >= steady.transient + averaged:
                break
    return trace, steady, cycle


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
