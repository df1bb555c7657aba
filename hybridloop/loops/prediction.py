"""The flow chart's predictions (Fig 6, eq. 10): candidate loops from basis loops A, B and
the isometric response, compared with the work loop.

One implementation for the flow chart on a model (``workflows.flowchart``: one row per
replica) and on recordings (``workflows.recorded_flowchart``: one row).

Candidates, in the order they are reported (``CANDIDATES``):

* ``predicted``: F = a·F_A + (1 − a)·F_B, with a(φ) the isometric response normalised by
  its own range, (F − min)/(max − min): the paper's "between zero and one". The range is
  that of the raw phase average (``range = "min-max"``, the paper's construction and the
  default), or of the response smoothed by a Fourier truncation (``range = "smoothed"``:
  ``smoothed_response``), which noise does not widen;
* ``predicted_minmax``: with the smoothed range, the paper's min/max prediction beside it;
* ``predicted_levels``: the same with a normalised by the isometric force levels at
  constant high and low stimulus, a = (F − F_B,iso)/(F_A,iso − F_B,iso): also measurable,
  and it does not force a full swing when the state cannot follow the pulses;
* ``spliced``: F_A inside the stimulus window [φ_on, φ_off), F_B outside (eqs. 1–2);
* ``basis_A_alone``: F_A, the benchmark that ignores the stimulus;
* ``predicted_small``, ``spliced_small``: ``predicted`` and ``spliced`` from basis loops
  measured at a small amplitude, reduced to Fourier moduli and scaled to the large one
  (Fig 6 supplement).

A candidate exists only where its inputs were given (the levels, the small-amplitude loops).
A response that does not change cannot be normalised: ``DegenerateProtocolError`` names
where it came from (a period and replica, or a file), for both flow charts.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..core.errors import DegenerateProtocolError
from ..core.phase import phase_grid
from ..core.work import net_work, pearson_r, relative_rms_error
from .basis import HarmonicBasis, SampledBasis
from .fourier import fourier_moduli
from .splice import interpolated_splice, splice

CANDIDATES = ("predicted", "predicted_minmax", "predicted_levels", "spliced",
              "basis_A_alone", "predicted_small", "spliced_small")
RANGES = ("smoothed", "min-max")


def _rows(values: ArrayLike) -> np.ndarray:
    return np.atleast_2d(np.asarray(values, dtype=float))


def _require(ok: np.ndarray, where: str, why: Callable[[int], str]) -> None:
    """Raise for the first row (of the column ``ok``) that is not ok: ``where``, the row
    when there are several, and ``why(row)``."""
    bad = np.flatnonzero(~ok[:, 0])
    if bad.size:
        i = int(bad[0])
        row = f", replica {i + 1} of {ok.shape[0]}" if ok.shape[0] > 1 else ""
        raise DegenerateProtocolError(f"{where}{row}: {why(i)}")


def range_activation(isometric: ArrayLike, where: str) -> np.ndarray:
    """a(φ) = (F − min)/(max − min) of each row of the phase-averaged isometric force.

    ``where`` names the response in the error raised when a row does not change (then
    a(φ) is undefined: the pulses do not move the force)."""
    f = _rows(isometric)
    lo = f.min(axis=-1, keepdims=True)
    hi = f.max(axis=-1, keepdims=True)
    _require(hi > lo, where, lambda i: f"the isometric force does not change (from "
             f"{lo[i, 0]:g} to {hi[i, 0]:g}): no activation a(φ) to normalise to 0..1")
    return (f - lo) / (hi - lo)


GAP = 3  # insignificant harmonics in a row that end the series


def truncation_order(isometric: ArrayLike) -> np.ndarray:
    """The Fourier order K of each row (phases 2πk/n, n ≥ 8): the last harmonic whose
    power exceeds what noise gives before ``GAP`` that do not.

    The noise σ per sample is estimated from the row's third differences (periodic), which
    cancel a curve that is smooth on the grid and leave noise: σ = MAD/0.6745/√20 (the
    third difference of white noise has variance 20σ²; the median ignores the few samples
    of a sharp rise). White noise gives every harmonic of the unnormalised DFT a power of
    n·σ² times an Exp(1) variable, so a harmonic is significant when its power exceeds
    n·σ²·ln(10·n): pure noise passes at one of the n/2 harmonics with probability about
    5 %. Scanning up from k = 1, the series ends at the first run of ``GAP`` insignificant
    harmonics; K is the last significant one before it (at least 1), and every harmonic up
    to K is kept. A noiseless response keeps every harmonic above roundoff."""
    f = _rows(isometric)
    n = f.shape[1]
    power = np.abs(np.fft.rfft(f, axis=-1)[:, 1:(n + 1) // 2]) ** 2  # harmonics 1..<n/2
    third = np.roll(f, -2, axis=-1) - 3 * np.roll(f, -1, axis=-1) + 3 * f - np.roll(f, 1, axis=-1)
    sigma = np.median(np.abs(third), axis=-1, keepdims=True) / 0.6745 / math.sqrt(20.0)
    significant = power > n * sigma**2 * math.log(10 * n)
    orders = np.ones(f.shape[0], dtype=int)
    for r, row in enumerate(significant):
        last = 0
        for k, sig in enumerate(row, start=1):
            if sig:
                last = k
            elif k - last >= GAP:
                break
        orders[r] = max(last, 1)
    return orders


def smoothed_response(isometric: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Each row truncated to its ``truncation_order`` K (harmonics 0..K kept) on the same
    grid, and the orders; a row that keeps every harmonic below n/2 is returned as is."""
    f = _rows(isometric)
    n = f.shape[1]
    order = truncation_order(f)
    out = f.copy()
    for r, k in enumerate(order):
        if k < (n + 1) // 2 - 1:
            c = np.fft.rfft(f[r])
            c[k + 1:] = 0.0
            out[r] = np.fft.irfft(c, n)
    return out, order


def level_activation(isometric: ArrayLike, level_a: ArrayLike, level_b: ArrayLike,
                     where: str) -> np.ndarray:
    """a(φ) = (F − F_B,iso)/(F_A,iso − F_B,iso) per row, the levels one per row or one for
    all; ``where`` names the response in the error raised when the two levels are equal."""
    f = _rows(isometric)
    f_a, f_b = np.broadcast_arrays(np.asarray(level_a, dtype=float).reshape(-1, 1),
                                   np.asarray(level_b, dtype=float).reshape(-1, 1))
    _require(f_a != f_b, where, lambda i: "the isometric force levels at high and low "
             f"stimulus are equal ({f_a[i, 0]:g}): no level-normalised activation")
    return (f - f_b) / (f_a - f_b)


@dataclass(frozen=True)
class SmallAmplitude:
    """Basis loops A and B measured at ``amplitude`` (one row per replica), reduced to
    ``harmonics`` Fourier moduli before they are scaled to the large amplitude."""

    basis_a: np.ndarray
    basis_b: np.ndarray
    amplitude: float
    harmonics: int


def predict(basis_a: ArrayLike, basis_b: ArrayLike, isometric: ArrayLike, amplitude: float,
            window: tuple[float, float], *, where: str,
            levels: tuple[ArrayLike, ArrayLike] | None = None, levels_from: str | None = None,
            small: SmallAmplitude | None = None, range_estimate: str = "min-max"
            ) -> dict[str, np.ndarray]:
    """Every candidate, row by row (replicas × phases on the grid 2πk/n): each row uses only
    its own basis loops and isometric response.

    ``basis_a``/``basis_b``: the forces of basis loops A and B at length amplitude
    ``amplitude``; ``isometric``: the isometric force under the pulse train; ``window``:
    (φ_on, φ_off) of the splice (radians); ``levels``: (F_A,iso, F_B,iso), per row or one
    for all, for ``predicted_levels``; ``small``: the small-amplitude basis loops.
    ``where`` names the isometric response and ``levels_from`` the levels (default:
    ``where``) in the errors of an activation that cannot be normalised;
    ``range_estimate`` (``RANGES``) the range that normalises ``predicted``'s a(φ).
    Returns the activations (``activation``, and ``activation_minmax`` with its Fourier
    orders ``activation_order`` when smoothed; ``activation_levels``) and the candidates."""
    if range_estimate not in RANGES:
        raise ValueError(f"range_estimate must be one of {RANGES}, got {range_estimate!r}")
    f_a, f_b, iso = _rows(basis_a), _rows(basis_b), _rows(isometric)
    n = iso.shape[1]
    phase = tuple(phase_grid(n))
    a_minmax = range_activation(iso, where)
    out: dict[str, list | np.ndarray] = {}
    if range_estimate == "smoothed":
        smooth, order = smoothed_response(iso)
        a = range_activation(smooth, f"{where} (smoothed to {order.min()} harmonics)")
        out.update({"activation": a, "activation_minmax": a_minmax, "activation_order": order,
                    "predicted_minmax": []})
    else:
        a = a_minmax
        out["activation"] = a
    if levels is not None:
        out["activation_levels"] = level_activation(iso, *levels, levels_from or where)
    out.update({"spliced": [], "predicted": []})
    if levels is not None:
        out["predicted_levels"] = []
    out["basis_A_alone"] = f_a.copy()
    if small is not None:
        out.update({"spliced_small": [], "predicted_small": []})
    for r in range(iso.shape[0]):
        ba = SampledBasis(phase, tuple(f_a[r]), amplitude)
        bb = SampledBasis(phase, tuple(f_b[r]), amplitude)
        out["spliced"].append(splice(ba, bb, *window, n).force)
        out["predicted"].append(interpolated_splice(ba, bb, a[r]).force)
        if range_estimate == "smoothed":
            out["predicted_minmax"].append(interpolated_splice(ba, bb, a_minmax[r]).force)
        if levels is not None:
            out["predicted_levels"].append(
                interpolated_splice(ba, bb, out["activation_levels"][r]).force)
        if small is not None:
            sa, sb = (HarmonicBasis.from_moduli(
                fourier_moduli(np.asarray(phase), rows[r], small.amplitude,
                               small.harmonics).scaled(amplitude))
                for rows in (_rows(small.basis_a), _rows(small.basis_b)))
            out["spliced_small"].append(splice(sa, sb, *window, n).force)
            out["predicted_small"].append(interpolated_splice(sa, sb, a[r]).force)
    return {k: np.asarray(v) for k, v in out.items()}


@dataclass(frozen=True)
class Comparison:
    """One candidate against the work loop: on the row-mean loops (``r``, ``work``,
    ``work_reference``, ``work_ratio``, ``rms_relative``) and row by row (``*_replicas``:
    the mean over rows; ``*_sem``: its standard error, None for one row). Work is net work
    (``core.work``) times the comparison's ``scale``."""

    r: float
    r_replicas: float
    r_sem: float | None
    work: float
    work_replicas: float
    work_sem: float | None
    work_reference: float
    work_reference_replicas: float
    work_reference_sem: float | None
    work_ratio: float
    work_ratio_replicas: float
    work_ratio_sem: float | None
    rms_relative: float
    rms_relative_replicas: float


def _stats(values: ArrayLike) -> tuple[float, float | None]:
    v = np.asarray(values, dtype=float)
    return float(v.mean()), (float(v.std(ddof=1) / math.sqrt(v.size)) if v.size > 1 else None)


METRICS = ("r", "work", "work_reference", "work_ratio", "rms_relative")


def row_values(length: ArrayLike, work_loop: ArrayLike, curves: dict[str, np.ndarray],
               scale: float = 1.0) -> dict[str, dict[str, np.ndarray]]:
    """Row by row, each candidate of ``curves`` present against the same row of the work
    loop ``work_loop`` on ``length``: ``METRICS`` (Pearson r, net work times ``scale``, the
    work loop's net work, their ratio, the RMS error relative to the work loop's range)."""
    ref = _rows(work_loop)
    w_ref = np.array([scale * net_work(length, f) for f in ref])
    out = {}
    for kind in CANDIDATES:
        if kind not in curves:
            continue
        cand = _rows(curves[kind])
        w = np.array([scale * net_work(length, f) for f in cand])
        out[kind] = {
            "r": np.array([pearson_r(ref[i], cand[i]) for i in range(cand.shape[0])]),
            "work": w, "work_reference": w_ref,
            "work_ratio": np.array([p / q for p, q in zip(w, w_ref, strict=True)]),
            "rms_relative": np.array([relative_rms_error(ref[i], cand[i])
                                      for i in range(cand.shape[0])])}
    return out


def compare(length: ArrayLike, work_loop: ArrayLike, curves: dict[str, np.ndarray],
            scale: float = 1.0) -> dict[str, Comparison]:
    """Each candidate of ``curves`` present (in ``CANDIDATES``' order) against the work
    loop's force ``work_loop`` (rows × phases, the rows of the candidates) on ``length``;
    ``scale`` converts net work to the reported unit (e.g. the recording's SI factors)."""
    ref_mean = _rows(work_loop).mean(axis=0)
    w_ref_mean = scale * net_work(length, ref_mean)
    out = {}
    for kind, v in row_values(length, work_loop, curves, scale).items():
        mean = _rows(curves[kind]).mean(axis=0)
        w_mean = scale * net_work(length, mean)
        r, work, work_ref = _stats(v["r"]), _stats(v["work"]), _stats(v["work_reference"])
        ratio, rms = _stats(v["work_ratio"]), _stats(v["rms_relative"])
        out[kind] = Comparison(
            r=pearson_r(ref_mean, mean), r_replicas=r[0], r_sem=r[1],
            work=w_mean, work_replicas=work[0], work_sem=work[1],
            work_reference=w_ref_mean, work_reference_replicas=work_ref[0],
            work_reference_sem=work_ref[1], work_ratio=w_mean / w_ref_mean,
            work_ratio_replicas=ratio[0], work_ratio_sem=ratio[1],
            rms_relative=relative_rms_error(ref_mean, mean), rms_relative_replicas=rms[0])
    return out
