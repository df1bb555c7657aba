"""The shape space of spliced loops (paper eqs. 3–9 and Methods A).

Nondimensional loop of a protocol that switches state B → A at φ_A and back at φ_B:
``ℓ = sin φ``, ``f = 1 + Δe′ sin φ + Δe″ cos φ`` inside the window, 0 outside, with
``Δe′ = ΔL(E′_A − E′_B)/(F_A0 − F_B0)`` and ``Δe″ = ΔL(E″_A − E″_B)/(F_A0 − F_B0)``.
Work terms: ``w0 = ℓ_A − ℓ_B``, ``w′ = ½Δe′(ℓ_A² − ℓ_B²)``, ``w″ = −Δe″β`` with
``β = ∫ cos²φ dφ`` over the window, ``w_n = w0 + w′ + w″``; coordinates ``x = w′/w0``,
``y = w″/w0``; dimensional ``W_n = w_n ΔL (F_A0 − F_B0) − π E″_B ΔL²``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..core.errors import DegenerateProtocolError
from ..core.phase import phase_grid
from ..core.protocol import in_window, window_bounds
from ..core.trace import Loop
from .fourier import Moduli

_EPS = 1e-12


@dataclass(frozen=True)
class SwitchingWindow:
    """The switching window [φ_A, φ_B) and its shape factors ℓ_A = sin φ_A, ℓ_B = sin φ_B, β."""

    phi_a: float
    phi_b: float
    l_a: float
    l_b: float
    beta: float

    @classmethod
    def of(cls, phi_a: float, phi_b: float) -> SwitchingWindow:
        start, stop = window_bounds(phi_a, phi_b)
        if np.isclose(np.mod(phi_a - phi_b + np.pi, 2 * np.pi) - np.pi, 0.0, atol=1e-12):
            raise DegenerateProtocolError(
                "phi_a equals phi_b: the stimulus window is empty, so beta = 0 and no "
                "switching work is done")
        beta = 0.5 * (stop - start) + 0.25 * (np.sin(2 * stop) - np.sin(2 * start))
        return cls(phi_a, phi_b, float(np.sin(phi_a)), float(np.sin(phi_b)), float(beta))

    @property
    def w0(self) -> float:
        return self.l_a - self.l_b

    def require_coordinates(self) -> None:
        """Raise unless (w′/w0, w″/w0) determine (Δe′, Δe″) for this protocol."""
        if abs(self.w0) < _EPS:
            raise DegenerateProtocolError(
                f"l_a = l_b = {self.l_a:.6g} (sin phi_a = sin phi_b): the ideal-force work w0 "
                "is zero, so the coordinates w'/w0 and w''/w0 are undefined")
        if abs(self.l_a + self.l_b) < _EPS:
            raise DegenerateProtocolError(
                "l_a + l_b = 0 (phi_b = phi_a + pi or phi_b = -phi_a, e.g. the printed Methods B "
                "protocol pi/6, 7pi/6): w'/w0 = de'(l_a + l_b)/2 vanishes for every de', so the "
                "storage coordinate is singular; use e.g. phi_b = 5pi/4 as in the Fig 3 caption")


@dataclass(frozen=True)
class ShapeCoordinates:
    """A spliced loop's place in the shape space; phases in radians."""

    de_storage: float
    de_loss: float
    phi_a: float
    phi_b: float
    l_a: float
    l_b: float
    beta: float
    w0: float
    w_storage: float
    w_loss: float
    w_net: float
    x: float
    y: float

    def loop(self, n: int = 256) -> Loop:
        """The nondimensional loop (ℓ = sin φ, f of eq. 4) on ``n`` uniform phases."""
        return nondimensional_loop(self.de_storage, self.de_loss, self.phi_a, self.phi_b, n)


def shape_coordinates(de_storage: float, de_loss: float, phi_a: float,
                      phi_b: float) -> ShapeCoordinates:
    """Shape-space coordinates from the moduli differences and the protocol (radians).

    Raises ``DegenerateProtocolError`` for φ_A = φ_B (β = 0), ℓ_A = ℓ_B (w0 = 0) and
    ℓ_A + ℓ_B = 0 (the storage axis is singular).
    """
    p = SwitchingWindow.of(phi_a, phi_b)
    p.require_coordinates()
    w_storage = 0.5 * de_storage * (p.l_a**2 - p.l_b**2)
    w_loss = -de_loss * p.beta
    return ShapeCoordinates(de_storage, de_loss, phi_a, phi_b, p.l_a, p.l_b, p.beta, p.w0,
                            w_storage, w_loss, p.w0 + w_storage + w_loss,
                            w_storage / p.w0, w_loss / p.w0)


def moduli_from_coordinates(x: float, y: float, phi_a: float,
                            phi_b: float) -> tuple[float, float]:
    """The inverse map: (w′/w0, w″/w0) plus the protocol → (Δe′, Δe″)."""
    p = SwitchingWindow.of(phi_a, phi_b)
    p.require_coordinates()
    return 2.0 * x / (p.l_a + p.l_b), -y * p.w0 / p.beta


def from_coordinates(x: float, y: float, phi_a: float, phi_b: float) -> ShapeCoordinates:
    """The shape point with coordinates (x, y) for this protocol (inverse then forward)."""
    return shape_coordinates(*moduli_from_coordinates(x, y, phi_a, phi_b), phi_a, phi_b)


def nondimensional_loop(de_storage: float, de_loss: float, phi_a: float, phi_b: float,
                        n: int = 256) -> Loop:
    """ℓ = sin φ and f = 1 + Δe′ sin φ + Δe″ cos φ inside the window, 0 outside (eq. 4)."""
    phi = phase_grid(n)
    on = in_window(phi, phi_a, phi_b)
    f = np.where(on, 1.0 + de_storage * np.sin(phi) + de_loss * np.cos(phi), 0.0)
    return Loop(phi, np.sin(phi), f, {"activation": on.astype(float)})


@dataclass(frozen=True)
class DimensionalShape:
    """Shape coordinates of a dimensional protocol and its net work W_n (eq. 9)."""

    coordinates: ShapeCoordinates
    force_scale: float
    amplitude: float
    W_n: float


def shape_from_moduli(F_A0: float, F_B0: float, E_storage_A: float, E_storage_B: float,
                      E_loss_A: float, E_loss_B: float, dL: float, phi_a: float,
                      phi_b: float) -> DimensionalShape:
    """Shape coordinates and net work from the two states' ideal forces and moduli."""
    scale = F_A0 - F_B0
    if abs(scale) < _EPS:
        raise DegenerateProtocolError("F_A0 = F_B0: the force scale F_A0 - F_B0 of the shape "
                                      "space is zero")
    coords = shape_coordinates(dL * (E_storage_A - E_storage_B) / scale,
                               dL * (E_loss_A - E_loss_B) / scale, phi_a, phi_b)
    W_n = coords.w_net * dL * scale - np.pi * E_loss_B * dL**2
    return DimensionalShape(coords, scale, dL, float(W_n))


@dataclass(frozen=True)
class HarmonicShape:
    """Methods A: per-harmonic shape factors α_k, β_k and work terms w′_k, w″_k (k = 1..K)."""

    alpha: np.ndarray
    beta: np.ndarray
    w0: float
    w_storage: np.ndarray
    w_loss: np.ndarray
    w_net: float


def harmonic_factors(phi_a: float, phi_b: float, harmonics: int) -> tuple[np.ndarray, np.ndarray]:
    """α_k = ∫ sin kφ cos φ dφ and β_k = ∫ cos kφ cos φ dφ over the window, k = 1..K."""
    SwitchingWindow.of(phi_a, phi_b)
    start, stop = window_bounds(phi_a, phi_b)
    k = np.arange(1, harmonics + 1, dtype=float)
    return (0.5 * (_int_sin(k + 1, start, stop) + _int_sin(k - 1, start, stop)),
            0.5 * (_int_cos(k + 1, start, stop) + _int_cos(k - 1, start, stop)))


def _int_sin(m: np.ndarray, a: float, b: float) -> np.ndarray:
    safe = np.where(m == 0, 1.0, m)
    return np.where(m == 0, 0.0, (np.cos(safe * a) - np.cos(safe * b)) / safe)


def _int_cos(m: np.ndarray, a: float, b: float) -> np.ndarray:
    safe = np.where(m == 0, 1.0, m)
    return np.where(m == 0, b - a, (np.sin(safe * b) - np.sin(safe * a)) / safe)


def harmonic_shape(de_storage: ArrayLike, de_loss: ArrayLike, phi_a: float,
                   phi_b: float) -> HarmonicShape:
    """Work terms of a spliced loop whose A − B difference has K harmonics."""
    des = np.atleast_1d(np.asarray(de_storage, dtype=float))
    del_ = np.atleast_1d(np.asarray(de_loss, dtype=float))
    if des.shape != del_.shape:
        raise ValueError("de_storage and de_loss need one value per harmonic each")
    alpha, beta = harmonic_factors(phi_a, phi_b, des.size)
    w0 = SwitchingWindow.of(phi_a, phi_b).w0
    w_s, w_l = -des * alpha, -del_ * beta
    return HarmonicShape(alpha, beta, w0, w_s, w_l, float(w0 + w_s.sum() + w_l.sum()))


def splice_net_work(moduli_a: Moduli, moduli_b: Moduli, phi_a: float, phi_b: float) -> float:
    """Net work of the instantaneous splice of two basis loops given by their moduli.

    ``W = ΔL ΔF_0 w_0 − ΔL² Σ_k (ΔE′_k α_k + ΔE″_k β_k) − π ΔL² E″_B,1``: eq. 9 with Methods
    A multiplied out, so it stays finite where the shape coordinates do not exist
    (F_A0 = F_B0, ℓ_A = ±ℓ_B). Both moduli must share ΔL and their number of harmonics.
    """
    if moduli_a.harmonics != moduli_b.harmonics or moduli_a.amplitude != moduli_b.amplitude:
        raise ValueError("the two basis loops need the same amplitude and harmonics")
    dL = moduli_a.amplitude
    alpha, beta = harmonic_factors(phi_a, phi_b, moduli_a.harmonics)
    d_storage = moduli_a.storage - moduli_b.storage
    d_loss = moduli_a.loss - moduli_b.loss
    return float(dL * (moduli_a.f0 - moduli_b.f0) * SwitchingWindow.of(phi_a, phi_b).w0
                 - dL**2 * np.sum(d_storage * alpha + d_loss * beta)
                 - np.pi * dL**2 * moduli_b.loss[0])
