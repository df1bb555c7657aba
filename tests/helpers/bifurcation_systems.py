"""Textbook systems with known bifurcations, built from the project's switched-system parts.

- ``duffing_family``: the forced Duffing oscillator ``x'' + δx' + αx + βx³ = γ cos ωt``
  (one smooth ``FunctionMode``), continued in ω; its folds are checked against a
  many-harmonic harmonic balance (``harmonic_balance_folds``).
- ``ball_family``: a ball bouncing on a table ``s(t) = A sin ωt`` under gravity ``g`` with
  restitution ``e`` (a ``StateGuard`` with an impact reset), continued in the table
  acceleration ``Γ = Aω²/g``. Its period-1 orbit is born in a fold at
  ``Γ = π(1−e)/(1+e)`` and period-doubles at
  ``Γ² = (π(1−e)/(1+e))² + (2(1+e²)/(1+e)²)²`` (Tufillaro, Mello, Choi & Albano 1986,
  "Period doubling boundaries of a bouncing ball", J. Physique 47, 1477; derived again in
  docs/continuation.md).
"""

from __future__ import annotations

import math

import numpy as np

from hybridloop.core.protocol import IsometricLength
from hybridloop.switched.jumps import UserJump
from hybridloop.switched.modes import FunctionMode
from hybridloop.switched.sensitivity import Family
from hybridloop.switched.system import StateGuard, SwitchedSystem


def duffing_system(omega: float, delta: float, alpha: float, beta: float,
                   gamma: float) -> SwitchedSystem:
    def rhs(t, x, L, v):
        return [x[1], gamma * math.cos(omega * t) - delta * x[1] - alpha * x[0]
                - beta * x[0] ** 3]

    def jac(t, x, L, v):
        return [[0.0, 1.0], [-alpha - 3 * beta * x[0] ** 2, -delta]]

    mode = FunctionMode("duffing", 2, rhs, lambda t, x, L, v: x[0], jac)
    return SwitchedSystem({"duffing": mode}, IsometricLength(0.0, omega))


def duffing_family(delta: float, alpha: float, beta: float, gamma: float) -> Family:
    return Family(lambda w: duffing_system(w, delta, alpha, beta, gamma), lambda w: 0.0,
                  "omega")


def _hb_residual(c, omega, delta, alpha, beta, gamma, n_harm, m=64):
    """Galerkin residual on the odd harmonics 1, 3, ..., 2N−1 (collocation on m points)."""
    theta = 2 * np.pi * np.arange(m) / m
    k = 2 * np.arange(n_harm) + 1
    a, b = c[:n_harm], c[n_harm:2 * n_harm]
    cos, sin = np.cos(np.outer(theta, k)), np.sin(np.outer(theta, k))
    x = cos @ a + sin @ b
    xd = omega * (-sin @ (k * a) + cos @ (k * b))
    xdd = -omega**2 * (cos @ (k**2 * a) + sin @ (k**2 * b))
    r = xdd + delta * xd + alpha * x + beta * x**3 - gamma * np.cos(theta)
    return np.concatenate([cos.T @ r, sin.T @ r]) * (2.0 / m)


def _hb_solve(phase, guess, params, n_harm):
    """Harmonic balance with the fundamental's lag fixed: unknowns the harmonics and ω."""
    from scipy.optimize import root

    def eqs(z):
        c, omega = z[:-1], z[-1]
        return np.append(_hb_residual(c, omega, *params, n_harm),
                         c[0] * math.sin(phase) - c[n_harm] * math.cos(phase))

    z = root(eqs, guess, method="hybr", tol=1e-14).x
    assert np.max(np.abs(eqs(z))) < 1e-11
    return z


def harmonic_balance_folds(delta, alpha, beta, gamma, n_harm=7, steps=300):
    """(ω of the lower fold, ω of the upper fold) of the hardening Duffing response.

    The harmonic-balance curve is a graph over the lag φ of the fundamental behind the
    forcing (0 far below resonance, π far above), so the folds are the extrema of ω(φ):
    the curve is followed from φ ≈ 0 with warm starts, then each extremum is polished by
    bounded scalar minimisation.
    """
    from scipy.optimize import minimize_scalar

    params = (delta, alpha, beta, gamma)
    omega0, amp = 0.9 * math.sqrt(alpha), 0.0
    for _ in range(50):  # the first-order amplitude at omega0 (a contraction below resonance)
        amp = gamma / math.hypot(alpha + 0.75 * beta * amp**2 - omega0**2, delta * omega0)
    lag0 = math.atan2(delta * omega0, alpha + 0.75 * beta * amp**2 - omega0**2)
    z = np.zeros(2 * n_harm + 1)
    z[0], z[n_harm], z[-1] = amp * math.cos(lag0), amp * math.sin(lag0), omega0
    phases = np.linspace(lag0, math.pi - 0.3, steps)
    curve = []
    for phase in phases:
        z = _hb_solve(phase, z, params, n_harm)
        curve.append(z)
    omegas = np.array([c[-1] for c in curve])

    def omega_at(phase):
        near = curve[int(np.argmin(np.abs(phases - phase)))]
        return _hb_solve(phase, near, params, n_harm)[-1]

    k_hi = int(np.argmax(omegas[:-1]))
    k_lo = k_hi + int(np.argmin(omegas[k_hi:]))
    high = minimize_scalar(lambda ph: -omega_at(ph), bounds=(phases[k_hi - 1], phases[k_hi + 1]),
                           method="bounded", options={"xatol": 1e-10})
    low = minimize_scalar(omega_at, bounds=(phases[k_lo - 1], phases[k_lo + 1]),
                          method="bounded", options={"xatol": 1e-10})
    return float(low.fun), float(-high.fun)


def ball_system(gamma_table: float, e: float, g: float = 1.0,
                omega: float = 2 * np.pi) -> SwitchedSystem:
    amp = gamma_table * g / omega**2

    def impact(t, x):
        return np.array([x[0], (1 + e) * amp * omega * math.cos(omega * t) - e * x[1]])

    mode = FunctionMode("flight", 2, lambda t, x, L, v: [x[1], -g], lambda t, x, L, v: 0.0,
                        lambda t, x, L, v: [[0.0, 1.0], [0.0, 0.0]])
    guard = StateGuard(lambda t, y: y[0] - amp * math.sin(omega * t), direction=-1.0,
                       jump=UserJump(impact, lambda t, x: np.array([[1.0, 0.0], [0.0, -e]])),
                       name="impact", gradient=lambda t, y: np.array([1.0, 0.0]))
    return SwitchedSystem({"flight": mode}, IsometricLength(0.0, omega), guards=(guard,))


def ball_family(e: float, g: float = 1.0, omega: float = 2 * np.pi,
                section: float = np.pi) -> Family:
    return Family(lambda p: ball_system(p, e, g, omega), lambda p: section, "Gamma")


def ball_period_one(gamma_table: float, e: float, g: float = 1.0, omega: float = 2 * np.pi,
                    section: float = np.pi, stable: bool = True) -> np.ndarray:
    """The closed-form period-1 orbit's state on the section (impacts once per cycle)."""
    T = 2 * np.pi / omega
    amp = gamma_table * g / omega**2
    theta = math.acos(math.pi * (1 - e) / ((1 + e) * gamma_table)) * (1 if stable else -1)
    v_plus = g * T / 2
    tau = ((section - theta) / omega) % T
    y_i = amp * math.sin(theta)
    return np.array([y_i + v_plus * tau - g * tau**2 / 2, v_plus - g * tau])


def ball_fold(e: float) -> float:
    return math.pi * (1 - e) / (1 + e)


def ball_period_doubling(e: float) -> float:
    return math.hypot(math.pi * (1 - e) / (1 + e), 2 * (1 + e * e) / (1 + e) ** 2)
