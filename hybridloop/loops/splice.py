"""Splicing basis loops: instantaneous (eqs. 1–2) and interpolated (eq. 10) splices."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..core import argcheck as check
from ..core.phase import phase_grid
from ..core.protocol import in_window
from ..core.trace import Loop
from .basis import BasisLoop


def splice(basis_a: BasisLoop, basis_b: BasisLoop, phi_a: float, phi_b: float, n: int = 256,
           offset: float = 0.0) -> Loop:
    """The instantaneous splice: ``F_A`` for φ_A <= φ < φ_B (wrapping through 2π), else ``F_B``.

    Phases in radians. The loop is sampled on ``n`` uniform phases and its length is
    ``offset + ΔL sin φ`` with ΔL of ``basis_a``; the two bases must share ΔL.
    """
    n = check.count(n, "n", minimum=2)
    phi_a, phi_b = check.finite(phi_a, "phi_a"), check.finite(phi_b, "phi_b")
    _same_amplitude(basis_a, basis_b)
    phi = phase_grid(n)
    on = in_window(phi, phi_a, phi_b)
    force = np.where(on, basis_a.force(phi), basis_b.force(phi))
    return Loop(phi, offset + basis_a.amplitude * np.sin(phi), force,
                {"activation": on.astype(float)})


def interpolated_splice(basis_a: BasisLoop, basis_b: BasisLoop, activation: ArrayLike,
                        offset: float = 0.0) -> Loop:
    """``F = a·F_A + (1 − a)·F_B`` with ``a`` given on the uniform phase grid of its length.

    ``activation`` is ``a(t − t0)`` sampled at phases ``2πk/n`` (already shifted by the
    onset time), usually normalised to [0, 1].
    """
    _same_amplitude(basis_a, basis_b)
    a = np.asarray(activation, dtype=float)
    phi = phase_grid(a.size)
    force = a * basis_a.force(phi) + (1.0 - a) * basis_b.force(phi)
    return Loop(phi, offset + basis_a.amplitude * np.sin(phi), force, {"activation": a})


def _same_amplitude(a: BasisLoop, b: BasisLoop) -> None:
    if not np.isclose(a.amplitude, b.amplitude):
        raise ValueError(f"basis loops differ in amplitude ({a.amplitude} vs {b.amplitude}); "
                         "scale their moduli to one amplitude first")
