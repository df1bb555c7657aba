"""Instantaneous and interpolated splices (eqs. 1, 2 and 10)."""

import numpy as np
import pytest

from hybridloop.loops.basis import EllipticBasis
from hybridloop.loops.splice import interpolated_splice, splice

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


def test_constant_activation_mixes_the_work_of_the_two_bases():
    # W(a F_A + (1 − a) F_B) = −π ΔL² (a E″_A + (1 − a) E″_B): the ideal forces and storage
    # moduli do no work over a whole cycle
    for a in (0.0, 0.3, 1.0):
        loop = interpolated_splice(A, B, np.full(2048, a))
        assert loop.net_work == pytest.approx(-np.pi * (a * A.loss + (1 - a) * B.loss), rel=1e-5)


def test_bases_of_different_amplitude_are_refused():
    with pytest.raises(ValueError, match="amplitude"):
        splice(A, EllipticBasis(0, 0, 0, amplitude=2.0), 0.0, 1.0)
