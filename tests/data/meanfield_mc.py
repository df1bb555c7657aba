"""Monte Carlo reference numbers for the mean-field sarcomere (writes meanfield_mc.json).

Run once: ``python tests/data/meanfield_mc.py [--n 500000] [--threads 1]`` (~15-25 min on
one core). Every quantity is measured at dt = 0.02 and dt = 0.01 with ``groups = 4``
independent rings (the replicas); the step bias of the Monte Carlo is first order in dt
(tests/test_crossbridge_convergence.py), so the dt → 0 value is the Richardson
extrapolation ``2 X(0.01) − X(0.02)`` with SEM ``sqrt(4 se(0.01)² + se(0.02)²)``.

Protocols (model units, lattice distance, the paper's C, D, E, K):
- isometric L = 0 at eight ε: mean tension and attached fraction over t in [40, 60] after
  an isometric pre-run of 40 from rest (``initial = "equilibrated"``);
- transient: equilibrated at ε = e^-5, ε = 0.15 for 10 <= t < 50, e^-5 again to t = 100
  (a pulse train of period 100), force sampled every 0.1;
- loops: L = sin(2πt/T) at T = 10, 40, 100 from the equilibrated states, basis loops at
  constant ε = 0.15 and e^-5 and the work loop of the pulse 45°-180°; the last cycles are
  phase-averaged on 128 phases (T = 10: cycles 3-5 of 6; T = 40: 1-2 of 3; T = 100: 1 of 2).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

from hybridloop.core.protocol import ConstantStimulus, IsometricLength, PulseTrain, SineLength
from hybridloop.core.work import net_work
from hybridloop.models.crossbridge import CrossbridgeParams, CrossbridgeRun

LOW, HIGH = math.exp(-5.0), 0.15
EPS = [math.exp(-5.0), 0.01, 0.02, 0.05, 0.1, 0.15, 0.3, 1.0]
DTS = (0.02, 0.01)
GROUPS = 4
LOOPS = {10.0: (6, 3), 40.0: (3, 2), 100.0: (2, 1)}  # T: (cycles, averaged last)
N_PHASE = 128


def _groups(trace, key: str) -> np.ndarray:
    return np.array([trace.extra[f"{key}_g{g}"] for g in range(GROUPS)])


def _equilibrated(params, eps: float, dt: float, threads: int):
    run = CrossbridgeRun(params, 7, dt, threads=threads)
    run.equilibrate(0.0, eps, 40.0)
    return run


def isometric(params, dt: float, threads: int) -> dict:
    out = {}
    for eps in EPS:
        run = _equilibrated(params, eps, dt, threads)
        tr = run.advance(IsometricLength(0.0), ConstantStimulus(eps), 20.0)
        out[f"{eps:.10g}"] = {"tension": _groups(tr, "force")[:, 1:].mean(axis=1).tolist(),
                              "attached": _groups(tr, "attached")[:, 1:].mean(axis=1).tolist()}
    return out


def transient(params, dt: float, threads: int) -> dict:
    run = _equilibrated(params, LOW, dt, threads)
    pulse = PulseTrain(HIGH, LOW, 2 * math.pi * 0.1, 2 * math.pi * 0.5, 2 * math.pi / 100.0)
    tr = run.advance(IsometricLength(0.0), pulse, 100.0)
    stride = round(0.1 / dt)
    return {"t": tr.t[::stride].tolist(),
            "tension": _groups(tr, "force")[:, ::stride].tolist(),
            "attached": _groups(tr, "attached")[:, ::stride].tolist()}


def loops(params, dt: float, threads: int) -> dict:
    states = {eps: _equilibrated(params, eps, dt, threads).state() for eps in (HIGH, LOW)}
    out = {}
    for period, (cycles, last) in LOOPS.items():
        omega = 2 * math.pi / period
        sine = SineLength(1.0, omega, 0.0)
        protocols = {"basis_A": ConstantStimulus(HIGH), "basis_B": ConstantStimulus(LOW),
                     "work_loop": PulseTrain(HIGH, LOW, math.radians(45), math.pi, omega)}
        res = {}
        for name, stim in protocols.items():
            run = CrossbridgeRun(params, 11, dt, threads=threads)
            run.load(*states[float(stim(0.0))])
            tr = run.advance(sine, stim, cycles * period)
            lps = [tr.loop(omega, c, N_PHASE) for c in range(cycles - last, cycles)]
            force = np.mean([[lp.extra[f"force_g{g}"] for g in range(GROUPS)] for lp in lps],
                            axis=0)
            length = np.mean([lp.length for lp in lps], axis=0)
            res[name] = {"force": force.tolist(),
                         "net_work": [net_work(length, f) for f in force]}
        res["length"] = length.tolist()
        out[f"{period:g}"] = res
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=500_000)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--out", default=str(Path(__file__).with_name("meanfield_mc.json")))
    args = ap.parse_args()
    params = CrossbridgeParams(n=args.n, groups=GROUPS, distance="lattice")
    result = {"provenance": {"script": "tests/data/meanfield_mc.py", "n": args.n,
                             "groups": GROUPS, "dts": list(DTS), "seed_equilibrate": 7,
                             "seed_loops": 11, "C": params.C, "D": params.D, "E": params.E,
                             "K": params.K, "distance": params.distance,
                             "engine": "taichi (cpu)", "threads": args.threads},
              "eps": EPS, "runs": {}}
    for dt in DTS:
        started = time.perf_counter()
        entry = {"isometric": isometric(params, dt, args.threads),
                 "transient": transient(params, dt, args.threads),
                 "loops": loops(params, dt, args.threads)}
        entry["seconds"] = round(time.perf_counter() - started, 1)
        result["runs"][f"{dt:g}"] = entry
        print(f"dt = {dt:g}: {entry['seconds']} s", flush=True)
        Path(args.out).write_text(json.dumps(result))
    Path(args.out).write_text(json.dumps(result))


if __name__ == "__main__":
    main()
