"""``hybridloop bench continuation``: a Hill branch in ω by continuation vs brute force.

The continuation follows ``scenarios/examples/continuation_hill_frequency.toml`` for
``--points`` branch points (fixed steps of the range over ``points − 1``). The brute-force
alternative simulates each of the same parameter values from the model's initial state,
cycle after cycle (the same RK4 integrator and time step), until the state on the section
changes by at most ``--tol`` (relative) per cycle, and takes that cycle's net work. Brute
force is timed on ``--brute-points`` evenly spaced values and scaled to all points when
fewer. Reported: both times, their ratio, the largest difference in net work, and the
cycles brute force needed.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import time

import numpy as np

HELP = "Hill branch in ω: pseudo-arclength continuation vs brute-force steady states"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from .. import args as types

    parser.add_argument("--points", type=types.at_least(2),
                        default=200, help="branch points (default 200)")
    parser.add_argument("--brute-points", type=types.at_least(0), default=50, metavar="N",
                        help="parameter values simulated by brute force (0: all; default 50)")
    parser.add_argument("--tol", type=types.positive_float, default=1e-10,
                        help="brute force: relative change per cycle that counts as steady")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def brute_force(scenario, family, p: float, tol: float, max_cycles: int = 2000):
    """(net work, cycles) of the steady state at ``p`` reached by plain simulation."""
    from ...switched.integrate import integrate

    system = family.make(p)
    t0 = float(np.mod(family.section(p), 2 * np.pi)) / system.omega
    x = scenario.model().initial_state(system)
    mode = system.mode_before(t0)
    for k in range(1, max_cycles + 1):
        sol = integrate(system, x, t0, t0 + system.period, dt=scenario["run"]["dt"], mode=mode)
        done = np.linalg.norm(sol.x_final - x) <= tol * max(1.0, float(np.linalg.norm(x)))
        x = sol.x_final
        if done:
            return sol.work, k
    return sol.work, max_cycles


def main(args: argparse.Namespace) -> int:
    with contextlib.redirect_stdout(sys.stderr):
        out = _measure(args)
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    scaled = " (scaled)" if out["brute_extrapolated"] else ""
    print(f"Hill branch in ω: {out['points']} points over ω = {out['omega_range'][0]:.4g} … "
          f"{out['omega_range'][1]:.4g}\n"
          f"  continuation  {out['continuation_s']:9.2f} s  ({out['map_evaluations_per_point']:.2f}"
          f" return maps per point)\n"
          f"  brute force   {out['brute_s']:9.2f} s{scaled}  (mean {out['brute_cycles_mean']:.1f} "
          f"cycles per value)\n  ratio         {out['ratio']:9.2f}×\n"
          f"  largest difference in net work {out['max_abs_work_difference']:.2e}")
    return 0


def _measure(args: argparse.Namespace) -> dict:
    from ...core.errors import HybridloopError
    from ...scenario.load import load_scenario
    from ...scenario.shipped import find_scenario
    from ...switched import sensitivity as _sensitivity
    from ...switched.branch import Settings
    from ...switched.continuation import continue_branch
    from ...workflows.continuation import scenario_family

    if args.points < 2 or args.brute_points < 0 or args.tol <= 0:
        raise HybridloopError("--points needs at least 2, --brute-points >= 0, --tol > 0")
    scenario = load_scenario(find_scenario("examples/continuation_hill_frequency"))
    an = scenario["analysis"]
    family = scenario_family(scenario, an["parameter"])
    step = (an["stop"] - an["start"]) / (args.points - 1)
    st = Settings(an["start"], an["stop"], step, step * 1e-4, step, args.points,
                  dt=scenario["run"]["dt"])
    before = _sensitivity.EVALUATIONS[0]
    started, cpu = time.perf_counter(), time.process_time()
    branch = continue_branch(family, scenario.model().initial_state(family.make(st.start)), st)
    cont_s, cont_cpu = time.perf_counter() - started, time.process_time() - cpu
    pts = branch.points
    n_brute = len(pts) if args.brute_points in (0,) or args.brute_points >= len(pts) else \
        args.brute_points
    chosen = np.unique(np.round(np.linspace(0, len(pts) - 1, n_brute)).astype(int))
    started, cpu = time.perf_counter(), time.process_time()
    brute = [brute_force(scenario, family, pts[i].p, args.tol) for i in chosen]
    brute_s = (time.perf_counter() - started) * len(pts) / chosen.size
    brute_cpu = (time.process_time() - cpu) * len(pts) / chosen.size
    diff = max(abs(w - pts[i].work) for (w, _), i in zip(brute, chosen, strict=True))
    return {"points": len(pts), "omega_range": [pts[0].p, pts[-1].p],
            "stop_reason": branch.stop_reason, "continuation_s": cont_s,
            "seconds_per_point": cont_s / len(pts),
            "map_evaluations_per_point": (_sensitivity.EVALUATIONS[0] - before) / len(pts),
            "brute_s": brute_s, "brute_points_timed": int(chosen.size),
            "brute_extrapolated": bool(chosen.size < len(pts)),
            "brute_cycles_mean": float(np.mean([k for _, k in brute])), "tol": args.tol,
            "ratio": brute_s / cont_s, "continuation_cpu_s": cont_cpu, "brute_cpu_s": brute_cpu,
            "cpu_ratio": brute_cpu / cont_cpu, "max_abs_work_difference": float(diff),
            "dt": scenario["run"]["dt"],
            "special_points": [(s.kind, s.point.p) for s in branch.special]}

