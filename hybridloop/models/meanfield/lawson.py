"""Lawson (integrating-factor) RK4 for the mean-field lattice, with projection onto the invariants.

Why: plain RK4 is held at dt ≈ 0.01 by three stiff linear parts of the right-hand side, none
of which carries the dynamics one wants to resolve (``docs/meanfield.md`` §4):

- the gap fragmentation F(ε) (a gap of g sites splits at ≈ εg; up to ~210 at ε = 0.15);
- the cluster fragmentation ḡ D_c (a cluster of m motors loses one at rate ḡ m; up to ~460
  when the motors are strained negatively);
- the detachment −g(a + L) of the attached strains (up to ~25).

The step treats these exactly and the rest with RK4 (Lawson 1967): with the frozen linear part
𝓛 and N(x) = f(x) − 𝓛x, and E = exp(h𝓛/2),

    x₁ = E[E(x + h/6 N₁) + h/3 (N₂ + N₃)] + h/6 N₄,
    N₁ = N(x),  N₂ = N(X₂ = E(x + h/2 N₁)),  N₃ = N(Ex + h/2 N₂),  N₄ = N(E(Ex + h N₃)),

computed with four applications of E (E N₁ = (X₂ − Ex)·2/h).

𝓛 is frozen per step from the state at its start (ḡ) and the length at its middle (strains),
so it is exact where these are constant and fourth order otherwise. (Freezing also the rate at
which detachment removes gaps, ≈ 2ḡ, made the step less accurate, not more: it varies within
a step more than the others.) Its three blocks:

- gaps: λ_g F(ε). exp(τF(ε)) is computed once per (ε, τ) with ``scipy.linalg.expm``
  (F's eigenvectors are ill conditioned): the full step of each plan takes τ = h/2 and
  λ_g = 1; a shorter step at a switch takes the nearest τ_k = (h/2)·2^(−k/16) and
  λ_g = τ_k/(h'/2) (the rest, (1 − λ_g) F, stays in N); steps too short to be stiff
  (h'/2 < 1/(2 max rate)) take none. These choices depend on the plan, never on
  the state.
- clusters: ḡ D_c, applied as V exp(τΛ) V⁻¹ with the eigen-decomposition of the triangular
  D_c (distinct eigenvalues −m; cond(V) ≈ 5.4e3 at the defaults, checked when the tables are
  built), so τ = ḡh/2 may take any value and the step is smooth in the state (the monodromy
  by finite differences needs that).
- strains: the diagonal −g(a + L(t + h/2)).

𝓛 alone does not keep the lattice sites (attachment moves sites from gaps to clusters, a
transfer left in N), so the step ends with the projection of x₁ onto the invariants of x
(``Lattice.invariant_rows`` W): x₁ + D Wᵀ λ with D = |x₁| (a relative correction, so no
component changes sign) and (W D Wᵀ) λ = W x − W x₁. Its size before the correction (the
*defect*) is a measure of the local error; ``DEFECT_LIMIT`` turns a step that is too long into
an error instead of a wrong answer. This module is the NumPy reference; the Taichi kernel
(``kernels/meanfield_lawson.py``) computes the same step.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ...core.errors import HybridloopError
from .rhs import Lattice

# the Lawson tables derived from each lattice (its cluster eigenbasis, the gap exponentials
# of every (ε, τ) in use), kept as long as the lattice lives and no longer
_DERIVED: weakref.WeakKeyDictionary[Lattice, dict] = weakref.WeakKeyDictionary()


def _derived(lat: Lattice) -> dict:
    return _DERIVED.setdefault(lat, {})

PER_OCTAVE = 16  # shorter steps' gap exponentials on τ = (h/2)·2^(−k/16)
DEFECT_LIMIT = 1e-3  # |W x₁ − W x| of one step beyond which the step is too long
EPS_LEVELS = 8  # distinct ε one batch may use (a sampled ε needs the RK4 integrator)


def weights_for(lat: Lattice, eps: float) -> tuple[float, ...]:
    """ε^{k/C} for k = 0..C (ε^0 = 1 even at ε = 0)."""
    w = np.power(eps, lat.powers) if eps > 0 else np.zeros(lat.powers.size)
    w[0] = 1.0
    return tuple(float(v) for v in w)


@dataclass(frozen=True)
class StepChoice:
    """Per step of a plan: the ε level, the gap-exponential entry (−1: none) and λ_g."""

    level: np.ndarray  # int
    entry: np.ndarray  # int: row of ``LawsonTables.gap_exps()``
    lam: np.ndarray  # float


class LawsonTables:
    """What the Lawson step needs of one lattice and one batch of plans.

    Gap exponentials are *entries* (ε level, τ): each plan's full step h (its longest; every
    step within 1e-12 of it takes τ = h/2 and λ_g = 1) and, for the shorter steps at
    switches, τ_k = (h/2)·2^(−k/16), the nearest to their half-step (λ_g = τ_k/(h'/2)).
    """

    def __init__(self, lat: Lattice, plans):
        levels = levels_of(plans)
        if len(levels) > EPS_LEVELS:
            raise HybridloopError(f"the Lawson integrator takes at most {EPS_LEVELS} stimulus "
                                  f"levels in one batch, got {len(levels)} (a sampled ε: use "
                                  f"model.integrator = \"rk4\")")
        self.lat, self.levels = lat, levels
        frag = [lat.fragmentation(weights_for(lat, e)) for e in levels]
        self.F = np.stack([F.toarray() for F, _ in frag])  # (levels, ng, ng)
        self.R = np.stack([R for _, R in frag])  # (levels, 4, ng): loss, fill, edge, inner
        fastest = max(1.0, float(np.max(-np.diagonal(self.F, axis1=1, axis2=2))))
        self.tau_min = 0.5 / fastest  # below: RK4 on F is stable, no exponential needed
        self._entries: dict[tuple[int, float], int] = {}
        self.choices = self._choose(plans)
        self.V, self.Vinv, self.lam_c = cluster_basis(lat)

    def _entry(self, level: int, tau: float) -> int:
        return self._entries.setdefault((level, tau), len(self._entries))

    def _choose(self, plans) -> list[StepChoice]:
        """One vectorised pass over every step of every plan (a work map has ~10⁵ steps per
        cycle; a pass per plan cost 0.64 s per call for 1024 plans, mostly ``np.unique``)."""
        sizes = np.array([p.steps for p in plans], dtype=int)
        if not sizes.sum():
            return [StepChoice(*(np.zeros(0, dtype=d) for d in (np.int32, np.int32, float)))
                    for _ in plans]
        eps = np.concatenate([np.asarray(p.eps, dtype=float) for p in plans])
        half = 0.5 * np.concatenate([np.asarray(p.h, dtype=float) for p in plans])
        top = np.repeat([0.5 * float(np.max(p.h)) if p.steps else 0.0 for p in plans],
                        sizes)  # each plan's full half step
        order = np.argsort(self.levels)  # level of each step: its ε's index in self.levels
        level = order[np.searchsorted(np.asarray(self.levels), eps, sorter=order)]
        level = level.astype(np.int32)
        stiff = half >= self.tau_min
        full = half >= top * (1.0 - 1e-12)
        with np.errstate(divide="ignore", invalid="ignore"):
            k = np.rint(-PER_OCTAVE * np.log2(np.where(stiff, half, top) / top))
        tau = np.where(full, top, top * 2.0 ** (-k / PER_OCTAVE))
        lam = np.where(stiff, np.where(full, 1.0, tau / np.where(stiff, half, 1.0)), 0.0)
        entry = np.full(half.size, -1, dtype=np.int32)
        taus, tau_index = np.unique(tau[stiff], return_inverse=True)
        keys, where = np.unique(level[stiff].astype(np.int64) * taus.size + tau_index.ravel(),
                                return_inverse=True)
        rows = np.array([self._entry(int(key // taus.size), float(taus[key % taus.size]))
                         for key in keys], dtype=np.int32)
        if rows.size:
            entry[stiff] = rows[np.ravel(where)]
        cuts = np.cumsum(sizes)[:-1]
        return [StepChoice(a, b, c) for a, b, c in zip(np.split(level, cuts),
                                                       np.split(entry, cuts),
                                                       np.split(lam, cuts), strict=True)]

    def gap_exps(self) -> np.ndarray:
        """exp(τ F(ε)) of every entry in use, (entries, ng, ng); cached per lattice."""
        from scipy.linalg import expm

        if getattr(self, "_exps", None) is not None:
            return self._exps
        cache = _derived(self.lat).setdefault("gap_exps", {})
        if len(cache) > 4096:
            cache.clear()
        out = np.zeros((max(1, len(self._entries)),) + self.F.shape[1:])
        for (level, tau), row in self._entries.items():
            key = (self.levels[level], tau)
            if key not in cache:
                cache[key] = expm(tau * self.F[level])
            out[row] = cache[key]
        self._exps = out
        return out


def cluster_basis(lat: Lattice) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(V, V⁻¹, λ) of the cluster fragmentation D_c = V diag(λ) V⁻¹, V upper triangular
    (D_c is: a cluster splits into shorter ones); checked against ``expm``. Cached."""
    derived = _derived(lat)
    if "cluster_basis" not in derived:
        if not lat.n_clu:
            derived["cluster_basis"] = (np.zeros((0, 0)), np.zeros((0, 0)), np.zeros(0))
        else:
            derived["cluster_basis"] = _triangular_eigenbasis(lat.cluster_fragmentation,
                                                              lat.params.max_cluster)
    return derived["cluster_basis"]


def _triangular_eigenbasis(D: np.ndarray, max_cluster: int):
    """Eigenvectors of an upper-triangular D with distinct diagonal, by back substitution."""
    from scipy.linalg import expm, solve_triangular

    n = D.shape[0]
    lam = np.diag(D).copy()
    if np.min(np.abs(np.diff(np.sort(lam)))) == 0:
        raise HybridloopError("cluster detachment operator has a repeated rate")
    V = np.eye(n)
    for j in range(n):  # (D − λ_j) v = 0 with v_j = 1, v_i = 0 below j
        for i in range(j - 1, -1, -1):
            V[i, j] = (D[i, i + 1:j + 1] @ V[i + 1:j + 1, j]) / (lam[j] - D[i, i])
    Vinv = solve_triangular(V, np.eye(n))
    exact = expm(D)  # τ = 1: beyond ḡh/2 of any step in use
    err = np.max(np.abs((V * np.exp(lam)) @ Vinv - exact))
    if err > 1e-10 * max(1.0, float(np.max(np.abs(exact)))):
        raise HybridloopError(f"model.max_cluster = {max_cluster}: the cluster eigenbasis is "
                              f"too ill-conditioned for the Lawson step (error {err:.1e}); "
                              f"use model.integrator = \"rk4\"")
    return V, Vinv, lam


def levels_of(plans) -> list[float]:
    """The distinct ε of a batch of plans, in order of first appearance."""
    eps = np.concatenate([np.asarray(p.eps, dtype=float) for p in plans]) if plans else []
    values, first = np.unique(eps, return_index=True)
    return [float(v) for v in values[np.argsort(first)]]


def mean_detachment(lat: Lattice, X: np.ndarray, L: float) -> np.ndarray:
    """ḡ = Σ g(a + L) p / ρ per column of X (dim, batch): the detachment rate per motor."""
    g = lat.detachment(L)[:, 0]
    rho = lat.attached(X)
    return (g @ X[lat.n_lat:]) / np.where(np.real(rho) > 0, rho, 1.0)


def project(W: np.ndarray, X0: np.ndarray, X1: np.ndarray) -> tuple[np.ndarray, float]:
    """Columns of X1 moved onto {W x = W x0} by corrections relative to each component;
    the largest defect |W x0 − W x1|."""
    r = W @ X0 - W @ X1  # (invariants, batch)
    d = np.sqrt(X1 * X1 + 1e-300)  # |x1|, analytic for the complex-step derivative
    A = np.einsum("pi,ib,qi->bpq", W, d, W)
    lam = np.linalg.solve(A, r.T[:, :, None])[:, :, 0].T
    return X1 + d * (W.T @ lam), float(np.max(np.abs(r)))


class LawsonStep(NamedTuple):
    """One Lawson step of a batch's columns (or of one column: then x is (dim,), work a
    scalar)."""

    x: np.ndarray  # X₁
    work: np.ndarray  # ∫−F dL over the step, per column
    defect: float  # the largest invariant defect before the projection


def lawson_step(tab: LawsonTables, exps: np.ndarray, X: np.ndarray, t: float, h: float,
                level: int, entry: int, lam_g: float, length) -> LawsonStep:
    """One Lawson RK4 step of the columns of X (dim,) or (dim, batch), real or complex, all
    on one step of one plan."""
    lat = tab.lat
    single = X.ndim == 1
    X = X.reshape(lat.dim, -1)
    ng, nc, nl = lat.n_gap, lat.n_clu, lat.n_lat
    eps = tab.levels[level]
    half = 0.5 * h
    g_ref = mean_detachment(lat, X, float(length(t)))
    g_mid = lat.detachment(float(length(t + half)))  # (grid, 1)
    gap_e = exps[entry] if entry >= 0 else None
    cq = np.exp(half * tab.lam_c[:, None] * g_ref[None, :])
    strain_f = np.exp(-half * g_mid)
    D_c = lat.cluster_fragmentation if nc else None

    def expo(V):
        out = np.empty_like(V)
        out[:ng] = gap_e @ V[:ng] if gap_e is not None else V[:ng]
        if nc:
            out[ng:nl] = tab.V @ (cq * (tab.Vinv @ V[ng:nl]))
        out[nl:] = strain_f * V[nl:]
        return out

    def remainder(s, V):
        L = float(length(s))
        f = lat.rhs(V, L, eps)
        f[:ng] -= lam_g * (tab.F[level] @ V[:ng])
        if nc:
            f[ng:nl] -= g_ref[None, :] * (D_c @ V[ng:nl])
        f[nl:] += g_mid * V[nl:]
        return f, -lat.tension(V, L) * float(length.velocity(s))

    n1, w1 = remainder(t, X)
    x2 = expo(X + half * n1)
    n2, w2 = remainder(t + half, x2)
    ex = expo(X)
    n3, w3 = remainder(t + half, ex + half * n2)
    n4, w4 = remainder(t + h, expo(ex + h * n3))
    # E N₁ = (X₂ − Ex)·2/h: E(E(x + h/6 N₁) + h/3 (N₂ + N₃)) with one application of E
    X1 = expo(ex + (x2 - ex) / 3.0 + h / 3.0 * (n2 + n3)) + h / 6.0 * n4
    X1, defect = project(lat.invariant_rows, X, X1)
    work = h / 6.0 * (w1 + 2.0 * w2 + 2.0 * w3 + w4)
    return LawsonStep(X1[:, 0], work[0], defect) if single else LawsonStep(X1, work, defect)
