"""``hybridloop bench analyze``: the cost of reading and analysing a recording vs its length.

Generates two work-loop recordings as CSV files (a 28 Hz sine of 3.15 mm sampled at
10 kHz with measurement noise, a force loop and a 4-pulse stimulus train per cycle: what a
lab records), ``--short`` and ``--long`` samples (0.2 M and 2 M by default), reads and
analyses each in this process as ``hybridloop analyze`` does (CSV reading, cycle
splitting, work, both net powers and stimulus phases of every cycle; no figure), the best
of ``--repeat`` times, and reports samples per second and the ratio of the two times
(≈ long/short for a cost linear in the length). ``--cli`` also runs ``hybridloop analyze
--no-figures --json`` on the long file in a child process and reports its wall time and
peak resident memory (start-up and imports included).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from ..args import positive_int

HELP = "time reading + cycle analysis of generated recordings at two lengths"
MAX_SAMPLES = 50_000_000  # about 2.5 GB of CSV: beyond, the benchmark measures the disk
RATE, FREQUENCY, AMPLITUDE = 10_000.0, 28.0, 3.15


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--short", type=int, default=200_000, metavar="N",
                        help="samples of the short recording (default 200000)")
    parser.add_argument("--long", type=int, default=2_000_000, metavar="N",
                        help="samples of the long recording (default 2000000)")
    parser.add_argument("--repeat", type=positive_int, default=2,
                        help="best of N runs (default 2)")
    parser.add_argument("--cli", action="store_true", help="also time `hybridloop analyze` "
                        "on the long file in a child process, with its peak memory")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def synthetic_csv(path: Path, samples: int, seed: int = 0) -> None:
    """A work-loop recording of ``samples`` rows: time (s), length (mm), force (mN), stim."""
    rng = np.random.default_rng(seed)
    t = np.arange(1, samples + 1) / RATE
    w = 2 * np.pi * FREQUENCY * t
    length = AMPLITUDE * np.sin(w) + 0.005 * rng.standard_normal(samples)
    force = 1000 + 800 * np.sin(w + 2.0) + 2.0 * rng.standard_normal(samples)
    period = RATE / FREQUENCY
    k = np.arange(samples)
    phase = np.mod(k, period)  # 4 pulses of 0.2 ms, 3.3 ms apart, a quarter cycle in
    stim = np.zeros(samples)
    for p in range(4):
        start = 0.25 * period + p * 33
        stim[(phase >= start) & (phase < start + 2)] = 1.0
    table = np.column_stack([t, length, force, stim])
    with open(path, "w") as fh:
        fh.write("time,length,force,stimulus\n")
        np.savetxt(fh, table, delimiter=",", fmt=["%.4f", "%.6f", "%.4f", "%d"])


def analyze_file(path: Path) -> int:
    """Read and analyse as ``hybridloop analyze`` does; the number of cycles."""
    from ...data.read import read_recording
    from ...data.workloopr import phase_percent

    rec = read_recording(path)
    analysis = rec.analyze("lo")
    phase_percent(rec)
    return len(analysis.cycles) + len(analysis.excluded)


def _best_time(path: Path, repeat: int) -> tuple[float, int]:
    best, cycles = float("inf"), 0
    for _ in range(max(repeat, 1)):
        start = time.perf_counter()
        cycles = analyze_file(path)
        best = min(best, time.perf_counter() - start)
    return best, cycles


def _cli_run(path: Path) -> dict:
    """Wall time and peak RSS of ``hybridloop analyze --no-figures --json`` on ``path``."""
    start = time.perf_counter()
    with open(os.devnull, "w") as sink:
        child = subprocess.Popen([sys.executable, "-m", "hybridloop", "analyze", str(path),
                                  "--no-figures", "--json"], stdout=sink)
        _, status, usage = os.wait4(child.pid, 0)
    child.returncode = os.waitstatus_to_exitcode(status)
    return {"wall_s": time.perf_counter() - start, "exit_status": child.returncode,
            "peak_rss_mb": usage.ru_maxrss / 1024.0}


def main(args: argparse.Namespace) -> int:
    from ...core.errors import HybridloopError

    if not 1000 <= args.short < args.long <= MAX_SAMPLES:
        raise HybridloopError(f"--short and --long: expected 1000 <= short < long <= "
                              f"{MAX_SAMPLES:,} samples, got {args.short} and {args.long}")
    out: dict = {"sample_rate_hz": RATE, "cycle_frequency_hz": FREQUENCY,
                 "cpu_count": os.cpu_count()}
    with tempfile.TemporaryDirectory(prefix="hybridloop-bench-") as folder:
        for key, samples in (("short", args.short), ("long", args.long)):
            path = Path(folder) / f"{key}.csv"
            synthetic_csv(path, samples)
            seconds, cycles = _best_time(path, args.repeat)
            out[key] = {"samples": samples, "cycles": cycles, "seconds": seconds,
                        "samples_per_s": samples / seconds,
                        "file_mb": path.stat().st_size / 2**20}
        if args.cli:
            out["cli_long"] = _cli_run(Path(folder) / "long.csv")
    out["length_ratio"] = args.long / args.short
    out["time_ratio"] = out["long"]["seconds"] / out["short"]["seconds"]
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        for key in ("short", "long"):
            r = out[key]
            print(f"{key:5s}: {r['samples']:>9d} samples, {r['cycles']:>5d} cycles, "
                  f"{r['seconds']:.3f} s, {r['samples_per_s']:.3g} samples/s")
        print(f"time ratio {out['time_ratio']:.2f} for a length ratio "
              f"{out['length_ratio']:.0f} (linear cost: equal)")
        if "cli_long" in out:
            c = out["cli_long"]
            print(f"hybridloop analyze (long, child process): {c['wall_s']:.2f} s, "
                  f"peak memory {c['peak_rss_mb']:.0f} MB")
    return 0
