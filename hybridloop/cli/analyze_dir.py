"""The parts of ``hybridloop analyze`` added for workloopR's users: folders, power and
phase definitions, whole cycles, per-sample tables and the trial summary.

Each file is read, analysed and drawn in turn and only its results are kept, so a folder
of hundreds of recordings, or one recording of millions of samples, is read in one pass
(with a progress bar from five files on).
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path
from types import SimpleNamespace

from ..core.errors import HybridloopError


def add_workloopr_arguments(parser: argparse.ArgumentParser) -> None:
    from ..data.cycles import WHOLE_TOLERANCE

    parser.add_argument("--power", choices=("work", "workloopR"), default="work",
                        help="net power: work ÷ cycle duration (work, default) or workloopR's "
                        "mean of force × filtered velocity (workloopR)")
    parser.add_argument("--whole-tolerance", type=float, default=WHOLE_TOLERANCE,
                        metavar="FRACTION", help="a cycle is whole when its duration is "
                        "within this fraction of the period (default %(default)s)")
    parser.add_argument("--phase-from-peak", action="store_true",
                        help="workloopR phase (percent) from the length peak, not from L0")
    parser.add_argument("--invert-position", action="store_true",
                        help="negate the length first (workloopR's invert_position)")
    parser.add_argument("--pattern", default="*.ddf",
                        help="files of a folder argument (shell pattern; default *.ddf)")
    parser.add_argument("--sort-by", choices=("file", "time"), default=None,
                        help="order of the output: file name or recording time (default: "
                        "as given, a folder's files by name)")
    parser.add_argument("--tables", action="store_true",
                        help="write each file's per-sample cycle table (workloopR's "
                        "Inst_Velocity, Filt_Velocity, Inst_Power, Percent_of_Cycle) as "
                        "<out>/<stem>.cycles.csv")
    parser.add_argument("--metadata", action="store_true",
                        help="print the size and times of the files under each folder "
                        "(workloopR's get_wl_metadata) as JSON, and stop")


def check_options(args: argparse.Namespace) -> tuple[int, ...] | None:
    from ..data.cycles import parse_cycles

    if not args.gear_ratio > 0:
        raise HybridloopError(f"--gear-ratio must be > 0, got {args.gear_ratio:g}")
    if not args.whole_tolerance >= 0:
        raise HybridloopError(f"--whole-tolerance must be >= 0, got {args.whole_tolerance}")
    return parse_cycles(args.keep, "--keep")


def print_metadata(args: argparse.Namespace) -> int:
    from ..data.trials import metadata

    rows = [row for folder in args.files for row in metadata(folder, args.pattern)]
    print(json.dumps(rows, indent=2))
    return 0


def analyze_all(args: argparse.Namespace, keep, run_times) -> tuple[list[dict], list[dict]]:
    """Per file: its JSON entry and its summary row (``summarize_wl_trials``)."""
    from ..core.progress import Progress
    from ..data.trials import expand_paths

    paths = expand_paths(args.files, args.pattern)
    out = Path(args.out)
    entries, summaries, stubs, stems = [], [], [], {}
    with Progress(quiet=len(paths) < 5).task("analyze", total=len(paths)) as advance:
        for path in paths:
            rec, analysis = _read_and_analyze(path, args, keep)
            entries.append(_entry(rec, analysis, args))
            summaries.append(_summary(rec, analysis, args))
            _write_outputs(rec, analysis, args, out / _figure_name(rec, stems), entries[-1])
            stubs.append(SimpleNamespace(name=rec.name, mtime=rec.mtime))
            advance()
    for entry, row, time in zip(entries, summaries, run_times(args.run_times, stubs),
                                strict=True):
        entry["time"] = row["time"] = time
    return entries, summaries


def _read_and_analyze(path: Path, args: argparse.Namespace, keep):
    from ..data.cycles import analyze_cycles
    from ..data.read import read_recording
    from ..data.workloopr import invert_position

    options = {} if args.format == "ddf" or path.suffix.lower() == ".ddf" else {
        "time_unit": args.time_unit, "length_unit": args.length_unit,
        "force_unit": args.force_unit, "cycle_frequency": args.frequency}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            rec = read_recording(path, args.format, **options)
            rec = rec.with_gear_ratio(args.gear_ratio)
            if args.invert_position:
                rec = invert_position(rec)
            analysis = analyze_cycles(rec, args.cycles, keep, power=args.power,
                                      tolerance=args.whole_tolerance,
                                      contiguous=args.contiguous)
        finally:  # warnings first: they may explain an error
            for w in caught:
                print(f"hybridloop: warning: {w.message}", file=sys.stderr)
    for line in analysis.notes(rec.name):
        print(f"hybridloop: note: {line}", file=sys.stderr)
    return rec, analysis


def _phase(rec, args) -> float | None:
    from ..data.workloopr import phase_percent

    return phase_percent(rec, from_peak=args.phase_from_peak)


def _entry(rec, analysis, args) -> dict:
    return {"file": rec.file, **analysis.to_dict(), "cycle_definition": args.cycles,
            "gear_ratio": args.gear_ratio, "phase_percent": _phase(rec, args),
            "phase_from_peak": args.phase_from_peak,
            "units": {"work": "J", "net_power": "W", "stimulus_phase": "degrees",
                      "phase_percent": "percent of the cycle"}}


def _summary(rec, analysis, args) -> dict:
    from ..data.trials import summary_row

    return summary_row(rec, analysis.mean_work, analysis.mean_net_power, _phase(rec, args),
                       None)


def _figure_name(rec, seen: dict[str, int]) -> str:
    """``<stem>.png`` per file (as documented); equal stems get ``<stem>-2.png``, ..."""
    stem = Path(rec.name).stem
    seen[stem] = seen.get(stem, 0) + 1
    return f"{stem}.png" if seen[stem] == 1 else f"{stem}-{seen[stem]}.png"


def _save_figure(rec, cycles, definition: str, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    from ..figures.recordings import recording_figure
    from ..system.figfile import save_figure

    return save_figure(recording_figure(rec, cycles, definition), path, "--out")


def _write_outputs(rec, analysis, args, figure: Path, entry: dict) -> None:
    """Figure and table of one file; the folder is made at the first write, after the first
    file was read, so a bad recording leaves nothing behind."""
    if not args.no_figures or args.tables:
        from ..system.figfile import prepare_folder

        prepare_folder(figure.parent, "--out")
    if not args.no_figures:
        entry["figure"] = str(_save_figure(rec, analysis.cycles, args.cycles, figure))
    if args.tables:
        from ..data.cycles import write_cycle_samples

        path = figure.parent / f"{Path(rec.name).stem}.cycles.csv"
        write_cycle_samples(path, rec, analysis)
        entry["table"] = str(path)


def print_summary(rows: list[dict]) -> None:
    """The trial table of ``summarize_wl_trials`` (and ``time_correct`` when known)."""
    corrected = all("time_corrected_mean_work" in r for r in rows)
    print()
    print(f"{'file':24s} {'f (Hz)':>7s} {'amp.':>6s} {'phase %':>8s} {'pulses':>6s} "
          f"{'stim Hz':>7s} {'time (s)':>12s} {'mean work (J)':>14s} {'mean power (W)':>14s}"
          + (f" {'corr. work':>12s} {'corr. power':>12s}" if corrected else ""))
    for r in rows:
        line = (f"{r['file'][:24]:24s} {r['cycle_frequency']:7.3g} {_g(r['amplitude']):>6s} "
                f"{_g(r['phase_percent']):>8s} {_g(r['stimulus_pulses']):>6s} "
                f"{_g(r['stimulus_frequency']):>7s} {r['time']:12.1f} {r['mean_work']:14.9f} "
                f"{r['mean_net_power']:14.6f}")
        if corrected:
            line += (f" {r['time_corrected_mean_work']:12.9f} "
                     f"{r['time_corrected_mean_net_power']:12.6f}")
        print(line)


def _g(value) -> str:
    return "-" if value is None else f"{value:.4g}"
