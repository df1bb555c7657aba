"""The ``[sweep]`` table's shape: modes, seeds, axes (lists, ranges or sampled bounds),
``[sweep.set]`` expressions.

Pure checks of the scenario file, so ``validate`` runs them with the rest of the
schema; expanding the axes into points and running them is ``hybridloop.sweep``'s work.

::

    [sweep]
    mode = "grid"                 # "grid": every combination (first axis slowest); "zip"
    seeds = "common"              # "common": every point uses `seed`; "independent"
    "stimulus.on" = [0.0, 90.0, 180.0, 270.0]           # a list of values, or
    "model.E" = { start = 0.5, stop = 2.0, num = 7 }    # evenly spaced (scale = "log")
    duration = [45.0, 90.0]       # a dotless name that is no scenario key: a variable
    [sweep.set]                   # keys computed per point from the axes
    "stimulus.off" = "(stimulus.on + duration) % 360"

A sampled sweep (``mode = "lhs"`` or ``"sobol"``) draws ``points`` points of a
``scipy.stats.qmc`` design with the design's own ``seed`` (default 0; in these modes
``seed`` is no axis), each axis given by its bounds: ``[min, max]`` samples it uniformly
on a linear scale, ``{ min = .., max = .., scale = "log" }`` uniformly in its logarithm::

    [sweep]
    mode = "lhs"                  # Latin hypercube: any points >= 2; "sobol": a power of 2
    points = 32
    seed = 7
    "model.A.tau" = { min = 0.01, max = 0.1, scale = "log" }
    duration = [45.0, 270.0]
"""

from __future__ import annotations

import ast
import math
import operator
from typing import Any

import numpy as np

from ..core.errors import ScenarioError

RESERVED = ("mode", "seeds", "set", "points")
MODES = ("grid", "zip", "lhs", "sobol")
SAMPLED = ("lhs", "sobol")  # modes whose points are a design drawn between each axis's bounds
_RANGE_KEYS = ("start", "stop", "num", "scale")
_BOUND_KEYS = ("min", "max", "scale")
MAX_POINTS = 100_000
MIN_SAMPLED = 2



def check_sweep(raw: Any) -> dict[str, Any]:
    """Validate a ``[sweep]`` table's shape (not its points) and normalise it."""
    if not isinstance(raw, dict):
        raise ScenarioError("expected a table", key="sweep")
    mode = raw.get("mode", "grid")
    if mode not in MODES:
        raise ScenarioError(f"expected one of {', '.join(map(repr, MODES))}, got {mode!r}",
                            key="sweep.mode")
    seeds = raw.get("seeds", "common")
    if seeds not in ("common", "independent"):
        raise ScenarioError(f"expected one of 'common', 'independent', got {seeds!r}",
                            key="sweep.seeds")
    derived = raw.get("set", {})
    if not isinstance(derived, dict):
        raise ScenarioError("expected a table of KEY = \"expression\"", key="sweep.set")
    derived = flatten(derived, "")
    for key, expr in derived.items():
        if not isinstance(expr, str | int | float) or isinstance(expr, bool):
            raise ScenarioError(f"expected an arithmetic expression (string), got {expr!r}",
                                key=f"sweep.set.{key}")
        if isinstance(expr, str):
            parse_expression(expr, f"sweep.set.{key}")
    design: dict[str, Any] = {}
    if mode in SAMPLED:
        design = {"points": design_points(raw.get("points"), mode),
                  "seed": design_seed(raw.get("seed", 0), mode)}
    elif "points" in raw:
        raise ScenarioError(f"points = N is for mode = \"lhs\" or \"sobol\" (the points of "
                            f"mode = \"{mode}\" are its axes' values), got {raw['points']!r}",
                            key="sweep.points")
    axes: dict[str, Any] = {}
    for key, spec in flatten({k: v for k, v in raw.items() if k not in reserved(mode)}, "",
                              ranges=True).items():
        if mode in SAMPLED:
            lo, hi, scale = sample_bounds(spec, f"sweep.{key}", mode)
            axes[key] = {"min": lo, "max": hi, "scale": scale}
        else:
            axes[key] = list(axis_values(spec, f"sweep.{key}"))
    if mode == "zip" and len({len(v) for v in axes.values()}) > 1:
        sizes = ", ".join(f"{k}: {len(v)}" for k, v in axes.items())
        raise ScenarioError(f"zip needs axes of equal length, got {sizes}", key="sweep.mode")
    # the same shape as the file, so the resolved scenario.toml reads back as the same sweep
    return {"mode": mode, "seeds": seeds, **design, **axes, "set": derived}


def reserved(mode: str) -> tuple[str, ...]:
    """The ``[sweep]`` keys that are no axis: in a sampled mode ``seed`` is the design's."""
    return (*RESERVED, "seed") if mode in SAMPLED else RESERVED


def sweep_parts(table: dict[str, Any]) -> tuple[str, str, dict[str, Any], dict[str, Any]]:
    """(mode, seeds, axes, derived keys) of a table checked by ``check_sweep``: an axis is
    its list of values, or in a sampled mode its ``{min, max, scale}``."""
    axes = {k: v for k, v in table.items() if k not in reserved(table["mode"])}
    return table["mode"], table["seeds"], axes, table["set"]


def design_points(value: Any, mode: str) -> int:
    """``points`` of a sampled sweep: 2 to ``MAX_POINTS``; a power of 2 for Sobol'."""
    allowed = f"an integer from {MIN_SAMPLED} to {MAX_POINTS}"
    if value is None:
        raise ScenarioError(f"mode = \"{mode}\" needs points = N, {allowed}", key="sweep.points")
    if isinstance(value, bool) or not isinstance(value, int) or not (
            MIN_SAMPLED <= value <= MAX_POINTS):
        raise ScenarioError(f"expected {allowed}, got {value!r}", key="sweep.points")
    if mode == "sobol" and value & (value - 1):
        below = 1 << (value.bit_length() - 1)
        raise ScenarioError(f"mode = \"sobol\" needs a power of 2 (its points are balanced "
                            f"only then), got {value}: take {below} or {below * 2}, or "
                            f"mode = \"lhs\", which takes any number", key="sweep.points")
    return value


def design_seed(value: Any, mode: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ScenarioError(f"with mode = \"{mode}\", seed is the design's seed: expected an "
                            f"integer >= 0, got {value!r} (the runs' seeds: seeds = "
                            f"\"common\" or \"independent\")", key="sweep.seed")
    return value


def sample_bounds(spec: Any, key: str, mode: str) -> tuple[float, float, str]:
    """(min, max, scale) of a sampled axis: ``[min, max]`` (linear) or ``{min, max[, scale]}``
    with ``scale`` ``"linear"`` or ``"log"`` (then min > 0)."""
    shape = ("expected [min, max] (two numbers) or { min = .., max = ..[, scale = \"log\"] }"
             f": mode = \"{mode}\" samples each axis between its bounds")
    if isinstance(spec, list):
        if len(spec) != 2:
            raise ScenarioError(f"{shape}, got a list of {len(spec)} value"
                                f"{'' if len(spec) == 1 else 's'} {_brief(spec)}", key=key)
        lo, hi, scale = spec[0], spec[1], "linear"
    elif isinstance(spec, dict):
        if set(spec) - set(_BOUND_KEYS) or not {"min", "max"} <= set(spec):
            raise ScenarioError(f"{shape}, got a table with keys {', '.join(spec)}", key=key)
        lo, hi, scale = spec["min"], spec["max"], spec.get("scale", "linear")
    else:
        raise ScenarioError(f"{shape}, got {spec!r}", key=key)
    if not (_is_number(lo) and _is_number(hi)):
        raise ScenarioError(f"min and max must be finite numbers, got {lo!r}, {hi!r}", key=key)
    if lo >= hi:
        raise ScenarioError(f"expected min < max, got min = {lo!r}, max = {hi!r}", key=key)
    if scale not in ("linear", "log"):
        raise ScenarioError(f"scale must be 'linear' or 'log', got {scale!r}", key=key)
    if scale == "log" and lo <= 0:
        raise ScenarioError(f"a log scale needs min > 0, got min = {lo!r}", key=key)
    return float(lo), float(hi), scale


def _brief(values: list) -> str:
    text = repr(values)
    return text if len(text) <= 60 else text[:57] + "...]"


def flatten(table: dict, prefix: str, ranges: bool = False) -> dict[str, Any]:
    """``{"stimulus": {"on": [...]}}`` (unquoted dotted keys) → ``{"stimulus.on": [...]}``."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        name = f"{prefix}.{key}" if prefix else key
        if isinstance(value, dict) and not (ranges and _is_range(value)):
            out.update(flatten(value, name, ranges))
        else:
            out[name] = value
    return out


def _is_range(value: dict) -> bool:
    """A range ``{start, stop, num}`` or a sampled axis's ``{min, max}``: one axis, no
    nested keys (no scenario key is named start, stop, num, min or max)."""
    return any(k in value for k in ("start", "stop", "num", "min", "max"))


def axis_values(spec: Any, key: str) -> tuple[Any, ...]:
    """A list as given, or ``{start, stop, num[, scale]}`` evenly spaced (integers when the
    ends are integers and the step is whole)."""
    if isinstance(spec, list):
        if not spec:
            raise ScenarioError("expected a non-empty list of values", key=key)
        return tuple(spec)
    if not isinstance(spec, dict):
        raise ScenarioError(f"expected a list of values or a table {{start, stop, num}}, "
                            f"got {spec!r}", key=key)
    unknown = [k for k in spec if k not in _RANGE_KEYS]
    missing = [k for k in ("start", "stop", "num") if k not in spec]
    if unknown or missing:
        hint = (" ({min, max} bounds are for mode = \"lhs\" or \"sobol\")"
                if {"min", "max"} & set(spec) else "")
        raise ScenarioError(f"a range is {{start, stop, num[, scale]}}, got keys "
                            f"{', '.join(spec)}{hint}", key=key)
    start, stop, num = spec["start"], spec["stop"], spec["num"]
    scale = spec.get("scale", "linear")
    if not all(_is_number(v) for v in (start, stop)):
        raise ScenarioError(f"start and stop must be numbers, got {start!r}, {stop!r}", key=key)
    if isinstance(num, bool) or not isinstance(num, int) or not 1 <= num <= MAX_POINTS:
        raise ScenarioError(f"num must be an integer from 1 to {MAX_POINTS}, got {num!r}",
                            key=key)
    if scale not in ("linear", "log"):
        raise ScenarioError(f"scale must be 'linear' or 'log', got {scale!r}", key=key)
    if scale == "log":
        if start <= 0 or stop <= 0:
            raise ScenarioError("a log range needs start, stop > 0", key=key)
        return tuple(float(x) for x in np.geomspace(start, stop, num))
    if isinstance(start, int) and isinstance(stop, int) and (
            num == 1 or (stop - start) % (num - 1) == 0):
        step = 0 if num == 1 else (stop - start) // (num - 1)
        return tuple(start + i * step for i in range(num))
    return tuple(float(x) for x in np.linspace(start, stop, num))


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


BINARY = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
           ast.Div: operator.truediv, ast.Mod: operator.mod, ast.FloorDiv: operator.floordiv,
           ast.Pow: operator.pow}
FUNCTIONS = {"min": min, "max": max, "abs": abs, "round": round, "int": int, "float": float}

# The reference's rows of [sweep] (``scenario.reference``): key, default, meaning.
REFERENCE = (
    ("mode", '"grid"', '"grid": every combination of the axes\' values, first axis slowest; '
     '"zip": the axes in step (equal lengths); "lhs": a Latin hypercube of `points` points '
     "between each axis's bounds (each axis has one point in each of its `points` equal "
     'bins); "sobol": a scrambled Sobol\' sequence of `points` points (a power of 2)'),
    ("seeds", '"common"', 'the runs\' seeds: "common", every point runs with the scenario\'s '
     '`seed`; "independent", point i with a seed derived from (`seed`, i)'),
    ("points", "required with lhs, sobol", f"points of a sampled design (an integer from "
     f"{MIN_SAMPLED} to {MAX_POINTS}; a power of 2 for sobol, whose points are balanced only "
     "then); not allowed with grid, zip"),
    ("seed", "0", "with lhs, sobol: the design's seed (an integer >= 0); the same seed, points "
     "and axes (in their order) give the same points, whatever the machine or the workers "
     "(with the same SciPy). With "
     "grid, zip `seed = [...]` is an axis over the scenario's seed"),
    ("KEY", "", "an axis over the scenario key KEY (dotted, quoted: `\"stimulus.on\"`) or a "
     "variable (a dotless name that `[sweep.set]` uses). grid, zip: a list of values or "
     '`{ start, stop, num[, scale = "log"] }` (evenly spaced, ends included); lhs, sobol: '
     "`[min, max]` (sampled uniformly on a linear scale) or "
     '`{ min, max, scale = "log" }` (uniformly in the logarithm; min > 0); real-valued keys '
     "only"),
    ("set.KEY", "", "KEY computed per point: an arithmetic expression (string) of numbers, "
     "axis and scenario names, + - * / // % ** and " + ", ".join(FUNCTIONS)),
)


def parse_expression(text: str, key: str) -> ast.Expression:
    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError:
        raise ScenarioError(f"not an arithmetic expression: {text!r}", key=key) from None
    for node in ast.walk(tree):
        allowed = (ast.Expression, ast.BinOp, ast.UnaryOp, ast.USub, ast.UAdd, ast.Constant,
                   ast.Name, ast.Attribute, ast.Load, ast.Call, *BINARY)
        if not isinstance(node, allowed) or (
                isinstance(node, ast.Call) and not (isinstance(node.func, ast.Name)
                                                    and node.func.id in FUNCTIONS)):
            raise ScenarioError(f"only numbers, names, + - * / // % ** and "
                                f"{', '.join(FUNCTIONS)} are allowed: {text!r}", key=key)
    return tree


