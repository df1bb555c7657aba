"""Fourier decomposition of a cycle against L = ΔL·sin(ωt): ideal force and moduli per harmonic.

``F(φ) = F0 + ΔL Σ_k (E′_k sin kφ + E″_k cos kφ)`` (Methods A). E′_k is the storage and E″_k
the loss modulus of harmonic k (force per unit length amplitude).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..core import argcheck as check


@dataclass(frozen=True)
class Moduli:
    """Ideal force ``f0`` and per-harmonic ``storage``/``loss`` moduli at ``amplitude`` ΔL."""

    f0: float
    storage: np.ndarray
    loss: np.ndarray
    amplitude: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "storage", np.atleast_1d(np.asarray(self.storage, float)))
        object.__setattr__(self, "loss", np.atleast_1d(np.asarray(self.loss, float)))
        if self.storage.shape != self.loss.shape:
            raise ValueError("storage and loss need one value per harmonic each")

    @property
    def harmonics(self) -> int:
        return self.storage.size

    def force(self, phase: ArrayLike) -> np.ndarray:
        """The inverse map: force on the given phases (radians)."""
        phi = np.asarray(phase, dtype=float)
        k = np.arange(1, self.harmonics + 1)
        kp = np.multiply.outer(phi, k)
        return self.f0 + self.amplitude * (np.sin(kp) @ self.storage + np.cos(kp) @ self.loss)

    def scaled(self, amplitude: float) -> Moduli:
        """The same moduli at another amplitude: the linear-rheology extrapolation."""
        return Moduli(self.f0, self.storage, self.loss, amplitude)


def fourier_moduli(phase: ArrayLike, force: ArrayLike, amplitude: float,
                   harmonics: int = 1) -> Moduli:
    """Least-squares fit of ``F0`` and ``E′_k, E″_k`` (k = 1..harmonics) to one cycle.

    On a uniform phase grid covering one cycle this equals the discrete Fourier
    coefficients; it also accepts non-uniform samples. ``amplitude`` is ΔL (> 0).
    """
    phi = np.asarray(phase, dtype=float)
    F = np.asarray(force, dtype=float)
    harmonics = check.count(harmonics, "harmonics")
    if not check.finite(amplitude, "amplitude") > 0:
        raise ValueError(f"amplitude must be > 0, got {amplitude}")
    check.finite_array(phi, "phase"), check.finite_array(F, "force")
    if phi.shape != F.shape or phi.ndim != 1:
        raise ValueError("phase and force must be 1-D of equal size")
    if phi.size < 2 * harmonics + 1:
        raise ValueError(f"{phi.size} samples cannot determine {2 * harmonics + 1} coefficients")
    k = np.arange(1, harmonics + 1)
    kp = np.multiply.outer(phi, k)
    design = np.hstack([np.ones((phi.size, 1)), amplitude * np.sin(kp), amplitude * np.cos(kp)])
    coef, *_ = np.linalg.lstsq(design, F, rcond=None)
    return Moduli(float(coef[0]), coef[1:harmonics + 1], coef[harmonics + 1:], amplitude)
