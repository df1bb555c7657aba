"""``hybridloop bench sweep``: a sweep on 1 and 2 local Dask workers beside a serial loop.

The same points (the crossbridge work loop at ``--points`` stimulus onsets, a few seconds
each at one Taichi thread) run four ways: a serial loop over ``run_scenario`` in one fresh
process (the strict baseline: timed from its first point, after its imports), the shell
loop a sweep replaces (one ``hybridloop run FILE --set stimulus.on=… --threads 1`` process
per point), ``run_sweep`` with one local worker, and with two. All but the shell loop run
``--repeat`` times, in turn, and the fastest of each is kept: this machine's
speed drifts by ±20 % over minutes, more than the effects measured, and the fastest run is
the least disturbed one. Every serial loop starts cold, as every worker does.

- ``overhead_s_per_point``: in the fastest one-worker sweep, (wall time − the points' own
  time, as the worker timed them: scenario and run) / points: what Dask costs (the
  cluster's start and close, the worker's imports, dispatch, the archive round trip),
  measured within one run and so free of the drift; ``cluster_start_s`` and
  ``cluster_close_s`` are its largest parts;
- ``overhead_s_per_point_vs_serial_loop``: (fastest one-worker sweep − fastest serial loop)
  / points: the same plus the drift between the two runs (±1 s per point on this machine);
- ``worker_point_time_ratio``: the points' own time in that sweep over the serial loop's;
- ``speedup``: the one-worker wall time over the two-worker one (cluster start included);
- ``overhead_s_per_point_vs_cli``: the one-worker sweep against the shell loop;
- ``client_import_s``: this process's import of ``distributed``, done before the rounds as
  the serial loop's imports are done before its clock starts; a ``hybridloop sweep``
  command pays it once more than the overhead above.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

from . import python_child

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
    from .. import args as types

    parser.add_argument("--points", type=types.at_least(2),
                        default=8, help="sweep points (default 8)")
    parser.add_argument("--n", type=types.at_least(24),
                        default=60_000, help="motors per point (default "
                        "60000: 5-7 s per point on one thread of the project's 2-core machine)")
    parser.add_argument("--cycles", type=types.positive_int,
                        default=6, help="cycles per point (default 6)")
    parser.add_argument("--repeat", type=types.positive_int,
                        default=2, help="rounds of serial loop, one "
                        "worker and two workers; the fastest of each is kept (default 2)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def measure(points: int, n: int, cycles: int, repeat: int = 2) -> dict:
    from ...scenario.load import load_scenario
    from ...sweep.plan import plan_sweep

    t0 = time.perf_counter()
    import distributed  # noqa: F401  (once, before any round: see client_import_s)

    client_import = time.perf_counter() - t0
    with tempfile.TemporaryDirectory(prefix="hybridloop-bench-sweep-") as tmp:
        root = Path(tmp)
        path = root / "bench_sweep.toml"
        path.write_text(SCENARIO.format(n=n, cycles=cycles))
        onsets = [f"{360.0 * k / points:.6g}" for k in range(points)]
        axis = f"stimulus.on={','.join(onsets)}"
        plan = plan_sweep(load_scenario(path), [axis])
        rounds = [_round(plan, path, axis, root / f"round{r}") for r in range(repeat)]
        serial_cli = _cli_loop(path, onsets, root / "cli")
        folders = [root / "cli" / str(k) for k in range(points)]
        for r in range(repeat):
            base = root / f"round{r}"
            folders += [base / "serial" / plan.folder(p) for p in plan.points]
            folders += [base / f"dask{w}" / "points" / plan.folder(p)
                        for w in (1, 2) for p in plan.points]
        works = [_work(folder) for folder in folders]
        same = all(works[k::points] == [works[k]] * len(works[k::points])
                   for k in range(points))
    return {"points": points, "n": n, "cycles": cycles, "repeat": repeat,
            **_summarise(rounds, points), "serial_cli_s": round(serial_cli, 3),
            "overhead_s_per_point_vs_cli": round(
                (min(r["sweep_1_worker_s"] for r in rounds) - serial_cli) / points, 3),
            "client_import_s": round(client_import, 3),
            "identical_to_serial": same, "rounds": rounds, "cores": os.cpu_count(),
            "load_average_1min_after": os.getloadavg()[0]}


def _round(plan, path: Path, axis: str, root: Path) -> dict:
    """One serial loop (a fresh process) and one sweep on 1 and on 2 workers."""
    from ...sweep.engine import run_sweep

    found = {"serial_s": _serial_loop(path, axis, root / "serial")}
    for workers in (1, 2):
        out = root / f"dask{workers}"
        t0 = time.perf_counter()
        run_sweep(plan, out, workers=workers, threads=1, figures=False)
        wall = time.perf_counter() - t0
        timing = json.loads((out / "sweep.json").read_text())["timing"]
        key = "sweep_1_worker" if workers == 1 else "sweep_2_workers"
        found[f"{key}_s"] = round(wall, 3)
        found[f"{key}_points_s"] = timing["points_s"]
        found[f"{key}_cluster_start_s"] = timing.get("cluster_start_s")
        found[f"{key}_cluster_close_s"] = timing.get("cluster_close_s")
    return found


def _summarise(rounds: list[dict], points: int) -> dict:
    serial = min(r["serial_s"] for r in rounds)
    one = min(rounds, key=lambda r: r["sweep_1_worker_s"])
    two = min(r["sweep_2_workers_s"] for r in rounds)
    wall1 = one["sweep_1_worker_s"]
    return {"serial_s": serial, "sweep_1_worker_s": wall1, "sweep_2_workers_s": two,
            "seconds_per_point_serial": round(serial / points, 3),
            "speedup": round(wall1 / two, 3), "speedup_vs_serial": round(serial / two, 3),
            "overhead_s_per_point": round((wall1 - one["sweep_1_worker_points_s"])
                                          / points, 3),
            "overhead_s_per_point_vs_serial_loop": round((wall1 - serial) / points, 3),
            "cluster_start_s": one["sweep_1_worker_cluster_start_s"],
            "cluster_close_s": one["sweep_1_worker_cluster_close_s"],
            "worker_point_time_ratio": round(one["sweep_1_worker_points_s"] / serial, 3)}


SERIAL_LOOP = """
import json, sys, time
from pathlib import Path
import matplotlib
matplotlib.use("Agg")
from hybridloop.scenario.load import load_scenario
from hybridloop.sweep.plan import plan_sweep
from hybridloop.workflows.runner import run_scenario
path, axis, out = sys.argv[1:4]
plan = plan_sweep(load_scenario(path), [axis])
t0 = time.perf_counter()
for point in plan.points:
    run_scenario(plan.scenario(point), Path(out) / plan.folder(point), threads=1)
print(json.dumps(time.perf_counter() - t0))
"""


def _serial_loop(path: Path, axis: str, out: Path) -> float:
    """Seconds of the serial loop over ``run_scenario`` in a fresh process, from its first
    point on: it starts as cold as a worker (Taichi, its kernels, matplotlib)."""
    stdout = python_child(["-c", SERIAL_LOOP, str(path), axis, str(out)],
                          "bench sweep: the serial loop")
    return round(float(stdout.strip().splitlines()[-1]), 3)


def _cli_loop(path: Path, onsets: list[str], out: Path) -> float:
    """Wall time of the shell loop: one ``hybridloop run`` process per point."""
    t0 = time.perf_counter()
    for k, onset in enumerate(onsets):
        python_child(["-m", "hybridloop", "run", str(path), "--set", f"stimulus.on={onset}",
                      "--out", str(out / str(k)), "--threads", "1", "--quiet"],
                     "bench sweep: hybridloop run")
    return time.perf_counter() - t0


def _work(folder: Path) -> float:
    return json.loads((folder / "summary.json").read_text())["metrics"]["net_work_mean"]


def main(args: argparse.Namespace) -> int:
    from ...core.errors import HybridloopError

    if args.points < 2 or args.n < 24 or args.cycles < 1 or args.repeat < 1:
        raise HybridloopError("bench sweep: --points >= 2, --n >= 24, --cycles >= 1, "
                              "--repeat >= 1")
    load_before = os.getloadavg()[0]
    result = {**measure(args.points, args.n, args.cycles, args.repeat),
              "load_average_1min_before": load_before}
    if args.json:
        print(json.dumps(result))
        return 0
    print(f"sweep of {result['points']} crossbridge points (N = {result['n']:,}, "
          f"{result['cycles']} cycles; {result['cores']} cores, load {load_before:.2f}); "
          f"fastest of {result['repeat']}")
    print(f"  serial loop over run : {result['serial_s']:7.1f} s "
          f"({result['seconds_per_point_serial']:.2f} s per point)")
    print(f"  shell loop over run  : {result['serial_cli_s']:7.1f} s")
    print(f"  sweep, 1 worker      : {result['sweep_1_worker_s']:7.1f} s "
          f"(overhead {result['overhead_s_per_point']:.2f} s per point outside the points: "
          f"cluster start {result['cluster_start_s']:.2f} s, close "
          f"{result['cluster_close_s']:.2f} s; "
          f"{result['overhead_s_per_point_vs_serial_loop']:+.2f} s per point against the "
          "serial loop)")
    print(f"  sweep, 2 workers     : {result['sweep_2_workers_s']:7.1f} s "
          f"(speedup {result['speedup']:.2f} over 1 worker, "
          f"{result['speedup_vs_serial']:.2f} over serial)")
    return 0
