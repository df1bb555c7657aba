"""Schema of ``[model] type = "crossbridge"``: the Walcott (2014) Monte Carlo sarcomere.

Defaults are the paper's Methods (N = 500,000, D = 100, C = 11, E = 1, K = 0.2). Units are
the model's own: time 1/k_a, length one power stroke d, force k·d per crossbridge. The
stimulus of this model is the coupling strength ε itself (no pCa conversion).
"""

from __future__ import annotations

from ...core.errors import ScenarioError
from ..schema import POSITIVE as _POS
from ..schema import Field, Variant

FIELDS = {
    "n": Field("int", 500_000, "number of crossbridges N (lattice sites)", "", lo=1),
    "D": Field("float", 100.0, "stiffness parameter: attachment strains are drawn from "
               "N(0, 1/D)", "1/d²", **_POS),
    "C": Field("int", 11, "coupling range: β(i, j, ε) of the Methods' five cases", "sites",
               lo=1, hi=30),
    "E": Field("float", 1.0, "strain dependence of detachment g(x) = exp(-E (x+1)) / K",
               "1/d", lo=0.0),
    "K": Field("float", 0.2, "detachment scale of g(x) = exp(-E (x+1)) / K", "k_a/k_d",
               **_POS),
    "distance": Field("str", "lattice", "how i and j count: \"lattice\" = lattice distance "
                      "(adjacent neighbour at 1), \"gaps\" = empty sites in between (adjacent "
                      "at 0)", choices=("lattice", "gaps")),
    "chain": Field("int", 0, "sites per periodic chain (n must be a multiple); 0: one "
                   "periodic ring per group", "sites", lo=0),
    "groups": Field("int", 1, "independent sub-ensembles of n/groups motors (whole chains), "
                    "also written one by one (force_g<k>, attached_g<k>): replicas within "
                    "one run", lo=1, hi=64),
    "initial": Field("str", "rest", "state at t = 0: \"rest\" = all detached, "
                     "\"equilibrated\" = after an isometric pre-run at L(0) and ε(0)",
                     choices=("rest", "equilibrated")),
    "equilibrate": Field("float", 60.0, "duration of that pre-run", "1/k_a", lo=0.0),
    "decimate": Field("int", 1, "keep every k-th time step in the traces", lo=1),
    "engine": Field("str", "taichi", "\"taichi\" kernel or its vectorised \"numpy\" twin "
                    "(same rules and random streams, slower)", choices=("taichi", "numpy")),
}

# dt = 0.02: the isometric tension at ε = e^-5 is ~+19 % above its dt → 0 limit (0.140 vs
# ≈ 0.118; +47 % at dt = 0.05), at ε = 0.15 within ~1 % (tests/test_crossbridge_convergence.py
# checks the first order; the numbers are in the README). The flow chart's comparisons
# (r, work ratios) agree between dt = 0.02 and 0.01 within their error bars.
RUN_DEFAULTS = {"dt": 0.02}


def check(model: dict, scenario: dict) -> None:
    """Lattice consistency and a stimulus that is a coupling strength (ε >= 0)."""
    C, n, chain, groups = model["C"], model["n"], model["chain"], model["groups"]
    if chain and n % chain:
        raise ScenarioError(f"n = {n} is not a multiple of chain = {chain}", key="model.chain")
    if not chain and n % groups:
        raise ScenarioError(f"n = {n} does not split into {groups} groups", key="model.groups")
    if chain and (n // chain) % groups:
        raise ScenarioError(f"{n // chain} chains do not split into {groups} groups",
                            key="model.groups")
    length = chain or n // groups
    if length < 2 * C + 2:
        raise ScenarioError(f"a periodic chain needs more than 2C + 1 = {2 * C + 1} sites, got "
                            f"{length}", key="model.chain" if chain else "model.n")
    stim = scenario.get("stimulus") or {}
    for key in ("value", "high", "low"):
        if key in stim and stim[key] < 0:
            raise ScenarioError(f"the crossbridge stimulus is the coupling strength ε >= 0, "
                                f"got {stim[key]:g}", key=f"stimulus.{key}")
    if stim.get("type") == "sampled" and min(stim["values"]) < 0:
        raise ScenarioError("the crossbridge stimulus is the coupling strength ε >= 0",
                            key="stimulus.values")
    if stim.get("type") == "spikes":
        raise ScenarioError("the crossbridge model takes ε (constant, pulse-train or sampled), "
                            "not spikes", key="stimulus.type")
    _check_length_range(model, scenario.get("length") or {})


def _check_length_range(model: dict, length: dict) -> None:
    """The kernel stores exp(−E·a) per motor (a = x − L): keep E·(|L| + 1) far from the
    overflow of exp (≈ 709), else detachment rates become inf·0 = NaN."""
    reach = abs(length.get("offset", 0.0)) + abs(length.get("amplitude", 0.0))
    if length.get("type") == "sampled" and length.get("values"):
        reach = max(abs(v) for v in length["values"])
    if model["E"] * (reach + 1.0 + 10.0 / model["D"] ** 0.5) > 600.0:
        raise ScenarioError(f"lengths up to |L| = {reach:g} power strokes with E = "
                            f"{model['E']:g} overflow exp(−E(x + 1)); keep E·(|L| + 1) < 600",
                            key="length.offset")


def motors(scenario: dict) -> int:
    """The state: one site per motor (attached or not, and its strain)."""
    return scenario["model"]["n"]


MODEL = Variant(
    "crossbridge", FIELDS,
    "Walcott (2014) crossbridge ensemble: N motors on a lattice, attachment at rate "
    "β(i, j, ε) with strain N(0, 1/D), detachment at g(x); stimulus = ε",
    factory="hybridloop.models.crossbridge:crossbridge_model",
    run_defaults=RUN_DEFAULTS,
    check="hybridloop.scenario.specs.crossbridge:check",
    capabilities=frozenset({"flowchart"}), cost="monte-carlo", state_dim=motors,
)


VARIANTS = {"model": (MODEL,)}
