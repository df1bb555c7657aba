"""``hybridloop analyze FILE...``: work, net power and stimulus phase of each recorded cycle.

Prints a table (or, with ``--json``, a list with one entry per file), writes each file's
loops as a PNG under ``--out`` (and with ``--tables`` workloopR's per-sample cycle table)
and prints the path of every file it writes. For several files it prints workloopR's trial
summary; with run times (``--run-times FILE`` or, explicitly, ``--run-times mtime``) also
their run order and the first-to-last drift of mean work (fatigue, when the first and last
trials repeat one protocol), and with ``--time-correct`` the time-corrected means. Nothing
is corrected unless asked, and whatever is computed from the run times is labelled as
derived (the ``derived`` block of each JSON entry). Definitions of cycles, work and power:
``hybridloop.data.cycles``; of workloopR's options: ``hybridloop.data.workloopr``.

Every option (and the run-times file) is checked before anything is written. Each file is
then read, analysed and drawn in turn and only its results are kept, so a folder of
hundreds of recordings, or one recording of millions of samples, is read in one pass (with
a progress bar from five files on).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path

from ..core.errors import HybridloopError
from . import args as _types

TIME_UNITS = ("s", "ms", "us", "µs", "μs", "ns")  # data.units.choices("time"), unimported
HELP = "work (J), net power (W) and stimulus phase per cycle of recorded work loops"
MTIME = "mtime"  # --run-times: the files' modification times, by explicit choice
CLOSE_MTIMES = 1.0  # s: modification times closer than this are unlikely run times
CORRECTION = ("linear drift of the mean work and net power between the first and the last "
              "trial in run order, removed from every trial (workloopR's time_correct)")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..data.cycles import WHOLE_TOLERANCE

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
    parser.add_argument("--power", choices=("work", "workloopR"), default="work",
                        help="net power: work ÷ cycle duration (work, default) or workloopR's "
                        "mean of force × filtered velocity (workloopR)")
    parser.add_argument("--whole-tolerance", type=_tolerance,
                        default=WHOLE_TOLERANCE, metavar="FRACTION",
                        help="a cycle is whole when its duration is within this fraction of "
                        "the period (default %(default)s)")
    parser.add_argument("--phase-from-peak", action="store_true",
                        help="workloopR phase (percent) from the length peak, not from L0")
    parser.add_argument("--invert-position", action="store_true",
                        help="negate the length first (workloopR's invert_position)")
    parser.add_argument("--pattern", default="*.ddf",
                        help="files of a folder argument (shell pattern; default *.ddf)")
    parser.add_argument("--sort-by", choices=("file", "time"), default=None,
                        help="order of the output: file name or run time (needs --run-times; "
                        "default: as given, a folder's files by name)")
    parser.add_argument("--tables", action="store_true",
                        help="write each file's per-sample cycle table (workloopR's "
                        "Inst_Velocity, Filt_Velocity, Inst_Power, Percent_of_Cycle) as "
                        "<out>/<stem>.cycles.csv")
    parser.add_argument("--metadata", action="store_true",
                        help="print the size and times of the files under each folder "
                        "(workloopR's get_wl_metadata) as JSON, and stop")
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
    parser.add_argument("--run-times", metavar="CSV|mtime",
                        help="when each trial was run, for the run order, the drift and "
                        "--time-correct: a CSV with columns File_ID, mtime (in --time-unit), "
                        "or 'mtime' for the files' modification times (after a copy or a "
                        "clone these are not run times); default: none")
    parser.add_argument("--time-correct", action="store_true",
                        help="remove the linear drift between the first and the last trial "
                        "(workloopR's time_correct) from the means; needs --run-times")


def _tolerance(text: str) -> float:
    """A finite fraction >= 0 (``--whole-tolerance``)."""
    value = _types.finite_float(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a finite number >= 0, got {text!r}")
    return value


@dataclass(frozen=True)
class RunTimes:
    """When each trial was run (s, any origin), and where the times came from."""

    source: str
    times: tuple[float, ...]


def main(args: argparse.Namespace) -> int:
    from ..data.trials import expand_paths

    keep = check_options(args)
    if args.metadata:
        return print_metadata(args)
    paths = expand_paths(args.files, args.pattern)
    run_times = read_run_times(args, paths)
    if args.time_correct and len(paths) < 2:
        raise HybridloopError(f"--time-correct needs at least two trials, got {len(paths)}")
    if args.time_correct and not max(run_times.times) > min(run_times.times):
        raise HybridloopError(f"--time-correct: the run times ({_source(run_times)}) span no "
                              "time: every trial was run at one time")
    entries, summaries = analyze_all(args, paths, keep)
    correction = _derive(args, entries, summaries, run_times)
    shown = _shown_order(args, entries)
    entries, summaries = [entries[i] for i in shown], [summaries[i] for i in shown]
    if args.json:
        print(json.dumps(entries, indent=2))
        return 0
    _print_table(entries)
    if len(summaries) > 1:
        print_summary(summaries)
    _print_run_order(entries, run_times, correction)
    for entry in entries:
        for key in ("figure", "table"):
            if key in entry:
                print(f"wrote {entry[key]}")
    return 0


# -- options -------------------------------------------------------------------------------
def check_options(args: argparse.Namespace) -> tuple[int, ...] | None:
    """Every option, before any file is read or written; the kept cycles."""
    from ..data.cycles import parse_keep
    from ..data.units import choices

    if not args.gear_ratio > 0:
        raise HybridloopError(f"--gear-ratio must be > 0, got {args.gear_ratio:g}")
    if not args.whole_tolerance >= 0:
        raise HybridloopError(f"--whole-tolerance must be >= 0, got {args.whole_tolerance}")
    for option, kind, value in (("--length-unit", "length", args.length_unit),
                                ("--force-unit", "force", args.force_unit)):
        if value not in choices(kind):
            raise HybridloopError(f"{option}: expected one of {', '.join(choices(kind))}, "
                                  f"got {value!r}")
    if not args.pattern.strip():
        raise HybridloopError("--pattern: expected a shell pattern such as *.ddf, got ''")
    if args.time_correct and args.run_times is None:
        raise HybridloopError("--time-correct needs run times: --run-times FILE (columns "
                              "File_ID, mtime) or --run-times mtime (the files' "
                              "modification times)")
    if args.sort_by == "time" and args.run_times is None:
        raise HybridloopError("--sort-by time needs run times: --run-times FILE or "
                              "--run-times mtime")
    if not (args.no_figures and not args.tables):
        check_folder(Path(args.out), "--out")
    return parse_keep(args.keep, "--keep")


def check_folder(folder: Path, option: str) -> None:
    """Refuse a folder that cannot be made (a parent is a file) before anything is written."""
    existing = next(p for p in [folder, *folder.parents, Path(".")] if p.exists())
    if not existing.is_dir():
        raise HybridloopError(f"{option} {folder}: {existing} is a file, not a folder")


def read_run_times(args: argparse.Namespace, paths: list[Path]) -> RunTimes | None:
    """The run time of each file (s), from the ``--run-times`` table or, when asked, the
    files' modification times; None without ``--run-times``."""
    if args.run_times is None:
        return None
    if args.run_times == MTIME:
        times = []
        for path in paths:
            try:
                times.append(path.stat().st_mtime)
            except OSError as exc:
                raise HybridloopError(f"{path}: cannot read its modification time "
                                      f"({exc.strerror or exc})") from None
        return RunTimes(MTIME, tuple(times))
    return RunTimes(args.run_times, tuple(_times_table(args.run_times, paths,
                                                       args.time_unit)))


def _times_table(path: str, paths: list[Path], unit: str) -> list[float]:
    import csv

    from ..data.units import si_factor

    try:
        with open(path, newline="") as fh:
            scale = si_factor("time", unit)
            table = {row["File_ID"]: scale * float(row["mtime"]) for row in csv.DictReader(fh)}
    except (OSError, KeyError, ValueError, TypeError, UnicodeDecodeError,
            csv.Error) as exc:
        raise HybridloopError(f"--run-times {path}: cannot read run times (expected a CSV "
                              f"with columns File_ID, mtime): {exc}") from None
    bad = [k for k, v in table.items() if not math.isfinite(v)]
    if bad:
        raise HybridloopError(f"--run-times {path}: the time of {bad[0]} is not finite")
    missing = [p.name for p in paths if p.name not in table]
    if missing:
        raise HybridloopError(f"--run-times {path}: no time for {', '.join(missing)}")
    return [table[p.name] for p in paths]


def print_metadata(args: argparse.Namespace) -> int:
    from ..data.trials import metadata

    rows = [row for folder in args.files for row in metadata(folder, args.pattern)]
    print(json.dumps(rows, indent=2))
    return 0


# -- files ---------------------------------------------------------------------------------
def analyze_all(args: argparse.Namespace, paths: list[Path], keep
                ) -> tuple[list[dict], list[dict]]:
    """Per file: its JSON entry and its summary row (``summarize_wl_trials``)."""
    from ..core.progress import Progress

    out = Path(args.out)
    entries, summaries, stems = [], [], {}
    with Progress(quiet=len(paths) < 5).task("analyze", total=len(paths)) as advance:
        for path in paths:
            rec, analysis = _read_and_analyze(path, args, keep)
            entries.append(_entry(rec, analysis, args))
            summaries.append(_summary(rec, analysis, args))
            _write_outputs(rec, analysis, args, out / _figure_name(rec, stems), entries[-1])
            advance()
    return entries, summaries


def _read_and_analyze(path: Path, args: argparse.Namespace, keep):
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
            analysis = rec.analyze(args.cycles, keep, args.contiguous, power=args.power,
                                   tolerance=args.whole_tolerance)
        finally:  # warnings first: they may explain an error
            for w in caught:
                print(f"hybridloop: warning: {w.message}", file=sys.stderr)
    for line in analysis.notes(rec.name):
        print(f"hybridloop: note: {line}", file=sys.stderr)
    return rec, analysis


def _phase(rec, args) -> float | None:
    from ..data.workloopr import phase_percent

    return phase_percent(rec, from_peak=args.phase_from_peak)


def _spread(values: list[float]) -> tuple[float | None, float | None]:
    """Cycle-to-cycle standard deviation (ddof = 1) and standard error of the mean; None
    for one cycle."""
    if len(values) < 2:
        return None, None
    sd = statistics.stdev(values)
    return sd, sd / math.sqrt(len(values))


def _entry(rec, analysis, args) -> dict:
    work = _spread([c.work for c in analysis])
    power = _spread([c.net_power(analysis.power) for c in analysis])
    return {"file": rec.file, **analysis.to_dict(), "work_sd": work[0], "work_sem": work[1],
            "net_power_sd": power[0], "net_power_sem": power[1],
            "cycle_definition": args.cycles,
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


# -- run times, order and correction -------------------------------------------------------
def _derive(args, entries: list[dict], summaries: list[dict], run_times: RunTimes | None
            ) -> dict | None:
    """The ``derived`` block of each entry (run order, seconds from the first trial and,
    with --time-correct, the corrected means) and the correction applied, if any."""
    from ..data.trials import time_correct

    for entry in entries:
        entry["run_times"] = None if run_times is None else run_times.source
        entry["time_correction"] = None
    if run_times is None:
        return None
    first = min(run_times.times)
    ranked = sorted(range(len(entries)), key=lambda i: run_times.times[i])
    for rank, i in enumerate(ranked):
        seconds = run_times.times[i] - first
        entries[i]["derived"] = {"run_index": rank, "seconds_from_first_trial": seconds}
        summaries[i]["time"] = seconds
    if run_times.source == MTIME:
        _warn_close_mtimes(entries, run_times, ranked)
    drift = time_correct(summaries) if len(entries) > 1 else None
    if not args.time_correct:
        for row in summaries:  # the drift is reported, but nothing is corrected unasked
            row.pop("time_corrected_mean_work", None)
            row.pop("time_corrected_mean_net_power", None)
        return {"drift": drift, "applied": False}
    if drift is None:
        raise HybridloopError(f"--time-correct: the run times ({_source(run_times)}) span no "
                              "time: every trial was run at one time")
    record = {"method": CORRECTION, "run_times": run_times.source,
              "work": drift["work"], "net_power": drift["net_power"],
              "order": drift["order"]}
    for entry, row in zip(entries, summaries, strict=True):
        for key in ("time_corrected_mean_work", "time_corrected_mean_net_power"):
            entry["derived"][key] = row[key]
        entry["time_correction"] = record
    return {"drift": drift, "applied": True}


def _source(run_times: RunTimes) -> str:
    return ("the files' modification times" if run_times.source == MTIME
            else f"--run-times {run_times.source}")


def _warn_close_mtimes(entries: list[dict], run_times: RunTimes, ranked: list[int]) -> None:
    gaps = [(run_times.times[b] - run_times.times[a], a, b)
            for a, b in zip(ranked[:-1], ranked[1:], strict=True)]
    close = [g for g in gaps if g[0] < CLOSE_MTIMES]
    if close:
        gap, a, b = min(close)
        print(f"hybridloop: warning: --run-times mtime: {len(close)} pair(s) of trials were "
              f"modified less than {CLOSE_MTIMES:g} s apart (smallest: "
              f"{Path(entries[a]['file']).name} and {Path(entries[b]['file']).name}, "
              f"{gap:.3g} s): unlikely run times (copied or cloned files?)", file=sys.stderr)


def _shown_order(args, entries: list[dict]) -> list[int]:
    from ..data.trials import order

    times = [e.get("derived", {}).get("seconds_from_first_trial", 0.0) for e in entries]
    return order([e["file"] for e in entries], times, args.sort_by)


def _print_table(entries: list[dict]) -> None:
    print(f"{'file':32s} {'cycle':>5s} {'work (J)':>13s} {'net power (W)':>14s} "
          f"{'stim. phase (°)':>15s}")
    for e in entries:
        name = Path(e["file"]).name
        for c in e["cycles"]:
            phase = "-" if c["stimulus_phase_deg"] is None else f"{c['stimulus_phase_deg']:.1f}"
            print(f"{name:32s} {c['index']:5d} {c['work']:13.9f} {c['net_power']:14.6f} "
                  f"{phase:>15s}")
        spread = ("" if e["work_sd"] is None else
                  f"; cycle to cycle SD {e['work_sd']:.3e} J, {e['net_power_sd']:.3e} W over "
                  f"{len(e['cycles'])} cycles")
        print(f"{name:32s} {'mean':>5s} {e['mean_work']:13.9f} {e['mean_net_power']:14.6f}"
              f"  ({e['power_definition']} power{spread})")
        for c in e["excluded_cycles"]:
            print(f"{name:32s} {c['index']:5d} {c['work']:13.9f} {c['net_power']:14.6f}  "
                  f"not whole ({c['samples']} samples): not in the mean")


def _print_run_order(entries: list[dict], run_times: RunTimes | None,
                     correction: dict | None) -> None:
    if len(entries) < 2:
        return
    if run_times is None:
        print("time correction: none (no run times; --run-times FILE or --run-times mtime, "
              "then --time-correct)")
        return
    ranked = sorted(entries, key=lambda e: e["derived"]["run_index"])
    print("run order: " + ", ".join(Path(e["file"]).name for e in ranked)
          + f" (run times from {_source(run_times)})")
    drift = correction["drift"] if correction else None
    if drift:
        work = drift["work"]
        print(f"derived: first → last mean work: {work['change']:+.3e} J "
              f"({100 * work['relative_change']:+.1f} %), {work['rate_per_s']:+.3e} J/s "
              "(a fatigue measure when the first and last trials repeat one protocol)")
    if correction and correction["applied"]:
        print(f"time correction: {CORRECTION}; run times from {_source(run_times)}")
    else:
        print("time correction: none (pass --time-correct to apply one)")


def print_summary(rows: list[dict]) -> None:
    """The trial table of ``summarize_wl_trials`` (and ``time_correct`` when applied);
    times in seconds from the first trial."""
    corrected = all("time_corrected_mean_work" in r for r in rows)
    print()
    print(f"{'file':24s} {'f (Hz)':>7s} {'amp.':>6s} {'phase %':>8s} {'pulses':>6s} "
          f"{'stim Hz':>7s} {'time (s)':>9s} {'mean work (J)':>14s} {'mean power (W)':>14s}"
          + (f" {'corr. work*':>12s} {'corr. power*':>12s}" if corrected else ""))
    for r in rows:
        time = "-" if r["time"] is None else f"{r['time']:.1f}"
        line = (f"{r['file'][:24]:24s} {r['cycle_frequency']:7.3g} {_g(r['amplitude']):>6s} "
                f"{_g(r['phase_percent']):>8s} {_g(r['stimulus_pulses']):>6s} "
                f"{_g(r['stimulus_frequency']):>7s} {time:>9s} {r['mean_work']:14.9f} "
                f"{r['mean_net_power']:14.6f}")
        if corrected:
            line += (f" {r['time_corrected_mean_work']:12.9f} "
                     f"{r['time_corrected_mean_net_power']:12.6f}")
        print(line)
    if any(r["time"] is not None for r in rows):
        print("time (s): from the first trial in run order" + (
            "; * derived, not measured: the means less the first-to-last linear drift "
            "(--time-correct)" if corrected else ""))


def _g(value) -> str:
    return "-" if value is None else f"{value:.4g}"
