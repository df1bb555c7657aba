"""Step plans and batch integration of the mean-field lattice: Taichi kernel or NumPy reference.

A plan is the list of RK4 steps of one trajectory: equal steps no longer than ``dt`` over
[t0, t1], with extra boundaries at every switch of the stimulus (segment-exact stepping, ε
constant inside a step: the midpoint value), and a flag per step telling whether it ends on
the uniform sample grid. ``integrate`` advances a batch of columns, each with its own plan and
sinusoidal or isometric length, on ``kernels/meanfield.py`` (``engine = "taichi"``) or on the
NumPy reference ``Lattice.step`` (``engine = "numpy"``, also any other length protocol).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.errors import HybridloopError
from ...core.phase import steps_for
from ...core.protocol import IsometricLength, Length, SineLength, Stimulus
from ...core.runtime import KernelCache, padded
from .rhs import Lattice


@dataclass(frozen=True)
class Plan:
    t: np.ndarray  # step starts
    h: np.ndarray  # step lengths
    eps: np.ndarray  # ε inside each step
    sample: np.ndarray  # bool: the step ends on the uniform grid

    @property
    def steps(self) -> int:
        return self.t.size


def make_plan(stimulus: Stimulus, t0: float, t1: float, dt: float) -> Plan:
    """Equal steps <= dt over [t0, t1], split at the stimulus's switches."""
    n = steps_for(t1 - t0, dt)
    grid = t0 + (t1 - t0) * np.arange(n + 1) / n
    switches = np.asarray(stimulus.switch_times(t0, t1), dtype=float)
    tol = 1e-9 * max(1.0, abs(t1))
    inside = switches[(switches > t0 + tol) & (switches < t1 - tol)]
    if inside.size:
        near = np.min(np.abs(grid[:, None] - inside[None, :]), axis=0) <= tol
        inside = inside[~near]
    edges = np.sort(np.concatenate([grid, inside]))
    on_grid = np.isin(edges, grid)
    mids = 0.5 * (edges[1:] + edges[:-1])
    eps = np.asarray(stimulus(mids), dtype=float)
    return Plan(edges[:-1], np.diff(edges), eps, on_grid[1:])


def _sine(length: Length) -> tuple[float, float, float]:
    if isinstance(length, SineLength):
        return length.amplitude, length.omega, length.offset
    if isinstance(length, IsometricLength):
        return 0.0, 0.0, length.offset
    raise HybridloopError(f"the Taichi mean-field kernel takes a sine or isometric length, got "
                          f"{type(length).__name__} (use engine = \"numpy\")")


@dataclass
class BatchOut:
    X: np.ndarray  # (dim, batch) end states
    work: np.ndarray  # (batch,) −∫F dL over the plan
    force: list[np.ndarray]  # per column: tension after every sampled step
    attached: list[np.ndarray]


def integrate(lat: Lattice, X: np.ndarray, plans: list[Plan], lengths: list[Length], *,
              engine: str = "taichi", arch: str | None = None,
              threads: int | None = None) -> BatchOut:
    """Advance the columns of X (dim, batch) along their plans; the invariants are checked."""
    X = np.array(X, dtype=float).reshape(lat.dim, -1)
    if engine == "numpy" or not all(isinstance(L, SineLength | IsometricLength)
                                    for L in lengths):
        out = _integrate_numpy(lat, X, plans, lengths)
    else:
        out = _integrate_taichi(lat, X, plans, lengths, arch, threads)
    lat.check(out.X, start=X)
    return out


def _integrate_numpy(lat, X, plans, lengths) -> BatchOut:
    cols, works, forces, atts = [], [], [], []
    for b, (plan, length) in enumerate(zip(plans, lengths, strict=True)):
        x, w, f, a = X[:, b].copy(), 0.0, [], []
        for t, h, eps, keep in zip(plan.t, plan.h, plan.eps, plan.sample, strict=True):
            x, dw = _step_with_work(lat, x, t, h, length, eps)
            w += dw
            if keep:
                f.append(float(lat.tension(x[:, None], length(t + h))[0]))
                a.append(float(lat.attached(x[:, None])[0]))
        cols.append(x)
        works.append(w)
        forces.append(np.array(f))
        atts.append(np.array(a))
    return BatchOut(np.stack(cols, axis=1), np.array(works), forces, atts)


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


# ------------------------------------------------------------------ the Taichi side

_KERNELS = KernelCache(keep=4)  # one compiled kernel per capacity
BLOCK = 512  # steps per launch


def tables(lat: Lattice) -> dict[str, np.ndarray]:
    """Dense arrays of the kernel's table fields (``kernels/meanfield.py``)."""
    from scipy import sparse

    att, C, ng = lat.att, lat.params.C, lat.n_gap
    out = {"F": np.stack([(Pk - sparse.diags(att.loss[k])).toarray()
                          for k, Pk in enumerate(att.P)]),
           "R": np.stack([np.stack([getattr(att, name)[k] for name in
                                    ("loss", "fill", "edge", "inner")]) for k in range(C + 1)]),
           "anchor": lat.anchors, "par": np.array([lat.params.D, lat.params.E, lat.params.K])}
    out.update(_pair_fields("gm", lat.gap_merge, ng))
    if lat.n_clu:
        out.update(_pair_fields("cm", lat.clu_merge, lat.n_clu))
        out.update(_pair_fields("gu", lat.gap_up, ng))
        out.update(_pair_fields("cu", lat.clu_up, lat.n_clu))
        det = lat.det
        out.update({"DP": det.P.toarray(), "d_loss": det.loss, "d_single": det.single,
                    "d_edge": det.edge, "d_inner": det.inner,
                    "att_w": lat.clu.x.astype(float)})
    return out


def _pair_fields(prefix: str, table, rows: int) -> dict[str, np.ndarray]:
    """(lo, hi, w_lo, w_hi) per column of a spreading table with at most two rows each."""
    T = table.tocsc()
    cols = T.shape[1]
    lo, hi = np.zeros(cols, dtype=np.int32), np.zeros(cols, dtype=np.int32)
    wl, wh = np.zeros(cols), np.zeros(cols)
    for c in range(cols):
        r = T.indices[T.indptr[c]:T.indptr[c + 1]]
        v = T.data[T.indptr[c]:T.indptr[c + 1]]
        if r.size > 2:
            raise HybridloopError("a spreading table column has more than two pivots")
        if r.size:
            lo[c], wl[c] = r[0], v[0]
            hi[c], wh[c] = (r[1], v[1]) if r.size == 2 else (r[0], 0.0)
    return {f"{prefix}_lo": lo, f"{prefix}_hi": hi, f"{prefix}_wl": wl, f"{prefix}_wh": wh}


def _kernel(lat: Lattice, batch: int, arch, threads):
    from ...core.runtime import init_taichi

    init_taichi(arch=arch, threads=threads, default_fp="f64")
    from ...kernels.meanfield import MeanfieldBatch, MeanfieldConfig

    # few capacities, so few compilations: 256 trajectories (a monodromy), then by 1024
    cfg = MeanfieldConfig(256 if batch <= 256 else _round(batch, 1024), _round(lat.n_gap, 16),
                          _round(lat.n_clu, 16), _round(lat.anchors.size, 32), lat.params.C,
                          BLOCK)
    kern = _KERNELS.get(cfg, MeanfieldBatch)  # sizes are run-time values
    if getattr(kern, "loaded_lattice", None) is not lat:  # load this lattice's tables
        for name, arr in tables(lat).items():
            field = getattr(kern, name)
            field.from_numpy(padded(arr, field.shape))
        kern.sizes.from_numpy(np.array([lat.n_gap, lat.n_clu, lat.anchors.size],
                                       dtype=np.int32))
        kern.loaded_lattice = lat
    return kern


def _round(k: int, step: int) -> int:
    return max(step, -(-int(k) // step) * step)


def _integrate_taichi(lat, X, plans, lengths, arch, threads) -> BatchOut:
    nb = X.shape[1]
    kern = _kernel(lat, nb, arch, threads)
    cap = kern.cfg.batch
    sine = np.array([_sine(L) for L in lengths])
    for name, col in zip(("amp", "omega", "offset"), sine.T, strict=True):
        getattr(kern, name).from_numpy(padded(np.asarray(col, dtype=float), (cap,)))
    kern.x.from_numpy(padded(X.T, kern.x.shape))
    kern.work.from_numpy(np.zeros(cap))
    kern.last_eps.from_numpy(np.full(cap, -1.0))  # recombine the tables at the first step
    total = max(p.steps for p in plans)
    forces = [[] for _ in range(nb)]
    atts = [[] for _ in range(nb)]
    for start in range(0, total, BLOCK):
        t, h, eps = (np.zeros((cap, BLOCK)) for _ in range(3))
        for b, p in enumerate(plans):
            sl = slice(start, min(start + BLOCK, p.steps))
            k = sl.stop - sl.start
            if k > 0:
                t[b, :k], h[b, :k], eps[b, :k] = p.t[sl], p.h[sl], p.eps[sl]
        kern.t.from_numpy(t)
        kern.h.from_numpy(h)
        kern.eps.from_numpy(eps)
        steps = min(BLOCK, total - start)
        kern.run(steps, nb)
        rf, ra = kern.rec_force.to_numpy(), kern.rec_att.to_numpy()
        for b, p in enumerate(plans):
            sl = slice(start, min(start + steps, p.steps))
            keep = p.sample[sl]
            forces[b].append(rf[b, :sl.stop - sl.start][keep])
            atts[b].append(ra[b, :sl.stop - sl.start][keep])
    return BatchOut(kern.x.to_numpy()[:nb, :lat.dim].T.copy(), kern.work.to_numpy()[:nb].copy(),
                    [np.concatenate(f) for f in forces], [np.concatenate(a) for a in atts])

