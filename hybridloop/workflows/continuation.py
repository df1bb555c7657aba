"""The ``continuation`` analysis: a branch of spliced periodic orbits against one scenario key.

``scenario_family`` turns a scenario and a dotted key into a ``Family`` (the system at each
parameter value, the Poincaré section, whether the key reaches the vector field). The
section is the switch-on plane φ_A, except when φ_A itself moves alone (then φ_B); with
``fixed_duty`` both planes move and the section moves with φ_A. The run writes
``tables/branch.csv`` (one row per branch point), ``metrics.branch_points`` and
``metrics.special_points``, and the figures of ``figures.continuation``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..core.errors import HybridloopError
from ..scenario.load import Scenario
from ..switched.branch import Branch, Settings
from ..switched.continuation import continue_branch, period_two_branch
from ..switched.integrate import integrate
from ..switched.sensitivity import Family
from .runner import RunContext

_PHASE_KEYS = ("stimulus.on", "stimulus.off")


def scenario_family(scenario: Scenario, key: str, fixed_duty: bool = False) -> Family:
    """The family ``p ↦ system`` of the scenario with ``key = p`` (phases in degrees)."""
    base = scenario.get(key)
    if isinstance(base, bool) or not isinstance(base, int | float):
        raise HybridloopError(f"--parameter {key!r}: expected a numeric scenario key, got "
                              f"{base!r}")
    stim = scenario["stimulus"]
    duty = (stim.get("off", 0.0) - stim.get("on", 0.0)) % 360.0 if fixed_duty else None
    cache: dict[float, object] = {}

    def make(p: float):
        if p not in cache:
            if len(cache) > 64:
                cache.clear()
            cache[p] = _system(scenario, key, p, duty)
        return cache[p]

    pulse = stim["type"] == "pulse-train"

    def section(p: float) -> float:
        if not pulse:
            return 0.0
        if fixed_duty:
            return math.radians(p)
        return math.radians(stim["off"] if key == "stimulus.on" else stim["on"])

    return Family(make, section, key, field_depends=key not in _PHASE_KEYS)


def _system(scenario: Scenario, key: str, p: float, duty: float | None):
    overrides = {key: p % 360.0 if key in _PHASE_KEYS else p}
    if duty is not None:
        overrides["stimulus.off"] = (p + duty) % 360.0
    try:
        sc = scenario.replace(**overrides)
    except HybridloopError as exc:
        raise HybridloopError(f"{key} = {p:.8g} is not a valid scenario value ({exc})") from None
    return sc.model().system(sc.length_protocol(), sc.stimulus_protocol())


def settings(scenario: Scenario, start: float, stop: float, **given) -> Settings:
    """Step controls from ``[analysis]`` (when it is a continuation) with their defaults."""
    an = scenario["analysis"] if scenario["analysis"]["type"] == "continuation" else {}
    span = abs(stop - start)
    step = given.get("step") or an.get("step") or span / 50
    return Settings(start, stop, step, given.get("min_step") or an.get("min_step") or step * 1e-4,
                    given.get("max_step") or an.get("max_step") or max(step, span / 10),
                    int(given.get("max_points") or an.get("max_points", 200)),
                    dt=scenario["run"]["dt"], newton_tol=an.get("newton_tol", 1e-11))


class Continued(NamedTuple):
    """A computed continuation: what the run folder and ``hybridloop continue`` report."""

    family: Family  # the system at each parameter value and the section
    branch: Branch
    period_two: Branch | None  # the period-2 branch from the first period doubling, if asked


def compute(scenario: Scenario, key: str, st: Settings, *, fixed_duty: bool = False,
            period_two: bool = False) -> Continued:
    """The branch of ``key`` over ``st`` (and the period-2 branch with ``period_two``)."""
    family = scenario_family(scenario, key, fixed_duty)
    system = family.make(st.start)
    x0 = scenario.model().initial_state(system)
    branch = continue_branch(family, x0, st)
    second = None
    doublings = [s for s in branch.special if s.kind == "period-doubling"]
    if period_two and doublings:
        second = period_two_branch(family, branch, doublings[0], st)
    return Continued(family, branch, second)


def branch_table(branch: Branch) -> tuple[list[str], list[list]]:
    """Header and rows of ``branch.csv`` (multipliers as re/im column pairs)."""
    n = max(pt.multipliers.size for pt in branch.points)
    header = [branch.parameter, "net_work", "mean_power", "max_abs_multiplier",
              *[f"mu{i + 1}_{part}" for i in range(n) for part in ("re", "im")],
              "stable", "special", "cycles"]
    rows = []
    for pt in branch.points:
        mu = [v for m in pt.multipliers for v in (float(m.real), float(m.imag))]
        rows.append([pt.p, pt.work, pt.mean_power, pt.max_abs_multiplier, *mu,
                     int(pt.stable), pt.special, branch.cycles])
    return header, rows


def branch_json(branch: Branch) -> dict:
    """Branch points, special points and the stop reason as JSON-ready data."""
    def point(pt):
        return {"parameter": pt.p, "net_work": pt.work, "mean_power": pt.mean_power,
                "max_abs_multiplier": pt.max_abs_multiplier, "stable": pt.stable,
                "multipliers": [[float(m.real), float(m.imag)] for m in pt.multipliers],
                "state": [float(v) for v in pt.x], "special": pt.special}

    return {"parameter": branch.parameter, "cycles": branch.cycles,
            "stop_reason": branch.stop_reason, "events": list(branch.signature),
            "branch_points": [point(pt) for pt in branch.points],
            "special_points": [{"type": s.kind, "parameter": s.point.p,
                                "net_work": s.point.work, "mean_power": s.point.mean_power,
                                "multipliers": [[float(m.real), float(m.imag)]
                                                for m in s.point.multipliers]}
                               for s in branch.special]}


def work_loop(family: Family, pt, dt: float, cycles: int = 1, n: int = 256):
    """(L, F) of the branch point's periodic orbit over ``cycles`` cycles from its section."""
    system = family.make(pt.p)
    t0 = float(np.mod(family.section(pt.p), 2 * np.pi)) / system.omega
    T = cycles * system.period
    times = t0 + T * np.arange(n * cycles) / (n * cycles)
    sol = integrate(system, pt.x, t0, t0 + T, dt=dt, mode=system.mode_before(t0), samples=times)
    return system.length(sol.t), sol.force


def continuation(scenario: Scenario, ctx: RunContext) -> None:
    """Run the analysis: the branch (and the period-2 branch), table, metrics, figures."""
    from ..figures.continuation import branch_figure, loops_figure
    from ..scenario.units import key_unit

    an = scenario["analysis"]
    st = settings(scenario, an["start"], an["stop"])
    ctx.progress.note(f"continuation of {an['parameter']} from {an['start']:g} to "
                      f"{an['stop']:g}")
    family, branch, second = compute(scenario, an["parameter"], st,
                                     fixed_duty=an["fixed_duty"], period_two=an["period_two"])
    files = ["tables/branch.csv"]
    _write_csv(ctx, files[0], *branch_table(branch))
    out = branch_json(branch)
    ctx.metrics.update({"parameter": an["parameter"], "stop_reason": branch.stop_reason,
                        "events": out["events"], "special_points": out["special_points"],
                        "branch_points": out["branch_points"]})
    if second is not None:
        _write_csv(ctx, "tables/branch_period2.csv", *branch_table(second))
        files.append("tables/branch_period2.csv")
        ctx.metrics["period_two"] = branch_json(second)
    ctx.metrics["files"] = files
    unit = key_unit(scenario, an["parameter"])
    ctx.save_figure("branch", branch_figure(branch, second, scenario.name, unit))
    if an["loops"]:
        picks = _loop_points(branch, an["loops"])
        loops = [(pt, *work_loop(family, pt, st.dt)) for pt in picks]
        ctx.save_figure("work_loops", loops_figure(loops, branch.parameter, scenario.name,
                                                   unit))


def _loop_points(branch: Branch, count: int) -> list:
    pts = branch.points
    idx = np.unique(np.round(np.linspace(0, len(pts) - 1, min(count, len(pts)))).astype(int))
    return [pts[i] for i in idx]


def _write_csv(ctx: RunContext, rel: str, header: list[str], rows: list[list]) -> None:
    def cell(v):
        return f"{v:.12g}" if isinstance(v, float) else str(v)

    ctx.write_table(rel, header, ([cell(v) for v in row] for row in rows), line_end="\n")
