"""``hybridloop analyze FILE...``: work, net power and stimulus phase of each recorded cycle.

Prints a table (or, with ``--json``, a list with one entry per file), writes each file's
loops as a PNG under ``--out``, and for several files reports their run order and the
first-to-last drift of mean work (fatigue, when the first and last trials repeat one
protocol). Definitions of cycles, work and power: ``hybridloop.data.recording``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ..core.errors import HybridloopError
from . import args as _types
from .analyze_dir import add_workloopr_arguments

TIME_UNITS = ("s", "ms", "us", "µs", "μs", "ns")  # _units.choices("time"), without importing
HELP = "work (J), net power (W) and stimulus phase per cycle of recorded work loops"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("files", nargs="+", metavar="FILE", help=".ddf (Aurora Scientific "
                        "DMC) or CSV with a header time,length,force[,stimulus]; a folder "
                        "stands for its files matching --pattern")
    parser.add_argument("--cycles", choices=("lo", "p2p", "t2t", "sine"), default="lo",
                        help="cycle definition: rest length to rest length (lo, default), "
                        "peak to peak (p2p), trough to trough (t2t) or phase 0 of the "
                        "length's sine fit (sine)")
    parser.add_argument("--keep", default="", metavar="CYCLES",
                        help="cycles to keep, 1-based: 2:4, 2,4 or 1,3:5 (default: every whole "
                        "cycle; cycles named here are kept even when not whole)")
    add_workloopr_arguments(parser)
    parser.add_argument("--gear-ratio", type=_types.positive_float, default=1.0, metavar="G",
                        help="lever gear ratio: length / G, force × G (default 1)")
    parser.add_argument("--contiguous", action="store_true",
                        help="include the sample step across each split, so cycles tile the "
                        "trace (default: workloopR's cycles, which leave that step out)")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.add_argument("--out", default="runs/analyze",
                        help="folder for the loop figures (default: runs/analyze)")
    parser.add_argument("--no-figures", action="store_true", help="write no PNG")
    parser.add_argument("--format", choices=("auto", "ddf", "csv"), default="auto",
                        help="file format (default: by extension)")
    parser.add_argument("--time-unit", choices=TIME_UNITS, default="s",
                        help="time unit of CSV files and of the --run-times table")
    parser.add_argument("--length-unit", default="mm", help="CSV length unit (default mm)")
    parser.add_argument("--force-unit", default="mN", help="CSV force unit (default mN)")
    parser.add_argument("--frequency", type=_types.positive_float, default=None, metavar="HZ",
                        help="cycle frequency for CSV files (default: from the spectrum)")
    parser.add_argument("--run-times", metavar="CSV",
                        help="recording times (columns File_ID, mtime in --time-unit) for run "
                        "order "
                        "and drift; default: the files' modification times")


def main(args: argparse.Namespace) -> int:
    from ..data.trials import order, time_correct
    from .analyze_dir import analyze_all, check_options, print_metadata

    keep = check_options(args)
    if args.metadata:
        return print_metadata(args)
    entries, summaries = analyze_all(
        args, keep, lambda path, recs: _run_times(path, recs, args.time_unit))
    ranked = sorted(range(len(entries)), key=lambda i: entries[i]["time"])
    for rank, i in enumerate(ranked):
        entries[i]["run_index"] = summaries[i]["run_index"] = rank
    drift = time_correct(summaries)  # needs two trials at different times
    for entry, row in zip(entries, summaries, strict=True):
        for key in ("time_corrected_mean_work", "time_corrected_mean_net_power"):
            if key in row:
                entry[key] = row[key]
    run_order = [entries[i]["file"] for i in ranked]
    shown = order([e["file"] for e in entries], [e["time"] for e in entries], args.sort_by)
    entries, summaries = [entries[i] for i in shown], [summaries[i] for i in shown]
    if args.json:
        print(json.dumps(entries, indent=2))
    else:
        _print_table(entries, run_order, drift)
        if len(summaries) > 1:
            from .analyze_dir import print_summary

            print_summary(summaries)
    return 0


def _run_times(path: str | None, recs, unit: str = "s") -> list[float]:
    """Recording times (s): from a File_ID,mtime CSV if given (mtime in ``unit``), else
    file modification times."""
    if path is None:
        return [rec.mtime if rec.mtime is not None else float(i) for i, rec in enumerate(recs)]
    import csv

    from ..data.units import si_factor

    try:
        with open(path, newline="") as fh:
            scale = si_factor("time", unit)
            table = {row["File_ID"]: scale * float(row["mtime"]) for row in csv.DictReader(fh)}
    except (OSError, KeyError, ValueError) as exc:
        raise HybridloopError(f"{path}: cannot read run times (expected columns File_ID, "
                              f"mtime): {exc}") from None
    missing = [rec.name for rec in recs if rec.name not in table]
    if missing:
        raise HybridloopError(f"{path}: no time for {', '.join(missing)}")
    return [table[rec.name] for rec in recs]


def _print_table(entries: list[dict], order: list[str], drift: dict | None) -> None:
    print(f"{'file':32s} {'cycle':>5s} {'work (J)':>13s} {'net power (W)':>14s} "
          f"{'stim. phase (°)':>15s}")
    for e in entries:
        name = Path(e["file"]).name
        for c in e["cycles"]:
            phase = "-" if c["stimulus_phase_deg"] is None else f"{c['stimulus_phase_deg']:.1f}"
            print(f"{name:32s} {c['index']:5d} {c['work']:13.9f} {c['net_power']:14.6f} "
                  f"{phase:>15s}")
        print(f"{name:32s} {'mean':>5s} {e['mean_work']:13.9f} {e['mean_net_power']:14.6f}"
              f"  ({e['power_definition']} power)")
        for c in e["excluded_cycles"]:
            print(f"{name:32s} {c['index']:5d} {c['work']:13.9f} {c['net_power']:14.6f}  "
                  f"not whole ({c['samples']} samples): not in the mean")
    if drift:
        drift = drift["work"]
        print("run order: " + ", ".join(Path(f).name for f in order))
        print(f"first → last mean work: {drift['change']:+.3e} J "
              f"({100 * drift['relative_change']:+.1f} %), {drift['rate_per_s']:+.3e} J/s "
              "(a fatigue measure when the first and last trials repeat one protocol)")


