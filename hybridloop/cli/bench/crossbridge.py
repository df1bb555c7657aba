"""``hybridloop bench crossbridge``: the Taichi step against its vectorised NumPy twin.

Both engines advance the same ensemble (same state, same random streams) under a sinusoid
at constant ε = 0.15 after a common warm-up, so they do the same work; the throughput is
motor-steps per second of wall time (best of ``--repeat`` timed batches for Taichi, whose
first call also compiles or loads the kernel from Taichi's offline cache).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import time

import numpy as np

HELP = "Taichi crossbridge kernel vs vectorised NumPy (motor-steps per second)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from .. import args as types

    parser.add_argument("--n", type=types.at_least(24),
                        default=500_000, help="motors (default 500000)")
    parser.add_argument("--steps", type=types.positive_int, default=200,
                        help="time steps per timed Taichi batch (default 200)")
    parser.add_argument("--numpy-steps", type=types.positive_int, default=20,
                        help="time steps timed for NumPy (default 20)")
    parser.add_argument("--repeat", type=types.positive_int,
                        default=3, help="timed Taichi batches (best)")
    parser.add_argument("--threads", type=types.positive_int, default=None,
                        help="Taichi CPU threads")
    parser.add_argument("--arch", choices=types.ARCHES, default=None,
                        help="Taichi arch (cpu, cuda, ...)")
    parser.add_argument("--dt", type=types.positive_float, default=0.02,
                        help="time step (default 0.02)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def _tables(params, dt: float, steps: int, first: int):
    from ...core.protocol import ConstantStimulus, SineLength
    from ...models.crossbridge import attach_tables

    t_end = dt * (first + np.arange(1, steps + 1))
    length = SineLength(1.0, 2 * np.pi / 20.0)(t_end)
    rate = (dt / params.K) * np.exp(-params.E * (1.0 + length))
    return attach_tables(ConstantStimulus(0.15), first, dt, steps, params.C), length, rate


def _timed(engine, params, dt: float, first: int, steps: int) -> float:
    from ...core.runtime import taichi_config

    tables = _tables(params, dt, steps, first)
    start = time.perf_counter()
    done = 0
    while done < steps:  # blocks of the engine's table size, as in a run
        k = min(256, steps - done)
        engine.run(first + done, *(x[done:done + k] for x in tables))
        done += k
    if taichi_config() is not None:
        import taichi as ti

        ti.sync()
    return time.perf_counter() - start


def measure(n: int, steps: int, numpy_steps: int, repeat: int, threads: int | None,
            arch: str | None, dt: float) -> dict:
    from ...core.random import seed_key
    from ...models.crossbridge import CrossbridgeParams, make_engine
    from ...models.crossbridge_numpy import NumpyEngine

    params = CrossbridgeParams(n=n)
    taichi = make_engine(params.kernel_config(), arch=arch, threads=threads)
    taichi.key = seed_key(1)
    taichi.load(np.zeros(n, dtype=np.uint8), np.zeros(n))
    compile_s = _timed(taichi, params, dt, 0, 1)
    _timed(taichi, params, dt, 1, 400)  # warm-up: an activated lattice
    first = 401
    best = min(_timed(taichi, params, dt, first + r * steps, steps) for r in range(repeat))
    numpy_engine = NumpyEngine(params.kernel_config())
    numpy_engine.key = taichi.key
    numpy_engine.load(*taichi.state())
    numpy_s = _timed(numpy_engine, params, dt, first, numpy_steps)
    from ...core.runtime import taichi_config

    config = taichi_config()
    taichi_rate = n * steps / best
    numpy_rate = n * numpy_steps / numpy_s
    flags, _ = taichi.state()
    return {
        "taichi_motor_steps_per_s": taichi_rate,
        "numpy_motor_steps_per_s": numpy_rate,
        "ratio": taichi_rate / numpy_rate,
        "n": n,
        "steps": steps,
        "numpy_steps": numpy_steps,
        "threads": (config.threads if config and config.threads else threads) or os.cpu_count(),
        "arch": config.arch if config else arch,
        "dt": dt,
        "attached_fraction": float(flags.mean()),
        "first_call_s": compile_s,
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "load_average_1min": os.getloadavg()[0],  # other processes share the cores
    }


def main(args: argparse.Namespace) -> int:
    from ...core.errors import HybridloopError

    if args.n < 24 or args.steps < 1 or args.numpy_steps < 1 or args.repeat < 1:
        raise HybridloopError("bench crossbridge: --n >= 24, --steps, --numpy-steps and "
                              "--repeat >= 1")
    result = measure(args.n, args.steps, args.numpy_steps, args.repeat, args.threads,
                     args.arch, args.dt)
    if args.json:
        print(json.dumps(result))
        return 0
    print(f"crossbridge step, N = {result['n']:,}, dt = {result['dt']:g}, "
          f"threads = {result['threads'] or 'all'} ({result['arch']})")
    print(f"  taichi : {result['taichi_motor_steps_per_s'] / 1e6:8.1f} M motor-steps/s "
          f"(best of {args.repeat} × {result['steps']} steps)")
    print(f"  numpy  : {result['numpy_motor_steps_per_s'] / 1e6:8.1f} M motor-steps/s "
          f"({result['numpy_steps']} steps)")
    print(f"  ratio  : {result['ratio']:8.1f}×   attached fraction "
          f"{result['attached_fraction']:.3f}   peak RSS {result['peak_rss_mb']:.0f} MB   "
          f"load average {result['load_average_1min']:.2f}")
    return 0
