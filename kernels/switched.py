"""Taichi batch integrator of linear-state switched systems (many trajectories in parallel).

Each trajectory ``b`` has modes ``m`` with ``dx/dt = A x + B u``, output ``y = C·x + D·u``,
``u = [1, L, v]``, ``L = offset + ΔL sin ωt``, and a force ``F = y`` (``output="linear"``) or
``F = hill(y, L, v)`` (``output="hill"``). A cycle of length ``T = 2π/ω`` starting at
``t_start + c·T`` is a list of segments; segment ``s`` starts ``seg_start`` after the cycle
start, lasts ``seg_len`` in ``seg_steps`` equal classical RK4 steps in mode ``seg_mode`` and
begins with the affine jump ``x ← J x + j``. Known switching times are therefore step
boundaries (segment-exact stepping). The work ``W = −∫F v dt`` of each cycle is integrated
as an extra RK4 component. Optionally the force and state are sampled at
``t_start + k·sample_dt`` by partial RK4 steps from the step start (a sample at a switching
time is taken after the jump).

The Python side (``hybridloop.switched.batch``) builds the tables; nothing here calls
``ti.init``. (No ``from __future__ import annotations``: Taichi reads the annotations.)
"""

from dataclasses import dataclass

import taichi as ti

N_IN = 3


@dataclass(frozen=True)
class BatchConfig:
    """Static sizes of one compiled batch.

    ``batch`` trajectories, state dimension ``dim``, ``modes`` per trajectory, at most
    ``segments`` per cycle and ``cycles`` per launch (one work value each), ``samples``
    recorded per trajectory (0: none), ``output`` "linear" or "hill". ``hill`` holds the
    constants of the Hill-type force (name, value) pairs when ``output == "hill"``: the
    kernel imports nothing from the package, so the model passes its one table in.
    """

    batch: int
    dim: int
    modes: int = 2
    segments: int = 3
    cycles: int = 1
    samples: int = 0
    output: str = "linear"
    hill: tuple = ()


@ti.data_oriented
class SwitchedBatch:
    """Fields hold the tables and the state; ``run(cycles)`` advances every trajectory."""

    def __init__(self, config: BatchConfig):
        if config.output not in ("linear", "hill"):
            raise ValueError(f"unknown output map {config.output!r}")
        self.cfg = config
        self.hill = dict(config.hill)  # compile-time constants of the Hill force
        nb, n, nm, ns = config.batch, config.dim, config.modes, config.segments
        f64 = ti.f64
        self.A = ti.field(f64, shape=(nb, nm, n, n))
        self.B = ti.field(f64, shape=(nb, nm, n, N_IN))
        self.C = ti.field(f64, shape=(nb, nm, n))
        self.D = ti.field(f64, shape=(nb, nm, N_IN))
        self.J = ti.field(f64, shape=(nb, ns, n, n))
        self.j = ti.field(f64, shape=(nb, ns, n))
        self.seg_start = ti.field(f64, shape=(nb, ns))
        self.seg_len = ti.field(f64, shape=(nb, ns))
        self.seg_steps = ti.field(ti.i32, shape=(nb, ns))
        self.seg_mode = ti.field(ti.i32, shape=(nb, ns))
        self.n_seg = ti.field(ti.i32, shape=nb)
        self.amp = ti.field(f64, shape=nb)
        self.omega = ti.field(f64, shape=nb)
        self.offset = ti.field(f64, shape=nb)
        self.t_start = ti.field(f64, shape=nb)
        self.x = ti.field(f64, shape=(nb, n))
        self.work = ti.field(f64, shape=(nb, max(config.cycles, 1)))
        ns_rec = max(config.samples, 1)
        self.sample_dt = ti.field(f64, shape=nb)
        self.n_samples = ti.field(ti.i32, shape=nb)
        self.rec_force = ti.field(f64, shape=(nb, ns_rec))
        self.rec_x = ti.field(f64, shape=(nb, ns_rec, n))
        self.rec_mode = ti.field(ti.i32, shape=(nb, ns_rec))

    # ------------------------------------------------------------------ pieces
    @ti.func
    def _inputs(self, b, t):
        w = self.omega[b]
        L = self.offset[b] + self.amp[b] * ti.sin(w * t)
        v = self.amp[b] * w * ti.cos(w * t)
        return L, v

    @ti.func
    def _hill(self, a, L, v):
        # Methods E with the corrected B(a, l) and F_P2(l); mirrors models/hill.py.
        nf = self.hill["nf0"] + self.hill["nf1"] * (1.0 / L - 1.0)
        ap = ti.max(a, 0.0)
        rec = 1.0 - ti.exp(-ti.pow(ap / (self.hill["b_scale"] * nf), nf))
        fl = ti.exp(-ti.pow(ti.abs((ti.pow(L, self.hill["fl_exp"]) - 1.0)
                                   / self.hill["fl_width"]), self.hill["fl_power"]))
        fv = 1.0
        if v <= 0.0:
            fv = (self.hill["fv_vmax"] - v) / (
                self.hill["fv_vmax"] + (self.hill["fv_c0"] + self.hill["fv_c1"] * L) * v)
        else:
            slope = self.hill["fv_l0"] + self.hill["fv_l1"] * L + self.hill["fv_l2"] * L * L
            fv = (self.hill["fv_b0"] - slope * v) / (self.hill["fv_b0"] + v)
        z = (L - self.hill["p1_rest"]) / self.hill["p1_width"]
        p1 = self.hill["p1_gain"] * (ti.max(z, 0.0) + ti.log(1.0 + ti.exp(-ti.abs(z))))
        p2 = self.hill["p2_gain"] * (
            ti.exp(self.hill["p2_rate"] * (L - self.hill["p2_rest"])) - 1.0)
        return rec * fl * fv + p1 + rec * p2

    @ti.func
    def _force(self, y, L, v):
        F = y
        if ti.static(self.cfg.output == "hill"):
            F = self._hill(y, L, v)
        return F

    @ti.func
    def _deriv(self, b, Am, Bm, Cm, Dm, x, t):
        """(dx/dt, dW/dt, F) at time t."""
        L, v = self._inputs(b, t)
        u = ti.Vector([1.0, L, v])
        F = self._force(Cm.dot(x) + Dm.dot(u), L, v)
        return Am @ x + Bm @ u, -F * v, F

    @ti.func
    def _step(self, b, Am, Bm, Cm, Dm, x, t, h):
        k1, w1, _f1 = self._deriv(b, Am, Bm, Cm, Dm, x, t)
        k2, w2, _f2 = self._deriv(b, Am, Bm, Cm, Dm, x + 0.5 * h * k1, t + 0.5 * h)
        k3, w3, _f3 = self._deriv(b, Am, Bm, Cm, Dm, x + 0.5 * h * k2, t + 0.5 * h)
        k4, w4, _f4 = self._deriv(b, Am, Bm, Cm, Dm, x + h * k3, t + h)
        return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4), (h / 6.0) * (
            w1 + 2.0 * w2 + 2.0 * w3 + w4)

    # ------------------------------------------------------------------ kernel
    @ti.kernel
    def run(self, cycles: ti.i32, count: ti.i32):
        """Advance trajectories ``0..count-1`` by ``cycles`` cycles; ``work[b, c]`` per cycle."""
        n = ti.static(self.cfg.dim)
        for b in range(count):
            x = ti.Vector([self.x[b, i] for i in ti.static(range(n))])
            period = 2.0 * 3.141592653589793 / self.omega[b]
            rec = 0
            for c in range(cycles):
                t_cycle = self.t_start[b] + c * period
                W = 0.0
                for s in range(self.n_seg[b]):
                    x = self._jump(b, s, x)
                    m = self.seg_mode[b, s]
                    Am = ti.Matrix([[self.A[b, m, i, k] for k in ti.static(range(n))]
                                    for i in ti.static(range(n))])
                    Bm = ti.Matrix([[self.B[b, m, i, k] for k in ti.static(range(N_IN))]
                                    for i in ti.static(range(n))])
                    Cm = ti.Vector([self.C[b, m, i] for i in ti.static(range(n))])
                    Dm = ti.Vector([self.D[b, m, k] for k in ti.static(range(N_IN))])
                    steps = self.seg_steps[b, s]
                    h = self.seg_len[b, s] / steps
                    t0 = t_cycle + self.seg_start[b, s]
                    for k in range(steps):
                        t = t0 + k * h
                        if ti.static(self.cfg.samples > 0):
                            rec = self._record(b, m, Am, Bm, Cm, Dm, x, t, h, rec)
                        x, dW = self._step(b, Am, Bm, Cm, Dm, x, t, h)
                        W += dW
                if c < ti.static(max(self.cfg.cycles, 1)):
                    self.work[b, c] = W
            for i in ti.static(range(n)):
                self.x[b, i] = x[i]

    @ti.func
    def _jump(self, b, s, x):
        n = ti.static(self.cfg.dim)
        Jm = ti.Matrix([[self.J[b, s, i, k] for k in ti.static(range(n))]
                        for i in ti.static(range(n))])
        jv = ti.Vector([self.j[b, s, i] for i in ti.static(range(n))])
        return Jm @ x + jv

    @ti.func
    def _record(self, b, m, Am, Bm, Cm, Dm, x, t, h, rec):
        """Samples with t <= t_k < t + h, by a partial RK4 step from (t, x)."""
        r = rec
        while r < self.n_samples[b]:
            ts = self.t_start[b] + r * self.sample_dt[b]
            if ts >= t + h - 1e-13 * ti.max(1.0, ti.abs(t)):
                break
            xs = x
            if ts > t:
                xs, _w = self._step(b, Am, Bm, Cm, Dm, x, t, ts - t)
            L, v = self._inputs(b, ts)
            u = ti.Vector([1.0, L, v])
            self.rec_force[b, r] = self._force(Cm.dot(xs) + Dm.dot(u), L, v)
            for i in ti.static(range(self.cfg.dim)):
                self.rec_x[b, r, i] = xs[i]
            self.rec_mode[b, r] = m
            r += 1
        return r
