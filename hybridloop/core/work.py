"""Scalar measures of loops: net work, correlation, relative RMS error."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from . import argcheck as check


def net_work(length: ArrayLike, force: ArrayLike) -> float:
    """Net work ``W = -∮ F dL`` around the closed path through the samples.

    The trapezoid rule is used on every segment, the closing segment from the last
    sample back to the first included, so the samples need not repeat the first point.
    Sign convention (ARCHITECTURE.md): length positive when lengthening, force positive when
    contracting; a counter-clockwise loop in the (L, F) plane gives ``W > 0`` (the muscle
    does work on its surroundings).
    """
    L = np.asarray(length, dtype=float)
    F = np.asarray(force, dtype=float)
    if L.shape != F.shape or L.ndim != 1:
        raise ValueError(f"length and force must be 1-D of equal size, got {L.shape} and {F.shape}")
    if L.size < 2:
        raise ValueError("a loop needs at least two samples")
    check.finite_array(L, "length"), check.finite_array(F, "force")
    dL = np.roll(L, -1) - L
    F_mid = 0.5 * (np.roll(F, -1) + F)
    return float(-np.sum(F_mid * dL))


def pearson_r(a: ArrayLike, b: ArrayLike) -> float:
    """The standard Pearson correlation coefficient of two equally long samples.

    The Methods of the paper print the formula without the square roots in its
    denominator; this is the usual coefficient, bounded by ±1.
    """
    x = np.asarray(a, dtype=float).ravel()
    y = np.asarray(b, dtype=float).ravel()
    if x.shape != y.shape:
        raise ValueError(f"samples differ in size: {x.size} and {y.size}")
    check.nonempty(x, "a"), check.nonempty(y, "b")
    check.finite_array(x, "a"), check.finite_array(y, "b")
    dx = x - x.mean()
    dy = y - y.mean()
    denom = np.sqrt(np.sum(dx * dx) * np.sum(dy * dy))
    if denom == 0.0:
        raise ValueError("pearson_r is undefined for a constant sample")
    return float(np.sum(dx * dy) / denom)


def relative_rms_error(reference: ArrayLike, predicted: ArrayLike) -> float:
    """RMS of ``predicted - reference`` divided by the force range of ``reference``."""
    ref = np.asarray(reference, dtype=float)
    pred = np.asarray(predicted, dtype=float)
    span = float(np.ptp(ref))
    if span == 0.0:
        raise ValueError("the reference has zero range")
    return float(np.sqrt(np.mean((pred - ref) ** 2)) / span)
