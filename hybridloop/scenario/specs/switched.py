"""Schema of the switched models ("maxwell", "sls", "hill") and analyses ("orbit", "work-map").

Per-mode parameters live in ``[model.A]`` (stimulated) and ``[model.B]`` (unstimulated); the
stimulus gives the switching phases (``[stimulus] type = "pulse-train"``, on/off in degrees)
and a level ``s`` mixes the tables as ``B + s (A − B)``. Only schema lives here: the
factories are import paths resolved when a run needs them.
"""

from __future__ import annotations

from ...core.errors import ScenarioError
from ..catalog import model_types
from ..schema import DEGREES as _DEG
from ..schema import POSITIVE as _POS
from ..schema import Field, Variant

_NONNEG = {"lo": 0.0}
_JUMP = Field("str", "identity", "state change at a switching plane: \"identity\" keeps the "
              "internal state (physical), \"projection\" puts it on the target state's periodic "
              "orbit (the paper's instantaneous splice)", choices=("identity", "projection"))


def _table(which: str, fields: dict[str, Field]) -> Field:
    return Field("table", doc=f"parameters of rheological state {which}", fields=fields)


def _maxwell_state(force: float, stiffness: float, viscosity: float) -> dict[str, Field]:
    return {
        "force": Field("float", force, "ideal force generator F_0", "force"),
        "stiffness": Field("float", stiffness, "Maxwell spring stiffness k", "force/length",
                           **_NONNEG),
        "viscosity": Field("float", viscosity, "Maxwell dashpot coefficient c",
                           "force·time/length", **_POS),
        "neutral_length": Field("float", 0.0, "length at which the springs are unstretched",
                                "model length"),
    }


def _sls_state(force: float, stiffness: float, arm_k: list[float],
               arm_c: list[float]) -> dict[str, Field]:
    return {
        "force": Field("float", force, "ideal force generator F_0", "force"),
        "stiffness": Field("float", stiffness, "parallel (equilibrium) spring k_∞",
                           "force/length", **_NONNEG),
        "arm_stiffness": Field("float_list", arm_k, "spring k_i of each Maxwell arm (M arms)",
                               "force/length", **_NONNEG),
        "arm_viscosity": Field("float_list", arm_c, "dashpot c_i of each Maxwell arm",
                               "force·time/length", **_POS),
        "neutral_length": Field("float", 0.0, "length at which the springs are unstretched",
                                "model length"),
    }


def _hill_state(activation: float) -> dict[str, Field]:
    return {
        "activation": Field("float", activation, "activation level a of the state", "", lo=0.0),
        "tau": Field("float", 0.02, "activation time constant τ when dynamics = \"first-order\"",
                     "s (model time)", **_POS),
    }


# switched systems whose orbits the continuation follows (a NumPy parametrised return map)
_ORBITS = frozenset({"switched", "continuation"})


def _sls_dim(scenario: dict) -> int:
    """One dashpot extension per Maxwell arm."""
    return len(scenario["model"]["A"]["arm_stiffness"])


def _hill_dim(scenario: dict) -> int:
    """The activation a, or the k + 1 stages of the twitch cascade."""
    model = scenario["model"]
    return model["twitch_stages"] + 1 if model["dynamics"] == "twitch" else 1


MODELS = (
    Variant("maxwell", {
        "jump": _JUMP,
        "A": _table("A (stimulated)", _maxwell_state(1.0, 1.0, 1.0)),
        "B": _table("B (unstimulated)", _maxwell_state(0.0, 0.5, 1.0)),
    }, "tunable Maxwell body (spring and dashpot in series) ∥ ideal force generator, as a "
       "switched system; state: the dashpot extension",
        factory="hybridloop.models.viscoelastic:maxwell_model", run_defaults={"dt": 0.01},
        check="hybridloop.scenario.specs.switched:check_switched",
        capabilities=_ORBITS, cost="switched", state_dim=lambda scenario: 1),
    Variant("sls", {
        "jump": _JUMP,
        "A": _table("A (stimulated)", _sls_state(1.0, 0.5, [1.0], [1.0])),
        "B": _table("B (unstimulated)", _sls_state(0.0, 0.2, [0.5], [1.0])),
    }, "standard linear solid / generalised Maxwell body: parallel spring + M Maxwell arms ∥ "
       "ideal force generator; state: the M dashpot extensions",
        factory="hybridloop.models.viscoelastic:sls_model", run_defaults={"dt": 0.01},
        check="hybridloop.scenario.specs.switched:check_sls",
        capabilities=_ORBITS, cost="switched", state_dim=_sls_dim),
    Variant("hill", {
        "dynamics": Field("str", "instant", "activation dynamics: \"instant\" (a jumps to the "
                          "state's level: the paper's splice), \"first-order\" (da/dt = "
                          "(a_m − a)/τ_m), \"twitch\" (k+1-stage cascade kicked at each spike: "
                          "needs a spikes stimulus)", choices=("instant", "first-order", "twitch")),
        "jump": Field("str", "projection", "with first-order dynamics: \"identity\" keeps a "
                      "continuous, \"projection\" jumps to the target level (\"instant\" always "
                      "projects)", choices=("identity", "projection")),
        "twitch_stages": Field("int", 3, "power k of the twitch c·t^k·e^(−t/τ) (k+1 stages)",
                               lo=0, hi=8),
        "twitch_tau": Field("float", 0.0132, "twitch time constant τ", "s (model time)", **_POS),
        "twitch_c": Field("float", 0.0, "twitch scale c; 0 scales one twitch to peak 1",
                          "1/s^k", lo=0.0),
        "A": _table("A (stimulated)", _hill_state(1.0)),
        "B": _table("B (unstimulated)", _hill_state(0.5)),
    }, "Hill-type muscle of Methods E (Todorov 2002) with switched activation; length in "
       "optimal lengths, time in seconds",
        factory="hybridloop.models.hill:hill_model", run_defaults={"dt": 0.002},
        check="hybridloop.scenario.specs.switched:check_hill",
        capabilities=_ORBITS, cost="switched", state_dim=_hill_dim),
)

_NEEDS = ("model", "length", "stimulus")
ANALYSES = (
    Variant("orbit", {
        "section": Field("str", "on", "Poincaré section: the switch-on plane φ_A (\"on\"), the "
                         "switch-off plane φ_B (\"off\") or `section_phase` (\"phase\")",
                         choices=("on", "off", "phase")),
        "section_phase": Field("float", 0.0, "section phase when section = \"phase\"", **_DEG),
        "tolerance": Field("float", 1e-6, "relative distance to the fixed point that counts as "
                           "converged (cycles to converge)", **_POS),
        "max_cycles": Field("int", 200, "most return-map iterations tried from the initial "
                            "state", lo=1),
        "transient": Field("int", 3, "return-map iterations before Newton's method", lo=0),
    }, "the spliced loop as a periodic orbit (Fig 1 supplement): basis orbits, spliced orbit "
       "with switching planes and jumps, loops, and its Poincaré return map",
        factory="hybridloop.workflows.switched:orbit", needs=_NEEDS,
        check="hybridloop.scenario.specs.switched:check_orbit"),
    Variant("work-map", {
        "grid": Field("int", 64, "phases per axis of the (φ_A, φ_B) grid", lo=4, hi=256),
        "frequencies": Field("int", 32, "frequencies of the sweep at the stimulus's phases "
                             "(0: no sweep)", lo=0, hi=1024),
        "omega_min": Field("float", 0.1, "lowest frequency of the sweep", "rad per model time",
                           **_POS),
        "omega_max": Field("float", 10.0, "highest frequency of the sweep",
                           "rad per model time", **_POS),
        "steps_per_cycle": Field("int", 256, "RK4 steps per cycle (segment-exact)", lo=16),
        "harmonics": Field("int", 1, "harmonics of the basis loops in the shape-space "
                           "prediction (Methods A); 1 is exact for linear bodies", lo=1, hi=32),
    }, "net work of the periodic orbit over a (φ_A, φ_B) grid and against frequency in one "
       "Taichi batch, beside the instantaneous-splice prediction from the shape space",
        factory="hybridloop.workflows.switched:work_map", needs=_NEEDS,
        check="hybridloop.scenario.specs.switched:check_work_map"),
)


VARIANTS = {"model": MODELS, "analysis": ANALYSES}


# ------------------------------------------------------------------ cross-field checks

def _check_length(section: dict, scenario: dict) -> None:
    length = scenario.get("length")
    if length and length["type"] not in ("sine", "isometric"):
        raise ScenarioError(f"model '{section['type']}' is integrated under a sine or isometric "
                            f"length, got {length['type']!r}", key="length.type")


def _check_levels(section: dict, scenario: dict) -> None:
    """Stimulus levels mix the states as B + s(A − B): keep s in [0, 1] (no extrapolation,
    which could make a viscosity or time constant negative)."""
    stim = scenario.get("stimulus") or {}
    for key in ("value", "high", "low"):
        level = stim.get(key)
        if level is not None and not 0.0 <= level <= 1.0:
            raise ScenarioError(f"model '{section['type']}' mixes its states as B + s(A − B): "
                                f"expected a level in [0, 1], got {level:g}",
                                key=f"stimulus.{key}")


def check_switched(section: dict, scenario: dict) -> None:
    """A viscoelastic model needs a pulse-train or constant stimulus."""
    _check_length(section, scenario)
    _check_levels(section, scenario)
    stim = scenario.get("stimulus")
    if stim and stim["type"] not in ("pulse-train", "constant"):
        raise ScenarioError(f"model '{section['type']}' switches at a pulse train's phases; "
                            f"got stimulus type {stim['type']!r} (use \"pulse-train\" or "
                            "\"constant\")", key="stimulus.type")


def check_sls(section: dict, scenario: dict) -> None:
    check_switched(section, scenario)
    counts = set()
    for which in ("A", "B"):
        k, c = section[which]["arm_stiffness"], section[which]["arm_viscosity"]
        if len(k) != len(c):
            raise ScenarioError(f"{len(k)} arm stiffnesses but {len(c)} arm viscosities",
                                key=f"model.{which}.arm_viscosity")
        counts.add(len(k))
    if len(counts) > 1:
        raise ScenarioError("states A and B need the same number of Maxwell arms (the arms "
                            "are the internal state)", key="model.B.arm_stiffness")


def check_hill(section: dict, scenario: dict) -> None:
    _check_length(section, scenario)
    _check_levels(section, scenario)
    length = scenario.get("length")
    if length:
        shortest = length["offset"] - (length["amplitude"] if length["type"] == "sine" else 0.0)
        if shortest <= 0:
            raise ScenarioError(f"the Hill model needs a positive length (in optimal lengths); "
                                f"offset − amplitude = {shortest:g}", key="length.offset")
    _check_activation_step(section, scenario)
    stim = scenario.get("stimulus")
    if not stim:
        return
    if section["dynamics"] == "twitch" and stim["type"] != "spikes":
        raise ScenarioError("dynamics = \"twitch\" is driven by spikes: set [stimulus] type = "
                            f"\"spikes\" (got {stim['type']!r})", key="model.dynamics")
    if section["dynamics"] != "twitch" and stim["type"] not in ("pulse-train", "constant"):
        raise ScenarioError(f"dynamics = {section['dynamics']!r} switches at a pulse train's "
                            f"phases; got stimulus type {stim['type']!r}", key="stimulus.type")


# RK4 on da/dt = −a/τ is stable for dt/τ < 2.785; the margin keeps the orbit's Newton
# iteration converging (measured on figS1_hill_orbit: dt/τ = 2.5 converges, 3.3 does not)
_RK4_STEPS_PER_TAU = 2.5


def _check_activation_step(section: dict, scenario: dict) -> None:
    """A time constant of the activation dynamics that the run's RK4 step resolves."""
    run = scenario.get("run") or {}
    if "dt" not in run or (scenario.get("analysis") or {}).get("type") == "work-map":
        return  # the work map steps by analysis.steps_per_cycle
    keys = {"first-order": ("A.tau", "B.tau"), "twitch": ("twitch_tau",)}
    for key in keys.get(section["dynamics"], ()):
        node = section
        for part in key.split("."):
            node = node[part]
        if run["dt"] > _RK4_STEPS_PER_TAU * node:
            raise ScenarioError(f"the activation time constant {node:g} is too short for "
                                f"run.dt = {run['dt']:g}: RK4 needs dt <= "
                                f"{_RK4_STEPS_PER_TAU:g}·τ, so τ >= "
                                f"{run['dt'] / _RK4_STEPS_PER_TAU:g} (or shorten run.dt)",
                                key=f"model.{key}")


def _need_switched_model(scenario: dict, analysis: str) -> None:
    need_capability(scenario, "switched", f"analysis '{analysis}'")
    if scenario["length"]["type"] == "sampled":
        raise ScenarioError(f"analysis '{analysis}' needs a periodic length: \"sine\" or "
                            "\"isometric\"", key="length.type")


def check_orbit(section: dict, scenario: dict) -> None:
    _need_switched_model(scenario, "orbit")
    if section["section"] != "phase" and scenario["stimulus"]["type"] != "pulse-train":
        raise ScenarioError("section = \"on\"/\"off\" names a pulse train's switching plane; "
                            "use section = \"phase\" with this stimulus", key="analysis.section")


def check_work_map(section: dict, scenario: dict) -> None:
    _need_switched_model(scenario, "work-map")
    if scenario["stimulus"]["type"] != "pulse-train":
        raise ScenarioError("a work map varies a pulse train's phases: set [stimulus] type = "
                            "\"pulse-train\"", key="stimulus.type")
    if scenario["model"]["type"] == "hill" and scenario["model"]["dynamics"] == "twitch":
        raise ScenarioError("a work map needs pulse-train switching, not twitch activation",
                            key="model.dynamics")
    if scenario["length"]["type"] != "sine":
        raise ScenarioError("a work map needs a sinusoidal length", key="length.type")
    if section["omega_min"] >= section["omega_max"]:
        raise ScenarioError(f"omega_min ({section['omega_min']:g}) must be below omega_max "
                            f"({section['omega_max']:g})", key="analysis.omega_max")


_NOUNS = {"switched": "a switched model", "continuation": "a model whose orbits can be "
          "continued", "flowchart": "an ensemble model"}


def need_capability(scenario: dict, capability: str, what: str, *,
                    file: str | None = None) -> None:
    """Refuse (one line, key ``model.type``) a scenario whose model lacks ``capability``,
    naming the model types that have it (from the registry, ``catalog.model_types``)."""
    allowed = model_types(capability)
    model = scenario.get("model")
    if model is None:
        raise ScenarioError(f"{what} needs {_NOUNS[capability]} in a [model] table (type one "
                            f"of {', '.join(allowed)}); this scenario has none",
                            key="model.type", file=file)
    if model["type"] not in allowed:
        raise ScenarioError(f"{what} needs {_NOUNS[capability]} (one of "
                            f"{', '.join(allowed)}), got {model['type']!r}", key="model.type",
                            file=file)
