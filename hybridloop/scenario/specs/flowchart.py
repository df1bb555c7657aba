"""Schema of ``[analysis] type = "flowchart"``: the paper's Fig 6 flow chart on the Monte
Carlo sarcomere (and its small-amplitude supplement).

The stimulus section gives the pulse train (``high`` = ε of state A, ``low`` = ε of state
B, ``on``/``off`` = φ_A/φ_B in degrees); the length section gives the sinusoid's amplitude
and offset (its ``omega`` is replaced by each of ``periods``).
"""

from __future__ import annotations

from ...core.errors import ScenarioError
from ...data.units import choices
from ...loops.prediction import RANGES
from ..schema import Field, Variant
from .switched import need_capability

# ``[analysis.export]``: the protocols written as recordings (hybridloop.workflows.flowchart_export)
EXPORT_FIELDS = {
    "recordings": Field("bool", False, "write each period's protocols as CSV recordings "
                        "under recordings/T<period>/, with a recorded-flowchart scenario"),
    "cycles": Field("int", 3, "stationary cycles written per recording, each as simulated "
                    "(the flow chart then runs and averages max(steady_cycles, cycles))",
                    lo=1),
    "time_unit": Field("str", "s", "time unit of the written files", choices=choices("time")),
    "length_unit": Field("str", "m", "length unit of the written files",
                         choices=choices("length")),
    "force_unit": Field("str", "N", "force unit of the written files",
                        choices=choices("force")),
    "time_scale": Field("float", 1.0, "one model time unit (1/k_a) in time_unit", "",
                        lo=0.0, lo_open=True),
    "length_scale": Field("float", 1.0, "one model length unit (d) in length_unit", "",
                          lo=0.0, lo_open=True),
    "force_scale": Field("float", 1.0, "one model force unit (k·d) in force_unit", "",
                         lo=0.0, lo_open=True),
}

FIELDS = {
    "periods": Field("float_list", [10.0, 40.0, 100.0], "length-cycle periods 2π/ω, one "
                     "column of the figure each", "1/k_a", lo=0.0, lo_open=True),
    "steady_cycles": Field("int", 2, "cycles averaged after the detected transient (also "
                           "the stationary cycles the detection asks for; export.cycles "
                           "when more and the export is on)", lo=1),
    "max_cycles": Field("int", 12, "most cycles of one run while waiting for the steady "
                        "state (the run is used anyway and flagged)", lo=2),
    "small_amplitude": Field("float", 0.25, "ΔL of the small-amplitude basis loops (Fig 6 "
                             "supplement), reduced to moduli and scaled to the large "
                             "amplitude; 0 skips them", "d", lo=0.0),
    "harmonics": Field("int", 1, "harmonics kept in the small-amplitude moduli", lo=1, hi=8),
    "activation_range": Field("str", "min-max", "range that normalises a(φ) of "
                              "predicted: \"min-max\" of the raw phase average (the "
                              "paper's), or \"smoothed\": of the isometric response smoothed "
                              "by a Fourier truncation, robust to noise (predicted_minmax "
                              "beside it)", choices=RANGES),
    "trace_samples": Field("int", 512, "samples per cycle kept in the written traces", lo=16),
    "export": Field("table", doc="write the protocols as recordings (CSV time, length, "
                    "force, stimulus) for recorded-flowchart", fields=EXPORT_FIELDS),
}


def averaged_cycles(spec: dict) -> int:
    """Stationary cycles each protocol runs and averages: ``steady_cycles``, or the
    ``export.cycles`` written as recordings when more (they are the same cycles)."""
    export = spec["export"]
    return max(spec["steady_cycles"], export["cycles"] if export["recordings"] else 0)


def check(analysis: dict, scenario: dict) -> None:
    """The flow chart needs the crossbridge model, a sinusoid and a pulse train."""
    need_capability(scenario, "flowchart", "the flowchart analysis")
    if scenario["length"]["type"] != "sine":
        raise ScenarioError("the flowchart needs a sinusoidal length", key="length.type")
    if scenario["stimulus"]["type"] != "pulse-train":
        raise ScenarioError("the flowchart needs a pulse-train stimulus (high = state A, "
                            "low = state B)", key="stimulus.type")
    if scenario["length"]["amplitude"] <= 0:
        raise ScenarioError("the basis loops need a sinusoid of amplitude > 0",
                            key="length.amplitude")
    stim, dt = scenario["stimulus"], scenario["run"]["dt"]
    if stim["high"] <= 0 or stim["high"] == stim["low"]:
        raise ScenarioError(f"basis loops A and B need two coupling strengths with high > 0 "
                            f"and high != low, got high = {stim['high']:g}, low = "
                            f"{stim['low']:g}", key="stimulus.high")
    if scenario["model"]["equilibrate"] <= 0:
        raise ScenarioError("the flow chart starts every protocol from an equilibrated "
                            "isometric state: set model.equilibrate > 0",
                            key="model.equilibrate")
    periods = analysis["periods"]
    repeated = sorted({p for p in periods if periods.count(p) > 1})
    if repeated:
        raise ScenarioError(f"expected distinct periods, got {periods} ({repeated[0]:g} "
                            "twice: each period is one column of the chart)",
                            key="analysis.periods")
    shortest = min(periods)
    if shortest < 16 * dt:
        raise ScenarioError(f"period {shortest:g} is shorter than 16 time steps (dt = {dt:g}): "
                            "a cycle must be resolved", key="analysis.periods")
    averaged = averaged_cycles(analysis)
    if analysis["max_cycles"] < averaged:
        raise ScenarioError(f"max_cycles = {analysis['max_cycles']} cannot hold the {averaged} "
                            "stationary cycles each protocol averages (max(steady_cycles, "
                            "export.cycles))", key="analysis.max_cycles")
    small = analysis["small_amplitude"]
    if small >= scenario["length"]["amplitude"]:
        raise ScenarioError(f"small_amplitude = {small:g} must lie below length.amplitude = "
                            f"{scenario['length']['amplitude']:g} (0 skips it)",
                            key="analysis.small_amplitude")


ANALYSIS = Variant(
    "flowchart", FIELDS,
    "Fig 6 flow chart: basis loops at constant high/low stimulus, the isometric response to "
    "the pulse train (→ a(t)), the work loop, and the spliced and predicted loops compared "
    "with it per frequency; optional small-amplitude basis loops",
    factory="hybridloop.workflows.flowchart:flowchart",
    needs=("model", "length", "stimulus"),
    check="hybridloop.scenario.specs.flowchart:check",
)


VARIANTS = {"analysis": (ANALYSIS,)}
