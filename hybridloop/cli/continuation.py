"""``hybridloop continue FILE --parameter KEY --from A --to B [--json]``: a branch of orbits.

Continues the scenario's periodic orbit (a switched model) in one scenario key and prints
the special points (folds, period doublings, Neimark–Sacker points), the reason the branch
ended and a few branch points; ``--json`` prints one object instead (keys
``branch_points``, ``special_points``, ``stop_reason``, ``parameter``). Step controls
come from ``--step``/``--min-step``/``--max-step``/``--max-points``, else the scenario's
continuation analysis, else defaults.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys

from ..core.errors import ScenarioError
from ..scenario.specs.continuation import check_parameter
from ..scenario.specs.switched import need_capability
from .args import finite_float, positive_float, positive_int

HELP = "continue a switched model's periodic orbit in one scenario key (folds, doublings)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", help="scenario file (a switched model), or a shipped name")
    parser.add_argument("--parameter", required=True, metavar="KEY",
                        help="dotted scenario key, e.g. length.omega or stimulus.on")
    parser.add_argument("--from", dest="start", type=finite_float, required=True, metavar="A")
    parser.add_argument("--to", dest="stop", type=finite_float, required=True, metavar="B")
    parser.add_argument("--step", type=positive_float, help="first step (parameter units)")
    parser.add_argument("--min-step", type=positive_float)
    parser.add_argument("--max-step", type=positive_float)
    parser.add_argument("--max-points", type=positive_int)
    parser.add_argument("--fixed-duty", action="store_true",
                        help="with stimulus.on: move stimulus.off along (constant duty)")
    parser.add_argument("--period-two", action="store_true",
                        help="also continue the period-2 branch at the first period doubling")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE", help="override one scenario key (TOML value)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def main(args: argparse.Namespace) -> int:
    with contextlib.redirect_stdout(sys.stderr):  # keep stdout for the result
        out = _compute(args)
    if args.json:
        json.dump(out, sys.stdout, indent=2)
        print()
    else:
        _print(out)
    return 0


def _compute(args: argparse.Namespace) -> dict:
    from ..scenario.shipped import load_named
    from ..workflows.continuation import branch_json, compute, settings

    scenario = load_named(args.file, args.overrides)
    where = args.file
    need_capability(scenario.data, "continuation", "continue", file=where)
    if scenario["length"]["type"] != "sine":
        raise ScenarioError("continue needs a sinusoidal length", key="length.type", file=where)
    check_parameter(scenario.data, args.parameter, option="--parameter", file=where)
    if args.start == args.stop:
        raise ScenarioError(f"--from and --to are both {args.start:g}: expected a range",
                            file=where)
    if args.fixed_duty and args.parameter != "stimulus.on":
        raise ScenarioError("--fixed-duty needs --parameter stimulus.on", file=where)
    if args.max_points is not None and args.max_points < 2:
        raise ScenarioError(f"--max-points: expected an integer >= 2 (a branch has a first "
                            f"and a last point), got {args.max_points}", file=where)
    if args.min_step and args.max_step and args.min_step > args.max_step:
        raise ScenarioError(f"--min-step {args.min_step:g} exceeds --max-step "
                            f"{args.max_step:g}", file=where)
    st = settings(scenario, args.start, args.stop, step=args.step, min_step=args.min_step,
                  max_step=args.max_step, max_points=args.max_points)
    _, branch, second = compute(scenario, args.parameter, st, fixed_duty=args.fixed_duty,
                                period_two=args.period_two)
    out = {"scenario": scenario.name, **branch_json(branch)}
    if second is not None:
        out["period_two"] = branch_json(second)
    return out


def _print(out: dict) -> None:
    pts = out["branch_points"]
    lines = [f"{out['scenario']}: {len(pts)} branch points in {out['parameter']}; "
             f"{out['stop_reason']}"]
    for s in out["special_points"]:
        lines.append(f"  {s['type']:16s} at {out['parameter']} = {s['parameter']:.10g}  "
                     f"(net work {s['net_work']:.6g})")
    lines.append(f"  {'parameter':>14s} {'net work':>14s} {'mean power':>14s} "
                 f"{'max|mu|':>10s} stable")
    step = max(1, len(pts) // 10)
    for pt in pts[::step] + ([pts[-1]] if (len(pts) - 1) % step else []):
        lines.append(f"  {pt['parameter']:14.8g} {pt['net_work']:14.8g} "
                     f"{pt['mean_power']:14.8g} {pt['max_abs_multiplier']:10.3g} "
                     f"{'yes' if pt['stable'] else 'no'}")
    print("\n".join(lines))
