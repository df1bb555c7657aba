"""Schema of the core sections: lengths, stimuli, the linear materials and the paper analyses."""

from __future__ import annotations

from ..schema import DEGREES as _DEG
from ..schema import POSITIVE as _POS
from ..schema import Field, Variant

LENGTHS = (
    Variant("sine", {
        "amplitude": Field("float", 1.0, "ΔL, zero-to-peak", "model length", lo=0.0),
        "omega": Field("float", 1.0, "angular frequency ω", "rad per model time", **_POS),
        "offset": Field("float", 0.0, "mean length", "model length"),
    }, "L(t) = offset + amplitude·sin(ω t)"),
    Variant("isometric", {
        "offset": Field("float", 0.0, "held length", "model length"),
        "omega": Field("float", 1.0, "reference cycle for pulse trains and phase averages",
                       "rad per model time", **_POS),
    }, "L(t) = offset; the stimulus still cycles at ω"),
    Variant("sampled", {
        "file": Field("path", "", "CSV (header row) with columns t, length; relative to the "
                      "scenario file; overrides times/values"),
        "times": Field("float_list", [0.0, 1.0], "sample times", "model time"),
        "values": Field("float_list", [0.0, 0.0], "lengths at those times", "model length"),
        "omega": Field("float", 0.0, "repeat with period 2π/ω (0: no repetition)",
                       "rad per model time", lo=0.0),
    }, "piecewise-linear length through samples",
       check="hybridloop.scenario.specs.core:check_sampled"),
)

STIMULI = (
    Variant("constant", {"value": Field("float", 1.0, "stimulus level", "model stimulus")},
            "fixed stimulus: the protocol of a basis loop"),
    Variant("pulse-train", {
        "high": Field("float", 1.0, "level from φ_A to φ_B (state A)", "model stimulus"),
        "low": Field("float", 0.0, "level otherwise (state B)", "model stimulus"),
        "on": Field("float", doc="φ_A: phase of the length cycle where the stimulus switches "
                    "on", **_DEG),
        "off": Field("float", doc="φ_B: phase where it switches off (may be below `on`: the "
                     "window then wraps through 360°)", **_DEG),
    }, "rectangular pulse train, one pulse per length cycle"),
    Variant("spikes", {
        "first": Field("float", 0.0, "phase of the first spike of each cycle", **_DEG),
        "count": Field("int", 1, "spikes per cycle", lo=1),
        "interval": Field("float", 1.0, "time between spikes", "model time", **_POS),
    }, "impulses (electrical spikes) each length cycle"),
    Variant("sampled", {
        "times": Field("float_list", [0.0, 1.0], "sample times", "model time"),
        "values": Field("float_list", [0.0, 0.0], "stimulus at those times", "model stimulus"),
    }, "piecewise-linear stimulus, repeated every length cycle",
        check="hybridloop.scenario.specs.core:check_sampled"),
)

_LINEAR_STATE = {
    "force": Field("float", 0.0, "ideal force F_0", "force"),
    "storage": Field("float", 0.0, "storage modulus E′ (force per unit length amplitude)",
                     "force/length"),
    "loss": Field("float", 0.0, "loss modulus E″", "force/length"),
}
_ELEMENT_STATE = {
    "stiffness": Field("float", 0.0, "Hookean spring stiffness k", "force/length", lo=0.0),
    "neutral_length": Field("float", 0.0, "spring neutral length L_0", "model length"),
    "viscosity": Field("float", 0.0, "Newtonian damper coefficient c", "force·time/length",
                       lo=0.0),
    "force": Field("float", 0.0, "ideal force generator level", "force"),
}


def _states(state: dict[str, Field], a: dict, b: dict) -> dict[str, Field]:
    def table(defaults: dict, which: str) -> Field:
        fields = {k: _default(f, defaults.get(k, f.default)) for k, f in state.items()}
        return Field("table", doc=f"parameters of rheological state {which}", fields=fields)

    return {"A": table(a, "A (stimulated)"), "B": table(b, "B (unstimulated)")}


def _default(f: Field, value) -> Field:
    from dataclasses import replace

    return replace(f, default=value)


def _stateless(scenario: dict) -> int:
    """The linear materials are closed forms of the phase: no internal state."""
    return 0


MODELS = (
    Variant("linear", _states(_LINEAR_STATE, {"force": 1.0, "storage": 1.0, "loss": 0.5},
                              {"storage": 0.4, "loss": 0.2}),
            "linear viscoelastic states: F = F_0 + ΔL(E′ sin ωt + E″ cos ωt) (eq. 2)",
            factory="hybridloop.models.materials:linear_model",
            check="hybridloop.scenario.specs.core:check_linear_model",
            cost="closed-form", state_dim=_stateless),
    Variant("elements", _states(_ELEMENT_STATE,
                                {"stiffness": 1.0, "viscosity": 0.5, "force": 1.0},
                                {"stiffness": 0.3, "neutral_length": 0.5, "viscosity": 0.1}),
            "tunable spring + damper + force generator in parallel (Fig 2a)",
            factory="hybridloop.models.materials:element_model",
            cost="closed-form", state_dim=_stateless),
)

_BASIS = ("model", "length", "stimulus")
ANALYSES = (
    Variant("loops", {}, "simulate the model under the protocol; write traces, loops and net "
            "work", factory="hybridloop.workflows.loops:loops", needs=_BASIS,
            check="hybridloop.scenario.specs.core:check_loops"),
    Variant("splice", {
        "decompose": Field("bool", True, "also draw state A as line + ellipse + ideal force "
                           "(Fig 2b)"),
    }, "basis loops of states A and B and their instantaneous splice (Fig 2b–c)",
        factory="hybridloop.workflows.paper:splice_figure", needs=_BASIS,
        check="hybridloop.scenario.specs.core:check_splice"),
    Variant("elements", {}, "each idealized element switched alone, then all together (Fig 2a)",
            factory="hybridloop.workflows.paper:elements_gallery", needs=_BASIS,
            check="hybridloop.scenario.specs.core:check_splice"),
    Variant("shape-grid", {
        "x_min": Field("float", -1.0, "smallest w′/w0"), "x_max": Field("float", 1.0,
                                                                          "largest w′/w0"),
        "y_min": Field("float", -1.0, "smallest w″/w0"), "y_max": Field("float", 1.0,
                                                                          "largest w″/w0"),
        "n": Field("int", 5, "loops per axis", lo=2, hi=15),
    }, "grid of normalised spliced loops in the (w′/w0, w″/w0) plane with w_n contours (Fig 3b)",
        factory="hybridloop.workflows.paper:shape_grid", needs=("stimulus", "length"),
        check="hybridloop.scenario.specs.core:check_shape_protocol"),
    Variant("maxwell-traversal", {
        "stiffness": Field("float", 1.0, "Maxwell spring stiffness", "force/length", **_POS),
        "viscosity": Field("float", 1.0, "Maxwell dashpot coefficient", "force·time/length",
                           **_POS),
        "ideal_work": Field("float", 1.5, "dimensional ideal-force work ΔL(F_A0−F_B0)w0, held "
                            "fixed", "force·length", **_POS),
        "frequencies": Field("int", 7, "frequencies, evenly spread on the Nyquist semicircle",
                             lo=2, hi=15),
    }, "tunable Maxwell body ∥ ideal force generator across frequency (Fig 3c)",
        factory="hybridloop.workflows.paper:maxwell_traversal", needs=("stimulus", "length"),
        check="hybridloop.scenario.specs.core:check_shape_protocol"),
)


VARIANTS = {"length": LENGTHS, "stimulus": STIMULI, "model": MODELS,
            "analysis": ANALYSES}


def _error(message: str, key: str):
    from ...core.errors import ScenarioError

    return ScenarioError(message, key=key)


def check_sampled(section: dict, scenario: dict) -> None:
    """Sampled lengths and stimuli: equal counts, at least two points, increasing times."""
    name = "length" if section is scenario.get("length") else "stimulus"
    if section.get("file"):
        return  # read (and checked) when the run builds the protocol
    times, values = section["times"], section["values"]
    if len(times) != len(values):
        raise _error(f"{len(values)} values for {len(times)} times", f"{name}.values")
    if len(times) < 2 or any(b <= a for a, b in zip(times, times[1:], strict=False)):
        raise _error("expected at least two strictly increasing times", f"{name}.times")


def check_loops(section: dict, scenario: dict) -> None:
    if not scenario["length"]["omega"]:
        raise _error("the loops analysis cuts the run into length cycles: set omega > 0",
                     "length.omega")


def check_splice(section: dict, scenario: dict) -> None:
    """Basis loops of linear states need a sinusoid and junctions from a pulse train."""
    length = scenario["length"]
    if length["type"] != "sine" or length["amplitude"] <= 0:
        raise _error(f"analysis '{section['type']}' needs a sine length with amplitude > 0",
                     "length.type" if length["type"] != "sine" else "length.amplitude")
    _junctions(scenario, section["type"], coordinates=False)


def check_shape_protocol(section: dict, scenario: dict) -> None:
    """Shape-space analyses need a protocol whose coordinates exist."""
    if section["type"] == "maxwell-traversal":
        check_splice(section, scenario)
    _junctions(scenario, section["type"], coordinates=True)


def _junctions(scenario: dict, analysis: str, coordinates: bool) -> None:
    import math

    from ...core.errors import DegenerateProtocolError
    from ...loops.shape import SwitchingWindow

    stim = scenario["stimulus"]
    if stim["type"] != "pulse-train":
        raise _error(f"analysis '{analysis}' takes its junctions φ_A, φ_B from a pulse-train "
                     f"stimulus, got type '{stim['type']}'", "stimulus.type")
    if coordinates:
        try:
            window = SwitchingWindow.of(math.radians(stim["on"]), math.radians(stim["off"]))
            window.require_coordinates()
        except DegenerateProtocolError as exc:
            raise _error(f"degenerate protocol: {exc}", "stimulus.off") from None


def check_linear_model(section: dict, scenario: dict) -> None:
    """States given by moduli are defined for one sinusoid only."""
    length = scenario.get("length")
    if length is not None and length["type"] != "sine":
        raise _error("a linear model's states are moduli at one frequency: it needs "
                     f"length.type = \"sine\", got \"{length['type']}\"", "length.type")
