"""Mean field against the stored Monte Carlo (meanfield_mc.json): the tables of docs/meanfield.md.

``python tests/data/meanfield_compare.py [--closures runs gaps]`` prints Markdown tables and
writes meanfield_compare.json. Monte Carlo values are dt → 0 Richardson extrapolations
``2 X(0.01) − X(0.02)`` of 4 independent rings of 125,000 (SEM over the rings, combined as
``sqrt(4 se₁² + se₂²)``); the mean field runs with its default integrator and step (Lawson,
dt = 0.1) and, for ``--rk4 CLOSURE``, also with classical RK4 at dt = 0.01 (keyed
``CLOSURE_rk4``): the two step errors are far below the differences from the Monte Carlo.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from hybridloop.core.protocol import ConstantStimulus, IsometricLength, PulseTrain, SineLength
from hybridloop.core.work import net_work, pearson_r
from hybridloop.models.meanfield.batch import make_plan
from hybridloop.models.meanfield.model import MeanfieldModel
from hybridloop.models.meanfield.rhs import MeanfieldParams

HERE = Path(__file__).parent
LOW, HIGH = math.exp(-5.0), 0.15


def richardson(a, b) -> tuple[np.ndarray, np.ndarray]:
    """(mean, SEM) over groups of 2b − a (arrays of shape (groups, ...))."""
    a, b = np.asarray(a), np.asarray(b)
    ext = 2 * b - a
    se = np.sqrt(4 * b.std(axis=0, ddof=1) ** 2 + a.std(axis=0, ddof=1) ** 2) / math.sqrt(
        a.shape[0])
    return ext.mean(axis=0), se


def isometric(mc, models) -> list[dict]:
    rows = []
    for key in mc["0.01"]["isometric"]:
        eps = float(key)
        row = {"eps": eps}
        for q in ("tension", "attached"):
            m, s = richardson(mc["0.02"]["isometric"][key][q], mc["0.01"]["isometric"][key][q])
            row[f"mc_{q}"], row[f"mc_{q}_sem"] = float(m), float(s)
        for name, model in models.items():
            lat = model.lattice(-1.0, 1.0)
            x = model.steady_state(lat, eps, 0.0)
            row[f"{name}_tension"] = float(lat.tension(x[:, None], 0.0)[0])
            row[f"{name}_attached"] = float(lat.attached(x[:, None])[0])
        rows.append(row)
    return rows


def transient(mc, models) -> dict:
    t = np.array(mc["0.01"]["transient"]["t"])
    ref, sem = richardson(mc["0.02"]["transient"]["tension"], mc["0.01"]["transient"]["tension"])
    pulse = PulseTrain(HIGH, LOW, 2 * math.pi * 0.1, 2 * math.pi * 0.5, 2 * math.pi / 100.0)
    out = {"t": t.tolist(), "mc": ref.tolist(), "mc_sem": sem.tolist()}
    on, off = (t >= 10) & (t < 50), t >= 50
    for name, model in models.items():
        tr = model.simulate(IsometricLength(0.0), pulse, t_stop=100.0, dt=model.dt_default)
        f = np.interp(t, tr.t, tr.force)
        out[name] = f.tolist()
        for label, w in (("on", on), ("off", off)):
            span = ref[w].max() - ref[w].min()
            out[f"{name}_rms_{label}"] = float(np.sqrt(np.mean((f[w] - ref[w]) ** 2)) / span)
    return out


def loops(mc, models) -> list[dict]:
    rows = []
    for period in mc["0.01"]["loops"]:
        T = float(period)
        omega = 2 * math.pi / T
        a, b = mc["0.02"]["loops"][period], mc["0.01"]["loops"][period]
        length = np.array(b["length"])
        sine = SineLength(1.0, omega)
        protocols = {"basis_A": ConstantStimulus(HIGH), "basis_B": ConstantStimulus(LOW),
                     "work_loop": PulseTrain(HIGH, LOW, math.radians(45), math.pi, omega)}
        for name, model in models.items():
            forces = _mf_loops(model, sine, protocols, T, length.size)
            for proto in protocols:
                ref, sem = richardson(a[proto]["force"], b[proto]["force"])
                w_ref, w_sem = richardson(np.array(a[proto]["net_work"]),
                                          np.array(b[proto]["net_work"]))
                w_mf = net_work(length, forces[proto])
                rows.append({"period": T, "closure": name, "protocol": proto,
                             "r": pearson_r(ref, forces[proto]), "mc_net_work": float(w_ref),
                             "mc_net_work_sem": float(w_sem), "mf_net_work": w_mf,
                             "force_mc": ref.tolist(), "force_mf": forces[proto].tolist()})
    return rows


def _mf_loops(model, sine, protocols, T, n_phase, tol=1e-9, max_cycles=60) -> dict:
    """Periodic loops (3 columns in one batch, iterated to a fixed point) on n_phase phases."""
    lat = model.lattice(-1.0, 1.0)
    k = math.ceil(T / n_phase / model.dt_default)
    dt = T / (n_phase * k)
    names = list(protocols)
    X = np.stack([model.steady_state(lat, float(s(0.0)), 0.0) for s in protocols.values()],
                 axis=1)
    plans = [make_plan(s, 0.0, T, dt) for s in protocols.values()]
    for _ in range(max_cycles):
        out = model.integrate(lat, X, plans, [sine] * len(names))
        change = float(np.max(np.abs(out.X - X)))
        X = out.X
        if change < tol:
            break
    res = {}
    for i, name in enumerate(names):
        f = out.force[i]  # after each step; the sample at t = T·j/n is step j·k
        res[name] = np.roll(f[k - 1::k], 1)
    return res


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--closures", nargs="+", default=["runs", "gaps"])
    ap.add_argument("--rk4", nargs="*", default=["runs"], help="closures also run with RK4")
    args = ap.parse_args()
    mc = json.loads((HERE / "meanfield_mc.json").read_text())["runs"]
    models = {c: MeanfieldModel(MeanfieldParams(closure=c, max_gap=1500)) for c in args.closures}
    models.update({f"{c}_rk4": MeanfieldModel(MeanfieldParams(closure=c, max_gap=1500,
                                                              integrator="rk4"))
                   for c in args.rk4})
    result = {"isometric": isometric(mc, models)}
    print(json.dumps(result["isometric"], indent=1), flush=True)
    result["transient"] = transient(mc, models)
    print({k: v for k, v in result["transient"].items() if "rms" in k}, flush=True)
    result["loops"] = loops(mc, models)
    for row in result["loops"]:
        print({k: v for k, v in row.items() if not k.startswith("force")}, flush=True)
    (HERE / "meanfield_compare.json").write_text(json.dumps(result))


if __name__ == "__main__":
    main()
