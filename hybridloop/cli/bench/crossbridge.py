"""``hybridloop bench crossbridge``: the Taichi step against its vectorised NumPy twin.

Both engines advance the same ensemble (same state, same random streams) under a sinusoid
at constant ε = 0.15 after a common warm-up, so they do the same work; the throughput is
motor-steps per second of wall time (best of ``--repeat`` timed batches for Taichi, whose
first call also compiles or loads the kernel from Taichi's offline cache), and per
CPU-second of the process: on cores shared with other jobs the wall-time rates follow the
load, the CPU-time rates (what each busy thread did) much less.

After each timed batch it times a trivial Taichi kernel with the step's task layout (one
task per domain, a chain of hashes in registers: ``kernels.crossbridge.ScalingProbe``), so
both see the same load of the machine. ``--scaling``
runs the whole bench in two fresh processes, on 1 thread and on ``--threads`` (default: every
core), and reports the step's speed-up beside the probe's: a step that scales as well as the
probe is as fast as this machine lets T threads be; one that scales less is limited by itself.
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
    parser.add_argument("--probe-rounds", type=types.positive_int, default=1_000_000,
                        help="hashes per task of the trivial scaling probe, timed after "
                             "each Taichi batch (default 1000000)")
    parser.add_argument("--scaling", action="store_true",
                        help="run on 1 thread and on --threads (default all cores), each in "
                             "a fresh process; report both speed-ups, the step's and the "
                             "trivial probe's")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def _tables(params, dt: float, steps: int, first: int):
    from ...core.protocol import ConstantStimulus, SineLength
    from ...models.crossbridge import attach_tables

    t_end = dt * (first + np.arange(1, steps + 1))
    length = SineLength(1.0, 2 * np.pi / 20.0)(t_end)
    rate = (dt / params.K) * np.exp(-params.E * (1.0 + length))
    return attach_tables(ConstantStimulus(0.15), first, dt, steps, params.C), length, rate


def _timed(engine, params, dt: float, first: int, steps: int) -> float:
    return _timed_cpu(engine, params, dt, first, steps)[0]


def _timed_cpu(engine, params, dt: float, first: int, steps: int) -> tuple[float, float]:
    """Wall seconds and CPU seconds of the process (all threads) for ``steps`` steps."""
    from ...core.runtime import taichi_config

    tables = _tables(params, dt, steps, first)
    start, cpu = time.perf_counter(), time.process_time()
    done = 0
    while done < steps:  # blocks of the engine's table size, as in a run
        k = min(256, steps - done)
        engine.run(first + done, *(x[done:done + k] for x in tables))
        done += k
    if taichi_config() is not None:
        import taichi as ti

        ti.sync()
    return time.perf_counter() - start, time.process_time() - cpu


def _probe(tasks: int):
    """The trivial probe kernel, compiled (its first call)."""
    import taichi as ti

    from ...kernels.crossbridge import ScalingProbe

    probe = ScalingProbe(tasks)
    probe.run(1)
    ti.sync()
    return probe


def _probe_seconds(probe, rounds: int) -> float:
    import taichi as ti

    start = time.perf_counter()
    probe.run(rounds)
    ti.sync()
    return time.perf_counter() - start


def measure(n: int, steps: int, numpy_steps: int, repeat: int, threads: int | None,
            arch: str | None, dt: float, probe_rounds: int = 1_000_000) -> dict:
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
    # the probe runs right after each timed batch, so both see the same load of the machine
    probe = _probe(params.kernel_config().domains)
    best, cpu_best, probe_best = float("inf"), float("inf"), float("inf")
    for r in range(repeat):
        wall, cpu = _timed_cpu(taichi, params, dt, first + r * steps, steps)
        best, cpu_best = min(best, wall), min(cpu_best, cpu)
        probe_best = min(probe_best, _probe_seconds(probe, probe_rounds))
    numpy_engine = NumpyEngine(params.kernel_config())
    numpy_engine.key = taichi.key
    numpy_engine.load(*taichi.state())
    numpy_s, numpy_cpu = _timed_cpu(numpy_engine, params, dt, first, numpy_steps)
    from ...core.runtime import taichi_config

    config = taichi_config()
    taichi_rate = n * steps / best
    numpy_rate = n * numpy_steps / numpy_s
    flags, _ = taichi.state()
    return {
        "taichi_motor_steps_per_s": taichi_rate,
        "numpy_motor_steps_per_s": numpy_rate,
        "ratio": taichi_rate / numpy_rate,
        # per CPU-second of the process (all its threads): what each busy thread achieved,
        # less disturbed than wall time by other jobs on the cores (their time is not ours)
        "taichi_motor_steps_per_cpu_s": n * steps / cpu_best,
        "numpy_motor_steps_per_cpu_s": n * numpy_steps / numpy_cpu,
        "ratio_cpu": (n * steps / cpu_best) / (n * numpy_steps / numpy_cpu),
        "probe_hashes_per_s": probe.tasks * probe_rounds / probe_best,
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
    if args.scaling:
        return _scaling_main(args)
    result = measure(args.n, args.steps, args.numpy_steps, args.repeat, args.threads,
                     args.arch, args.dt, args.probe_rounds)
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
    print(f"  probe  : {result['probe_hashes_per_s'] / 1e6:8.1f} M hashes/s (trivial kernel, "
          f"same task layout)")
    print(f"  per CPU-second: taichi {result['taichi_motor_steps_per_cpu_s'] / 1e6:.1f} M, "
          f"numpy {result['numpy_motor_steps_per_cpu_s'] / 1e6:.1f} M, ratio "
          f"{result['ratio_cpu']:.1f}× (per busy thread; other jobs' time not counted)")
    return 0


def _child(args: argparse.Namespace, threads: int) -> dict:
    """One bench in a fresh process: Taichi's thread count is fixed when it starts."""
    from . import python_child

    command = ["-m", "hybridloop", "bench", "crossbridge", "--json",
               "--n", str(args.n), "--steps", str(args.steps),
               "--numpy-steps", str(args.numpy_steps), "--repeat", str(args.repeat),
               "--dt", repr(args.dt), "--probe-rounds", str(args.probe_rounds),
               "--threads", str(threads)]
    if args.arch:
        command += ["--arch", args.arch]
    out = python_child(command, f"bench crossbridge --scaling: the {threads}-thread run")
    return json.loads(out.strip().splitlines()[-1])


def scaling(one: dict, many: dict) -> dict:
    """Speed-ups from the 1-thread run to the T-thread run: the step's, the probe's, and the
    step's per-thread ratio to its NumPy twin in the T-thread run."""
    step = many["taichi_motor_steps_per_s"] / one["taichi_motor_steps_per_s"]
    probe = many["probe_hashes_per_s"] / one["probe_hashes_per_s"]
    return {
        "threads": many["threads"],
        "scaling": step,
        "probe_scaling": probe,
        "scaling_vs_probe": step / probe,
        "ratio_1_thread": one["ratio"],
        "ratio_per_thread": many["ratio"] / many["threads"],
        # CPU-time rates are per busy thread already
        "ratio_cpu_1_thread": one.get("ratio_cpu"),
        "ratio_cpu_per_thread": many.get("ratio_cpu"),
        "one_thread": one,
        "many_threads": many,
    }


def _scaling_main(args: argparse.Namespace) -> int:
    threads = args.threads or os.cpu_count() or 1
    result = scaling(_child(args, 1), _child(args, threads))
    if args.json:
        print(json.dumps(result))
        return 0
    one, many = result["one_thread"], result["many_threads"]
    print(f"crossbridge step, N = {one['n']:,}, dt = {one['dt']:g}: 1 thread vs {threads}")
    for label, r in (("1 thread", one), (f"{threads} threads", many)):
        print(f"  {label:10s}: step {r['taichi_motor_steps_per_s'] / 1e6:7.1f} M motor-steps/s, "
              f"numpy {r['numpy_motor_steps_per_s'] / 1e6:5.1f} M, probe "
              f"{r['probe_hashes_per_s'] / 1e6:7.1f} M hashes/s, load average "
              f"{r['load_average_1min']:.2f}")
    print(f"  speed-up  : step {result['scaling']:.2f}×, trivial probe "
          f"{result['probe_scaling']:.2f}× (step / probe {result['scaling_vs_probe']:.2f})")
    print(f"  vs numpy  : {result['ratio_1_thread']:.1f}× on 1 thread, "
          f"{result['ratio_per_thread']:.1f}× per thread on {threads}; per CPU-second "
          f"{result['ratio_cpu_1_thread']:.1f}× and {result['ratio_cpu_per_thread']:.1f}×")
    return 0
