"""Schema of ``[analysis] type = "continuation"``: a branch of spliced periodic orbits.

The branch follows one scenario key (``parameter``) from ``start`` to ``stop``; see
``switched.continuation`` for the method and ``workflows.continuation`` for what a run writes.
"""

from __future__ import annotations

from ...core.errors import ScenarioError
from ..schema import POSITIVE as _POS
from ..schema import Field, Variant
from .switched import need_capability

_NONNEG = {"lo": 0.0}
_PHASES = ("stimulus.on", "stimulus.off")

ANALYSES = (
    Variant("continuation", {
        "parameter": Field("str", doc="the scenario key continued, e.g. \"length.omega\", "
                           "\"stimulus.on\", \"length.amplitude\", \"model.A.tau\""),
        "start": Field("float", doc="first parameter value (in the key's own unit)"),
        "stop": Field("float", doc="the branch ends where it leaves [start, stop]"),
        "step": Field("float", 0.0, "first arclength step (parameter units); 0: (stop − "
                      "start)/50", **_NONNEG),
        "min_step": Field("float", 0.0, "smallest step before the branch is given up; 0: "
                          "step/10⁴", **_NONNEG),
        "max_step": Field("float", 0.0, "largest step; 0: (stop − start)/10", **_NONNEG),
        "max_points": Field("int", 200, "most branch points", lo=2, hi=100000),
        "fixed_duty": Field("bool", False, "with parameter = \"stimulus.on\": move φ_B with "
                            "φ_A (constant duty)"),
        "period_two": Field("bool", False, "at the first period doubling, also continue the "
                            "period-2 branch"),
        "loops": Field("int", 4, "work loops drawn along the branch", lo=0, hi=12),
        "newton_tol": Field("float", 1e-11, "relative residual |P(x) − x| of a branch point",
                            **_POS),
    }, "branch of periodic orbits against one scenario key by pseudo-arclength continuation: "
       "net work, mean power, Floquet multipliers, folds, period doublings, Neimark–Sacker "
       "points and where the switching structure changes",
        factory="hybridloop.workflows.continuation:continuation",
        needs=("model", "length", "stimulus"),
        check="hybridloop.scenario.specs.continuation:check_continuation"),
)

VARIANTS = {"analysis": ANALYSES}


def check_continuation(section: dict, scenario: dict) -> None:
    """A switched model under a sine length; the parameter a number of the scenario."""
    need_capability(scenario, "continuation", "analysis 'continuation'")
    model = scenario["model"]["type"]
    if scenario["length"]["type"] != "sine":
        raise ScenarioError("a continuation needs a sinusoidal length", key="length.type")
    key = section["parameter"]
    check_parameter(scenario, key, key="analysis.parameter")
    if section["fixed_duty"] and key != "stimulus.on":
        raise ScenarioError(f"fixed_duty moves φ_B with φ_A: it needs parameter = "
                            f"\"stimulus.on\", got {key!r}", key="analysis.fixed_duty")
    if section["start"] == section["stop"]:
        raise ScenarioError(f"start and stop are both {section['start']:g}: expected a range",
                            key="analysis.stop")
    if section["min_step"] and section["max_step"] and section["min_step"] > section["max_step"]:
        raise ScenarioError(f"min_step ({section['min_step']:g}) exceeds max_step "
                            f"({section['max_step']:g})", key="analysis.min_step")
    if model == "hill" and scenario["model"]["dynamics"] == "twitch":
        raise ScenarioError("a continuation follows pulse-train switching, not twitch "
                            "activation", key="model.dynamics")


_CONTINUED = ("model", "length", "stimulus")


def numeric_keys(scenario: dict) -> list[str]:
    """The dotted keys of [model], [length] and [stimulus] that hold a number: what a
    continuation can follow."""
    out: list[str] = []

    def walk(node: dict, prefix: str) -> None:
        for name, value in node.items():
            if isinstance(value, dict):
                walk(value, f"{prefix}.{name}")
            elif isinstance(value, int | float) and not isinstance(value, bool):
                out.append(f"{prefix}.{name}")

    for section in _CONTINUED:
        if isinstance(scenario.get(section), dict):
            walk(scenario[section], section)
    return out


def check_parameter(scenario: dict, parameter: str, *, key: str | None = None,
                    option: str | None = None, file: str | None = None) -> None:
    """``parameter`` names a number of [model], [length] or [stimulus] that a continuation
    can follow; else one line naming it and what is allowed (``option``, e.g.
    "--parameter", says where it was typed; ``key``, the scenario key that holds it)."""
    said = f"{option}: " if option else ""
    allowed = numeric_keys(scenario)
    if parameter not in allowed:
        node: object = scenario
        for part in parameter.split("."):
            node = node.get(part) if isinstance(node, dict) else None
        if node is None:
            import difflib

            near = difflib.get_close_matches(parameter, allowed, n=1)
            why = "no such key" + (f"; did you mean {near[0]!r}?" if near else "")
        elif parameter.split(".")[0] not in _CONTINUED:
            why = "not a key of [model], [length] or [stimulus]"
        elif isinstance(node, dict):
            why = "a table, not a number"
        else:
            why = f"it holds {node!r}, not a number"
        raise ScenarioError(f"{said}expected the dotted name of a numeric scenario key, got "
                            f"{parameter!r} ({why}); the numeric keys of [model], [length] "
                            f"and [stimulus] here: {', '.join(allowed)}", key=key, file=file)
    if parameter in _PHASES and scenario["stimulus"]["type"] != "pulse-train":
        raise ScenarioError(f"{said}{parameter} is a pulse train's phase: set [stimulus] "
                            "type = \"pulse-train\"", key=key, file=file)
