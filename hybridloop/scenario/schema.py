"""Declarative scenario schema: fields with kinds, units, ranges and defaults; typed sections.

A section such as ``[model]`` is *typed*: its ``type`` key selects a ``Variant`` whose fields
apply. Variants are registered by spec modules (see ``scenario.catalog.py``), so each model or
analysis keeps its schema next to its own code and the README reference is generated
from the same objects (``hybridloop schema``).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from ..core.errors import ScenarioError


class _Required:
    def __repr__(self) -> str:
        return "REQUIRED"


REQUIRED: Any = _Required()
KINDS = ("float", "int", "str", "bool", "float_list", "str_list", "int_or_auto", "table",
         "path", "name")
# Common bounds, spread into Field(...): a positive number; a phase in degrees.
POSITIVE = {"lo": 0.0, "lo_open": True}
DEGREES = {"unit": "degrees", "lo": 0.0, "hi": 360.0, "hi_open": True}
_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9._-]*")
# Every scenario number is a physical quantity in model units: beyond this magnitude a
# product of two of them (a force k·ΔL, a work F·ΔL) no longer fits float64 safely.
MAGNITUDE = 1e15
NAME_MAX = 200  # file names hold 255 bytes; the run folder's temporary adds up to ~40


@dataclass(frozen=True)
class Field:
    """One scenario key. ``check`` returns the normalised value or raises ``ScenarioError``."""

    kind: str
    default: Any = REQUIRED
    doc: str = ""
    unit: str = ""
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple[Any, ...] | None = None
    fields: Mapping[str, Field] | None = None  # for kind == "table"

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"unknown field kind {self.kind!r}")

    @property
    def required(self) -> bool:
        return self.default is REQUIRED

    def expected(self) -> str:
        """What is allowed, in words: 'a number > 0', 'one of "sine", "isometric"'."""
        if self.choices is not None:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        noun = {"float": "a finite number", "int": "an integer", "str": "a string",
                "bool": "true or false", "float_list": "a non-empty list of finite numbers",
                "str_list": "a non-empty list of strings",
                "int_or_auto": "an integer or \"auto\"", "table": "a table",
                "path": "a file path (string)",
                "name": "a name of letters, digits, '.', '_' or '-' (not starting with '.' "
                        "or '-')"}[self.kind]
        bounds = []
        if self.lo is not None:
            bounds.append(f"{'>' if self.lo_open else '>='} {self.lo:g}")
        if self.hi is not None:
            bounds.append(f"{'<' if self.hi_open else '<='} {self.hi:g}")
        return noun + (" " + " and ".join(bounds) if bounds else "")

    def check(self, value: Any, key: str) -> Any:
        if value is None and self.default is None:  # an optional key left unset
            return None
        checker = getattr(self, f"_check_{self.kind}")
        return checker(value, key)

    def _fail(self, value: Any, key: str) -> ScenarioError:
        return ScenarioError(f"expected {self.expected()}, got {_show(value)}", key=key)

    def _too_large(self, value: float, key: str, where: str = "") -> ScenarioError:
        return ScenarioError(f"expected {self.expected()} of magnitude at most {MAGNITUDE:g} "
                             f"(a physical bound: products of larger values overflow the "
                             f"model's float64 arithmetic), got {value!r}{where}", key=key)

    def _in_range(self, x: float) -> bool:
        if self.lo is not None and (x < self.lo or (self.lo_open and x == self.lo)):
            return False
        return not (self.hi is not None and (x > self.hi or (self.hi_open and x == self.hi)))

    def _number(self, value: Any, key: str, integer: bool) -> float | int:
        ok_type = isinstance(value, int) if integer else isinstance(value, int | float)
        if isinstance(value, bool) or not ok_type:
            raise self._fail(value, key)
        if not integer and not math.isfinite(value):
            raise self._fail(value, key)
        if not integer and abs(value) > MAGNITUDE:
            raise self._too_large(value, key)
        if integer and abs(value) > 2**63 - 1:
            raise ScenarioError(f"expected {self.expected()} that fits in 64 bits, got an "
                                f"integer of {len(str(abs(value)))} digits", key=key)
        if not self._in_range(value):
            raise self._fail(value, key)
        return value if integer else float(value)

    def _check_float(self, value: Any, key: str) -> float:
        return self._number(value, key, integer=False)

    def _check_int(self, value: Any, key: str) -> int:
        return self._number(value, key, integer=True)

    def _check_int_or_auto(self, value: Any, key: str) -> int | str:
        return "auto" if value == "auto" else self._number(value, key, integer=True)

    def _check_str(self, value: Any, key: str) -> str:
        if not isinstance(value, str) or (self.choices is not None and value not in self.choices):
            raise self._fail(value, key)
        return value

    _check_path = _check_str

    def _check_name(self, value: Any, key: str) -> str:
        if not isinstance(value, str) or not _NAME.fullmatch(value):
            raise self._fail(value, key)
        if len(value) > NAME_MAX:  # it names the run folder: leave room for suffixes
            raise ScenarioError(f"expected a name of at most {NAME_MAX} characters (it names "
                                f"the run folder), got one of {len(value)}", key=key)
        return value

    def _check_bool(self, value: Any, key: str) -> bool:
        if not isinstance(value, bool):
            raise self._fail(value, key)
        return value

    def _check_float_list(self, value: Any, key: str) -> list[float]:
        if not isinstance(value, list) or not value:
            raise self._fail(value, key)
        for i, x in enumerate(value):
            if (isinstance(x, bool) or not isinstance(x, int | float) or not math.isfinite(x)
                    or not self._in_range(x)):
                raise ScenarioError(f"expected {self.expected()}, got {_show(x)} at index {i}",
                                    key=key)
            if abs(x) > MAGNITUDE:
                raise self._too_large(x, key, f" at index {i}")
        return [float(x) for x in value]

    def _check_str_list(self, value: Any, key: str) -> list[str]:
        if not isinstance(value, list) or not value:
            raise self._fail(value, key)
        for i, item in enumerate(value):
            if not isinstance(item, str) or not item.strip():
                raise ScenarioError(f"expected {self.expected()}, got {_show(item)} at index {i}",
                                    key=key)
        return list(value)

    def _check_table(self, value: Any, key: str) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise self._fail(value, key)
        return check_table(value, self.fields or {}, key)


def _show(value: Any) -> str:
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return repr(value)
    if isinstance(value, list):
        return "a list" if len(value) > 4 else repr(value)
    return repr(value)


def check_table(raw: Mapping[str, Any], fields: Mapping[str, Field], prefix: str) -> dict:
    """Validate one table: unknown keys, missing keys, each value; fill defaults."""
    for key in raw:
        if key not in fields:
            allowed = ", ".join(fields) or "none"
            raise ScenarioError(f"unknown key (allowed here: {allowed})", key=_join(prefix, key))
    out: dict[str, Any] = {}
    for key, spec in fields.items():
        if key in raw:
            out[key] = spec.check(raw[key], _join(prefix, key))
        elif spec.kind == "table":  # a table of defaults may be left out whole
            out[key] = check_table({}, spec.fields or {}, _join(prefix, key))
        elif spec.required:
            raise ScenarioError(f"missing required key ({spec.expected()})",
                                key=_join(prefix, key))
        else:
            out[key] = spec.default
    return out


def _join(prefix: str, key: str) -> str:
    return f"{prefix}.{key}" if prefix else key


# What a model type can do, declared once on its Variant (``capabilities``); the checks of
# the analyses and commands, the estimate and the README's model list read it from there
# (``scenario.catalog.model_types``).
CAPABILITIES = {
    "switched": "a switched system (a `SwitchedModel`): periodic orbits, the `orbit` and "
                "`work-map` analyses, `hybridloop poincare`",
    "continuation": "its periodic orbits are continued in a scenario key (`continuation` "
                    "analysis, `hybridloop continue`)",
    "flowchart": "an ensemble that is equilibrated and advanced cycle by cycle (the "
                 "`flowchart` analysis)",
}
# How ``scenario.estimate`` costs a simulation of the model: closed-form samples, switched
# integration steps, mean-field lattice steps (steps × state components) or Monte Carlo
# motor-steps.
COST_MODELS = ("closed-form", "switched", "mean-field", "monte-carlo")


@dataclass(frozen=True)
class Variant:
    """One value of a typed section's ``type`` key and the fields it brings.

    ``factory`` is an import path ``"module:callable"`` resolved only when a run needs it
    (models: ``callable(scenario) -> Model``; analyses: ``callable(scenario, ctx) -> None``).
    ``needs`` lists the sections an analysis requires; ``run_defaults`` overrides ``[run]``
    defaults for a model (e.g. its time step): a value, or ``ByModelKey`` when the default
    follows one of the model's own keys (``run_default`` reads either).
    """

    name: str
    fields: Mapping[str, Field]
    doc: str
    factory: str | None = None
    needs: tuple[str, ...] = ()
    run_defaults: Mapping[str, Any] = field(default_factory=dict)
    check: str | None = None  # optional "module:callable(resolved_section, scenario_dict)"
    # model variants only: what the model can do (keys of CAPABILITIES), how a run of it is
    # costed (one of COST_MODELS) and the size of its state, ``state_dim(scenario_dict)``
    capabilities: frozenset[str] = frozenset()
    cost: str | None = None
    state_dim: Callable[[Mapping[str, Any]], int] | None = None

    def __post_init__(self) -> None:
        unknown = set(self.capabilities) - set(CAPABILITIES)
        if unknown:
            raise ValueError(f"variant {self.name!r}: unknown capabilities {sorted(unknown)}")
        if self.cost is not None and self.cost not in COST_MODELS:
            raise ValueError(f"variant {self.name!r}: unknown cost model {self.cost!r}")


@dataclass(frozen=True)
class ByModelKey:
    """A model's default ``[run]`` value that follows one of its keys, e.g. the time step of
    its integrator: ``ByModelKey("integrator", {"lawson": 0.1, "rk4": 0.01})``."""

    key: str
    values: Mapping[str, Any]

    def __call__(self, model: Mapping[str, Any]) -> Any:
        return self.values[model[self.key]]

    def __repr__(self) -> str:
        return " or ".join(f"{v!r} ({self.key} = {k!r})" for k, v in self.values.items())


def run_default(variant: Variant, name: str, model: Mapping[str, Any]) -> Any:
    """The model variant's default of ``run.<name>`` for this validated model section."""
    default = variant.run_defaults[name]
    return default(model) if isinstance(default, ByModelKey) else default


@dataclass
class TypedSection:
    name: str
    doc: str
    variants: dict[str, Variant] = field(default_factory=dict)
    default_type: str | None = None

    def add(self, variant: Variant) -> None:
        if variant.name in self.variants:
            raise ValueError(f"[{self.name}] type {variant.name!r} registered twice")
        self.variants[variant.name] = variant

    def validate(self, raw: Any) -> dict[str, Any]:
        if not isinstance(raw, dict):
            raise ScenarioError(f"expected a table, got {_show(raw)}", key=self.name)
        type_name = raw.get("type", self.default_type)
        type_field = Field("str", choices=tuple(sorted(self.variants)))
        if type_name is None:
            raise ScenarioError(f"missing required key ({type_field.expected()})",
                                key=f"{self.name}.type")
        type_field.check(type_name, f"{self.name}.type")
        variant = self.variants[type_name]
        body = {k: v for k, v in raw.items() if k != "type"}
        return {"type": type_name, **check_table(body, variant.fields, self.name)}


SECTIONS: dict[str, TypedSection] = {
    "model": TypedSection("model", "the material or muscle model and its parameters"),
    "length": TypedSection("length", "the imposed length L(t)", default_type="sine"),
    "stimulus": TypedSection("stimulus", "the stimulus protocol", default_type="constant"),
    "analysis": TypedSection("analysis", "what the run computes, compares and plots",
                             default_type="loops"),
    "data": TypedSection("data", "recorded files to analyse", default_type="files"),
}

TOP_LEVEL: dict[str, Field] = {
    "name": Field("name", doc="short name (letters, digits, . _ -); the default run folder is "
                  "runs/<name>"),
    "description": Field("str", "", doc="one line shown by `hybridloop list`"),
    "seed": Field("int", 0, lo=0, doc="root of every random stream (counter-based)"),
}

RUN_FIELDS: dict[str, Field] = {
    "dt": Field("float", 0.01, "integration or Monte Carlo time step", "model time", lo=0,
                lo_open=True),
    "cycles": Field("int", 10, "length cycles simulated after any equilibration", lo=1),
    "discard": Field("int_or_auto", 0,
                     "leading cycles dropped as transient; \"auto\" detects the periodic "
                     "steady state at the Poincaré section", lo=0),
    "replicas": Field("int", 1, "independent runs (seeds derived from `seed`) for error bars",
                      lo=1),
    "samples_per_cycle": Field("int", 256, "phase grid of loops and compared curves", lo=8),
    "arch": Field("str", "cpu", "Taichi backend", choices=("cpu", "gpu", "cuda", "vulkan")),
}
