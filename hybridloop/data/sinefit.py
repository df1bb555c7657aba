"""Least-squares fit of ``y ≈ c + s·sin(ωt) + k·cos(ωt)`` at a known ω.

By the 3×3 normal equations of a (3 × n) design ``D``: ``(D Dᵀ) coef = D y``, a handful
of NumPy calls whatever n, so fitting each of thousands of cycles, or a long recording at
trial frequencies, costs little more than its samples. ``y`` is centred first to keep the
normal equations well scaled.
"""

from __future__ import annotations

import numpy as np


def sine_coefficients(t: np.ndarray, y: np.ndarray, omega: float
                      ) -> tuple[float, float, float, float]:
    """``(c, s, k, residual)``: the least-squares coefficients and the sum of squared
    residuals of ``y − c − s·sin(ωt) − k·cos(ωt)``."""
    mean = float(np.mean(y))
    yc = y - mean
    design = np.empty((3, t.size))
    design[0] = 1.0
    np.multiply(omega, t, out=design[2])
    np.sin(design[2], out=design[1])
    np.cos(design[2], out=design[2])
    rhs = design @ yc
    gram = design @ design.T
    try:
        coef = np.linalg.solve(gram, rhs)
    except np.linalg.LinAlgError:  # too few samples for three coefficients
        coef = np.linalg.lstsq(gram, rhs, rcond=None)[0]
    residual = float(yc @ yc - coef @ rhs)
    return float(coef[0] + mean), float(coef[1]), float(coef[2]), max(residual, 0.0)
