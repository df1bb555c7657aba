"""``hybridloop isometric FILE...``: stimulus, peak, rise and relaxation timing of
isometric twitches and tetani (workloopR's ``isometric_timing``; definitions in
``hybridloop.data.isometric``).

Prints a table, or with ``--json`` one object per file (a list for several files) with
``stimulus_time``, ``stimulus_force``, ``peak_time``, ``peak_force`` and ``rise`` and
``relaxation`` as lists of ``{percent, time, force}``. Every option is checked before any
file is read; a recording whose length moves (a work loop) is refused
(``data.isometric.check_isometric``). Writes no file.
"""

from __future__ import annotations

import argparse
import json

from .args import positive_float

HELP = "stimulus, peak, rise and relaxation times and forces of isometric twitches/tetani"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("files", nargs="+", metavar="FILE",
                        help=".ddf (Aurora Scientific DMC) or CSV with time, length, force "
                        "and stimulus columns")
    parser.add_argument("--rise", default="10,90", metavar="PERCENTS",
                        help="set points of the rise, percent of stimulus-to-peak force "
                        "(default 10,90)")
    parser.add_argument("--relax", default=None, metavar="PERCENTS",
                        help="set points of the relaxation (default 90,50 for a twitch, none "
                        "for a tetanus, as workloopR)")
    parser.add_argument("--gear-ratio", type=positive_float, default=1.0, metavar="G",
                        help="lever gear ratio: length / G, force × G (default 1)")
    parser.add_argument("--kind", choices=("twitch", "tetanus"), default=None,
                        help="experiment kind of a CSV file (a .ddf says it; default twitch)")
    parser.add_argument("--time-unit", choices=("s", "ms"), default="s", help="CSV time unit")
    parser.add_argument("--force-unit", default="mN", help="CSV force unit (default mN)")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")


def main(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from ..core.errors import HybridloopError
    from ..data.isometric import check_isometric, isometric_timing, parse_percentages
    from ..data.units import choices

    rise = parse_percentages(args.rise, "--rise")
    relax = None if args.relax is None else parse_percentages(args.relax, "--relax")
    if args.force_unit not in choices("force"):
        raise HybridloopError(f"--force-unit: expected one of {', '.join(choices('force'))}, "
                              f"got {args.force_unit!r}")
    results = []
    for name in args.files:
        options = {} if name.lower().endswith(".ddf") else {
            "time_unit": args.time_unit, "force_unit": args.force_unit}
        rec = _read(name, options).with_gear_ratio(args.gear_ratio)
        check_isometric(rec)  # before --kind: a .ddf's own protocol may say "workloop"
        if args.kind or rec.kind not in ("twitch", "tetanus"):
            rec = replace(rec, kind=args.kind or "twitch")
        results.append(isometric_timing(rec, rise, relax))
    if args.json:
        print(json.dumps(results[0] if len(results) == 1 else results, indent=2))
    else:
        for r in results:
            _print(r)
    return 0


def _read(name: str, options: dict):
    """The recording, its reader's warnings printed as ``hybridloop: warning:`` lines."""
    import sys
    import warnings

    from ..data.read import read_recording

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            return read_recording(name, **options)
        finally:  # warnings first: they may explain an error
            for w in caught:
                print(f"hybridloop: warning: {w.message}", file=sys.stderr)


def _print(r: dict) -> None:
    unit = r["units"]["force"]
    print(f"{r['file']} ({r['kind']})")
    print(f"  {'stimulus':>16s}  {r['stimulus_time']:.4f} s  {r['stimulus_force']:.6g} {unit}")
    print(f"  {'peak':>16s}  {r['peak_time']:.4f} s  {r['peak_force']:.6g} {unit}")
    for label, points in (("rising", r["rise"]), ("relaxing", r["relaxation"])):
        for p in points:
            where = "-" if p["time"] is None else (f"{p['time']:.4f} s  "
                                                   f"{p['force']:.6g} {unit}")
            print(f"  {label + ' ' + format(p['percent'], 'g') + ' %':>16s}  {where}")
