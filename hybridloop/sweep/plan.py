"""A sweep's plan: the base scenario as resolved text, the axes and every validated point.

What travels to a worker is text and plain values (``Point.task``), never Python objects:
the worker parses the base text, applies the point's overrides and validates, exactly as
the planner did, so a point means the same everywhere.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import ScenarioError
from ..scenario import load
from ..scenario.load import Scenario, dump_toml
from ..scenario.sweep_table import SAMPLED, check_sweep, flatten, sample_bounds, sweep_parts
from .spec import (
    Axis,
    base_dir_of,
    combinations,
    evaluate,
    expression_names,
    parse_over,
    sampled_axes,
    without_sweep,
)


@dataclass(frozen=True)
class Point:
    index: int
    values: dict[str, Any]      # every axis (variables included) → its value here
    overrides: dict[str, Any]   # scenario key → value (axes, [sweep.set] keys, seed)
    seed: int

    def describe(self) -> str:
        return ", ".join(f"{k} = {_short(v)}" for k, v in self.values.items())


@dataclass
class SweepPlan:
    name: str
    source: Path | None
    base_text: str
    base_dir: str
    mode: str
    seeds: str
    axes: list[Axis]
    derived: dict[str, Any]
    points: list[Point] = field(default_factory=list)
    design: dict[str, int] | None = None  # a sampled sweep's {"points": N, "seed": s}

    @property
    def sampled(self) -> bool:
        """A Latin hypercube or Sobol' design: scattered points, no grid."""
        return self.mode in SAMPLED

    def folder(self, point: Point) -> str:
        width = max(4, len(str(len(self.points) - 1)))
        return f"p{point.index:0{width}d}"

    def scenario(self, point: Point) -> Scenario:
        return scenario_from_text(self.base_text, point.overrides, self.base_dir, self.name)

    def task(self, point: Point, threads: int | None) -> dict[str, Any]:
        return {"index": point.index, "text": self.base_text, "overrides": point.overrides,
                "base_dir": self.base_dir, "name": self.name, "threads": threads}


def scenario_from_text(text: str, overrides: dict[str, Any], base_dir: str,
                       name: str) -> Scenario:
    """The point's scenario: base text + overrides, validated like ``--set`` values (the
    resource limits of ``scenario.estimate`` included), as ``scenario.load`` reads any text;
    it stands for ``<base_dir>/<name>.toml`` (relative paths are taken from there)."""
    return load.scenario_from_text(text, source=Path(base_dir) / f"{name}.toml",
                                   overrides=overrides)


def point_seed(seed: int, index: int) -> int:
    """Seed of point ``index`` under ``seeds = "independent"`` (counter-based, so it does not
    depend on which worker runs the point or when; distinct from the replica seeds)."""
    return int(np.random.SeedSequence([seed, 0x5357, index]).generate_state(1)[0])


def plan_sweep(scenario: Scenario, over: list[str] | None = None) -> SweepPlan:
    """Every point of the scenario's ``[sweep]`` with ``--over`` axes; each one validated."""
    where = str(scenario.source) if scenario.source else None
    table = scenario.data.get("sweep") or check_sweep({})
    mode, seeds, file_axes, derived = sweep_parts(table)
    axes = {k: tuple(v) for k, v in file_axes.items()} if mode not in SAMPLED else {
        k: (v["min"], v["max"], v["scale"]) for k, v in file_axes.items()}
    for item in over or []:
        key, values = parse_over(item)
        if mode in SAMPLED:  # --over KEY=MIN,MAX: the axis's bounds, on a linear scale
            try:
                values = sample_bounds(list(values), f"--over {key}", mode)
            except ScenarioError as exc:
                raise ScenarioError(f"{exc.message} (--over KEY=MIN,MAX)", key=exc.key,
                                    file=where) from None
        axes[key] = values  # replaces the file's axis of that key, or adds one (fastest)
    if not axes:
        raise ScenarioError("a sweep needs at least one axis: a [sweep] table in the file or "
                            "--over KEY=VALUES", file=where, key="sweep")
    if mode == "zip" and len({len(v) for v in axes.values()}) > 1:
        sizes = ", ".join(f"{k}: {len(v)}" for k, v in axes.items())
        raise ScenarioError(f"zip needs axes of equal length, got {sizes}", file=where,
                            key="sweep.mode")
    if mode in SAMPLED:
        design = {"points": table["points"], "seed": table["seed"]}
        plan_axes = sampled_axes([Axis(k, (), (lo, hi), scale)
                                  for k, (lo, hi, scale) in axes.items()], mode, **design)
    else:
        design, plan_axes = None, [Axis(k, v) for k, v in axes.items()]
    base = without_sweep(scenario.data)
    plan = SweepPlan(scenario.name, scenario.source, dump_toml(base),
                     base_dir_of(scenario.source), mode, seeds, plan_axes, dict(derived),
                     design=design)
    _check_axes(plan, where)
    scalars = flatten(base, "")  # every scalar of the resolved scenario by dotted key
    for index, combo in enumerate(combinations(plan.axes, plan.mode)):
        point = _point(plan, index, combo, scalars, where)
        try:
            plan.scenario(point)
        except ScenarioError as exc:
            raise ScenarioError(f"sweep point {index} ({point.describe()}): {exc.message}",
                                key=exc.key, file=where) from None
        plan.points.append(point)
    return plan


def _check_axes(plan: SweepPlan, where: str | None) -> None:
    used = set().union(*(expression_names(e) for e in plan.derived.values()))
    for axis in plan.axes:
        if axis.is_variable and axis.key not in used:
            raise ScenarioError("not a scenario key (a dotted key such as \"stimulus.on\") and "
                                "no [sweep.set] expression uses it", file=where,
                                key=f"sweep.{axis.key}")
        if axis.key == "seed" and plan.seeds == "independent":
            raise ScenarioError("an axis over seed contradicts seeds = \"independent\"",
                                file=where, key="sweep.seed")
    clash = [k for k in plan.derived if k in {a.key for a in plan.axes}]
    if clash:
        raise ScenarioError("set both as an axis and by [sweep.set]", file=where,
                            key=f"sweep.set.{clash[0]}")


def _point(plan: SweepPlan, index: int, combo: tuple, scalars: dict[str, Any],
           where: str | None) -> Point:
    values = {a.key: v for a, v in zip(plan.axes, combo, strict=True)}
    overrides = {k: v for k, v in values.items()
                 if not next(a for a in plan.axes if a.key == k).is_variable}
    names = {**scalars, **values}
    for key, expr in plan.derived.items():
        try:
            overrides[key] = names[key] = evaluate(expr, names, f"sweep.set.{key}")
        except ScenarioError as exc:
            raise ScenarioError(f"sweep point {index}: {exc.message}", key=exc.key,
                                file=where) from None
    seed = scalars["seed"] if "seed" not in overrides else overrides["seed"]
    if plan.seeds == "independent":
        seed = overrides["seed"] = point_seed(scalars["seed"], index)
    return Point(index, values, overrides, int(seed))


def _short(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:g}"
    return repr(value) if isinstance(value, str) else str(value)


def axis_number(value: Any) -> float | None:
    """A value's place on a plotted axis: a number, or the element of a one-element list
    (``analysis.periods = [[10.0], [40.0]]``); None when it has none."""
    if isinstance(value, list) and len(value) == 1:
        value = value[0]
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    return float(value)
