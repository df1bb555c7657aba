"""Batch integration of the mean-field lattice: Taichi kernel or NumPy reference.

``integrate`` advances a batch of columns, each with its own step plan
(``models.meanfield.plans``) and sinusoidal or isometric length, by one of two methods:
``"lawson"`` (the default: the integrating-factor RK4 of ``models.meanfield.lawson``, stable
at any step) or ``"rk4"`` (classical RK4, stable for dt·(ε·max_gap + 3) < 2.7), on the Taichi
kernels (``kernels/meanfield.py``, ``kernels/meanfield_lawson.py``; ``engine = "taichi"``,
driven by ``models.meanfield.taichi_driver``) or on the NumPy references
(``engine = "numpy"``, also any other length protocol).
"""

from __future__ import annotations

import numpy as np

from ...core.errors import HybridloopError
from ...core.protocol import IsometricLength, Length, SineLength
from .lawson import DEFECT_LIMIT, LawsonTables, lawson_step
from .plans import BatchOut, Plan, make_plan
from .rhs import INTEGRATORS, Lattice

__all__ = ["BatchOut", "Plan", "integrate", "make_plan"]


def integrate(lat: Lattice, X: np.ndarray, plans: list[Plan], lengths: list[Length], *,
              engine: str = "taichi", method: str = "lawson", arch: str | None = None,
              threads: int | None = None, keep_states: bool = False) -> BatchOut:
    """Advance the columns of X (dim, batch) along their plans; the invariants are checked.

    ``keep_states`` also returns column 0's state after every sampled step.
    """
    if method not in INTEGRATORS:
        raise HybridloopError(f"mean-field integrator: expected one of {INTEGRATORS}, got "
                              f"{method!r}")
    X = np.array(X, dtype=float).reshape(lat.dim, -1)
    if engine == "numpy" or not all(isinstance(L, SineLength | IsometricLength)
                                    for L in lengths):
        out = _integrate_numpy(lat, X, plans, lengths, method, keep_states)
    else:
        from .taichi_driver import integrate_taichi

        out = integrate_taichi(lat, X, plans, lengths, method, arch, threads, keep_states)
    if out.defect > DEFECT_LIMIT or not np.isfinite(out.defect):
        step = max(float(np.max(p.h)) for p in plans if p.steps)
        raise HybridloopError(f"mean-field Lawson step: the invariants moved by "
                              f"{out.defect:.2g} in one step of {step:g} (limit "
                              f"{DEFECT_LIMIT:g}); reduce run.dt")
    lat.check(out.X, start=X)
    return out


def _integrate_numpy(lat, X, plans, lengths, method, keep_states) -> BatchOut:
    tab = LawsonTables(lat, plans) if method == "lawson" else None
    exps = tab.gap_exps() if tab is not None else None
    cols, works, forces, atts, states, defect = [], [], [], [], [], 0.0
    for b, (plan, length) in enumerate(zip(plans, lengths, strict=True)):
        x, w, f, a = X[:, b].copy(), 0.0, [], []
        for s, (t, h, eps, keep) in enumerate(zip(plan.t, plan.h, plan.eps, plan.sample,
                                                  strict=True)):
            if tab is None:
                x, dw = _step_with_work(lat, x, t, h, length, eps)
            else:
                c = tab.choices[b]
                x, dw, d = lawson_step(tab, exps, x, t, h, int(c.level[s]), int(c.entry[s]),
                                       float(c.lam[s]), length)
                defect = max(defect, d)
            w += dw
            if keep:
                f.append(float(lat.tension(x[:, None], length(t + h))[0]))
                a.append(float(lat.attached(x[:, None])[0]))
                if keep_states and b == 0:
                    states.append(x.copy())
        cols.append(x)
        works.append(w)
        forces.append(np.array(f))
        atts.append(np.array(a))
    return BatchOut(np.stack(cols, axis=1), np.array(works), forces, atts,
                    np.array(states) if keep_states else None, defect)


def _step_with_work(lat, x, t, h, length, eps):
    """RK4 of the state and of W = −∫F v dt (the kernel's augmented system)."""
    def f(s, y):
        L = float(length(s))
        v = float(length.velocity(s))
        return lat.rhs(y, L, eps), -float(lat.tension(y[:, None], L)[0]) * v

    k1, w1 = f(t, x)
    k2, w2 = f(t + 0.5 * h, x + 0.5 * h * k1)
    k3, w3 = f(t + 0.5 * h, x + 0.5 * h * k2)
    k4, w4 = f(t + h, x + h * k3)
    return (x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4),
            h / 6.0 * (w1 + 2 * w2 + 2 * w3 + w4))
