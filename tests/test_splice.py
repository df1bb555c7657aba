"""Instantaneous and interpolated splices (eqs. 1, 2 and 10)."""

import numpy as np
import pytest

from hybridloop._basis import EllipticBasis
from hybridloop._splice import interpolated_splice, phase_grid, splice

A = EllipticBasis(1.0, 1.0, 0.5)
B = EllipticBasis(0.0, 0.4, 0.2)


def test_splice_takes_a_inside_the_window_and_b_outside():
    loop = splice(A, B, np.radians(60.5), np.radians(250.5), n=360)
    deg = np.degrees(loop.phase)
    inside = (deg > 60.5) & (deg < 250.5)
    np.testing.assert_allclose(loop.force[inside], A.force(loop.phase[inside]))
    np.testing.assert_allclose(loop.force[~inside], B.force(loop.phase[~inside]))
    np.testing.assert_allclose(loop.length, np.sin(loop.phase))


def test_window_with_phi_a_above_phi_b_wraps_through_360():
    loop = splice(A, B, np.radians(300.5), np.radians(40.5), n=360)
    deg = np.degrees(loop.phase)
    inside = (deg > 300.5) | (deg < 40.5)
    np.testing.assert_allclose(loop.force[inside], A.force(loop.phase[inside]))
    np.testing.assert_allclose(loop.force[~inside], B.force(loop.phase[~inside]))


def test_interpolated_splice_with_the_indicator_is_the_instantaneous_splice():
    phi_a, phi_b = 1.0, 4.0
    sharp = splice(A, B, phi_a, phi_b, n=256)
    smooth = interpolated_splice(A, B, sharp.extra["activation"])
    np.testing.assert_allclose(smooth.force, sharp.force)


def test_interpolated_splice_is_linear_in_the_activation():
    a = 0.5 * (1 + np.sin(phase_grid(128)))
    loop = interpolated_splice(A, B, a)
    phi = phase_grid(128)
    np.testing.assert_allclose(loop.force, a * A.force(phi) + (1 - a) * B.force(phi))
    assert interpolated_splice(A, B, np.ones(64)).net_work == pytest.approx(
        -np.pi * A.loss, rel=1e-2)


def test_bases_of_different_amplitude_are_refused():
    with pytest.raises(ValueError, match="amplitude"):
        splice(A, EllipticBasis(0, 0, 0, amplitude=2.0), 0.0, 1.0)
