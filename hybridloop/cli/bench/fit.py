"""``hybridloop bench fit``: the shipped 2-parameter mean-field fit, and a Jacobian in one
batch against one run per perturbation.

The fit is ``examples/fit_meanfield`` run whole (E and K from two stimulus timings, the
third predicted): its wall time with the Taichi compilation of a first run timed apart,
the optimiser's evaluations and the model runs behind them. The Jacobian part times, on
a Maxwell body under a pulse train (the switched Taichi batch), the p + 1 parameter
vectors of a forward-difference Jacobian times the targets as one ``switched.batch`` call
against one ``simulate`` per vector and target, each the best of two after an untimed
call that compiles the kernels; both give the same forces (the largest difference is
printed).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys
import tempfile
import time
from pathlib import Path

HELP = "the mean-field E, K fit's time and evaluations; batched vs one-by-one Jacobians"

_MAXWELL = """
name = "bench_fit_maxwell"
[model]
type = "maxwell"
jump = "identity"
[length]
type = "sine"
[stimulus]
type = "pulse-train"
on = 30.0
off = 225.0
[run]
cycles = 3
[analysis]
type = "fit"
cycles = 1
[analysis.parameters]
"model.A.stiffness" = { start = 1.0, min = 0.1, max = 10.0 }
[[analysis.targets]]
work = 0.0
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from .. import args as types

    parser.add_argument("--perturbations", type=types.at_least(1), default=8, metavar="P",
                        help="parameter vectors of the timed Jacobian beyond the base one "
                             "(default 8)")
    parser.add_argument("--targets", type=types.at_least(1), default=3,
                        help="protocols of the timed Jacobian (default 3)")
    parser.add_argument("--threads", type=types.positive_int, help="CPU threads for Taichi")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def main(args: argparse.Namespace) -> int:
    with contextlib.redirect_stdout(sys.stderr):
        out = _measure(args)
    if args.json:
        json.dump(out, sys.stdout, indent=2)
        print()
    else:
        for key, value in out.items():
            print(f"{key:34s} {value}")
    return 0


def _fit_seconds(threads) -> tuple[float, dict]:
    from ...scenario.shipped import load_named
    from ...workflows.runner import run_scenario

    scenario = load_named("examples/fit_meanfield")
    with tempfile.TemporaryDirectory() as tmp:
        started = time.perf_counter()
        out = run_scenario(scenario, Path(tmp) / "run", threads=threads)
        seconds = time.perf_counter() - started
        summary = json.loads((out / "summary.json").read_text())
    return seconds, summary["metrics"]["fit"]


def _jacobian(perturbations: int, targets: int) -> dict:
    import numpy as np

    from ...scenario.load import scenario_from_text
    from ...workflows.fit import run_batch_protocols, run_protocol

    base = scenario_from_text(_MAXWELL)
    ks = 1.0 + 1e-6 * np.arange(perturbations + 1)
    ons = np.linspace(30.0, 150.0, targets)
    sets = [base.replace(**{"model.A.stiffness": float(k), "stimulus.on": float(on)})
            for k in ks for on in ons]
    run_batch_protocols(sets)  # compile both kernel capacities once, untimed
    run_protocol(sets[0])
    batch_s = single_s = float("inf")
    for _ in range(2):  # best of two
        started = time.perf_counter()
        batched = run_batch_protocols(sets)
        batch_s = min(batch_s, time.perf_counter() - started)
        started = time.perf_counter()
        single = [run_protocol(sc) for sc in sets]
        single_s = min(single_s, time.perf_counter() - started)
    diff = max(float(np.max(np.abs(a.force - b.force))) for a, b in zip(batched, single,
                                                                         strict=True))
    return {"jacobian_runs": len(sets), "jacobian_batch_seconds": round(batch_s, 4),
            "jacobian_one_by_one_seconds": round(single_s, 4),
            "jacobian_speedup": round(single_s / batch_s, 2),
            "jacobian_max_force_difference": diff}


def _measure(args) -> dict:
    from ...core.runtime import prefer

    prefer(threads=args.threads)
    first_s, _ = _fit_seconds(args.threads)  # includes Taichi's compilation of the kernels
    fit_s, fit = _fit_seconds(args.threads)
    out = {"fit_seconds": round(fit_s, 2), "fit_first_run_seconds": round(first_s, 2),
           "evaluations": fit["evaluations"], "model_runs": fit["model_runs"],
           "seconds_per_model_run": round(fit_s / fit["model_runs"], 3),
           "converged": fit["converged"],
           "values": {k: p["value"] for k, p in fit["parameters"].items()},
           "stderr": {k: p["stderr"] for k, p in fit["parameters"].items()},
           "meanfield_jacobian": "one task per parameter vector (the Taichi kernel holds one "
                                 "lattice's E, K per launch)"}
    out.update(_jacobian(args.perturbations, args.targets))
    out.update({"threads": args.threads, "cpus": os.cpu_count(),
                "load_average": [round(x, 2) for x in os.getloadavg()]})
    return out
