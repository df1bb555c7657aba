"""The ``[sweep]`` table: axes over scenario keys, expanded into validated points.

::

    [sweep]
    mode = "grid"                 # "grid": every combination (first axis slowest); "zip"
    seeds = "common"              # "common": every point uses `seed`; "independent"
    "stimulus.on" = [0.0, 90.0, 180.0, 270.0]           # a list of values, or
    "model.E" = { start = 0.5, stop = 2.0, num = 7 }    # evenly spaced (scale = "log")
    duration = [45.0, 90.0]       # a dotless name that is no scenario key: a variable
    [sweep.set]                   # keys computed per point from the axes
    "stimulus.off" = "(stimulus.on + duration) % 360"

Each point is the scenario with its overrides applied and validated exactly like ``--set``
values, so a bad point is an error before anything runs, naming the point and the key.
"""

from __future__ import annotations

import ast
import copy
import itertools
import math
import operator
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import ScenarioError

RESERVED = ("mode", "seeds", "set")
_RANGE_KEYS = ("start", "stop", "num", "scale")
_TOP_SCENARIO_KEYS = ("name", "description", "seed")
MAX_POINTS = 100_000


@dataclass(frozen=True)
class Axis:
    key: str
    values: tuple[Any, ...]

    @property
    def is_variable(self) -> bool:
        """A dotless name that is no scenario key: used only by ``[sweep.set]``."""
        return "." not in self.key and self.key not in _TOP_SCENARIO_KEYS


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
    derived = _flatten(derived, "")
    for key, expr in derived.items():
        if not isinstance(expr, str | int | float) or isinstance(expr, bool):
            raise ScenarioError(f"expected an arithmetic expression (string), got {expr!r}",
                                key=f"sweep.set.{key}")
        if isinstance(expr, str):
            _parse_expression(expr, f"sweep.set.{key}")
    axes = {}
    for key, spec in _flatten({k: v for k, v in raw.items() if k not in RESERVED}, "",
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


def _flatten(table: dict, prefix: str, ranges: bool = False) -> dict[str, Any]:
    """``{"stimulus": {"on": [...]}}`` (unquoted dotted keys) → ``{"stimulus.on": [...]}``."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        name = f"{prefix}.{key}" if prefix else key
        if isinstance(value, dict) and not (ranges and _is_range(value)):
            out.update(_flatten(value, name, ranges))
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


_RANGE_TEXT = re.compile(r"^\s*([-+0-9.eE]+)\s*:\s*([-+0-9.eE]+)\s*:\s*(\d+)\s*$")


def parse_over(item: str) -> tuple[str, tuple[Any, ...]]:
    """``--over KEY=a:b:n`` (evenly spaced, ends included) or ``KEY=v1,v2,...`` (TOML values;
    a value that is not TOML is a string)."""
    from ..scenario.load import parse_override, tomllib

    key, sep, text = item.partition("=")
    key = key.strip()
    if not sep or not key or not text.strip() or any(not p for p in key.split(".")):
        raise ScenarioError(f"--over expects KEY=START:STOP:NUM or KEY=V1,V2,..., got {item!r}")
    match = _RANGE_TEXT.match(text)
    if match:
        nums = [tomllib.loads(f"v = {g}")["v"] for g in match.groups()[:2]]
        return key, axis_values({"start": nums[0], "stop": nums[1], "num": int(match[3])},
                                f"--over {key}")
    try:
        return key, tuple(tomllib.loads(f"v = [{text}]")["v"])
    except tomllib.TOMLDecodeError:
        return key, tuple(parse_override(f"{key}={part}")[1] for part in text.split(","))


_BINARY = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
           ast.Div: operator.truediv, ast.Mod: operator.mod, ast.FloorDiv: operator.floordiv,
           ast.Pow: operator.pow}
_FUNCTIONS = {"min": min, "max": max, "abs": abs, "round": round, "int": int, "float": float}


def _parse_expression(text: str, key: str) -> ast.Expression:
    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError:
        raise ScenarioError(f"not an arithmetic expression: {text!r}", key=key) from None
    for node in ast.walk(tree):
        allowed = (ast.Expression, ast.BinOp, ast.UnaryOp, ast.USub, ast.UAdd, ast.Constant,
                   ast.Name, ast.Attribute, ast.Load, ast.Call, *_BINARY)
        if not isinstance(node, allowed) or (
                isinstance(node, ast.Call) and not (isinstance(node.func, ast.Name)
                                                    and node.func.id in _FUNCTIONS)):
            raise ScenarioError(f"only numbers, names, + - * / // % ** and "
                                f"{', '.join(_FUNCTIONS)} are allowed: {text!r}", key=key)
    return tree


def evaluate(text: str | int | float, names: dict[str, Any], key: str) -> Any:
    """Value of a ``[sweep.set]`` expression; dotted names read the point, then the scenario."""
    if not isinstance(text, str):
        return text
    used: set[str] = set()

    def value(node: ast.AST) -> Any:
        if isinstance(node, ast.Expression):
            return value(node.body)
        if isinstance(node, ast.Constant):
            return node.value
        if isinstance(node, ast.Name | ast.Attribute):
            name = _dotted(node)
            if name not in names:
                raise ScenarioError(f"{text!r}: no axis or scenario value {name!r}", key=key)
            used.add(name)
            return names[name]
        if isinstance(node, ast.UnaryOp):
            return -value(node.operand) if isinstance(node.op, ast.USub) else value(node.operand)
        if isinstance(node, ast.Call):
            return _FUNCTIONS[node.func.id](*(value(a) for a in node.args))
        return _BINARY[type(node.op)](value(node.left), value(node.right))

    try:
        return value(_parse_expression(text, key))
    except (TypeError, ZeroDivisionError, OverflowError) as exc:
        raise ScenarioError(f"{text!r}: {exc}", key=key) from None


def _dotted(node: ast.AST) -> str:
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        return f"{_dotted(node.value)}.{node.attr}"
    raise ScenarioError("only dotted names may be read")


def expression_names(text: Any) -> set[str]:
    if not isinstance(text, str):
        return set()
    tree = ast.parse(text, mode="eval")
    return {_dotted(n) for n in ast.walk(tree)
            if isinstance(n, ast.Name | ast.Attribute) and not _inside_attribute(n, tree)
            and not _is_function(n, tree)}


def _inside_attribute(node: ast.AST, tree: ast.AST) -> bool:
    return any(isinstance(p, ast.Attribute) and p.value is node for p in ast.walk(tree))


def _is_function(node: ast.AST, tree: ast.AST) -> bool:
    return any(isinstance(p, ast.Call) and p.func is node for p in ast.walk(tree))


def flat_values(data: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Every scalar of a resolved scenario by its dotted key."""
    out: dict[str, Any] = {}
    for key, value in data.items():
        name = f"{prefix}.{key}" if prefix else key
        if isinstance(value, dict):
            out.update(flat_values(value, name))
        else:
            out[name] = value
    return out


def without_sweep(data: dict[str, Any]) -> dict[str, Any]:
    return {k: copy.deepcopy(v) for k, v in data.items() if k != "sweep"}


def combinations(axes: list[Axis], mode: str) -> list[tuple[Any, ...]]:
    if mode == "zip":
        return list(zip(*(a.values for a in axes), strict=True))
    count = math.prod(len(a.values) for a in axes)
    if count > MAX_POINTS:
        raise ScenarioError(f"the grid has {count:,} points (at most {MAX_POINTS:,})",
                            key="sweep")
    return list(itertools.product(*(a.values for a in axes)))


def base_dir_of(source: Path | None) -> str:
    return str((source.parent if source else Path.cwd()).resolve())
