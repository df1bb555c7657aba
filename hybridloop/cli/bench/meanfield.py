"""``hybridloop bench meanfield``: mean-field periodic orbits against the Monte Carlo's loop.

Times, on the Taichi kernel: (1) one periodic orbit of the paper's pulse-train work loop at
T = 40 (ε 0.15 / e^-5, φ_A 45°, φ_B 180°, A = 1) by Newton on the Poincaré return map,
multipliers included; (2) a ``grid × grid`` (φ_A, φ_B) work map of periodic orbits in one
batch. Beside them, the Monte Carlo (N = ``--mc-n``, dt 0.02) is timed over
``--mc-cycles`` cycles of the same work loop from its equilibrated state (the flow chart
needs >= 5 cycles to call a loop steady); the ratio is Monte Carlo time / mean-field orbit
time. The first call of this process is timed separately (it loads the kernels from Taichi's
offline cache, or compiles them), the rest is the best of ``--repeat`` runs. The orbit is also
timed by return-map iteration alone (what a loop needs: no monodromy, no multipliers).

Kernel start-up is measured in two fresh processes sharing a new, empty offline cache: the
first compiles the kernels (``cold_compile_seconds``: its first orbit minus its second), the
second loads what the first wrote (``warm_load_seconds``), as every later command, Dask
worker and test process does.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import sys
import tempfile
import time

from ..args import at_least, positive_float, positive_int
from . import python_child

HELP = "mean-field sarcomere: periodic orbit and work map vs the Monte Carlo's work loop"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--grid", type=at_least(2), default=32,
                        help="phases per axis (default 32)")
    parser.add_argument("--period", type=positive_float, default=40.0,
                        help="cycle period (default 40)")
    parser.add_argument("--mc-n", type=at_least(24), default=500_000, help="Monte Carlo motors")
    parser.add_argument("--mc-cycles", type=positive_int, default=5,
                        help="Monte Carlo cycles timed")
    parser.add_argument("--repeat", type=positive_int, default=1, help="best of this many runs")
    parser.add_argument("--threads", type=positive_int, help="CPU threads for Taichi")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--no-startup", action="store_true",
                        help="skip the cold-compile and warm-load processes")
    # the child process of the start-up measurement: two orbits, their times as JSON
    parser.add_argument("--startup-child", action="store_true", help=argparse.SUPPRESS)


def _orbit(model, period: float):
    from ...core.protocol import PulseTrain, SineLength
    from ...models.meanfield.orbit import find_orbit

    omega = 2 * math.pi / period
    system = model.system(SineLength(1.0, omega), PulseTrain(
        0.15, math.exp(-5.0), math.radians(45.0), math.pi, omega))
    started = time.perf_counter()
    res = find_orbit(model, system, math.radians(45.0), model.initial_state(system),
                     dt=model.dt_default, max_cycles=0)
    return time.perf_counter() - started, res


def _orbit_plain(model, period: float):
    """The same orbit by return-map iteration alone (no monodromy, no multipliers)."""
    from ...core.protocol import PulseTrain, SineLength

    omega = 2 * math.pi / period
    system = model.system(SineLength(1.0, omega), PulseTrain(
        0.15, math.exp(-5.0), math.radians(45.0), math.pi, omega))
    started = time.perf_counter()
    _, work = model.periodic_orbits([system], 0.0)
    return time.perf_counter() - started, float(work[0])


def _work_map(model, period: float, grid: int):
    import numpy as np

    from ...core.protocol import PulseTrain, SineLength

    omega = 2 * math.pi / period
    length = SineLength(1.0, omega)
    phases = 2 * math.pi * np.arange(grid) / grid
    systems = [model.system(length, PulseTrain(0.15, math.exp(-5.0), a, b, omega))
               for a in phases for b in phases if a != b]
    started = time.perf_counter()
    _, works = model.periodic_orbits(systems, 0.0)
    return time.perf_counter() - started, works


def _monte_carlo(n: int, period: float, cycles: int, threads):
    from ...core.protocol import PulseTrain, SineLength
    from ...models.crossbridge import CrossbridgeParams, CrossbridgeRun

    omega = 2 * math.pi / period
    run = CrossbridgeRun(CrossbridgeParams(n=n, groups=4), 0, 0.02, threads=threads)
    run.equilibrate(0.0, math.exp(-5.0), 20.0)
    started = time.perf_counter()
    run.advance(SineLength(1.0, omega), PulseTrain(0.15, math.exp(-5.0), math.radians(45.0),
                                                   math.pi, omega), cycles * period)
    return time.perf_counter() - started


def _startup_child(args) -> dict:
    from ...core.runtime import init_taichi
    from ...models.meanfield.model import MeanfieldModel
    from ...models.meanfield.rhs import MeanfieldParams

    started = time.perf_counter()
    init_taichi(threads=args.threads, default_fp="f64")
    init_s = time.perf_counter() - started
    model = MeanfieldModel(MeanfieldParams(), reach=(-1.0, 1.0), threads=args.threads)
    first = _orbit(model, args.period)[0]
    second = _orbit(model, args.period)[0]
    return {"init": init_s, "first": first, "second": second}


def _startup(args) -> dict:
    """Cold compile and warm load, each in a fresh process on one new offline cache."""
    command = ["-m", "hybridloop", "bench", "meanfield", "--startup-child",
               "--period", repr(args.period)]
    if args.threads:
        command += ["--threads", str(args.threads)]
    runs = {}
    with tempfile.TemporaryDirectory(prefix="hybridloop-ticache-") as cache:
        env = {**os.environ, "TI_OFFLINE_CACHE_FILE_PATH": cache}
        for name in ("cold", "warm"):
            runs[name] = json.loads(python_child(
                command, f"bench meanfield: the {name} start-up process", env=env))
    cold, warm = runs["cold"], runs["warm"]
    return {"cold_compile_seconds": round(cold["first"] - cold["second"], 3),
            "warm_load_seconds": round(warm["first"] - warm["second"], 3),
            "cold_first_orbit_seconds": round(cold["first"], 3),
            "warm_first_orbit_seconds": round(warm["first"], 3),
            "warm_second_orbit_seconds": round(warm["second"], 3),
            "taichi_init_seconds": round(warm["init"], 3)}


def main(args: argparse.Namespace) -> int:
    if args.startup_child:
        with contextlib.redirect_stdout(sys.stderr):
            out = _startup_child(args)
        json.dump(out, sys.stdout)
        print()
        return 0
    load_before = os.getloadavg()[0]  # the machine's load, since timings depend on it
    with contextlib.redirect_stdout(sys.stderr):
        out = _measure(args)
        if not args.no_startup:
            out.update(_startup(args))
    out.update(load_average_before=round(load_before, 2),
               load_average_after=round(os.getloadavg()[0], 2))
    if args.json:
        json.dump(out, sys.stdout, indent=2)
        print()
    else:
        for key, value in out.items():
            print(f"{key:28s} {value}")
    return 0


def _measure(args) -> dict:
    from ...core.runtime import init_taichi
    from ...models.meanfield.model import MeanfieldModel
    from ...models.meanfield.rhs import MeanfieldParams

    init_taichi(threads=args.threads, default_fp="f64")
    model = MeanfieldModel(MeanfieldParams(), reach=(-1.0, 1.0), threads=args.threads)
    first, res = _orbit(model, args.period)  # includes kernel compilation
    orbit_s = min(_orbit(model, args.period)[0] for _ in range(args.repeat))
    plain_s, plain_w = min(_orbit_plain(model, args.period) for _ in range(args.repeat))
    map_s, works = _work_map(model, args.period, args.grid)
    mc_s = _monte_carlo(args.mc_n, args.period, args.mc_cycles, args.threads)
    return {"period": args.period, "state_dim": int(res.fixed_point.size),
            "orbit_seconds": round(orbit_s, 3), "orbit_first_call_seconds": round(first, 3),
            "orbit_net_work": res.work, "max_abs_multiplier": res.max_abs_multiplier,
            "orbit_by_iteration_seconds": round(plain_s, 3),
            "orbit_by_iteration_net_work": plain_w,
            "work_map_grid": args.grid, "work_map_orbits": int(works.size),
            "work_map_seconds": round(map_s, 3),
            "orbits_per_second": round(works.size / map_s, 2),
            "monte_carlo_n": args.mc_n, "monte_carlo_cycles": args.mc_cycles,
            "monte_carlo_seconds": round(mc_s, 3),
            "ratio_monte_carlo_over_orbit": round(mc_s / orbit_s, 2),
            "ratio_monte_carlo_over_orbit_by_iteration": round(mc_s / plain_s, 2),
            "threads": args.threads}
