"""Taichi kernel of the mean-field lattice's Lawson (integrating-factor) RK4 step.

The step, its frozen linear part and the projection onto the invariants are those of the
NumPy reference ``hybridloop.models.meanfield.lawson.lawson_step`` (read its docstring for
the why). The remainder N = f − 𝓛x is the right-hand side of ``kernels/meanfield.py`` with
its three hooks set: ``use_f = 0`` (the gap fragmentation of a full step is all in the
factor; a shorter step keeps (1 − λ_g) F in ``Fw``), ``gref`` (the cluster fragmentation
in the factor) and ``gp`` (the strains' detachment in the factor).

Tables (host-computed): ``EG[e]`` = exp(τ F(ε)) per entry (upper triangular, like F), ``FE``
and ``RE`` (fragmentation and event-rate rows per ε level), ``V``, ``Vinv``, ``lam_c`` (the
eigen-decomposition of the cluster fragmentation, both factors upper triangular), ``INV``
(the rows of the linear invariants). Per step of the plan: the ε level, the entry (−1:
no gap factor) and λ_g. The work inside one trajectory is serial, so results do not depend
on the thread count. Nothing here imports hybridloop or calls ``ti.init``.
"""

from dataclasses import dataclass

import taichi as ti

from .meanfield import N_RATES, SPREAD, MeanfieldBatch, MeanfieldConfig

N_INV = 3  # sites; strain mass − attached; clusters − gaps (runs closure)


@dataclass(frozen=True)
class LawsonConfig(MeanfieldConfig):
    """A ``MeanfieldConfig`` plus the capacities of the gap-exponential entries and levels."""

    entries: int = 64
    levels: int = 8


@ti.data_oriented
class LawsonBatch(MeanfieldBatch):
    def __init__(self, cfg: LawsonConfig):
        super().__init__(cfg)
        nb, ng, nc, na, S = cfg.batch, cfg.n_gap, cfg.n_clu, cfg.n_grid, cfg.steps
        nc1 = max(nc, 1)
        f64, i32 = ti.f64, ti.i32
        self.EG = ti.field(f64, shape=(cfg.entries, ng, ng))
        self.FE = ti.field(f64, shape=(cfg.levels, ng, ng))
        self.RE = ti.field(f64, shape=(cfg.levels, N_RATES, ng))
        self.V, self.Vinv = ti.field(f64, shape=(nc1, nc1)), ti.field(f64, shape=(nc1, nc1))
        self.lam_c = ti.field(f64, shape=nc1)
        self.INV = ti.field(f64, shape=(N_INV, cfg.dim))
        self.level = ti.field(i32, shape=(nb, S))
        self.entry = ti.field(i32, shape=(nb, S))
        self.lam = ti.field(f64, shape=(nb, S))
        self.cq = ti.field(f64, shape=(nb, nc1))  # exp(τ λ_j) of the cluster factor
        self.cy = ti.field(f64, shape=(nb, nc1))  # scratch: eigen-coordinates
        self.pe = ti.field(f64, shape=(nb, na))  # exp(−h/2 · g) of the strain factor
        self.u = ti.field(f64, shape=(nb, cfg.dim))  # scratch: input of the factor
        self.ex = ti.field(f64, shape=(nb, cfg.dim))  # E x
        self.x2 = ti.field(f64, shape=(nb, cfg.dim))  # X₂ = E(x + h/2 N₁)
        self.defect = ti.field(f64, shape=nb)
        self.last_level = ti.field(i32, shape=nb)
        self.last_lam = ti.field(f64, shape=nb)

    GROUPS = {"lattice": (*MeanfieldBatch.GROUPS["lattice"], "V", "Vinv", "lam_c", "INV"),
              "start": (*MeanfieldBatch.GROUPS["start"], "EG", "FE", "RE", "last_level",
                        "defect"),
              "block": (*MeanfieldBatch.GROUPS["block"], "level", "entry", "lam"),
              "records": (*MeanfieldBatch.GROUPS["records"], "defect")}

    # ------------------------------------------------------------------ the factor
    @ti.func
    def load_level(self, b, e, lam):
        """Rw = R(ε_e); Fw = (1 − λ_g) F(ε_e), used only when λ_g != 1."""
        ng = self.sizes[0]
        for g in range(ng):
            for j in range(N_RATES):
                self.Rw[b, j, g] = self.RE[e, j, g]
            for g2 in range(ng):
                self.Fw[b, g, g2] = (1.0 - lam) * self.FE[e, g, g2]
        self.use_f[b] = 1 if lam != 1.0 else 0
        self.last_level[b] = e
        self.last_lam[b] = lam

    @ti.func
    def freeze(self, b, t, h):
        """The frozen linear part at the step start: ḡ (clusters), g(a + L(t + h/2))."""
        ng, nc, na = self.sizes[0], self.sizes[1], self.sizes[2]
        off = ng + nc
        E = self.par[1]
        half = 0.5 * h
        shift0 = ti.exp(-E * self.length(b, t))  # g(a + L) = g(a) e^{−EL}
        shift_m = ti.exp(-E * self.length(b, t + half))
        release = 0.0
        for i in range(ng + nc + na):
            self.z[b, i] = self.x[b, i]
        for i in range(na):
            release += self.g0[i] * shift0 * self.x[b, off + i]
            g = self.g0[i] * shift_m
            self.gp[b, i] = g
            self.pe[b, i] = ti.exp(-half * g)
        rho = self.attached(b)
        g_ref = release / (rho if rho > 0.0 else 1.0)
        self.gref[b] = g_ref if ti.static(self.cfg.n_clu > 0) else 0.0
        for j in range(nc):
            self.cq[b, j] = ti.exp(half * g_ref * self.lam_c[j])

    @ti.func
    def expo(self, b, e, src: ti.template(), dst: ti.template()):
        """dst = exp(h𝓛/2) src (gap entry e, −1: identity on the gaps)."""
        ng, nc, na = self.sizes[0], self.sizes[1], self.sizes[2]
        for g in range(ng):
            if e >= 0:
                acc = 0.0
                for g2 in range(g, ng):
                    acc += self.EG[e, g, g2] * src[b, g2]
                dst[b, g] = acc
            else:
                dst[b, g] = src[b, g]
        for j in range(nc):
            acc = 0.0
            for m in range(j, nc):
                acc += self.Vinv[j, m] * src[b, ng + m]
            self.cy[b, j] = acc * self.cq[b, j]
        for m in range(nc):
            acc = 0.0
            for j in range(m, nc):
                acc += self.V[m, j] * self.cy[b, j]
            dst[b, ng + m] = acc
        for i in range(na):
            dst[b, ng + nc + i] = self.pe[b, i] * src[b, ng + nc + i]

    @ti.func
    def remainder(self, b, t, s: ti.i32):
        """k[b, s] = N(z[b]) at time t; kw[b, s] = −F v."""
        force = self.rhs(b, self.length(b, t), s)
        self.kw[b, s] = -force * self.velocity(b, t)

    @ti.func
    def prepare(self, b, ph, half, h):
        """u = the input of the factor in phase ph of the step (see ``lawson``)."""
        for i in range(self.sizes[0] + self.sizes[1] + self.sizes[2]):
            if ph == 1:
                self.u[b, i] = self.x[b, i] + half * self.k[b, 0, i]
            elif ph == 2:
                self.u[b, i] = self.x[b, i]
            elif ph == 3:
                self.u[b, i] = self.ex[b, i] + h * self.k[b, 2, i]
            else:  # E N₁ = (X₂ − Ex)·2/h spares the factor one application
                self.u[b, i] = (self.ex[b, i] + (self.x2[b, i] - self.ex[b, i]) / 3.0
                                + h / 3.0 * (self.k[b, 1, i] + self.k[b, 2, i]))

    @ti.func
    def lawson(self, b, t, h, e):
        """One step in five phases, so that the factor and N each have one call site (a
        quarter of the code to compile): N₁ at x; N₂ at X₂ = E(x + h/2 N₁); Ex, then N₃ at
        Ex + h/2 N₂; N₄ at E(Ex + h N₃); x₁ = E(Ex + (X₂ − Ex)/3 + h/3 (N₂ + N₃)) + h/6 N₄
        (= E(E(x + h/6 N₁) + h/3 (N₂ + N₃)) + h/6 N₄)."""
        dim = self.sizes[0] + self.sizes[1] + self.sizes[2]
        half = 0.5 * h
        for ph in range(5):  # z = x on entry (set by freeze)
            if ph != 0:
                self.prepare(b, ph, half, h)
                self.expo(b, e, self.u, self.z)
            if ph == 1:
                for i in range(dim):
                    self.x2[b, i] = self.z[b, i]
            if ph == 2:
                for i in range(dim):
                    self.ex[b, i] = self.z[b, i]
                    self.z[b, i] = self.z[b, i] + half * self.k[b, 1, i]
            if ph <= 3:
                self.remainder(b, t if ph == 0 else (t + h if ph == 3 else t + half), ph)
        self.work[b] = self.work[b] + h / 6.0 * (
            self.kw[b, 0] + 2.0 * self.kw[b, 1] + 2.0 * self.kw[b, 2] + self.kw[b, 3])
        self.project(b, h / 6.0)

    @ti.func
    def project(self, b, h6):
        """z += h/6 N₄ (the step's last term), then x = z + D Wᵀ λ with D = |z| and
        (W D Wᵀ) λ = W x − W z; the defect is kept."""
        dim = self.sizes[0] + self.sizes[1] + self.sizes[2]
        n = ti.static(N_INV if self.cfg.n_clu else N_INV - 1)  # invariants of the closure
        A = ti.Matrix.zero(ti.f64, N_INV, N_INV)
        r = ti.Vector.zero(ti.f64, N_INV)
        for i in range(dim):  # one pass for every sum: a loop per sum is as much code again
            self.z[b, i] = self.z[b, i] + h6 * self.k[b, 3, i]
            zi, dx = ti.abs(self.z[b, i]), self.x[b, i] - self.z[b, i]
            for p in ti.static(range(n)):
                wp = self.INV[p, i]
                r[p] += wp * dx
                for q in ti.static(range(n)):
                    A[p, q] += wp * zi * self.INV[q, i]
        for p in ti.static(range(n, N_INV)):
            A[p, p] = 1.0
        lam = A.inverse() @ r
        worst = 0.0
        for p in ti.static(range(N_INV)):
            worst = ti.max(worst, ti.abs(r[p]))
        self.defect[b] = ti.max(self.defect[b], worst)
        for i in range(dim):
            corr = 0.0
            for p in ti.static(range(N_INV)):
                corr += self.INV[p, i] * lam[p]
            self.x[b, i] = self.z[b, i] + ti.abs(self.z[b, i]) * corr

    # ------------------------------------------------------------------ launch
    @ti.kernel
    def run_lawson(self, steps: ti.i32, nb: ti.i32, keep: ti.i32):
        for q in range(nb * SPREAD):  # one trajectory per SPREAD iterations (meanfield.py)
            if q % SPREAD == 0:
                self.advance_lawson(q // SPREAD, steps, keep)

    @ti.func
    def advance_lawson(self, b, steps, keep):
        for s in range(steps):
            h, t = self.h[b, s], self.t[b, s]
            if h > 0.0:
                e, lam = self.level[b, s], self.lam[b, s]
                if e != self.last_level[b] or lam != self.last_lam[b]:
                    self.load_level(b, e, lam)
                self.freeze(b, t, h)
                self.lawson(b, t, h, self.entry[b, s])
            self.record(b, s, t + h, keep)
