"""The ``[sweep]`` table's shape: modes, seeds, axes (lists or ranges), ``[sweep.set]``
expressions.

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
"""

from __future__ import annotations

import ast
import math
import operator
from typing import Any

import numpy as np

from ..core.errors import ScenarioError

RESERVED = ("mode", "seeds", "set")
_RANGE_KEYS = ("start", "stop", "num", "scale")
MAX_POINTS = 100_000


def check_sweep(raw: Any) -> dict[str, Any]:
    """Validate a ``[sweep]`` table's shape (not its points) and normalise it."""
    if not isinstance(raw, dict):
        raise ScenarioError("expected a table", key="sweep")
    mode = raw.get("mode", "grid")
    if mode not in ("grid", "zip"):
        raise ScenarioError(f"expected one of 'grid', 'zip', got {mode!r}", key="sweep.mode")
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
    axes = {}
    for key, spec in flatten({k: v for k, v in raw.items() if k not in RESERVED}, "",
                              ranges=True).items():
        axes[key] = list(axis_values(spec, f"sweep.{key}"))
    if mode == "zip" and len({len(v) for v in axes.values()}) > 1:
        sizes = ", ".join(f"{k}: {len(v)}" for k, v in axes.items())
        raise ScenarioError(f"zip needs axes of equal length, got {sizes}", key="sweep.mode")
    # the same shape as the file, so the resolved scenario.toml reads back as the same sweep
    return {"mode": mode, "seeds": seeds, **axes, "set": derived}


def sweep_parts(table: dict[str, Any]) -> tuple[str, str, dict[str, list], dict[str, Any]]:
    """(mode, seeds, axes, derived keys) of a table checked by ``check_sweep``."""
    axes = {k: v for k, v in table.items() if k not in RESERVED}
    return table["mode"], table["seeds"], axes, table["set"]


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
    return any(k in value for k in ("start", "stop", "num"))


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
        raise ScenarioError(f"a range is {{start, stop, num[, scale]}}, got keys "
                            f"{', '.join(spec)}", key=key)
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


