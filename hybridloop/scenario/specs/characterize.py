"""Schema of ``[analysis] type = "characterize"``: a model characterised as labs do
(force–stimulus, frequency response, force–velocity, length steps, ktr, with their fits).

The length section's ``offset`` is the operating length and the constant stimulus's
``value`` the level of the protocols held at one stimulus (the frequency response).
Only schema lives here.
"""

from __future__ import annotations

from ...core.errors import ScenarioError
from ..schema import POSITIVE as _POS
from ..schema import Field, Variant

# protocol → the model types it is accepted on
PROTOCOLS = {
    "force-stimulus": ("crossbridge", "crossbridge-meanfield", "hill", "maxwell", "sls"),
    "frequency-response": ("crossbridge", "crossbridge-meanfield", "hill", "maxwell", "sls"),
    "force-velocity": ("crossbridge", "crossbridge-meanfield", "hill", "maxwell", "sls"),
    "length-steps": ("crossbridge", "crossbridge-meanfield", "hill", "maxwell", "sls"),
    "ktr": ("crossbridge", "crossbridge-meanfield", "hill", "maxwell", "sls"),
}
_SAMPLED = ("force-velocity", "length-steps", "ktr")  # protocols of a sampled length
# the model types that take a force clamp (fitting/isotonic.py): the lattices by a switched
# controller, the Hill model and the Maxwell body exactly
ISOTONIC = ("crossbridge", "crossbridge-meanfield", "hill", "maxwell")

_DEFAULT_OMEGAS = [round(0.1 * 10 ** (k / 4.5), 6) for k in range(10)]  # 0.1 … 10, 10 points

FORCE_STIMULUS = {
    "levels": Field("float_list", [0.007, 0.01, 0.02, 0.05, 0.1, 0.15, 0.3, 0.6, 1.0],
                    "stimulus levels of the isometric runs (ε for the lattices, the state "
                    "mix s for Hill and the linear models), in increasing order", "",
                    lo=0.0),
}

FREQUENCY_RESPONSE = {
    "omegas": Field("float_list", _DEFAULT_OMEGAS, "angular frequencies of the sinusoids "
                    "(at least 8, distinct)", "rad per model time", **_POS),
    "amplitude": Field("float", 0.01, "length amplitude ΔL of the small sinusoids",
                       "model length", **_POS),
    "cycles": Field("int", 2, "steady cycles decomposed after the settling time", lo=1),
}

FORCE_VELOCITY = {
    "velocities": Field("float_list", [0.0, 0.1, 0.2, 0.5, 1.0, 2.0, 4.0], "shortening "
                        "velocities of the ramps (> 0 shortening), in increasing order",
                        "model length per model time", lo=0.0),
    "ramp": Field("float", 6.0, "duration of each ramp up to the operating length, where its "
                  "force is read", "model time", **_POS),
    "average": Field("float", 0.0, "ramp mode: window centred on the operating length over "
                     "which the ramp's force is averaged; isotonic mode: window at the end of "
                     "each clamp over which the velocity and force are averaged (0: their "
                     "values at that instant)", "model time", lo=0.0),
    "mode": Field("str", "ramp", "\"ramp\" imposes each velocity and reads the force; "
                  "\"isotonic\" clamps the force at each load and reads the velocity (on "
                  + ", ".join(ISOTONIC) + ")", choices=("ramp", "isotonic")),
    "loads": Field("float_list", [1.0, 0.8, 0.6, 0.4, 0.3, 0.2, 0.1], "isotonic mode: the "
                   "clamped forces, as fractions of the isometric force just before each "
                   "clamp (its mean over `analysis.average` after `analysis.settle`), in "
                   "decreasing order", "",
                   lo=0.0, hi=1.0),
    "clamp": Field("float", 10.0, "isotonic mode: time each force clamp is held from the "
                   "isometric state at length.offset; the velocity is read at its end",
                   "model time", **_POS),
}

LENGTH_STEPS = {
    "steps": Field("float_list", [-0.5, -0.25, -0.1, 0.1, 0.25], "step sizes (< 0 releases, "
                   "> 0 stretches), in increasing order", "model length"),
    "duration": Field("float", 0.1, "time each step takes (T1 is read at its end)",
                      "model time", **_POS),
    "recovery": Field("float", 1.0, "time after the step at which T2 is read (the quick "
                      "recovery)", "model time", **_POS),
}

KTR = {
    "release": Field("float", 2.0, "length of the quick release (the restretch returns to "
                     "length.offset)", "model length", **_POS),
    "duration": Field("float", 0.5, "time the release and the restretch each take",
                      "model time", **_POS),
    "hold": Field("float", 2.0, "time held at the released length", "model time", lo=0.0),
    "redevelop": Field("float", 15.0, "time after the restretch over which the single "
                       "exponential is fitted", "model time", **_POS),
}

FIELDS = {
    "protocols": Field("str_list", ["force-stimulus", "frequency-response"],
                       "protocols to run, any of " + ", ".join(f'"{p}"' for p in PROTOCOLS)),
    "settle": Field("float", 20.0, "time each run is given to reach its steady state before "
                    "it is measured", "model time", lo=0.0),
    "average": Field("float", 10.0, "time the isometric force is averaged over after "
                     "`settle`", "model time", **_POS),
    "force_stimulus": Field("table", doc="the force–stimulus protocol", fields=FORCE_STIMULUS),
    "frequency_response": Field("table", doc="the frequency-response protocol",
                                fields=FREQUENCY_RESPONSE),
    "force_velocity": Field("table", doc="the force-velocity protocol: from the isometric "
                            "state at the ramp's start (held for `settle`), shortening at "
                            "constant velocity through `length.offset`; or (mode = "
                            "\"isotonic\") from the isometric state at `length.offset`, "
                            "the force clamped at each load",
                            fields=FORCE_VELOCITY),
    "length_steps": Field("table", doc="the quick length steps from isometric (T1, T2)",
                          fields=LENGTH_STEPS),
    "ktr": Field("table", doc="the release–restretch protocol and its redevelopment rate",
                 fields=KTR),
}


def check(analysis: dict, scenario: dict) -> None:
    """Known protocols, each on a model it makes sense for; a constant stimulus."""
    model = scenario["model"]["type"]
    protocols = analysis["protocols"]
    for i, name in enumerate(protocols):
        if name not in PROTOCOLS:
            raise ScenarioError(f"expected one of {', '.join(map(repr, PROTOCOLS))}, got "
                                f"{name!r} at index {i}", key="analysis.protocols")
        if model not in PROTOCOLS[name]:
            raise ScenarioError(f"protocol {name!r} runs on the models "
                                f"{', '.join(PROTOCOLS[name])}, not on {model!r}",
                                key="analysis.protocols")
        if protocols.count(name) > 1:
            raise ScenarioError(f"protocol {name!r} is listed twice", key="analysis.protocols")
    if scenario["stimulus"]["type"] != "constant":
        raise ScenarioError("characterize holds the stimulus at one level: set [stimulus] "
                            f"type = \"constant\" (got {scenario['stimulus']['type']!r})",
                            key="stimulus.type")
    levels = analysis["force_stimulus"]["levels"]
    if any(b <= a for a, b in zip(levels, levels[1:], strict=False)):
        raise ScenarioError(f"expected increasing, distinct levels, got {levels}",
                            key="analysis.force_stimulus.levels")
    if model in ("hill", "maxwell", "sls") and max(levels) > 1.0:
        raise ScenarioError(f"model {model!r} mixes its states as B + s(A − B): expected "
                            f"levels in [0, 1], got {max(levels):g}",
                            key="analysis.force_stimulus.levels")
    if model == "hill" and scenario["model"]["dynamics"] == "twitch":
        raise ScenarioError("characterize holds a constant stimulus: the Hill model's "
                            "dynamics must be \"instant\" or \"first-order\", not \"twitch\"",
                            key="model.dynamics")
    if "force-velocity" in protocols:
        _check_force_velocity(analysis, scenario)
    sampled = [p for p in protocols if p in _SAMPLED]
    if sampled and model == "crossbridge-meanfield" and scenario["model"]["engine"] != "numpy":
        raise ScenarioError(f"protocol {sampled[0]!r} imposes a sampled length, which the "
                            "Taichi mean-field kernel does not take: set model.engine = "
                            "\"numpy\"", key="model.engine")
    steps = analysis["length_steps"]["steps"]
    if any(b <= a for a, b in zip(steps, steps[1:], strict=False)) or 0.0 in steps:
        raise ScenarioError(f"expected increasing, distinct, non-zero steps, got {steps}",
                            key="analysis.length_steps.steps")
    if model == "hill":
        changes = ([min(steps)] if "length-steps" in protocols else []) + (
            [-analysis["ktr"]["release"]] if "ktr" in protocols else [])
        shortest = scenario["length"]["offset"] + min(changes, default=0.0)
        if shortest <= 0:
            raise ScenarioError(f"the Hill model needs a positive length: the shortest length "
                                f"of the steps or the release is {shortest:g}",
                                key="analysis.protocols")
    fr = analysis["frequency_response"]
    omegas = fr["omegas"]
    if "frequency-response" in protocols:
        if len(omegas) < 8 or len(set(omegas)) != len(omegas):
            raise ScenarioError(f"expected at least 8 distinct frequencies, got {omegas}",
                                key="analysis.frequency_response.omegas")
        if model == "hill" and fr["amplitude"] >= scenario["length"]["offset"]:
            raise ScenarioError("the Hill model needs a positive length: expected "
                                f"amplitude < length.offset = {scenario['length']['offset']:g}"
                                f", got {fr['amplitude']:g}",
                                key="analysis.frequency_response.amplitude")


def _check_force_velocity(analysis: dict, scenario: dict) -> None:
    fv = analysis["force_velocity"]
    if fv["mode"] == "isotonic":
        _check_isotonic(fv, scenario["model"]["type"])
        return
    velocities = fv["velocities"]
    if any(b <= a for a, b in zip(velocities, velocities[1:], strict=False)):
        raise ScenarioError(f"expected increasing, distinct velocities, got {velocities}",
                            key="analysis.force_velocity.velocities")
    if fv["average"] > fv["ramp"]:
        raise ScenarioError(f"the averaging window ({fv['average']:g}) must lie within the "
                            f"ramp ({fv['ramp']:g})", key="analysis.force_velocity.average")


def _check_isotonic(fv: dict, model: str) -> None:
    if model not in ISOTONIC:
        why = (": a solid's creep under a load stops at a finite length, so it has no steady "
               "velocity" if model == "sls" else "")
        raise ScenarioError(f"the isotonic force clamp runs on the models "
                            f"{', '.join(ISOTONIC)}, not on {model!r}{why}",
                            key="analysis.force_velocity.mode")
    loads = fv["loads"]
    if any(b >= a for a, b in zip(loads, loads[1:], strict=False)):
        raise ScenarioError(f"expected decreasing, distinct loads, got {loads}",
                            key="analysis.force_velocity.loads")
    if fv["average"] > fv["clamp"]:
        raise ScenarioError(f"the averaging window ({fv['average']:g}) must lie within the "
                            f"clamp ({fv['clamp']:g})", key="analysis.force_velocity.average")


ANALYSIS = Variant(
    "characterize", FIELDS,
    "a model characterised as labs do: isometric force against stimulus with its Hill "
    "equation, storage and loss moduli of small sinusoids across frequency, and the "
    "force-velocity curve of constant-velocity shortening or isotonic clamps with its Hill "
    "hyperbola, quick "
    "length steps (T1, T2) and release-restretch (ktr); tables, "
    "fitted summaries and figures",
    factory="hybridloop.workflows.characterize:characterize",
    needs=("model", "length", "stimulus"),
    check="hybridloop.scenario.specs.characterize:check",
)


VARIANTS = {"analysis": (ANALYSIS,)}
