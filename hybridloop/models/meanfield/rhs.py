"""Mean-field (N → ∞) crossbridge lattice: the reference right-hand side (NumPy/SciPy).

The state is a column vector (or a batch of columns) of
- the run-length distribution of the lattice, per site (see ``docs/meanfield.md``):
  closure "gaps": ``n_g``, the number of gaps of g detached sites between consecutive
  attached motors (g >= 0), consecutive gaps independent;
  closure "runs": ``c_m`` (clusters of m >= 1 attached motors) and ``h_g`` (gaps of
  g >= 1 detached sites), consecutive runs independent (an alternating renewal sequence);
- ``p_i``, the attached motors per site with anchor ``a_i = x − L`` on a uniform grid: an
  attached motor's strain is ``x = a + L(t)``, so p needs no transport in a; attachment
  adds the flux A·N(0, 1/D) at the current length (weights normalised on the grid, so
  the flux is exact and its moments are spectrally accurate for a step <= σ = D^{-1/2}/2);
  detachment removes ``g(a + L) p``, ``g(x) = exp(−E (x + 1)) / K``.
Lattice and strains are coupled through the attachment flux A and the mean detachment rate
ḡ = Σ g p / ρ (detachment independent of the neighbours, as in the Monte Carlo, and of the
position in the run: the closure's assumption). Tension = Σ (a + L + 1) p.

Invariants (checked by ``invariants``): sites = 1 and strain mass − attached fraction = 0;
both are linear, so every Runge-Kutta step keeps them to round-off.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ...core.errors import HybridloopError
from ..lattice import LatticeParams
from .ops import Pivots, attach_tables, detach_tables, merge_table, pivots, shift_table

CLOSURES = ("gaps", "runs")
INTEGRATORS = ("lawson", "rk4")  # models.meanfield.lawson; classical RK4 (Lattice.step)
RK4_STABLE = 2.7  # RK4 is stable for dt·(ε·max_gap + 3) below this (the fastest gap split)


@dataclass(frozen=True)
class MeanfieldParams(LatticeParams):
    """The lattice's physics (``LatticeParams``: C, D, E, K, distance, equilibrate; the paper's
    Methods) and the discretisation of the mean-field state.

    N is 0 (N → ∞) and groups 1: the flow chart, which also drives the Monte Carlo, reads them
    as one deterministic replica; ``equilibrate`` is only the duration shown for the isometric
    pre-run (the steady state itself is solved for).
    """

    n: int = 0
    closure: str = "runs"
    integrator: str = "lawson"
    exact: int = 22  # run lengths held exactly up to here (2C), geometric pivots beyond
    ratio: float = 1.2  # pivot growth beyond ``exact``
    max_gap: int = 1500  # last gap pivot
    max_cluster: int = 100  # last cluster pivot (runs closure)
    strain_step: float = 0.05  # anchor grid step (model length)
    strain_margin: float = 0.6  # grid reach beyond the anchors of strain 0 (6σ at D = 100)

    def __post_init__(self) -> None:
        if self.closure not in CLOSURES:
            raise HybridloopError(f"closure: expected one of {CLOSURES}, got {self.closure!r}")
        if self.integrator not in INTEGRATORS:
            raise HybridloopError(f"integrator: expected one of {INTEGRATORS}, got "
                                  f"{self.integrator!r}")


def anchor_grid(params: MeanfieldParams, l_min: float, l_max: float) -> np.ndarray:
    """Anchors covering every strain-0 attachment at lengths in [l_min, l_max]."""
    h, m = params.strain_step, params.strain_margin
    lo = math.floor((-l_max - m) / h)
    hi = math.ceil((-l_min + m) / h)
    return h * np.arange(lo, hi + 1)


class Lattice:
    """The right-hand side of one closure on one anchor grid (batched over columns)."""

    def __init__(self, params: MeanfieldParams, anchors: np.ndarray):
        self.params, self.anchors = params, np.asarray(anchors, dtype=float)
        p = params
        gaps = p.distance == "gaps"
        runs = p.closure == "runs"
        first = 1 if runs else 0
        self.gap = Pivots(pivots(first, p.exact, p.max_gap, p.ratio), 0 if runs else 1)
        self.att = attach_tables(self.gap, p.C, gaps, runs)
        self.gap_merge = merge_table(self.gap)
        if runs:
            self.clu = Pivots(pivots(1, p.exact, p.max_cluster, p.ratio), 0)
            self.det = detach_tables(self.clu)
            self.clu_merge = merge_table(self.clu)
            self.gap_up, self.clu_up = shift_table(self.gap, 1), shift_table(self.clu, 1)
        self.n_gap = self.gap.size
        self.n_clu = self.clu.size if runs else 0
        self.n_lat = self.n_gap + self.n_clu
        self.dim = self.n_lat + self.anchors.size
        self.powers = np.arange(p.C + 1) / p.C
        self._fragmentations: dict = {}  # fragmentation(weight) per ε: a few levels recur

    # ---------------------------------------------------------------- pieces of the state
    @cached_property
    def site_weights(self) -> np.ndarray:
        """w with w·x = sites per lattice site (= 1)."""
        w = np.zeros(self.dim)
        w[:self.n_gap] = self.gap.x + self.gap.offset
        if self.n_clu:
            w[self.n_gap:self.n_lat] = self.clu.x
        return w

    @cached_property
    def attached_weights(self) -> np.ndarray:
        """w with w·x = attached fraction from the lattice part."""
        w = np.zeros(self.dim)
        if self.n_clu:
            w[self.n_gap:self.n_lat] = self.clu.x
        else:
            w[:self.n_gap] = 1.0
        return w

    @cached_property
    def cluster_fragmentation(self) -> np.ndarray:
        """D_c = P − diag(loss): the clusters' detachment events per unit ḡ (runs closure),
        dense and upper triangular (a cluster splits into shorter ones)."""
        return self.det.P.toarray() - np.diag(self.det.loss)

    @cached_property
    def invariant_rows(self) -> np.ndarray:
        """Rows W of the linear invariants W x (constant along every trajectory): sites,
        strain mass − attached fraction, and in the runs closure clusters − gaps."""
        mass = np.r_[-self.attached_weights[:self.n_lat], np.ones(self.anchors.size)]
        rows = [self.site_weights, mass]
        if self.n_clu:
            rows.append(np.r_[-np.ones(self.n_gap), np.ones(self.n_clu),
                              np.zeros(self.anchors.size)])
        return np.vstack(rows)

    def attached(self, X: np.ndarray) -> np.ndarray:
        return self.attached_weights @ X

    def strain_mass(self, X: np.ndarray) -> np.ndarray:
        return X[self.n_lat:].sum(axis=0)

    def tension(self, X: np.ndarray, L) -> np.ndarray:
        return (self.anchors + 1.0) @ X[self.n_lat:] + np.asarray(L) * self.strain_mass(X)

    def invariants(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(sites − 1, strain mass − attached fraction): zero on every valid state."""
        return self.site_weights @ X - 1.0, self.strain_mass(X) - self.attached(X)

    # ---------------------------------------------------------------- right-hand side
    def detachment(self, L) -> np.ndarray:
        """g(a + L) on the grid, shape (grid, batch)."""
        p = self.params
        x = self.anchors[:, None] + np.atleast_1d(np.asarray(L, dtype=float))[None, :]
        return np.exp(-p.E * (x + 1.0)) / p.K

    def attach_weights(self, L) -> np.ndarray:
        """N(0, 1/D) in strain at length L, normalised on the anchor grid: (grid, batch)."""
        x = self.anchors[:, None] + np.atleast_1d(np.asarray(L, dtype=float))[None, :]
        w = np.exp(-0.5 * self.params.D * x * x)
        return w / w.sum(axis=0, keepdims=True)

    def rhs(self, X: np.ndarray, L, eps) -> np.ndarray:
        """dX/dt for columns X (dim, batch) at lengths L and coupling strengths ε (batch,)."""
        X = np.asarray(X)
        single = X.ndim == 1
        X = X.reshape(self.dim, -1)
        batch = X.shape[1]
        L = np.broadcast_to(np.asarray(L, dtype=float), (batch,))
        eps = np.broadcast_to(np.asarray(eps, dtype=float), (batch,))
        with np.errstate(divide="ignore"):
            weight = np.where(eps[None, :] > 0, np.power(np.maximum(eps, 1e-300)[None, :],
                                                         self.powers[:, None]), 0.0)
        weight[0] = 1.0  # ε^0 = 1 even at ε = 0
        g = self.detachment(L)
        strains = X[self.n_lat:]
        release = (g * strains).sum(axis=0)  # Σ g p: detachment events per site
        rho = self.attached(X)
        g_mean = release / np.where(np.real(rho) > 0, rho, 1.0)
        out = np.empty_like(X)
        flux = self._lattice(X, weight, g_mean, out)
        out[self.n_lat:] = flux[None, :] * self.attach_weights(L) - g * strains
        return out[:, 0] if single else out

    def _attach_part(self, n: np.ndarray, weight: np.ndarray):
        """(Σ_k ε^{k/C}(P_k n − loss_k ∘ n), event rates (loss, fill, edge, inner)) for gaps n."""
        att = self.att
        if np.all(weight == weight[:, :1]):  # one ε for the batch: cached matrices
            F, R = self.fragmentation(tuple(weight[:, 0]))
            return F @ n, R @ n
        rates = np.stack([np.einsum("kb,kg,gb->b", weight, getattr(att, name), n)
                          for name in ("loss", "fill", "edge", "inner")])
        dn = np.zeros_like(n)
        for k, Pk in enumerate(att.P):
            if Pk.nnz or att.loss[k].any():
                dn += weight[k][None, :] * (Pk @ n - att.loss[k][:, None] * n)
        return dn, rates

    def fragmentation(self, weight: tuple[float, ...]):
        """(Σ_k w_k (P_k − diag loss_k), the event-rate rows), cached per ε."""
        cache = self._fragmentations
        if weight not in cache:
            from scipy import sparse

            att = self.att
            F = sum(w * (Pk - sparse.diags(att.loss[k])) for k, (w, Pk)
                    in enumerate(zip(weight, att.P, strict=True)))
            w = np.asarray(weight)
            R = np.stack([w @ getattr(att, name) for name in ("loss", "fill", "edge", "inner")])
            if len(cache) > 8:
                cache.clear()
            cache[weight] = (sparse.csr_matrix(F), R)
        return cache[weight]

    def _lattice(self, X, weight, g_mean, out) -> np.ndarray:
        """Write the lattice part of dX/dt into ``out``; return the attachment flux A."""
        ng = self.n_gap
        n = X[:ng]
        dn, rates = self._attach_part(n, weight)
        if not self.n_clu:  # gaps closure: a detaching motor merges its two gaps
            rho = n.sum(axis=0)
            pairs = _outer(n) / np.where(np.real(rho) > 0, rho, 1.0)[None, :]
            out[:ng] = dn + g_mean[None, :] * (self.gap_merge @ pairs - 2.0 * n)
            return rates[0]
        c = X[ng:self.n_lat]
        h = n
        q_gap, q_clu = h.sum(axis=0), c.sum(axis=0)
        inv_q = 1.0 / np.where(np.real(q_gap) > 0, q_gap, 1.0)
        inv_qc = 1.0 / np.where(np.real(q_clu) > 0, q_clu, 1.0)
        det = self.det
        # gaps of one site filled: the clusters on both sides merge
        r_loss, r_fill, r_grow, r_new = rates
        dc = r_fill[None, :] * (self.clu_merge @ _outer(c) * inv_qc**2
                                       - 2.0 * c * inv_qc)
        dc += r_grow[None, :] * (self.clu_up @ c - c) * inv_qc  # a cluster grows
        dc[0] += r_new  # a new cluster of one motor
        dc += g_mean[None, :] * (det.P @ c - det.loss[:, None] * c)
        r_single = g_mean * (det.single @ c)
        r_edge = g_mean * (det.edge @ c)
        r_inner = g_mean * (det.inner @ c)
        dh = dn + r_single[None, :] * (self.gap_merge @ _outer(h) * inv_q**2 - 2.0 * h * inv_q)
        dh += r_edge[None, :] * (self.gap_up @ h - h) * inv_q
        dh[0] += r_inner
        out[:ng], out[ng:self.n_lat] = dh, dc
        return r_loss

    # ---------------------------------------------------------------- integrators
    def step(self, X: np.ndarray, t: float, h: float, length, eps) -> np.ndarray:
        """One classical RK4 step (ε held over the step: steps end on every switch)."""
        L0, Lm, L1 = (np.asarray(length(s), dtype=float) for s in (t, t + 0.5 * h, t + h))
        k1 = self.rhs(X, L0, eps)
        k2 = self.rhs(X + 0.5 * h * k1, Lm, eps)
        k3 = self.rhs(X + 0.5 * h * k2, Lm, eps)
        k4 = self.rhs(X + h * k3, L1, eps)
        return X + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

    def check(self, X: np.ndarray, start: np.ndarray | None = None, tol: float = 1e-9,
              mass_tol: float = 1e-6) -> None:
        """Raise if the invariants moved from those of ``start`` (default: a valid state,
        sites = 1, strain mass = attached) by more than ``tol`` (sites) or ``mass_tol``
        (merged gaps longer than ``max_gap`` keep their sites but not their count, which
        in the gaps closure is the attached fraction), or the state is not finite."""
        X = X.reshape(self.dim, -1)
        if not np.all(np.isfinite(X)):
            raise HybridloopError("mean-field state is not finite: the step dt is too long for "
                                  "the fastest split of long gaps (reduce run.dt or max_gap)")
        sites, mass = self.invariants(X)
        if start is not None:
            s0, m0 = self.invariants(start.reshape(self.dim, -1))
            sites, mass = sites - s0, mass - m0
        if np.max(np.abs(sites)) > tol or np.max(np.abs(mass)) > mass_tol:
            raise HybridloopError(f"mean-field conservation violated: sites − 1 = "
                                  f"{np.max(np.abs(sites)):.3g}, strain mass − attached = "
                                  f"{np.max(np.abs(mass)):.3g} (raise model.max_gap)")


def _outer(n: np.ndarray) -> np.ndarray:
    """vec(n ⊗ n) per column: (K², batch)."""
    return (n[:, None, :] * n[None, :, :]).reshape(n.shape[0] ** 2, n.shape[1])


def huxley_closed_form(params: MeanfieldParams, L: float = 0.0) -> dict[str, float]:
    """ε = 1: β = 1 everywhere, so every detached site attaches at rate 1 (a Huxley model).

    Steady state: p(x) = (1 − ρ) φ(x) / g(x), φ = N(0, 1/D), hence
    ρ = I₀ / (1 + I₀) with I₀ = ∫ φ/g = K e^{E} e^{E²/(2D)}, and the tension
    T = ∫ (x + 1) p = ρ (1 + E/D) (the mean strain of the tilted Gaussian is E/D).
    Independent of L (strains are drawn at the current length).
    """
    p = params
    i0 = p.K * math.exp(p.E + p.E**2 / (2 * p.D))
    rho = i0 / (1.0 + i0)
    return {"attached": rho, "tension": rho * (1.0 + p.E / p.D)}


def bernoulli_state(lat: Lattice, rho: float, L: float = 0.0) -> np.ndarray:
    """The state of motors attached independently with probability ρ, strains just drawn."""
    X = np.zeros(lat.dim)
    q = rho * (1.0 - rho)  # runs (of either kind) per site
    if lat.n_clu:
        g = np.arange(1, lat.params.max_gap + 1)
        m = np.arange(1, lat.params.max_cluster + 1)
        X[:lat.n_gap] = lat.gap.column(g, q * (1 - rho) ** (g - 1) * rho)
        X[lat.n_gap:lat.n_lat] = lat.clu.column(m, q * rho ** (m - 1) * (1 - rho))
    else:
        g = np.arange(0, lat.params.max_gap + 1)
        X[:lat.n_gap] = lat.gap.column(g, rho * rho * (1 - rho) ** g)
    X[:lat.n_lat] /= lat.site_weights[:lat.n_lat] @ X[:lat.n_lat]  # the truncated tail
    X[lat.n_lat:] = lat.attached(X) * lat.attach_weights(L)[:, 0]
    return X
