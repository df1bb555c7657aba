"""``hybridloop bench sweep``: a sweep on 1 and 2 local Dask workers beside a serial loop.

The same points (the crossbridge work loop at ``--points`` stimulus onsets, each a few
seconds at one Taichi thread) run four ways: a serial loop over ``run_scenario`` in this
process (the strict baseline, threads = 1), the shell loop a sweep replaces (one
``hybridloop run FILE --set stimulus.on=… --threads 1`` process per point), ``run_sweep``
with one local worker, and with two. ``overhead_s_per_point`` is (one-worker wall time −
in-process loop) / points: what Dask, the worker start and the archive round trip cost per
point; ``overhead_s_per_point_vs_cli`` is the same against the shell loop (each of its
processes pays the imports and the kernel load that a worker pays once); ``speedup`` is
the one-worker wall time over the two-worker one (cluster start-up included in both).
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

HELP = "a sweep on 1 and 2 local Dask workers vs a serial loop over run (speedup, overhead)"

SCENARIO = """
name = "bench_sweep"
description = "bench: crossbridge work loops over the stimulus onset"
[model]
type = "crossbridge"
n = {n}
initial = "equilibrated"
equilibrate = 10.0
[length]
type = "sine"
amplitude = 1.0
omega = 0.3141592653589793
[stimulus]
type = "pulse-train"
high = 0.15
low = 0.006737946999085467
on = 0.0
off = 120.0
[run]
dt = 0.02
cycles = {cycles}
[analysis]
type = "loops"
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--points", type=int, default=8, help="sweep points (default 8)")
    parser.add_argument("--n", type=int, default=40_000, help="motors per point (default "
                        "40000: ~5 s per point on one thread)")
    parser.add_argument("--cycles", type=int, default=6, help="cycles per point (default 6)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def measure(points: int, n: int, cycles: int) -> dict:
    import matplotlib

    matplotlib.use("Agg")
    from ...scenario.load import load_scenario
    from ...sweep.engine import run_sweep
    from ...sweep.plan import plan_sweep
    from ...workflows.runner import run_scenario

    with tempfile.TemporaryDirectory(prefix="hybridloop-bench-sweep-") as tmp:
        root = Path(tmp)
        path = root / "bench_sweep.toml"
        path.write_text(SCENARIO.format(n=n, cycles=cycles))
        onsets = ",".join(f"{360.0 * k / points:.6g}" for k in range(points))
        plan = plan_sweep(load_scenario(path), [f"stimulus.on={onsets}"])
        t0 = time.perf_counter()
        for point in plan.points:
            run_scenario(plan.scenario(point), root / "serial" / plan.folder(point), threads=1)
        serial = time.perf_counter() - t0
        serial_cli = _cli_loop(path, onsets.split(","), root / "cli")
        walls = {}
        for workers in (1, 2):
            t0 = time.perf_counter()
            run_sweep(plan, root / f"dask{workers}", workers=workers, threads=1, figures=False)
            walls[workers] = time.perf_counter() - t0
        same = all(_work(root / "serial" / plan.folder(p)) == _work(root / "dask2" /
                   "points" / plan.folder(p)) == _work(root / "cli" / str(k))
                   for k, p in enumerate(plan.points))
    return {"points": points, "n": n, "cycles": cycles, "serial_s": round(serial, 3),
            "sweep_1_worker_s": round(walls[1], 3), "sweep_2_workers_s": round(walls[2], 3),
            "seconds_per_point_serial": round(serial / points, 3),
            "speedup": round(walls[1] / walls[2], 3),
            "speedup_vs_serial": round(serial / walls[2], 3),
            "overhead_s_per_point": round((walls[1] - serial) / points, 3),
            "serial_cli_s": round(serial_cli, 3),
            "overhead_s_per_point_vs_cli": round((walls[1] - serial_cli) / points, 3),
            "identical_to_serial": same, "cores": os.cpu_count(),
            "load_average_1min_after": os.getloadavg()[0]}


def _cli_loop(path: Path, onsets: list[str], out: Path) -> float:
    """Wall time of the shell loop: one ``hybridloop run`` process per point."""
    import subprocess
    import sys

    t0 = time.perf_counter()
    for k, onset in enumerate(onsets):
        subprocess.run([sys.executable, "-m", "hybridloop", "run", str(path), "--set",
                        f"stimulus.on={onset}", "--out", str(out / str(k)), "--threads", "1",
                        "--quiet"], check=True, stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def _work(folder: Path) -> float:
    return json.loads((folder / "summary.json").read_text())["metrics"]["net_work_mean"]


def main(args: argparse.Namespace) -> int:
    from ...core.errors import HybridloopError

    if args.points < 2 or args.n < 24 or args.cycles < 1:
        raise HybridloopError("bench sweep: --points >= 2, --n >= 24, --cycles >= 1")
    load_before = os.getloadavg()[0]
    result = {**measure(args.points, args.n, args.cycles), "load_average_1min_before":
              load_before}
    if args.json:
        print(json.dumps(result))
        return 0
    print(f"sweep of {result['points']} crossbridge points (N = {result['n']:,}, "
          f"{result['cycles']} cycles; {result['cores']} cores, load {load_before:.2f})")
    print(f"  serial loop over run : {result['serial_s']:7.1f} s "
          f"({result['seconds_per_point_serial']:.2f} s per point)")
    print(f"  shell loop over run  : {result['serial_cli_s']:7.1f} s")
    print(f"  sweep, 1 worker      : {result['sweep_1_worker_s']:7.1f} s "
          f"(overhead {result['overhead_s_per_point']:+.2f} s per point)")
    print(f"  sweep, 2 workers     : {result['sweep_2_workers_s']:7.1f} s "
          f"(speedup {result['speedup']:.2f} over 1 worker, "
          f"{result['speedup_vs_serial']:.2f} over serial)")
    return 0
