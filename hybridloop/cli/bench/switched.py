"""``hybridloop bench switched``: a Maxwell work map on the Taichi batch vs a scipy loop.

Both compute, for every (φ_A, φ_B) of a ``grid × grid`` map (diagonal excluded), the
periodic orbit of the switched Maxwell body by the same exact affine-map construction
(one cycle from x = 0 and from x = 1, the fixed point, one cycle from it) and its net work.
SciPy runs ``solve_ivp`` (RK45, ``rtol``, ``atol = rtol/100``) point after point,
restarting at each switch; Taichi runs all points as one batch of segment-exact RK4
trajectories. Both are checked against the exact piecewise solution
(``exact_cycle_work``), and the Taichi steps per cycle are the fewest (of 32, 64, ...,
4096) whose largest error is no larger than scipy's, so the times compare equal accuracy.
Kernel compilation is timed separately; the Taichi time is the best of three runs.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys
import time

import numpy as np

from ...core.phase import phase_grid

HELP = "Maxwell work map: Taichi batch integrator vs a scipy.integrate.solve_ivp loop"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from .. import args as types

    parser.add_argument("--grid", type=types.at_least(2), default=64,
                        help="phases per axis (default 64)")
    parser.add_argument("--rtol", type=types.positive_float, default=1e-8,
                        help="solve_ivp relative tolerance (atol = rtol/100; default 1e-8)")
    parser.add_argument("--scipy-points", type=types.at_least(0), default=0, metavar="N",
                        help="time scipy on N random grid points and scale up (0: all)")
    parser.add_argument("--threads", type=types.positive_int, help="CPU threads for Taichi")
    parser.add_argument("--arch", choices=types.ARCHES, default=None,
                        help="Taichi arch (cpu, cuda, ...)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def _systems(grid: int):
    from ...core.protocol import PulseTrain, SineLength
    from ...models.viscoelastic import ViscoelasticModel, maxwell_state

    model = ViscoelasticModel(maxwell_state(1.0, 1.0, 0.5), maxwell_state(0.0, 0.5, 0.5))
    length = SineLength(1.0, 1.0, 0.0)
    phases = phase_grid(grid)
    pairs = [(a, b) for a in phases for b in phases if a != b]
    stims = [PulseTrain(1.0, 0.0, a, b, 1.0) for a, b in pairs]
    return model, length, stims, [model.system(length, s) for s in stims]


def _scipy_work(system, rtol: float) -> float:
    from ...switched.integrate import integrate_scipy

    T, atol = system.period, rtol * 1e-2
    p = integrate_scipy(system, [0.0], 0.0, T, rtol=rtol, atol=atol).x_final
    m = integrate_scipy(system, [1.0], 0.0, T, rtol=rtol, atol=atol).x_final - p
    x_star = p / (1.0 - m)
    return integrate_scipy(system, x_star, 0.0, T, rtol=rtol, atol=atol).work


def main(args: argparse.Namespace) -> int:
    # Taichi prints its banner on stdout; keep stdout for the result.
    with contextlib.redirect_stdout(sys.stderr):
        out, exact_span = _measure(args)
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    scaled = (f" (scaled from {out['scipy_points_timed']} points)"
              if out["scipy_extrapolated"] else "")
    print(f"switched Maxwell work map, {args.grid}×{args.grid} grid ({out['points']} orbits)\n"
          f"  taichi batch  {out['taichi_s']:9.3f} s  ({out['steps_per_cycle']} RK4 steps/cycle, "
          f"max error {out['taichi_max_error']:.2e}; compile {out['compile_s']:.2f} s)\n"
          f"  scipy loop    {out['scipy_s']:9.3f} s{scaled}  (solve_ivp RK45 rtol {args.rtol:g}, "
          f"max error {out['scipy_max_error']:.2e})\n"
          f"  ratio         {out['ratio']:9.1f}×\n"
          f"  largest difference in net work  {out['max_abs_difference']:.2e} "
          f"(net work spans {exact_span:.3g})")
    return 0


def _time_taichi(args: argparse.Namespace, systems: list, exact: np.ndarray,
                 scipy_err: float) -> tuple[float, int, float, np.ndarray]:
    """(compile s, steps per cycle reaching SciPy's accuracy, best of 3 s, works)."""
    from ...switched.batch import periodic_orbits

    def works(steps: int) -> np.ndarray:
        return periodic_orbits(systems, 0.0, steps_per_cycle=steps, arch=args.arch,
                               threads=args.threads)[1]

    started = time.perf_counter()
    periodic_orbits(systems[:1], 0.0, steps_per_cycle=32, arch=args.arch, threads=args.threads)
    compile_s = time.perf_counter() - started
    steps, w_taichi = 32, None
    for steps in 2 ** np.arange(5, 13):
        w_taichi = works(int(steps))
        if np.abs(w_taichi - exact).max() <= scipy_err:
            break
    times = []
    for _ in range(3):
        started = time.perf_counter()
        w_taichi = works(int(steps))
        times.append(time.perf_counter() - started)
    return compile_s, int(steps), min(times), w_taichi


def _measure(args: argparse.Namespace) -> tuple[dict, float]:
    from ...core.errors import HybridloopError
    from ...core.runtime import init_taichi
    from ...models.viscoelastic import exact_cycle_work

    if args.grid < 2:
        raise HybridloopError("--grid needs at least 2 phases per axis")
    init_taichi(arch=args.arch, threads=args.threads)
    model, length, stims, systems = _systems(args.grid)
    exact = np.array([exact_cycle_work(model, length, s) for s in stims])
    chosen = np.arange(len(systems))
    if 0 < args.scipy_points < len(systems):
        chosen = np.sort(np.random.default_rng(0).choice(len(systems), args.scipy_points,
                                                          replace=False))
    started = time.perf_counter()
    w_scipy = np.array([_scipy_work(systems[i], args.rtol) for i in chosen])
    scipy_s = (time.perf_counter() - started) * len(systems) / chosen.size
    scipy_err = float(np.abs(w_scipy - exact[chosen]).max())

    compile_s, steps, taichi_s, w_taichi = _time_taichi(args, systems, exact, scipy_err)
    from ...core.runtime import taichi_config

    config = taichi_config()
    out = {
        "taichi_s": taichi_s, "scipy_s": scipy_s, "ratio": scipy_s / taichi_s,
        "grid": args.grid, "points": len(systems),
        "max_abs_difference": float(np.abs(w_taichi[chosen] - w_scipy).max()),
        "taichi_max_error": float(np.abs(w_taichi - exact).max()),
        "scipy_max_error": scipy_err, "steps_per_cycle": int(steps), "rtol": args.rtol,
        "atol": args.rtol * 1e-2, "scipy_points_timed": int(chosen.size),
        "scipy_extrapolated": bool(chosen.size < len(systems)),
        "compile_s": compile_s, "arch": config.arch,
        "threads": config.threads or os.cpu_count(),
        "net_work_range": [float(exact.min()), float(exact.max())],
    }
    return out, float(exact.max() - exact.min())
