"""Resource estimates of a scenario, made at validation before any work starts.

The estimate counts what a run holds and does, from the resolved scenario alone:

* **memory**: the traces held at once (time steps kept × columns × 8 bytes, every replica),
  the phase-grid loops, the crossbridge ensemble (``MOTOR_BYTES`` per motor) and the
  switched batch (systems × state copies);
* **work**: motor-steps (crossbridge: motors × time steps), integration steps (switched
  models: RK4 or exact-segment steps, summed over every orbit and copy) and samples
  (closed-form materials, phase grids);
* **time**: work divided by the throughputs in ``THROUGHPUT``, plus the fixed time of a
  run (start-up, kernel load, figures), measured on the 2-core development machine
  (docs/reliability.md gives the commands; docs/validation.md compares estimates with
  measured runs): a scale, not a promise.

The rule (``check_resources``): a scenario is refused, with one line naming the keys that
drive the estimate, when its memory exceeds the machine's physical memory or its
estimated time exceeds ``MAX_SECONDS`` (30 days); ``--force`` (``force=True``) runs it
anyway. Limits no machine can lift are refused even with ``--force``: more motors than
Taichi's 32-bit indices address, more time steps than float64 time counts exactly (2^53).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

from ..core.errors import ScenarioError

# Per second on the 2-core development machine (docs/reliability.md gives the commands and
# docs/validation.md the runs they were checked against):
THROUGHPUT = {
    "motor-steps": 2.0e8,        # Taichi crossbridge kernel, 2 threads
    "motor-steps (numpy)": 1.4e7,  # its vectorised NumPy twin
    "time steps": 1.5e4,         # the Monte Carlo's host work per time step (launch, sums)
    "lattice steps": 4.0e7,      # mean-field batch: steps × columns × state components
    "lattice steps (numpy)": 4.0e6,  # its NumPy reference
    "mean-field steps": 6.7e3,   # the mean field's host work per step (launch, tables)
    "integration steps": 2.0e6,  # switched models, per state copy
    "samples": 5.0e6,            # closed-form materials and phase grids (NumPy)
    "cycle loops": 115.0,        # one cycle cut out, resampled and reduced (Python, per cycle)
    # one leave-one-out fold fit (least squares over the other loops): 156 and 217 per second
    # on examples/own_recordings/leave_one_out and examples/workloopR_duration (2026-12-21)
    "fold fits": 180.0,
    "mean-field column steps": 630.0,  # one mean-field column, NumPy Lawson step (one call)
    "steady states": 2.2,        # a mean-field lattice's tables and its isometric Newton
    # the isotonic clamp's host work per one-step call (fitting.isotonic), fitted to the
    # runs of docs/characterize.md ("Cost estimate")
    "clamp steps (mean field)": 1500.0,
    "clamp steps (Monte Carlo)": 350.0,
    "fixed seconds": 1.0,        # start-up, kernel load, figures (cost_models.fixed_seconds)
}
MOTOR_BYTES = 48  # Taichi fields + NumPy stash per crossbridge (uint8 flag, f64 strains, keys)
MAX_SECONDS = 30 * 86400.0
MAX_MOTORS = 2**31 - 1  # Taichi indexes fields with i32
MAX_STEPS = 2**53  # time = dt·k is exact in float64 only up to here


@dataclass
class Estimate:
    """What a run will hold (bytes) and do (work units), and the keys that drive it."""

    memory_bytes: float = 0.0
    work: dict[str, float] = field(default_factory=dict)
    keys: list[str] = field(default_factory=list)
    steps: float = 0.0  # the largest number of time steps of one simulation
    # an analysis that simulates a model without a cost model (cost_models._COSTS): its
    # simulation is not counted, and the estimate says so rather than a time that misleads
    uncosted: str | None = None

    def add(self, unit: str, amount: float) -> None:
        self.work[unit] = self.work.get(unit, 0.0) + amount

    def drive(self, *keys: str) -> None:
        """Record keys that drive the estimate (each once, in the order first met)."""
        self.keys.extend(k for k in keys if k not in self.keys)

    @property
    def seconds(self) -> float:
        return sum(amount / THROUGHPUT[unit] for unit, amount in self.work.items())

    def describe(self) -> str:
        fixed = self.work.get("fixed seconds", 0.0)
        if self.uncosted:
            return (f"no cost model for [analysis] type = {self.uncosted!r}: its simulation "
                    f"time is not estimated (start-up and figures about {_duration(fixed)})")
        work = ", ".join(f"{_count(v)} {u}" for u, v in self.work.items()
                         if v and u != "fixed seconds") or "no simulation"
        return (f"{_bytes(self.memory_bytes)} memory, {work}, about {_duration(self.seconds)}"
                + (f" (of which {_duration(fixed)} start-up and figures)" if fixed else ""))

    def to_json(self) -> dict:
        return {"memory_bytes": self.memory_bytes, "work": self.work,
                "seconds": self.seconds, "keys": list(dict.fromkeys(self.keys)),
                "uncosted": self.uncosted,
                "machine_memory_bytes": machine_memory()}


def estimate(scenario) -> Estimate:
    """The estimate of a validated ``Scenario`` (see the module docstring)."""
    from .cost_models import analysis_cost

    est = Estimate()
    analysis_cost(scenario.data, est)
    return est


def check_resources(scenario, *, force: bool = False, shown: str | None = None) -> Estimate:
    """Refuse (``ScenarioError``) a scenario beyond the machine or any sensible run; the
    message names ``shown`` (else the scenario's source)."""
    est = estimate(scenario)
    if force or _within(est):
        keys = ", ".join(dict.fromkeys(est.keys)) or "run"
    else:
        blamed = culprits(scenario.data, est)
        keys = ", ".join(blamed)
        est.keys = blamed
    where = shown or (str(scenario.source) if scenario.source else None)
    n = scenario.get("model.n") if scenario.get("model.type") == "crossbridge" else None
    if n is not None and n > MAX_MOTORS:
        raise ScenarioError(f"{n:,} motors exceed the {MAX_MOTORS:,} a Taichi field indexes "
                            "(even with --force)", key="model.n", file=where)
    if est.steps > MAX_STEPS:
        raise ScenarioError(f"{_count(est.steps)} time steps in one simulation exceed 2^53, "
                            f"beyond exact time stepping (even with --force); driven by {keys}",
                            key=est.keys[0] if est.keys else "run.dt", file=where)
    if force:
        return est
    memory = machine_memory()
    if memory and est.memory_bytes > memory:
        raise ScenarioError(f"the run would hold {_bytes(est.memory_bytes)}, more than this "
                            f"machine's {_bytes(memory)} (driven by {keys}; estimate: "
                            f"{est.describe()}); pass --force to run it anyway",
                            key=est.keys[0] if est.keys else None, file=where)
    if est.seconds > MAX_SECONDS:
        raise ScenarioError(f"the run would take about {_duration(est.seconds)}, beyond the "
                            f"{_duration(MAX_SECONDS)} limit of a sensible run (driven by "
                            f"{keys}; estimate: {est.describe()}); pass --force to run it "
                            "anyway", key=est.keys[0] if est.keys else None, file=where)
    return est


def _within(est: Estimate) -> bool:
    memory = machine_memory()
    return (not memory or est.memory_bytes <= memory) and est.seconds <= MAX_SECONDS


def culprits(data: dict, est: Estimate) -> list[str]:
    """The keys that alone bring the estimate within the limits when set to their default
    (else every key that drives it and differs from its default)."""
    import copy

    from .cost_models import analysis_cost
    from .cost_models import default_of as default

    candidates = [k for k in dict.fromkeys(est.keys) if default(data, k) not in (None,
                                                                                  _get(data, k))]
    found = []
    for key in candidates:
        trial = copy.deepcopy(data)
        section, _, name = key.rpartition(".")
        trial[section][name] = default(data, key)
        again = Estimate()
        analysis_cost(trial, again)
        if _within(again) and again.steps <= MAX_STEPS:
            found.append(key)
    return found or candidates or list(dict.fromkeys(est.keys))


def _get(data: dict, dotted: str):
    section, _, name = dotted.rpartition(".")
    return data.get(section, {}).get(name)


def machine_memory() -> float:
    """Physical memory in bytes (0 when the system does not say)."""
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return 0.0


def _bytes(n: float) -> str:
    for unit, size in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20), ("kiB", 2**10)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.0f} B"


def _count(x: float) -> str:
    if x < 1e6:
        return f"{x:,.0f}"
    exponent = int(math.floor(math.log10(x))) if math.isfinite(x) else 308
    return f"{x / 10**exponent:.2g}e{exponent}" if exponent < 300 else f"{x:.2g}"


def _duration(seconds: float) -> str:
    for unit, size in (("years", 365.25 * 86400), ("days", 86400), ("hours", 3600),
                       ("minutes", 60)):
        if seconds >= size:
            return f"{seconds / size:.3g} {unit}"
    return f"{seconds:.2g} s"
