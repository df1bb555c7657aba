"""``hybridloop poincare FILE [--section DEG] [--json]``: the periodic orbit at a Poincaré section.

Prints the fixed point, the Floquet multipliers, the slowest time constant and the cycles
the return map needs from the model's initial state (placed on the section) to converge;
``--json`` prints one object instead (keys ``section_deg``, ``fixed_point``, ``multipliers``
as ``[re, im]`` pairs, ``max_abs_multiplier``, ``cycles_to_converge`` and more). A PNG shows
the orbit in its phase space with the switching planes and the return-map iterates.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import sys
from pathlib import Path

from ..core.errors import ScenarioError
from ..scenario.specs.switched import need_capability
from . import args as _types

HELP = "periodic orbit of a switched model at a Poincaré section: fixed point, multipliers"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", help="scenario file (a switched model), or a shipped name")
    parser.add_argument("--section", type=_types.finite_float, metavar="DEG",
                        help="section phase in degrees (default: the analysis's section, or "
                        "the switch-on plane φ_A of a pulse train, else 0)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE", help="override one scenario key (TOML value)")
    parser.add_argument("--png", metavar="PATH",
                        help="figure path (default: runs/poincare/<scenario name>.png)")
    parser.add_argument("--no-png", action="store_true", help="skip the figure")


def main(args: argparse.Namespace) -> int:
    # Taichi prints its banner on stdout; keep stdout for the result (one JSON object).
    with contextlib.redirect_stdout(sys.stderr):
        out, name = _compute(args)
    if args.json:
        json.dump(out, sys.stdout, indent=2)
        print()
    else:
        _print(name, out)
    return 0


def _compute(args: argparse.Namespace) -> tuple[dict, str]:
    import matplotlib

    matplotlib.use("Agg")
    from ..figures.switched import orbit_figure
    from ..scenario.shipped import load_named
    from ..workflows.switched import section_phase

    scenario = load_named(args.file, args.overrides)
    where = args.file
    need_capability(scenario.data, "switched", "poincare", file=where)
    if "stimulus" not in scenario.data or "length" not in scenario.data:
        raise ScenarioError("poincare needs [length] and [stimulus] tables", file=where)
    an = scenario["analysis"] if scenario["analysis"]["type"] == "orbit" else {}
    if args.png and not args.no_png:  # an unwritable place fails before the work
        from ..system.figfile import prepare_folder

        prepare_folder(Path(args.png).parent, "--png")
    study = scenario.model().orbit_study(scenario.length_protocol(),
                        scenario.stimulus_protocol(), section_phase(scenario, args.section),
                        dt=scenario["run"]["dt"], n=scenario["run"]["samples_per_cycle"],
                        tolerance=an.get("tolerance", 1e-6),
                        max_cycles=an.get("max_cycles", 200), transient=an.get("transient", 3))
    out = study.result.to_json()
    if not args.no_png:
        png = Path(args.png) if args.png else Path("runs") / "poincare" / f"{scenario.name}.png"
        from ..system.figfile import save_figure

        save_figure(orbit_figure(study, scenario.name), png, "--png")
        out["png"] = str(png)
    return out, scenario.name


def _fmt(z: list[float]) -> str:
    re, im = z
    return f"{re:.6g}" if im == 0 else f"{re:.6g}{im:+.6g}i"


def _print(name: str, out: dict) -> None:
    tau = out["slowest_time_constant"]
    conv = out["cycles_to_converge"]
    pred = out["cycles_predicted"]
    lines = [
        f"{name}: Poincaré section at {out['section_deg']:.4f}° (mode {out['mode']} on the "
        f"section, period {out['period']:.6g})",
        f"fixed point          {', '.join(f'{v:.10g}' for v in out['fixed_point'])}",
        f"multipliers          {', '.join(_fmt(m) for m in out['multipliers'])}"
        f"   (max |μ| = {out['max_abs_multiplier']:.6g})",
        f"slowest time const.  {'inf' if tau is None else f'{tau:.6g}'} model time "
        "(τ = −T/ln|μ|)",
        f"cycles to converge   {conv if conv is not None else 'not within the limit'} "
        f"(tolerance {out['tolerance']:g}; predicted from max|μ|: "
        f"{'—' if pred is None else math.ceil(pred - 1e-9)})",
        f"net work per cycle   {out['net_work']:.8g}",
    ]
    if "png" in out:
        lines.append(f"figure               {out['png']}")
    print("\n".join(lines))
