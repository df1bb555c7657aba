"""Event tables of the mean-field crossbridge lattice: run lengths on pivots, as sparse matrices.

The lattice state is a distribution of run lengths (gaps between attached motors, and for
the "runs" closure also clusters of attached motors). Lengths are integers; they are held
exactly up to ``exact`` and on geometric pivots beyond (fixed-pivot discretisation of a
fragmentation-coagulation equation, Kumar & Ramkrishna 1996): an event that creates a run
of length y between two pivots x_lo < y < x_hi puts the fractions (x_hi − y)/(x_hi − x_lo)
and (y − x_lo)/(x_hi − x_lo) on them, which conserves both the number of runs and their
total length, so lattice sites are conserved exactly. A run longer than the last pivot is
put on the last pivot with the weight that conserves its sites (only its count changes;
``Pivots.top`` is chosen so that no appreciable mass gets there, and the model reports it).

The attachment rate of a detached site, β(i, j, ε) = ε^{k/C} with
k = max(0, min(i, C) + min(j, C) − C) (the five cases of the paper's Methods in one formula),
depends on ε only through the power k, so every attachment table is kept per power k and
combined with the weights ε^{k/C} at run time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import sparse


def pivots(first: int, exact: int, top: int, ratio: float) -> np.ndarray:
    """Integers first..exact, then geometric (ratio) up to ``top`` (always included)."""
    xs = list(range(first, exact + 1))
    while xs[-1] < top:
        xs.append(min(top, max(xs[-1] + 1, int(round(xs[-1] * ratio)))))
    return np.array(xs, dtype=np.int64)


@dataclass(frozen=True)
class Pivots:
    """Pivot lengths and the length offset whose sum is conserved (sites per run)."""

    x: np.ndarray
    offset: int  # a gap of length g between attached motors owns g + 1 sites; a run g

    @property
    def size(self) -> int:
        return self.x.size

    def assign(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(lo, hi, w_lo, w_hi) spreading runs of lengths ``y`` over the pivots."""
        y = np.asarray(y, dtype=np.int64)
        x = self.x
        hi = np.clip(np.searchsorted(x, y, side="left"), 0, x.size - 1)
        exact = x[hi] == y
        lo = np.where(exact, hi, np.maximum(hi - 1, 0))
        span = np.where(exact, 1, x[hi] - x[lo]).astype(float)
        w_hi = np.where(exact, 1.0, (y - x[lo]) / span)
        w_lo = 1.0 - w_hi
        beyond = y > x[-1]  # keep the sites (y + offset), lose the count
        lo = np.where(beyond, x.size - 1, lo)
        w_lo = np.where(beyond, (y + self.offset) / (x[-1] + self.offset), w_lo)
        w_hi = np.where(beyond, 0.0, w_hi)
        return lo, hi, w_lo, w_hi

    def column(self, y: np.ndarray, weight: np.ndarray | float = 1.0) -> np.ndarray:
        """Dense vector of the runs ``y`` (each with ``weight``) spread over the pivots."""
        y = np.atleast_1d(y)
        weight = np.broadcast_to(np.asarray(weight, dtype=float), y.shape)
        lo, hi, w_lo, w_hi = self.assign(y)
        out = np.zeros(self.size)
        np.add.at(out, lo, weight * w_lo)
        np.add.at(out, hi, weight * w_hi)
        return out


def power(i: np.ndarray, j: np.ndarray, C: int) -> np.ndarray:
    """k of β = ε^{k/C}: k = max(0, min(i, C) + min(j, C) − C)."""
    return np.maximum(0, np.minimum(i, C) + np.minimum(j, C) - C)


def neighbour_distances(x: int, gaps: bool) -> tuple[np.ndarray, np.ndarray]:
    """(i, j) of the sites p = 1..x of a run of x detached sites between attached motors."""
    p = np.arange(1, x + 1)
    if gaps:  # distance = empty sites in between (adjacent neighbour at 0)
        return p - 1, x - p
    return p, x + 1 - p  # lattice distance (adjacent neighbour at 1)


def merge_table(piv: Pivots, extra: int = 1) -> sparse.csr_matrix:
    """T with (T vec(n ⊗ n))_k = the runs a + b + extra of all pairs, spread on pivots."""
    K = piv.size
    a, b = np.meshgrid(np.arange(K), np.arange(K), indexing="ij")
    y = piv.x[a.ravel()] + piv.x[b.ravel()] + extra
    lo, hi, w_lo, w_hi = piv.assign(y)
    cols = np.arange(K * K)
    return sparse.csr_matrix((np.concatenate([w_lo, w_hi]),
                              (np.concatenate([lo, hi]), np.concatenate([cols, cols]))),
                             shape=(K, K * K))


def shift_table(piv: Pivots, by: int) -> sparse.csr_matrix:
    """U with (U n)_k = the runs x + by (one per run), spread on pivots."""
    K = piv.size
    lo, hi, w_lo, w_hi = piv.assign(piv.x + by)
    cols = np.arange(K)
    return sparse.csr_matrix((np.concatenate([w_lo, w_hi]),
                              (np.concatenate([lo, hi]), np.concatenate([cols, cols]))),
                             shape=(K, K))


@dataclass(frozen=True)
class AttachTables:
    """Per power k (rows of the stacks): daughters ``P[k]`` (K×K), events per run ``loss[k]``
    and, for the runs closure, the kinds of event ``fill``, ``edge``, ``inner``."""

    P: tuple[sparse.csr_matrix, ...]
    loss: np.ndarray  # (C + 1, K)
    fill: np.ndarray  # (C + 1, K): a gap of one site filled: its two clusters merge
    edge: np.ndarray  # (C + 1, K): a site next to a cluster: the cluster grows by one
    inner: np.ndarray  # (C + 1, K): a site inside: a new cluster of one


def attach_tables(piv: Pivots, C: int, gaps: bool, runs: bool) -> AttachTables:
    """Attachment events of runs of detached sites between attached motors.

    ``runs`` False (gap closure): a gap of x >= 1 sites splits into p − 1 and x − p at the
    attaching site p (a gap of 0 sites is two adjacent motors). ``runs`` True: the edge sites
    (p = 1, x) shrink the gap to x − 1 and grow the neighbouring cluster, the inner sites
    split it and start a cluster, and x = 1 fills the gap.
    """
    K = piv.size
    P = [np.zeros((K, K)) for _ in range(C + 1)]
    loss, fill, edge, inner = (np.zeros((C + 1, K)) for _ in range(4))
    for col, x in enumerate(piv.x):
        if x < 1:
            continue
        i, j = neighbour_distances(int(x), gaps)
        k = power(i, j, C)
        p = np.arange(1, x + 1)
        np.add.at(loss, (k, col), 1.0)
        if not runs:
            for kk in np.unique(k):
                sel = p[k == kk]
                P[kk][:, col] += piv.column(np.concatenate([sel - 1, x - sel]))
            continue
        if x == 1:
            np.add.at(fill, (k, col), 1.0)
            continue
        is_edge = (p == 1) | (p == x)
        np.add.at(edge, (k[is_edge], col), 1.0)
        np.add.at(inner, (k[~is_edge], col), 1.0)
        for kk in np.unique(k):
            sel = p[(k == kk) & ~is_edge]
            n_edge = int(np.sum(is_edge & (k == kk)))
            P[kk][:, col] += piv.column(np.concatenate([sel - 1, x - sel]))
            if n_edge:
                P[kk][:, col] += piv.column(np.array([x - 1]), n_edge)
    return AttachTables(tuple(sparse.csr_matrix(m) for m in P), loss, fill, edge, inner)


@dataclass(frozen=True)
class DetachTables:
    """Detachment of the motors of clusters (runs closure), per motor at the rate ḡ."""

    P: sparse.csr_matrix  # daughters of each cluster when one of its motors detaches
    loss: np.ndarray  # x: events per cluster (each motor)
    single: np.ndarray  # 1 for the one-motor cluster: its two gaps merge
    edge: np.ndarray  # 2 for clusters of >= 2: an end motor leaves, a gap grows by one
    inner: np.ndarray  # x − 2: a cluster splits, a gap of one site appears


def detach_tables(piv: Pivots) -> DetachTables:
    K = piv.size
    P = np.zeros((K, K))
    single, edge, inner = np.zeros(K), np.zeros(K), np.zeros(K)
    for col, x in enumerate(piv.x):
        if x == 1:
            single[col] = 1.0
            continue
        q = np.arange(2, x)
        P[:, col] += piv.column(np.array([x - 1]), 2.0)
        if q.size:
            P[:, col] += piv.column(np.concatenate([q - 1, x - q]))
        edge[col], inner[col] = 2.0, x - 2.0
    return DetachTables(sparse.csr_matrix(P), piv.x.astype(float), single, edge, inner)
