"""The Taichi driver of the mean-field batch: tables into kernel fields, plans in blocks, records
out.

``integrate_taichi`` is ``batch.integrate`` on ``kernels/meanfield.py`` (RK4) or
``kernels/meanfield_lawson.py`` (Lawson): the lattice's tables (with the cluster eigenbasis and
the invariant rows) are loaded once per compiled kernel (capacities are rounded, so one
compilation serves many lattices), the Lawson tables of the batch (ε levels, gap
exponentials) on every call, and the plans go in blocks of ``BLOCK`` steps per launch. Each
group of fields moves as one flat buffer through the kernel's ``put`` and ``get``.
"""

from __future__ import annotations

import numpy as np

from ...core.errors import HybridloopError
from ...core.protocol import IsometricLength, Length, SineLength
from ...core.runtime import KernelCache, padded
from .lawson import LawsonTables
from .plans import BatchOut, Plan
from .rhs import Lattice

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
           "anchor": lat.anchors, "g0": lat.detachment(0.0)[:, 0],
           "par": np.array([lat.params.D, lat.params.E, lat.params.K])}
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


def _sine(length: Length) -> tuple[float, float, float]:
    if isinstance(length, SineLength):
        return length.amplitude, length.omega, length.offset
    if isinstance(length, IsometricLength):
        return 0.0, 0.0, length.offset
    raise HybridloopError(f"the Taichi mean-field kernel takes a sine or isometric length, got "
                          f"{type(length).__name__} (use engine = \"numpy\")")


def _kernel(lat: Lattice, batch: int, arch, threads, lawson: LawsonTables | None):
    from ...core.runtime import init_taichi

    init_taichi(arch=arch, threads=threads, default_fp="f64")
    from ...kernels.meanfield import MeanfieldConfig

    # few capacities, so few compilations: 256 trajectories (a monodromy), then by 1024
    sizes = (256 if batch <= 256 else _round(batch, 1024), _round(lat.n_gap, 16),
             _round(lat.n_clu, 16) if lat.n_clu else 0,  # 0: the gaps closure's kernel
             _round(lat.anchors.size, 32), lat.params.C, BLOCK)
    if lawson is None:
        cfg = MeanfieldConfig(*sizes)
        from ...kernels.meanfield import MeanfieldBatch as build
    else:
        from ...kernels.meanfield_lawson import LawsonBatch as build
        from ...kernels.meanfield_lawson import LawsonConfig

        entries = 64
        while entries < len(lawson.gap_exps()):
            entries *= 4
        cfg = LawsonConfig(*sizes, entries=entries)
    kern = _KERNELS.get(cfg, build)  # sizes are run-time values
    if getattr(kern, "loaded_lattice", None) is not lat:  # load this lattice's tables
        arrays = {**tables(lat), "sizes": np.array([lat.n_gap, lat.n_clu, lat.anchors.size],
                                                   dtype=np.int32)}
        if lawson is not None:  # the cluster eigenbasis and the invariants: the lattice's too
            arrays.update(V=np.asarray(lawson.V, dtype=float),
                          Vinv=np.asarray(lawson.Vinv, dtype=float),
                          lam_c=np.asarray(lawson.lam_c, dtype=float),
                          INV=np.asarray(lat.invariant_rows, dtype=float))
        _put(kern, "lattice", arrays)
        kern.loaded_lattice = lat
    return kern


def _put(kern, group: str, arrays: dict[str, np.ndarray]) -> None:
    """The fields of ``group`` (``kernels/meanfield.py``'s ``GROUPS``) set to ``arrays``, each
    in the leading corner of its field (a field without an array is zeroed), in one launch."""
    nf, ni = kern.buffer_sizes(group)
    f, n = np.zeros(max(nf, 1)), np.zeros(max(ni, 1), dtype=np.int32)
    for name, off, is_int in kern.layout(group):
        field = getattr(kern, name)
        if name in arrays:
            flat = padded(arrays[name], field.shape).ravel()
            (n if is_int else f)[off:off + flat.size] = flat
    kern.put(group, f, n)


def _get(kern, group: str) -> dict[str, np.ndarray]:
    """The fields of ``group``, read in one launch."""
    nf, ni = kern.buffer_sizes(group)
    f, n = np.zeros(max(nf, 1)), np.zeros(max(ni, 1), dtype=np.int32)
    kern.get(group, f, n)
    out = {}
    for name, off, is_int in kern.layout(group):
        shape = getattr(kern, name).shape
        size = int(np.prod(shape))
        out[name] = (n if is_int else f)[off:off + size].reshape(shape)
    return out


def _round(k: int, step: int) -> int:
    return max(step, -(-int(k) // step) * step)


def integrate_taichi(lat: Lattice, X: np.ndarray, plans: list[Plan], lengths: list[Length],
                     method: str, arch: str | None, threads: int | None,
                     keep_states: bool) -> BatchOut:
    """``batch.integrate`` on the Taichi kernels (see the module docstring)."""
    nb = X.shape[1]
    tab = LawsonTables(lat, plans) if method == "lawson" else None
    kern = _kernel(lat, nb, arch, threads, tab)
    cap = kern.cfg.batch
    sine = np.array([_sine(L) for L in lengths])
    start = {name: np.asarray(col, dtype=float)
             for name, col in zip(("amp", "omega", "offset"), sine.T, strict=True)}
    start.update(x=X.T, last_eps=np.full(cap, -1.0))  # recombine the tables at the first step
    if tab is not None:  # this batch's ε levels and gap exponentials
        start.update(EG=tab.gap_exps(), FE=tab.F, RE=tab.R,
                     last_level=np.full(cap, -1, dtype=np.int32))
    _put(kern, "start", start)  # work (and the Lawson defect) start at zero
    total = max(p.steps for p in plans)
    forces, atts, states = [[] for _ in range(nb)], [[] for _ in range(nb)], []
    rec = _get(kern, "records") if total == 0 else {}
    for start_step in range(0, total, BLOCK):
        steps = min(BLOCK, total - start_step)
        _load_block(kern, plans, tab, start_step, cap)
        if tab is None:
            kern.run(steps, nb, int(keep_states))
        else:
            kern.run_lawson(steps, nb, int(keep_states))
        rec = _get(kern, "records")
        rf, ra = rec["rec_force"], rec["rec_att"]
        for b, p in enumerate(plans):
            sl = slice(start_step, min(start_step + steps, p.steps))
            keep = p.sample[sl]
            forces[b].append(rf[b, :sl.stop - sl.start][keep])
            atts[b].append(ra[b, :sl.stop - sl.start][keep])
            if keep_states and b == 0:
                states.append(rec["rec_x"][:sl.stop - sl.start][keep, :lat.dim])
    defect = float(rec["defect"][:nb].max()) if tab is not None else 0.0
    return BatchOut(rec["x"][:nb, :lat.dim].T.copy(), rec["work"][:nb].copy(),
                    [np.concatenate(f) for f in forces], [np.concatenate(a) for a in atts],
                    np.concatenate(states) if keep_states else None, defect)


def _load_block(kern, plans, tab: LawsonTables | None, start: int, cap: int) -> None:
    """Steps start..start + BLOCK of every plan into the kernel's plan fields (h = 0: idle)."""
    t, h, eps = (np.zeros((cap, BLOCK)) for _ in range(3))
    level, entry = (np.zeros((cap, BLOCK), dtype=np.int32) for _ in range(2))
    lam = np.zeros((cap, BLOCK))
    for b, p in enumerate(plans):
        sl = slice(start, min(start + BLOCK, p.steps))
        k = sl.stop - sl.start
        if k > 0:
            t[b, :k], h[b, :k], eps[b, :k] = p.t[sl], p.h[sl], p.eps[sl]
            if tab is not None:
                c = tab.choices[b]
                level[b, :k], entry[b, :k], lam[b, :k] = c.level[sl], c.entry[sl], c.lam[sl]
    arrays = {"t": t, "h": h, "eps": eps}
    if tab is not None:
        arrays.update(level=level, entry=entry, lam=lam)
    _put(kern, "block", arrays)
