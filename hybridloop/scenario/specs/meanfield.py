"""Schema of ``[model] type = "crossbridge-meanfield"``: the N → ∞ limit of the Monte Carlo.

Same parameters and meaning as ``type = "crossbridge"`` (C, D, E, K, distance; stimulus = ε)
without N; the lattice is a run-length distribution closed by ``closure`` and the strains of
attached motors live on an anchor grid (``docs/meanfield.md``). Only schema lives here.
"""

from __future__ import annotations

import math

from ...core.errors import ScenarioError
from ...models.meanfield.model import DT_DEFAULTS
from ...models.meanfield.rhs import INTEGRATORS, RK4_STABLE
from ..schema import POSITIVE as _POS
from ..schema import ByModelKey, Field, Variant
from .crossbridge import FIELDS as _MC

FIELDS = {
    "D": _MC["D"], "C": _MC["C"], "E": _MC["E"], "K": _MC["K"], "distance": _MC["distance"],
    "closure": Field("str", "runs", "lattice closure: \"runs\" = clusters and gaps as "
                     "independent alternating runs, \"gaps\" = consecutive gaps between "
                     "attached motors independent", choices=("runs", "gaps")),
    "integrator": Field("str", "lawson", "time stepping: \"lawson\" = integrating-factor RK4 "
                        "(stiff parts exact, invariants projected; dt set by accuracy) or "
                        "\"rk4\" = classical RK4 (needs dt·(high·max_gap + 3) < 2.7, e.g. "
                        "run.dt = 0.01)", choices=INTEGRATORS),
    "exact": Field("int", 22, "run lengths held exactly up to here (geometric pivots beyond)",
                   "sites", lo=2, hi=200),
    "ratio": Field("float", 1.2, "growth of the run-length pivots beyond `exact`", "",
                   lo=1.01, hi=2.0),
    "max_gap": Field("int", 1500, "longest gap on the pivots (a longer merged gap keeps its "
                     "sites, not its count: at ε = e^-5 under a sine of amplitude 1, 600 loses "
                     "~1e-7 gaps per 1/k_a, 1500 none measurable); integrator \"rk4\" is "
                     "stable for dt·(high·max_gap + 3) < 2.7", "sites", lo=8, hi=100_000),
    "max_cluster": Field("int", 100, "longest cluster of attached motors on the pivots",
                         "motors", lo=4, hi=10_000),
    "strain_step": Field("float", 0.05, "anchor grid step of the attached strains (<= σ/2 = "
                         "D^-1/2 / 2 keeps the strain moments spectrally accurate)", "d",
                         **_POS),
    "strain_margin": Field("float", 0.6, "anchor grid reach beyond the strain-0 anchors of "
                           "the length range", "d", **_POS),
    "equilibrate": Field("float", 60.0, "duration shown for the isometric pre-run (the "
                         "steady state itself is solved for)", "1/k_a", lo=0.0),
    "engine": Field("str", "taichi", "\"taichi\" batch kernel or the NumPy reference "
                    "(also any length protocol)", choices=("taichi", "numpy")),
}

# dt = 0.1 for the Lawson integrator (accuracy: force within ~1e-4 of dt → 0, docs/meanfield.md
# §4). RK4 on the fastest split of long gaps (rate ≈ ε·max_gap) needs
# dt·(ε_high·max_gap + 3) < 2.7, e.g. dt = 0.01: 0.15 · 1500 · 0.01 + 0.03 = 2.28.
RUN_DEFAULTS = {"dt": ByModelKey("integrator", DT_DEFAULTS)}
LAWSON_DT_MAX = 0.5  # beyond, one step spans a large part of the fastest loop (T = 10)


def check(model: dict, scenario: dict) -> None:
    """A coupling-strength stimulus (constant or pulse train) and a stable step."""
    stim = scenario.get("stimulus") or {}
    for key in ("value", "high", "low"):
        if key in stim and stim[key] < 0:
            raise ScenarioError(f"the crossbridge stimulus is the coupling strength ε >= 0, "
                                f"got {stim[key]:g}", key=f"stimulus.{key}")
    if stim.get("type") == "spikes":
        raise ScenarioError("the mean-field crossbridge takes ε (constant, pulse-train or "
                            "sampled), not spikes", key="stimulus.type")
    top = max([stim.get(k, 0.0) for k in ("value", "high", "low")]
              + list(stim.get("values", [])) + [0.0])
    _check_step(model, scenario, top)
    length = scenario.get("length") or {}
    if length.get("type") == "sampled" and model["engine"] == "taichi":
        raise ScenarioError("the Taichi mean-field kernel takes a sine or isometric length; "
                            "use model.engine = \"numpy\" for a sampled length",
                            key="model.engine")


def _check_step(model: dict, scenario: dict, top: float) -> None:
    dt = scenario["run"]["dt"]  # validated: the integrator's default if not given
    if model["integrator"] == "lawson":
        if dt > LAWSON_DT_MAX:
            raise ScenarioError(f"run.dt = {dt:g} is too long for the Lawson integrator: "
                                f"expected <= {LAWSON_DT_MAX:g} (default "
                                f"{DT_DEFAULTS['lawson']:g})", key="run.dt")
        if (scenario.get("stimulus") or {}).get("type") == "sampled":
            raise ScenarioError("a sampled ε needs model.integrator = \"rk4\" (the Lawson "
                                "step tabulates one exponential per stimulus level)",
                                key="model.integrator")
    elif dt * (top * model["max_gap"] + 3.0) >= RK4_STABLE:
        raise ScenarioError(f"run.dt = {dt:g} is unstable for RK4 with ε up to {top:g} and "
                            f"max_gap = {model['max_gap']}: need dt·(ε·max_gap + 3) < "
                            f"{RK4_STABLE:g} (e.g. run.dt = {DT_DEFAULTS['rk4']:g})",
                            key="run.dt")


def state_dim(scenario: dict) -> int:
    """Gap pivots, cluster pivots (closure "runs") and the anchors of the attached strains
    over the length range: the size of ``models.meanfield.rhs.Lattice``'s state."""
    from ...models.meanfield.ops import pivots

    model, length = scenario["model"], scenario.get("length") or {}
    runs = model["closure"] == "runs"
    size = pivots(1 if runs else 0, model["exact"], model["max_gap"], model["ratio"]).size
    if runs:
        size += pivots(1, model["exact"], model["max_cluster"], model["ratio"]).size
    offset, reach = length.get("offset", 0.0), length.get("amplitude", 0.0)
    if length.get("type") == "sampled" and length.get("values"):
        lo, hi = min(length["values"]), max(length["values"])
    else:
        lo, hi = offset - reach, offset + reach
    h, margin = model["strain_step"], model["strain_margin"]  # as rhs.anchor_grid
    return size + math.ceil((-lo + margin) / h) - math.floor((-hi - margin) / h) + 1


MODEL = Variant(
    "crossbridge-meanfield", FIELDS,
    "N → ∞ limit of the Walcott (2014) crossbridge lattice: run-length distribution (closure "
    "\"runs\" or \"gaps\") and strains of attached motors as a deterministic switched ODE; "
    "stimulus = ε",
    factory="hybridloop.models.meanfield.model:meanfield_model",
    run_defaults=RUN_DEFAULTS,
    check="hybridloop.scenario.specs.meanfield:check",
    capabilities=frozenset({"switched", "flowchart"}), cost="mean-field",
    state_dim=state_dim,
)

VARIANTS = {"model": (MODEL,)}
