"""Taichi kernel of the mean-field crossbridge lattice: RK4 for a batch of trajectories.

The right-hand side is ``hybridloop.models.meanfield.rhs.Lattice.rhs`` (its NumPy reference) written
out with dense tables: per power k of β = ε^{k/C} the fragmentation matrix
``F[k] = P_k − diag(loss_k)`` of the gaps and the event-rate rows ``R[k]`` (attachment
flux, gaps of one site filled, clusters grown, clusters started); the merge tables of run
pairs (a, b) → a + b + 1 spread on two pivots ``(lo, hi, w_lo, w_hi)``; the "+1" shift
tables; the detachment tables of clusters; the anchor grid. A capacity ``n_clu == 0``
compiles the "gaps" closure (consecutive gaps independent), otherwise the "runs" closure:
each kernel holds the code of one closure only.

Trajectory b has the length ``L = offset_b + amp_b sin(omega_b t)`` and a plan of steps:
step s runs from ``t[b, s]`` for ``h[b, s]`` at coupling ``eps[b, s]`` (the host puts step
boundaries on every switch, so ε is constant inside a step). Classical RK4; the net work
``W = −∫ F dL`` is an extra RK4 component; tension and attached fraction are recorded after
every step. The trajectories are independent (the outer loop runs in parallel), the work
inside one is serial, so results do not depend on the thread count.

Nothing here imports hybridloop or calls ``ti.init``. (No ``from __future__ import
annotations``: Taichi reads the annotations.)
"""

from dataclasses import dataclass

import taichi as ti

N_RATES = 4  # attachment flux, fill, grow, new cluster
# Taichi's CPU backend hands a range-for to its threads in chunks of several hundred
# iterations (measured with Taichi 1.7.4: no speed-up on 2 threads below ~1024 iterations,
# whatever ti.loop_config says), so a batch of a few heavy trajectories ran on one thread.
# Spreading trajectory b over iterations b·SPREAD … (b + 1)·SPREAD − 1, all but the first
# empty, gives every chunk at most one trajectory (measured on 2 threads: 1.96× for a trivial
# kernel from 2 trajectories up, 1.6× for 64 mean-field trajectories).
SPREAD = 512


def _size(shape) -> int:
    size = 1
    for k in shape:
        size *= k
    return size


@ti.func
def _unflat(q, shape: ti.template()):
    """The index of row-major position q in a field of ``shape``."""
    idx = ti.Vector(ti.static([0] * len(shape)), dt=ti.i32)
    rest = q
    for d in ti.static(range(len(shape) - 1, -1, -1)):
        idx[d] = rest % shape[d]
        rest = rest // shape[d]
    return idx


@dataclass(frozen=True)
class MeanfieldConfig:
    """Capacities (fields are allocated this large; the sizes in use are set at run time,
    so one compiled kernel serves every lattice that fits): batch, gap and cluster pivots,
    anchor grid, C, steps per launch."""

    batch: int
    n_gap: int
    n_clu: int
    n_grid: int
    C: int
    steps: int

    @property
    def dim(self) -> int:
        return self.n_gap + self.n_clu + self.n_grid


@ti.data_oriented
class MeanfieldBatch:
    """Fields hold the tables, the states and a block of the plan; ``run(steps)`` advances."""

    def __init__(self, cfg: MeanfieldConfig):
        self.cfg = cfg
        nb, ng, nc, na, C, S = cfg.batch, cfg.n_gap, cfg.n_clu, cfg.n_grid, cfg.C, cfg.steps
        nc1 = max(nc, 1)
        f64, i32 = ti.f64, ti.i32
        self.F = ti.field(f64, shape=(C + 1, ng, ng))
        self.R = ti.field(f64, shape=(C + 1, N_RATES, ng))
        self.gm_lo, self.gm_hi = ti.field(i32, shape=ng * ng), ti.field(i32, shape=ng * ng)
        self.gm_wl, self.gm_wh = ti.field(f64, shape=ng * ng), ti.field(f64, shape=ng * ng)
        self.cm_lo, self.cm_hi = ti.field(i32, shape=nc1 * nc1), ti.field(i32, shape=nc1 * nc1)
        self.cm_wl, self.cm_wh = ti.field(f64, shape=nc1 * nc1), ti.field(f64, shape=nc1 * nc1)
        self.gu_lo, self.gu_hi = ti.field(i32, shape=ng), ti.field(i32, shape=ng)
        self.gu_wl, self.gu_wh = ti.field(f64, shape=ng), ti.field(f64, shape=ng)
        self.cu_lo, self.cu_hi = ti.field(i32, shape=nc1), ti.field(i32, shape=nc1)
        self.cu_wl, self.cu_wh = ti.field(f64, shape=nc1), ti.field(f64, shape=nc1)
        self.DP = ti.field(f64, shape=(nc1, nc1))
        self.d_loss, self.d_single = ti.field(f64, shape=nc1), ti.field(f64, shape=nc1)
        self.d_edge, self.d_inner = ti.field(f64, shape=nc1), ti.field(f64, shape=nc1)
        self.att_w = ti.field(f64, shape=nc1)  # cluster lengths (attached motors per cluster)
        self.anchor = ti.field(f64, shape=na)
        self.g0 = ti.field(f64, shape=na)  # detachment rate at L = 0: exp(−E(a + 1))/K
        self.sizes = ti.field(i32, shape=3)  # gap pivots, cluster pivots (0: gaps closure), grid
        self.par = ti.field(f64, shape=3)  # D, E, K
        self.amp, self.omega, self.offset = (ti.field(f64, shape=nb) for _ in range(3))
        self.t = ti.field(f64, shape=(nb, S))
        self.h = ti.field(f64, shape=(nb, S))
        self.eps = ti.field(f64, shape=(nb, S))
        self.x = ti.field(f64, shape=(nb, cfg.dim))
        self.work = ti.field(f64, shape=nb)
        self.rec_force = ti.field(f64, shape=(nb, S))
        self.rec_att = ti.field(f64, shape=(nb, S))
        # scratch: stage state, stage derivatives, weights ε^{k/C}, per-stage scalars
        self.z = ti.field(f64, shape=(nb, cfg.dim))
        self.k = ti.field(f64, shape=(nb, 4, cfg.dim))
        self.kw = ti.field(f64, shape=(nb, 4))
        self.w = ti.field(f64, shape=(nb, C + 1))
        self.rate = ti.field(f64, shape=(nb, N_RATES))
        self.Fw = ti.field(f64, shape=(nb, ng, ng))  # Σ_k w_k F[k] at the current ε
        self.Rw = ti.field(f64, shape=(nb, N_RATES, ng))
        self.last_eps = ti.field(f64, shape=nb)
        # the frozen linear part of an integrating-factor step (kernels/meanfield_lawson.py):
        # zero for RK4, where they leave the right-hand side unchanged bit for bit
        self.gp = ti.field(f64, shape=(nb, na))  # strains' frozen detachment rate
        self.gg = ti.field(f64, shape=(nb, na))  # scratch: g(a + L) of the current stage
        self.wg = ti.field(f64, shape=(nb, na))  # scratch: attachment weights at L
        self.gref = ti.field(f64, shape=nb)  # clusters' frozen ḡ
        self.use_f = ti.field(i32, shape=nb)  # 0: the gap fragmentation is all in the factor
        self.rec_x = ti.field(f64, shape=(S, cfg.dim))  # column 0's state after each step

    # ------------------------------------------------------------------ pieces
    @ti.func
    def length(self, b, t):
        return self.offset[b] + self.amp[b] * ti.sin(self.omega[b] * t)

    @ti.func
    def velocity(self, b, t):
        return self.amp[b] * self.omega[b] * ti.cos(self.omega[b] * t)

    @ti.func
    def tension(self, b, L):
        off = self.sizes[0] + self.sizes[1]
        total = 0.0
        for i in range(self.sizes[2]):
            total += (self.anchor[i] + L + 1.0) * self.z[b, off + i]
        return total

    @ti.func
    def attached(self, b):
        ng, nc = self.sizes[0], self.sizes[1]
        rho = 0.0
        if ti.static(self.cfg.n_clu == 0):
            for g in range(ng):
                rho += self.z[b, g]
        else:
            for m in range(nc):
                rho += self.att_w[m] * self.z[b, ng + m]
        return rho

    @ti.func
    def merge(self, b, base, n, lo: ti.template(),
              hi: ti.template(), wl: ti.template(), wh: ti.template(), scale, s: ti.i32):
        """k[b, s, base + ·] += scale · Σ_pairs n_a n_b spread on (lo, hi).

        (a, b) and (b, a) merge into the same run, so each unordered pair is visited once
        with weight 2 (the tables are symmetric), and an empty run is skipped: the inner
        loop is the kernel's hottest."""
        for a in range(n):
            za = self.z[b, base + a] * scale
            if za != 0.0:
                for c in range(a, n):
                    q = a * n + c
                    prod = za * self.z[b, base + c] * (1.0 if c == a else 2.0)
                    ilo = base + lo[q]
                    self.k[b, s, ilo] = self.k[b, s, ilo] + wl[q] * prod
                    ihi = base + hi[q]
                    self.k[b, s, ihi] = self.k[b, s, ihi] + wh[q] * prod

    @ti.func
    def shift(self, b, base, n, lo: ti.template(),
              hi: ti.template(), wl: ti.template(), wh: ti.template(), scale, s: ti.i32):
        """k[b, s, base + ·] += scale · (U n − n)."""
        for g in range(n):
            v = self.z[b, base + g] * scale
            ilo = base + lo[g]
            self.k[b, s, ilo] = self.k[b, s, ilo] + wl[g] * v
            ihi = base + hi[g]
            self.k[b, s, ihi] = self.k[b, s, ihi] + wh[g] * v
            self.k[b, s, base + g] = self.k[b, s, base + g] - (v)

    @ti.func
    def rhs(self, b, L, s: ti.i32):
        """k[b, s, :] = f(z[b, :]) at length L with weights w[b, :]; returns the tension."""
        ng, nc, na = self.sizes[0], self.sizes[1], self.sizes[2]
        off = ng + nc
        D, E = self.par[0], self.par[1]
        release, wsum = 0.0, 0.0
        shift = ti.exp(-E * L)  # g(a + L) = g(a) e^{−EL}: one exponential, not one per anchor
        for i in range(na):
            x = self.anchor[i] + L
            g = self.g0[i] * shift
            w = ti.exp(-0.5 * D * x * x)
            self.gg[b, i] = g
            self.wg[b, i] = w
            release += g * self.z[b, off + i]
            wsum += w
        rho = self.attached(b)
        g_mean = release / (rho if rho > 0.0 else 1.0)
        r = ti.Vector.zero(ti.f64, N_RATES)
        for g in range(ng):  # the four rates in one pass: a loop per rate is four times the code
            zg = self.z[b, g]
            for j in ti.static(range(N_RATES)):
                r[j] += self.Rw[b, j, g] * zg
        for j in ti.static(range(N_RATES)):
            self.rate[b, j] = r[j]
        for g in range(ng):
            acc = 0.0
            if self.use_f[b] != 0:
                for g2 in range(g, ng):  # F is upper triangular: runs split into shorter
                    acc += self.Fw[b, g, g2] * self.z[b, g2]
            self.k[b, s, g] = acc
        for m in range(nc):
            self.k[b, s, ng + m] = 0.0
        if ti.static(self.cfg.n_clu == 0):
            self.merge(b, 0, ng, self.gm_lo, self.gm_hi, self.gm_wl, self.gm_wh,
                       g_mean / (rho if rho > 0.0 else 1.0), s)
            for g in range(ng):
                self.k[b, s, g] = self.k[b, s, g] - (2.0 * g_mean * self.z[b, g])
        else:
            self.runs_part(b, g_mean, s)
        flux = self.rate[b, 0]
        for i in range(na):
            self.k[b, s, off + i] = (flux * self.wg[b, i] / wsum
                                     - (self.gg[b, i] - self.gp[b, i]) * self.z[b, off + i])
        return self.tension(b, L)

    @ti.func
    def runs_part(self, b, g_mean, s: ti.i32):
        """The cluster and gap terms of the runs closure (see the NumPy reference)."""
        ng, nc = self.sizes[0], self.sizes[1]
        q_gap, q_clu = 0.0, 0.0
        for g in range(ng):
            q_gap += self.z[b, g]
        for m in range(nc):
            q_clu += self.z[b, ng + m]
        inv_q = 1.0 / (q_gap if q_gap > 0.0 else 1.0)
        inv_qc = 1.0 / (q_clu if q_clu > 0.0 else 1.0)
        r_fill, r_grow, r_new = self.rate[b, 1], self.rate[b, 2], self.rate[b, 3]
        g_lin = g_mean - self.gref[b]  # the cluster fragmentation left outside the factor
        self.merge(b, ng, nc, self.cm_lo, self.cm_hi, self.cm_wl, self.cm_wh,
                   r_fill * inv_qc * inv_qc, s)
        self.shift(b, ng, nc, self.cu_lo, self.cu_hi, self.cu_wl, self.cu_wh,
                   r_grow * inv_qc, s)
        r_single, r_edge, r_inner = 0.0, 0.0, 0.0
        for m in range(nc):
            c = self.z[b, ng + m]
            self.k[b, s, ng + m] = (self.k[b, s, ng + m] - 2.0 * r_fill * c * inv_qc
                                    - g_lin * self.d_loss[m] * c)
            acc = 0.0
            for m2 in range(m, nc):  # upper triangular: clusters split into shorter
                acc += self.DP[m, m2] * self.z[b, ng + m2]
            self.k[b, s, ng + m] = self.k[b, s, ng + m] + (g_lin * acc)
            r_single += g_mean * self.d_single[m] * c
            r_edge += g_mean * self.d_edge[m] * c
            r_inner += g_mean * self.d_inner[m] * c
        self.k[b, s, ng] = self.k[b, s, ng] + (r_new)
        self.merge(b, 0, ng, self.gm_lo, self.gm_hi, self.gm_wl, self.gm_wh,
                   r_single * inv_q * inv_q, s)
        self.shift(b, 0, ng, self.gu_lo, self.gu_hi, self.gu_wl, self.gu_wh,
                   r_edge * inv_q, s)
        for g in range(ng):
            self.k[b, s, g] = self.k[b, s, g] - (2.0 * r_single * self.z[b, g] * inv_q)
        self.k[b, s, 0] = self.k[b, s, 0] + (r_inner)

    @ti.func
    def stage(self, b, t, src: ti.i32, factor, s: ti.i32):
        """z = x + factor·k[src] (factor 0: z = x), then k[s] = f(z, t); kw[s] = −F v."""
        for i in range(self.sizes[0] + self.sizes[1] + self.sizes[2]):
            self.z[b, i] = self.x[b, i]
            if factor != 0.0:
                self.z[b, i] = self.z[b, i] + (factor * self.k[b, src, i])
        force = self.rhs(b, self.length(b, t), s)
        self.kw[b, s] = -force * self.velocity(b, t)

    @ti.func
    def combine(self, b, eps):
        """Fw = Σ_k ε^{k/C} F[k], Rw likewise (once per change of ε)."""
        C = ti.static(self.cfg.C)
        ng = self.sizes[0]
        for kk in range(C + 1):
            self.w[b, kk] = 1.0 if kk == 0 else (ti.pow(eps, kk / C) if eps > 0.0 else 0.0)
        for g in range(ng):
            for g2 in range(ng):
                acc = 0.0
                for kk in range(C + 1):
                    acc += self.w[b, kk] * self.F[kk, g, g2]
                self.Fw[b, g, g2] = acc
            for j in range(N_RATES):
                acc = 0.0
                for kk in range(C + 1):
                    acc += self.w[b, kk] * self.R[kk, j, g]
                self.Rw[b, j, g] = acc
        self.last_eps[b] = eps
        self.use_f[b] = 1

    # ------------------------------------------------------------------ transfers
    # Field.from_numpy and to_numpy compile one small kernel per field (about 50 here, each
    # ~60 ms to load from the offline cache), so each group of fields that moves at one time
    # moves as one flat host buffer through one kernel: ``put`` fills a group, ``get`` reads it
    # (few groups: each kernel also costs ~40 kB of code to load, however few fields it moves).
    GROUPS = {
        "lattice": ("F", "R", "gm_lo", "gm_hi", "gm_wl", "gm_wh", "cm_lo", "cm_hi", "cm_wl",
                    "cm_wh", "gu_lo", "gu_hi", "gu_wl", "gu_wh", "cu_lo", "cu_hi", "cu_wl",
                    "cu_wh", "DP", "d_loss", "d_single", "d_edge", "d_inner", "att_w",
                    "anchor", "g0", "sizes", "par"),  # once per lattice
        "start": ("amp", "omega", "offset", "x", "work", "last_eps"),  # once per batch
        "block": ("t", "h", "eps"),  # once per launch
        "records": ("rec_force", "rec_att", "rec_x", "x", "work"),  # read after each launch
    }

    def layout(self, group: str) -> list[tuple[str, int, bool]]:
        """(name, offset, is_int) of each field of ``group`` in its flat buffers (f64, i32)."""
        out, off = [], {False: 0, True: 0}
        for name in self.GROUPS[group]:
            field = getattr(self, name)
            is_int = field.dtype == ti.i32
            out.append((name, off[is_int], is_int))
            off[is_int] += _size(field.shape)
        return out

    def buffer_sizes(self, group: str) -> tuple[int, int]:
        sizes = [0, 0]
        for name in self.GROUPS[group]:
            field = getattr(self, name)
            sizes[field.dtype == ti.i32] += _size(field.shape)
        return sizes[0], sizes[1]

    @ti.kernel
    def put(self, group: ti.template(), f: ti.types.ndarray(dtype=ti.f64, ndim=1),
            n: ti.types.ndarray(dtype=ti.i32, ndim=1)):
        # one loop over each buffer, each entry finding its field: a loop per field would be
        # vectorised and unrolled, many times the code to load for a copy
        for q in range(f.shape[0]):
            for name, off, is_int in ti.static(self.layout(group)):
                if ti.static(not is_int):
                    field = ti.static(getattr(self, name))
                    if off <= q < off + ti.static(_size(field.shape)):
                        field[_unflat(q - off, field.shape)] = f[q]
        for q in range(n.shape[0]):
            for name, off, is_int in ti.static(self.layout(group)):
                if ti.static(is_int):
                    field = ti.static(getattr(self, name))
                    if off <= q < off + ti.static(_size(field.shape)):
                        field[_unflat(q - off, field.shape)] = n[q]

    @ti.kernel
    def get(self, group: ti.template(), f: ti.types.ndarray(dtype=ti.f64, ndim=1),
            n: ti.types.ndarray(dtype=ti.i32, ndim=1)):
        for q in range(f.shape[0]):
            for name, off, is_int in ti.static(self.layout(group)):
                if ti.static(not is_int):
                    field = ti.static(getattr(self, name))
                    if off <= q < off + ti.static(_size(field.shape)):
                        f[q] = field[_unflat(q - off, field.shape)]
        for q in range(n.shape[0]):
            for name, off, is_int in ti.static(self.layout(group)):
                if ti.static(is_int):
                    field = ti.static(getattr(self, name))
                    if off <= q < off + ti.static(_size(field.shape)):
                        n[q] = field[_unflat(q - off, field.shape)]

    # ------------------------------------------------------------------ launch
    @ti.func
    def record(self, b, s, t_end, keep: ti.i32):
        """Tension and attached fraction after step s (and column 0's state if ``keep``)."""
        dim = self.sizes[0] + self.sizes[1] + self.sizes[2]
        for i in range(dim):
            self.z[b, i] = self.x[b, i]
        if keep != 0 and b == 0:
            for i in range(dim):
                self.rec_x[s, i] = self.x[b, i]
        self.rec_force[b, s] = self.tension(b, self.length(b, t_end))
        self.rec_att[b, s] = self.attached(b)

    @ti.kernel
    def run(self, steps: ti.i32, nb: ti.i32, keep: ti.i32):
        for q in range(nb * SPREAD):  # one trajectory per SPREAD iterations: see SPREAD
            if q % SPREAD == 0:
                self.advance(q // SPREAD, steps, keep)

    @ti.func
    def advance(self, b, steps, keep):
        dim = self.sizes[0] + self.sizes[1] + self.sizes[2]
        for s in range(steps):
            h, t, eps = self.h[b, s], self.t[b, s], self.eps[b, s]
            if h > 0.0:
                if eps != self.last_eps[b]:
                    self.combine(b, eps)
                for st in range(4):  # one call site: a quarter of the code to compile
                    c = 0.0 if st == 0 else (1.0 if st == 3 else 0.5)
                    self.stage(b, t + c * h, ti.max(st - 1, 0), c * h, st)
                for i in range(dim):
                    self.x[b, i] = self.x[b, i] + h / 6.0 * (
                        self.k[b, 0, i] + 2.0 * self.k[b, 1, i] + 2.0 * self.k[b, 2, i]
                        + self.k[b, 3, i])
                self.work[b] = self.work[b] + h / 6.0 * (
                    self.kw[b, 0] + 2.0 * self.kw[b, 1] + 2.0 * self.kw[b, 2] + self.kw[b, 3])
            self.record(b, s, t + h, keep)
