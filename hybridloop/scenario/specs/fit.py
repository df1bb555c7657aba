"""Schema of ``[analysis] type = "fit"``: a model's parameters fitted to work loops, with
errors, identifiability and held-out predictions.

``parameters`` maps any numeric (float) key of the scenario to ``{start, min, max}``;
``targets`` (fitted) and ``holdout`` (predicted only) are lists of protocols, each the
scenario's ``[length]``/``[stimulus]`` with the overrides of its ``set``, compared with a
CSV of columns ``t`` and ``force`` (``t`` from the start of the compared cycles), with a
recording (its own length and stimulus), with a net work per cycle (``work``) or with a
steady isometric force (``isometric``). Only schema lives here.
"""

from __future__ import annotations

import math
from typing import Any

from ...core.errors import ScenarioError
from ...data.cycles import parse_keep
from ...data.units import choices
from ..schema import Field, Variant

MODELS = ("crossbridge", "crossbridge-meanfield", "hill", "maxwell", "sls")
# the forward-difference step (relative, in the scaled variable) unless analysis.step says:
# round-off sized for the deterministic models; for the Monte Carlo, whose runs share one
# seed across parameter vectors (common random numbers), a step whose force change spans
# many motors' decisions, not the one or two a tiny step flips
STEPS = {"crossbridge": 0.02}
DEFAULT_STEP = 1e-6
_BOUNDS = ("start", "min", "max")
_TARGET_KEYS = ("file", "work", "isometric", "set", "weight", "units", "scale", "keep")
_KINDS = ("file", "work", "isometric")
_QUANTITIES = ("time", "length", "force")


def _number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


class _Parameters(Field):
    """A table of ``"KEY" = {start, min, max}``: keys are checked against the scenario in
    ``check`` below, once the other sections are known."""

    def expected(self) -> str:
        return 'a table of "KEY" = { start = …, min = …, max = … }'

    def check(self, value: Any, key: str) -> Any:
        if not isinstance(value, dict):
            raise self._fail(value, key)
        out = {}
        for name, bounds in value.items():
            where = f'{key}."{name}"'
            if not isinstance(bounds, dict) or set(bounds) != set(_BOUNDS):
                raise ScenarioError("expected a table { start = …, min = …, max = … }, got "
                                    + (f"the keys {sorted(bounds)}" if isinstance(bounds, dict)
                                       else repr(bounds)), key=where)
            for b in _BOUNDS:
                if not _number(bounds[b]):
                    raise ScenarioError(f"expected a finite number, got {bounds[b]!r}",
                                        key=f"{where}.{b}")
            lo, start, hi = (float(bounds[b]) for b in ("min", "start", "max"))
            if not lo < hi:
                raise ScenarioError(f"expected min < max, got min = {lo:g}, max = {hi:g}",
                                    key=where)
            if not lo <= start <= hi:
                raise ScenarioError(f"the bounds [{lo:g}, {hi:g}] do not hold the start "
                                    f"{start:g}", key=where)
            out[name] = {"start": start, "min": lo, "max": hi}
        return out


class _Targets(Field):
    """A list of protocols: ``{file = "x.csv" | work = W, set = {KEY = value}, weight}``."""

    def expected(self) -> str:
        return "a list of tables { file = … or work = …, set = { … }, weight = … }"

    def check(self, value: Any, key: str) -> Any:
        if value == {} or value is None:
            value = []
        if not isinstance(value, list) or not all(isinstance(t, dict) for t in value):
            raise self._fail(value, key)
        out = []
        for i, target in enumerate(value):
            where = f"{key}[{i}]"
            unknown = [k for k in target if k not in _TARGET_KEYS]
            if unknown:
                raise ScenarioError(f"unknown key (allowed here: {', '.join(_TARGET_KEYS)})",
                                    key=f"{where}.{unknown[0]}")
            given = [k for k in _KINDS if k in target]
            if len(given) != 1:
                raise ScenarioError("expected one of file (a CSV of t and force, or a "
                                    "recording), work (a net work per cycle) or isometric (a "
                                    "steady isometric force)"
                                    + (f", got {' and '.join(given)}" if given else ""),
                                    key=where)
            if "file" in target and (not isinstance(target["file"], str)
                                     or not target["file"].strip()):
                raise ScenarioError(f"expected a file path (string), got {target['file']!r}",
                                    key=f"{where}.file")
            for k in ("work", "isometric"):
                if k in target and not _number(target[k]):
                    raise ScenarioError(f"expected a finite number, got {target[k]!r}",
                                        key=f"{where}.{k}")
            weight = target.get("weight", 1.0)
            if not _number(weight) or weight <= 0:
                raise ScenarioError(f"expected a finite number > 0, got {weight!r}",
                                    key=f"{where}.weight")
            overrides = target.get("set", {})
            if not isinstance(overrides, dict):
                raise ScenarioError(f"expected a table of KEY = value, got {overrides!r}",
                                    key=f"{where}.set")
            item = {"set": dict(overrides), "weight": float(weight), given[0]: (
                target[given[0]] if given[0] == "file" else float(target[given[0]]))}
            for k in ("units", "scale", "keep"):
                if k in target and "file" not in target:
                    raise ScenarioError(f"{k} belongs to a file target, not to a "
                                        f"{given[0]} target", key=f"{where}.{k}")
            if "units" in target:
                item["units"] = _units(target["units"], f"{where}.units")
            if "scale" in target:
                if "units" not in target and not target["file"].lower().endswith(".ddf"):
                    raise ScenarioError("scale converts the units a target names (or a .ddf "
                                        "names): give units = { … } too", key=f"{where}.scale")
                item["scale"] = _scale(target["scale"], f"{where}.scale")
            if "keep" in target:
                if not isinstance(target["keep"], str):
                    raise ScenarioError(f"expected a string, got {target['keep']!r}",
                                        key=f"{where}.keep")
                parse_keep(target["keep"], f"{where}.keep")
                item["keep"] = target["keep"]
            out.append(item)
        return out


def _quantity_table(value: Any, key: str) -> dict:
    """A target's ``units`` or ``scale``: a table keyed by time, length and force."""
    if not isinstance(value, dict):
        raise ScenarioError(f"expected a table {{ time = …, length = …, force = … }}, got "
                            f"{value!r}", key=key)
    for name in value:
        if name not in _QUANTITIES:
            raise ScenarioError(f"unknown key (allowed here: {', '.join(_QUANTITIES)})",
                                key=f"{key}.{name}")
    return value


def _units(value: Any, key: str) -> dict[str, str]:
    """``{time = "ms", length = "mm", force = "mN"}`` (any of them): the units of [data]'s
    table (``data.units``)."""
    for name, unit in _quantity_table(value, key).items():
        if unit not in choices(name):
            raise ScenarioError(f"expected one of {', '.join(choices(name))}, got {unit!r}",
                                key=f"{key}.{name}")
    return dict(value)


def _scale(value: Any, key: str) -> dict[str, float]:
    """``{time = …, length = …, force = …}``: one model unit in s, m, N."""
    for name, v in _quantity_table(value, key).items():
        if not _number(v) or v <= 0:
            raise ScenarioError(f"expected a finite number > 0, got {v!r}", key=f"{key}.{name}")
    return {k: float(v) for k, v in value.items()}


FIELDS = {
    "cycles": Field("int", 2, "the last length cycles of each run compared with its target "
                    "(the run is `run.cycles` cycles long)", lo=1),
    "parameters": _Parameters("table", doc='the fitted keys: "KEY" = { start, min, max } for '
                              "any numeric key of the scenario (a positive range is searched "
                              "in log)"),
    "targets": _Targets("table", doc="the fitted protocols: [[analysis.targets]] with file (CSV "
                        "t, force; t from the start of the compared cycles; or a recording, "
                        ".ddf or CSV with length and stimulus, its kept cycles `keep`), work "
                        "(net work per cycle) or isometric (steady isometric force at the "
                        "stimulus's high level), set (overrides of this protocol), weight "
                        "(default 1), units (of a file: { time, length, force } from [data]'s "
                        "units) and scale (one model unit in s, m, N)"),
    "holdout": _Targets("table", [], doc="protocols predicted by the calibrated model, not fitted "
                        "(the same form as targets)"),
    "starts": Field("int", 1, "optimiser starts: the given start, then a Latin hypercube over "
                    "the bounds", lo=1, hi=100),
    "seed": Field("int", 0, "seed of the Latin hypercube of starts", lo=0),
    "step": Field("float", None, "forward-difference step of the Jacobian, relative to "
                  "max(1, |u|) in the searched variable u (ln θ or θ); default 1e-6, 0.02 "
                  "for the Monte Carlo", lo=0.0, hi=0.5, lo_open=True),
    "max_evaluations": Field("int", 100, "most residual evaluations of one start (scipy's "
                             "max_nfev)", lo=1, hi=100_000),
}


def key_field(scenario: dict, key: str) -> Field | None:
    """The schema ``Field`` of a dotted scenario key (None if the schema has none)."""
    from ..catalog import sections
    from ..schema import RUN_FIELDS

    section, _, rest = key.partition(".")
    if section == "run":
        fields: Any = RUN_FIELDS
    elif section in ("model", "length", "stimulus") and section in scenario:
        fields = sections()[section].variants[scenario[section]["type"]].fields
    else:
        return None
    parts = rest.split(".")
    for part in parts[:-1]:
        f = fields.get(part)
        if f is None or f.kind != "table" or not f.fields:
            return None
        fields = f.fields
    return fields.get(parts[-1])


def check(analysis: dict, scenario: dict) -> None:
    """A model it runs on; every fitted key a float key of the scenario, bounds it allows;
    at least one target; every ``set`` key in the scenario."""
    model = scenario["model"]["type"]
    if model not in MODELS:
        raise ScenarioError(f"the fit runs on the models {', '.join(MODELS)}, not on "
                            f"{model!r}", key="model.type")
    if not analysis["parameters"]:
        raise ScenarioError("expected at least one fitted key", key="analysis.parameters")
    for name, bounds in analysis["parameters"].items():
        where = f'analysis.parameters."{name}"'
        f = key_field(scenario, name)
        value = _lookup(scenario, name)
        if f is None:
            raise ScenarioError(f"{name!r} is not a key of this scenario's [model], [length], "
                                "[stimulus] or [run]", key=where)
        if f.kind != "float" or value is None:
            raise ScenarioError(f"{name!r} is not a numeric (float) key: it takes "
                                f"{f.expected()}", key=where)
        for b in ("min", "max"):
            try:
                f.check(bounds[b], name)
            except ScenarioError as exc:
                raise ScenarioError(f"the bound {b} = {bounds[b]:g} is outside what {name!r} "
                                    f"allows ({f.expected()})", key=where) from exc
    if not analysis["targets"]:
        raise ScenarioError("expected at least one [[analysis.targets]]",
                            key="analysis.targets")
    for group in ("targets", "holdout"):
        for i, target in enumerate(analysis[group]):
            for name in target["set"]:
                if _lookup(scenario, name) is None or key_field(scenario, name) is None:
                    raise ScenarioError(f"{name!r} is not a key of this scenario's [model], "
                                        "[length], [stimulus] or [run]",
                                        key=f"analysis.{group}[{i}].set")
                if name in analysis["parameters"]:
                    raise ScenarioError(f"{name!r} is fitted: a target cannot set it",
                                        key=f"analysis.{group}[{i}].set")
    _check_kinds(analysis, scenario)
    if scenario["run"]["cycles"] < analysis["cycles"]:
        raise ScenarioError(f"the run has {scenario['run']['cycles']} cycles, fewer than the "
                            f"{analysis['cycles']} compared: expected run.cycles >= "
                            "analysis.cycles", key="run.cycles")
    if scenario["length"]["type"] not in ("sine",):
        raise ScenarioError("the fit compares the last cycles of a sinusoidal length: set "
                            f"[length] type = \"sine\" (got {scenario['length']['type']!r})",
                            key="length.type")


# the models a recording's sampled length and stimulus can drive (the switched systems take
# pulse trains and constant stimuli only: switched.system.system_for_stimulus)
RECORDING_MODELS = ("crossbridge", "crossbridge-meanfield")


def _check_kinds(analysis: dict, scenario: dict) -> None:
    """Isometric targets need a model with an isometric state and a stimulus with a high
    level; recordings a model that takes a sampled protocol."""
    from pathlib import Path

    model, stimulus = scenario["model"], scenario["stimulus"]["type"]
    for group in ("targets", "holdout"):
        for i, target in enumerate(analysis[group]):
            where = f"analysis.{group}[{i}]"
            if ("isometric" in target and model["type"] == "hill"
                    and model.get("dynamics") == "twitch"):
                raise ScenarioError("an isometric target needs a steady isometric state: "
                                        "the Hill model with dynamics = \"twitch\" has none "
                                        "(use \"instant\" or \"first-order\")",
                                        key=f"{where}.isometric")
            recorded = "file" in target and ("keep" in target or Path(
                target["file"]).suffix.lower() == ".ddf")
            if ("isometric" in target or recorded) and stimulus not in ("pulse-train",
                                                                        "constant"):
                raise ScenarioError(f"a {'recording' if recorded else 'isometric'} target "
                                    "takes its stimulus levels from a pulse-train or constant "
                                    f"[stimulus], not {stimulus!r}", key="stimulus.type")
            if recorded:
                check_recording_model(model["type"], f"{where}.file")


def check_recording_model(model: str, key: str) -> None:
    """Refuse a recording target on a model that cannot run a sampled protocol."""
    if model not in RECORDING_MODELS:
        raise ScenarioError(f"the model type {model!r} cannot run a recording's sampled "
                            f"length and stimulus (recording targets run on "
                            f"{', '.join(RECORDING_MODELS)})", key=key)


def _lookup(scenario: dict, key: str) -> Any:
    node: Any = scenario
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node if _number(node) else None


ANALYSIS = Variant(
    "fit", FIELDS,
    "model parameters fitted to work loops by bounded least squares: values, standard "
    "errors and 95 % intervals from the Jacobian, parameter correlation, undetermined "
    "directions, and held-out protocols predicted by the calibrated model",
    factory="hybridloop.workflows.fit:fit",
    needs=("model", "length", "stimulus"),
    check="hybridloop.scenario.specs.fit:check",
)


VARIANTS = {"analysis": (ANALYSIS,)}
