"""Schema of ``[analysis] type = "recorded-flowchart"``: the paper's Fig 6 flow chart on
recordings (basis loops A and B, the isometric response, work loops).

The workflow is ``hybridloop.workflows.recorded_flowchart``. Paths are relative to the
scenario file and are read in the units given here (``data.units``)."""

from __future__ import annotations

from ...core.errors import ScenarioError
from ...data.read import parse_keep
from ...data.units import choices
from ...loops.prediction import RANGES
from ..schema import POSITIVE as _POS
from ..schema import Field, Variant

FIELDS = {
    "basis_A": Field("path", doc="basis loop A: the sinusoid under constant high stimulation"),
    "basis_B": Field("path", doc="basis loop B: the sinusoid unstimulated (or at low "
                     "stimulation)"),
    "isometric": Field("str_list", doc="isometric response to the pulse train: one file "
                       "per work loop, or one for all (aligned by each loop's stimulus "
                       "phase)"),
    "work_loops": Field("str_list", doc="work loops under pulse trains, each predicted"),
    "isometric_A": Field("path", "", "isometric recording at constant high stimulation "
                         "(with isometric_B: the predicted_levels comparison); \"\" skips"),
    "isometric_B": Field("path", "", "isometric recording at constant low stimulation"),
    "format": Field("str", "auto", "file format; \"auto\" goes by extension (.ddf, else CSV)",
                    choices=("auto", "ddf", "csv")),
    "cycles": Field("str", "sine", "cycle definition of the sinusoidal records (see "
                    "data.cycles)", choices=("lo", "p2p", "sine")),
    "keep": Field("str", "", "cycles kept, \"first:last\"; \"\" keeps every whole cycle"),
    "time_unit": Field("str", "s", "CSV time unit", choices=choices("time")),
    "length_unit": Field("str", "mm", "CSV length unit", choices=choices("length")),
    "force_unit": Field("str", "mN", "CSV force unit", choices=choices("force")),
    "frequency": Field("float", 0.0, "cycle frequency; 0 takes it from the file's protocol "
                       "or the length", "Hz", lo=0.0),
    "gear_ratio": Field("float", 1.0, "lever gear ratio: length / G, force × G", "", **_POS),
    "activation_range": Field("str", "min-max", "range that normalises a(φ) of "
                              "predicted: \"min-max\" of the raw phase average (the "
                              "paper's), or \"smoothed\": of the isometric response smoothed "
                              "by a Fourier truncation, robust to noise (predicted_minmax "
                              "beside it)", choices=RANGES),
    "bootstrap": Field("int", 200, "bootstrap draws of every record's kept cycles (whole "
                       "cycles with replacement, seeded by the top-level seed) for the "
                       "error bars of every comparison; 0 skips them", lo=0),
}


def check(section: dict, scenario: dict) -> None:
    parse_keep(section["keep"], key="analysis.keep")
    n_iso, n_work = len(section["isometric"]), len(section["work_loops"])
    if n_iso not in (1, n_work):
        raise ScenarioError(f"expected one isometric file or one per work loop ({n_work}), "
                            f"got {n_iso}", key="analysis.isometric")
    if bool(section["isometric_A"]) != bool(section["isometric_B"]):
        raise ScenarioError("the isometric levels need both isometric_A and isometric_B "
                            "(or neither)", key="analysis.isometric_B")
    if section["bootstrap"] == 1:
        raise ScenarioError("bootstrap = 1: a spread needs at least 2 draws (0 skips the "
                            "bootstrap)", key="analysis.bootstrap")


ANALYSIS = Variant(
    "recorded-flowchart", FIELDS,
    "Fig 6 flow chart on recordings: basis loops A and B, the isometric response to the "
    "pulse train (→ a(φ)) and work loops; the spliced and predicted loops compared with "
    "each work loop",
    factory="hybridloop.workflows.recorded_flowchart:recorded_flowchart",
    check="hybridloop.scenario.specs.recorded_flowchart:check",
)

VARIANTS = {"analysis": (ANALYSIS,)}
