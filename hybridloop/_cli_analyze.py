"""``hybridloop analyze FILE...``: work, net power and stimulus phase of each recorded cycle.

Prints a table (or, with ``--json``, a list with one entry per file), writes each file's
loops as a PNG under ``--out``, and for several files reports their run order and the
first-to-last drift of mean work (fatigue, when the first and last trials repeat one
protocol). Definitions of cycles, work and power: ``hybridloop._recording``.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path

from . import _cliargs as _types
from ._errors import HybridloopError

HELP = "work (J), net power (W) and stimulus phase per cycle of recorded work loops"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("files", nargs="+", metavar="FILE", help=".ddf (Aurora Scientific "
                        "DMC) or CSV with a header time,length,force[,stimulus]")
    parser.add_argument("--cycles", choices=("lo", "p2p"), default="lo",
                        help="cycle definition: rest length to rest length (lo, default) or "
                        "peak to peak (p2p)")
    parser.add_argument("--keep", default="", metavar="FIRST:LAST",
                        help="cycles to keep, 1-based and inclusive, e.g. 2:4 (default: all)")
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
    parser.add_argument("--time-unit", choices=("s", "ms"), default="s", help="CSV time unit")
    parser.add_argument("--length-unit", default="mm", help="CSV length unit (default mm)")
    parser.add_argument("--force-unit", default="mN", help="CSV force unit (default mN)")
    parser.add_argument("--frequency", type=_types.positive_float, default=None, metavar="HZ",
                        help="cycle frequency for CSV files (default: from the spectrum)")
    parser.add_argument("--run-times", metavar="CSV",
                        help="recording times (columns File_ID, mtime in s) for run order "
                        "and drift; default: the files' modification times")


def main(args: argparse.Namespace) -> int:
    from ._recording import fatigue_drift, read_recording
    from ._spec_data import parse_keep

    keep = parse_keep(args.keep, key="--keep")
    if not args.gear_ratio > 0:
        raise HybridloopError(f"--gear-ratio must be > 0, got {args.gear_ratio:g}")
    results = []
    for name in args.files:
        options = {} if args.format == "ddf" or name.lower().endswith(".ddf") else {
            "time_unit": args.time_unit, "length_unit": args.length_unit,
            "force_unit": args.force_unit, "cycle_frequency": args.frequency}
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                rec = read_recording(name, args.format, **options)
                rec = rec.with_gear_ratio(args.gear_ratio)
                cycles = rec.analyze(args.cycles, keep, args.contiguous)
            finally:  # warnings first: they may explain an error
                for w in caught:
                    print(f"hybridloop: warning: {w.message}", file=sys.stderr)
        results.append((rec, cycles))
    times = _run_times(args.run_times, [rec for rec, _ in results])
    entries = [_entry(rec, cycles, args) for rec, cycles in results]
    order = sorted(range(len(entries)), key=lambda i: times[i])
    for rank, i in enumerate(order):
        entries[i]["run_index"] = rank
        entries[i]["time"] = times[i]
    drift = None
    if len(entries) >= 2 and times[order[-1]] > times[order[0]]:  # drift needs a time span
        drift = fatigue_drift([entries[i]["mean_work"] for i in order],
                              [times[i] for i in order])
        for rank, i in enumerate(order):
            entries[i]["time_corrected_mean_work"] = drift["corrected"][rank]
    if not args.no_figures:
        from ._figfile import prepare_folder

        out = Path(args.out)
        prepare_folder(out, "--out")
        names = _figure_names([rec for rec, _ in results])
        for (rec, cycles), entry, name in zip(results, entries, names, strict=True):
            entry["figure"] = str(_figure(rec, cycles, args.cycles, out / name))
    if args.json:
        print(json.dumps(entries, indent=2))
    else:
        _print_table(entries, [entries[i]["file"] for i in order], drift)
    return 0


def _entry(rec, cycles, args) -> dict:
    works = [c.work for c in cycles]
    return {"file": rec.file, "cycles": [c.to_dict() for c in cycles],
            "mean_work": sum(works) / len(works),
            "mean_net_power": sum(c.net_power for c in cycles) / len(cycles),
            "cycle_definition": args.cycles, "gear_ratio": args.gear_ratio,
            "units": {"work": "J", "net_power": "W", "stimulus_phase": "degrees"}}


def _run_times(path: str | None, recs) -> list[float]:
    """Recording times: from a File_ID,mtime CSV if given, else file modification times."""
    if path is None:
        return [rec.mtime if rec.mtime is not None else float(i) for i, rec in enumerate(recs)]
    import csv

    try:
        with open(path, newline="") as fh:
            table = {row["File_ID"]: float(row["mtime"]) for row in csv.DictReader(fh)}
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
        print(f"{name:32s} {'mean':>5s} {e['mean_work']:13.9f} {e['mean_net_power']:14.6f}")
    if drift:
        print("run order: " + ", ".join(Path(f).name for f in order))
        print(f"first → last mean work: {drift['change']:+.3e} J "
              f"({100 * drift['relative_change']:+.1f} %), {drift['rate_per_s']:+.3e} J/s "
              "(a fatigue measure when the first and last trials repeat one protocol)")


def _figure_names(recs) -> list[str]:
    """``<stem>.png`` per file (as documented); equal stems get ``<stem>-2.png``, ..."""
    names, seen = [], {}
    for rec in recs:
        stem = Path(rec.name).stem
        seen[stem] = seen.get(stem, 0) + 1
        names.append(f"{stem}.png" if seen[stem] == 1 else f"{stem}-{seen[stem]}.png")
    return names


def _figure(rec, cycles, definition: str, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from . import _figures as figs

    fig, axes = figs.subplots(1, 1, size=4.2)
    ax = axes[0, 0]
    colours = plt.get_cmap("viridis")(range(0, 256, max(1, 256 // max(len(cycles), 1))))
    for c, colour in zip(cycles, colours, strict=False):
        x, F = rec.length[c.start:c.stop], rec.force[c.start:c.stop]
        figs.shade_work(ax, x, F, alpha=0.6 / len(cycles))
        figs.plot_loop(ax, x, F, color=colour, lw=0.9,
                       label=f"cycle {c.index}: W = {1e3 * c.work:.3f} mJ")
    figs.label_loop_axes(ax, rec.units["length"], rec.units["force"])
    ax.legend(fontsize=6, title=f"{rec.name} ({definition}, G = {rec.gear_ratio:g})",
              title_fontsize=6)
    from ._figfile import save_figure

    return save_figure(fig, path, "--out")
