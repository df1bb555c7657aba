"""Schema of recorded data (``[data]``) and the leave-one-out analysis (Methods C, Fig 5).

Light on purpose (schema only): the readers and fits are imported when a run needs them.
File paths are taken relative to the scenario file; they are checked when the run reads
them, so a shipped scenario whose fixtures are absent still validates.
"""

from __future__ import annotations

from ...core.errors import ScenarioError
from ...data.cycles import KEEP_GRAMMAR, parse_keep
from ...data.units import choices as _unit_choices
from ..schema import POSITIVE as _POS
from ..schema import Field, Variant

# Keys that apply to some sources only default to unset (None, the default named in the
# doc): set explicitly for another source they are refused (_activation_sources.check).
ACTIVATION = {
    "source": Field("str", "parameters", "where the activation comes from: a recorded "
                    "isometric twitch (\"twitch-file\", fitted), the twitch constants below "
                    "(\"parameters\"), a column of each recording (\"column\") or isometric "
                    "recordings under the same stimulus (\"isometric-file\")",
                    choices=("twitch-file", "parameters", "column", "isometric-file")),
    "twitch": Field("path", None, "twitch recording (.ddf or .csv, in data's units), "
                    "relative to the scenario file; source = \"twitch-file\""),
    "fit_latency": Field("bool", None, "also fit a latency before the twitch rises "
                         "(twitch-file only; unset: false)"),
    "c": Field("float", None, "twitch scale c of c·t^k·e^(−t/τ) (normalised twitch, t in "
               "ms; unset: 3.39e-4, the paper's sculpin value; parameters only)", "ms^-k",
               **_POS),
    "k": Field("float", None, "twitch exponent k (unset: 2.99; parameters only)", "", **_POS),
    "tau": Field("float", None, "twitch decay time τ (unset: 13.2; parameters only)", "ms",
                 **_POS),
    "latency": Field("float", None, "twitch latency before the rise (unset: 0; parameters "
                     "only)", "ms", lo=0.0),
    "periodic": Field("str", None, "periodic activation of twitch sources: the paper's shift "
                      "δ with a*(δ) = a*(T+δ) (\"offset\", the unset default) or the exact sum "
                      "of earlier cycles' tails (\"sum\")", choices=("offset", "sum")),
    "spike_interval": Field("float", None, "twitch sources: a stimulus pulse of duration d "
                            "is ceil(d/Δ) spikes, one every Δ from its rising edge; unset or "
                            "0: one spike per pulse", "ms", lo=0.0),
    "column": Field("str", None, "source = \"column\": the recordings' column holding the "
                    "activation (normalised by its maximum over the set)"),
    "isometric": Field("str_list", None, "source = \"isometric-file\": isometric "
                       "recordings under the loops' stimulus, one per loop or one for all "
                       "(shifted to each loop's stimulus phase), relative to the scenario "
                       "file"),
    "lag": Field("float", None, "first-order lag τ of τ·da/dt = s − a applied to the source "
                 "(its periodic steady solution); the starting value when fitted (unset: "
                 "0, none)", "ms", lo=0.0),
    "fit_lag": Field("bool", None, "fit the lag τ inside each leave-one-out fold (unset: "
                     "false)"),
}


def _activation_table(doc: str) -> Field:
    return Field("table", doc=doc, fields=ACTIVATION)


FILES = Variant("files", {
    "files": Field("str_list", doc="recordings, relative to the scenario file; one loop "
                          "each (the mean of the kept cycles)"),
    "format": Field("str", "auto", "file format; \"auto\" goes by extension (.ddf, else CSV)",
                    choices=("auto", "ddf", "csv")),
    "cycles": Field("str", "lo", "cycle definition: rest length to rest length (\"lo\"), "
                    "peak to peak (\"p2p\"), trough to trough (\"t2t\") or phase 0 of the "
                    "least-squares sine fit of the length, whole cycles only (\"sine\")",
                    choices=("lo", "p2p", "t2t", "sine")),
    "keep": Field("str", "", f"cycles kept: {KEEP_GRAMMAR}, as `hybridloop analyze "
                  "--keep` reads them; \"\" keeps every whole cycle"),
    "gear_ratio": Field("float", 1.0, "lever gear ratio: length / G, force × G", "", **_POS),
    "time_unit": Field("str", "s", "time unit of every CSV the scenario reads (recordings, "
                       "twitch, isometric)", choices=_unit_choices("time")),
    "length_unit": Field("str", "mm", "CSV length unit", choices=_unit_choices("length")),
    "force_unit": Field("str", "mN", "CSV force unit", choices=_unit_choices("force")),
    "frequency": Field("float", 0.0, "cycle frequency; 0 takes it from the file's protocol "
                       "or the length spectrum", "Hz", lo=0.0),
    "activation": _activation_table("how the activation a(t) is built from a twitch"),
}, "recorded work loops (Aurora Scientific .ddf or CSV time,length,force[,stimulus])",
    check="hybridloop.scenario.specs.data:check_files")

SYNTHETIC = Variant("synthetic-sculpin", {
    "frequency": Field("float", 5.0, "cycle frequency", "Hz", **_POS),
    "rest_length": Field("float", 10.0, "muscle rest length L0", "mm", **_POS),
    "strain": Field("float", 0.05, "strain amplitude ΔL/L0", "", **_POS),
    "spikes": Field("int", 3, "stimulus spikes per cycle", lo=1),
    "interval": Field("float", 20.0, "time between spikes", "ms", **_POS),
    "phases": Field("int", 12, "loops, first spikes at 0°, 360°/n, ...", lo=3, hi=72),
    "force": Field("float", 100.0, "F_A0, ideal force of the stimulated basis loop", "mN"),
    "storage": Field("float", 60.0, "E′_A, storage modulus of the stimulated basis loop",
                     "mN/mm"),
    "loss": Field("float", 40.0, "E″_A, loss modulus of the stimulated basis loop", "mN/mm"),
    "passive_force": Field("float", 0.0, "F_B0 of the passive basis loop", "mN"),
    "passive_storage": Field("float", 0.0, "E′_B", "mN/mm"),
    "passive_loss": Field("float", 0.0, "E″_B", "mN/mm"),
    "noise": Field("float", 0.02, "independent Gaussian noise per sample, as a fraction of "
                   "F_A0 (seeded by `seed`)", "", lo=0.0),
    "activation": _activation_table("twitch constants (source must be \"parameters\")"),
}, "a generated sculpin-like set (Johnson & Johnston 1991 protocol) with a known basis loop",
    check="hybridloop.scenario.specs.data:check_synthetic")

LEAVE_ONE_OUT = Variant("leave-one-out", {
    "passive": Field("bool", False, "also fit a passive basis loop F_B (three more "
                     "parameters per harmonic set); false takes F_B = 0 as the paper does"),
    "harmonics": Field("int", 1, "harmonics of each basis loop", lo=1, hi=5),
    "fit_delay": Field("bool", False, "fit an onset delay t0 shifting every spike"),
    "delay": Field("float", 0.0, "onset delay t0 (the starting value when fitted)", "ms"),
    "summation": Field("str", "linear", "how twitches add: linearly (the paper) or with a "
                       "saturating non-linearity (one more fitted parameter λ)",
                       choices=("linear", "saturating")),
    "saturation": Field("float", 1.0, "starting value of λ for saturating summation", "",
                        lo=0.0),
    "shape_space": Field("bool", True, "place each loop in the shape space (w′/w0, w″/w0) "
                         "from the fitted basis loops"),
    "bootstrap": Field("int", 200, "bootstrap draws of every loop's kept cycles (whole "
                       "cycles with replacement, seeded by the top-level seed), each fold "
                       "refitted on every draw, for the error bars of the scores; 0 skips "
                       "them (as do loops of one cycle each)", lo=0),
}, "fit the stimulated basis loop on all loops but one and predict the excluded loop "
   "(Methods C, Fig 5c and its supplement)",
    factory="hybridloop.workflows.leave_one_out:leave_one_out", needs=("data",),
    check="hybridloop.scenario.specs.data:check_leave_one_out")


def check_files(section: dict, scenario: dict) -> None:
    from ...fitting.activation_sources import check

    parse_keep(section["keep"], "data.keep")
    check(section["activation"])


def check_synthetic(section: dict, scenario: dict) -> None:
    from ...fitting.activation_sources import check

    if section["activation"]["source"] != "parameters":
        raise ScenarioError("the synthetic set is generated from twitch constants: use "
                            "source = \"parameters\"", key="data.activation.source")
    check(section["activation"])
    period_ms = 1000.0 / section["frequency"]
    train = section["interval"] * (section["spikes"] - 1)
    if train >= period_ms:
        raise ScenarioError(f"the spike train lasts {train:g} ms, not shorter than the "
                            f"{period_ms:g} ms cycle", key="data.interval")


def check_leave_one_out(section: dict, scenario: dict) -> None:
    data = scenario.get("data", {})
    count = len(data["files"]) if data.get("type") == "files" else data.get("phases", 0)
    if count < 3:
        raise ScenarioError(f"leave-one-out needs at least 3 loops, got {count}",
                            key="data.files")
    if abs(section["delay"]) * 1e-3 * _frequency(data) > 0.25:
        raise ScenarioError("the onset delay exceeds a quarter cycle", key="analysis.delay")
    if section["bootstrap"] == 1:
        raise ScenarioError("bootstrap = 1: a spread needs at least 2 draws (0 skips the "
                            "bootstrap)", key="analysis.bootstrap")


def _frequency(data: dict) -> float:
    return data.get("frequency") or 0.0


VARIANTS = {"data": (FILES, SYNTHETIC), "analysis": (LEAVE_ONE_OUT,)}
