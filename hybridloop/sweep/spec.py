"""A sweep's axes expanded into points: ``--over``, ``[sweep.set]``, the grid or zip of the
axes, or a sampled design (Latin hypercube, Sobol').

The table's shape is checked with the schema (``scenario.sweep_table``).

Each point is the scenario with its overrides applied and validated exactly like ``--set``
values, so a bad point is an error before anything runs, naming the point and the key.
A sampled design is drawn once, by the planner, from the design's seed alone: the points
are the same whatever runs them (workers, threads, a resumed sweep).
"""

from __future__ import annotations

import ast
import copy
import itertools
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import ScenarioError
from ..core.random import unit_design
from ..scenario.sweep_table import (
    BINARY,
    FUNCTIONS,
    MAX_POINTS,
    SAMPLED,
    axis_values,
    parse_expression,
)

_TOP_SCENARIO_KEYS = ("name", "description", "seed")


@dataclass(frozen=True)
class Axis:
    """One swept key and its value at each of its places; a sampled axis also keeps the
    bounds and scale it was drawn between (its values are then the design's column, one per
    point, in point order)."""

    key: str
    values: tuple[Any, ...]
    bounds: tuple[float, float] | None = None
    scale: str = "linear"

    @property
    def is_variable(self) -> bool:
        """A dotless name that is no scenario key: used only by ``[sweep.set]``."""
        return "." not in self.key and self.key not in _TOP_SCENARIO_KEYS


_RANGE_TEXT = re.compile(r"^\s*([-+0-9.eE]+)\s*:\s*([-+0-9.eE]+)\s*:\s*(\d+)\s*$")


def parse_over(item: str) -> tuple[str, tuple[Any, ...]]:
    """``--over KEY=a:b:n`` (evenly spaced, ends included) or ``KEY=v1,v2,...`` (TOML values;
    a value that is not TOML is a string)."""
    from ..scenario.load import parse_override, toml_value

    key, sep, text = item.partition("=")
    key = key.strip()
    if not sep or not key or not text.strip() or any(not p for p in key.split(".")):
        raise ScenarioError(f"--over expects KEY=START:STOP:NUM or KEY=V1,V2,..., got {item!r}")
    match = _RANGE_TEXT.match(text)
    if match:
        nums = [toml_value(g) for g in match.groups()[:2]]
        return key, axis_values({"start": nums[0], "stop": nums[1], "num": int(match[3])},
                                f"--over {key}")
    values = toml_value(f"[{text}]")
    if isinstance(values, list):
        return key, tuple(values)
    return key, tuple(parse_override(f"{key}={part}")[1] for part in text.split(","))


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
            return FUNCTIONS[node.func.id](*(value(a) for a in node.args))
        return BINARY[type(node.op)](value(node.left), value(node.right))

    try:
        return value(parse_expression(text, key))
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


def without_sweep(data: dict[str, Any]) -> dict[str, Any]:
    return {k: copy.deepcopy(v) for k, v in data.items() if k != "sweep"}


def scaled(unit: np.ndarray, bounds: tuple[float, float], scale: str) -> tuple[float, ...]:
    """Design values in [0, 1) mapped onto [min, max): linearly, or linearly in log."""
    lo, hi = bounds
    if scale == "log":
        values = np.exp(np.log(lo) + unit * (np.log(hi) - np.log(lo)))
    else:
        values = lo + unit * (hi - lo)
    return tuple(float(v) for v in np.clip(values, lo, hi))


def sampled_axes(axes: list[Axis], mode: str, points: int, seed: int) -> list[Axis]:
    """The axes with their values drawn: column j of the design is axis j (file order)."""
    unit = unit_design(mode, points, len(axes), seed)
    return [Axis(a.key, scaled(unit[:, j], a.bounds, a.scale), a.bounds, a.scale)
            for j, a in enumerate(axes)]


def combinations(axes: list[Axis], mode: str) -> list[tuple[Any, ...]]:
    """The points' values: the grid's product (first axis slowest), or the axes in step
    (zip, and a sampled design, whose axes hold one value per point)."""
    if mode == "zip" or mode in SAMPLED:
        return list(zip(*(a.values for a in axes), strict=True))
    count = math.prod(len(a.values) for a in axes)
    if count > MAX_POINTS:
        raise ScenarioError(f"the grid has {count:,} points (at most {MAX_POINTS:,})",
                            key="sweep")
    return list(itertools.product(*(a.values for a in axes)))


def base_dir_of(source: Path | None) -> str:
    return str((source.parent if source else Path.cwd()).resolve())
