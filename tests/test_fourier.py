"""Fourier moduli: recovery of known coefficients and the inverse map."""

import numpy as np
import pytest

from hybridloop.loops.basis import EllipticBasis, HarmonicBasis, SampledBasis
from hybridloop.loops.fourier import Moduli, fourier_moduli


def test_recovers_known_moduli_on_a_uniform_grid():
    phi = 2 * np.pi * np.arange(128) / 128
    true = Moduli(0.7, [1.2, -0.3, 0.05], [0.4, 0.2, -0.1], amplitude=0.5)
    got = fourier_moduli(phi, true.force(phi), 0.5, harmonics=3)
    assert got.f0 == pytest.approx(0.7)
    np.testing.assert_allclose(got.storage, true.storage, atol=1e-12)
    np.testing.assert_allclose(got.loss, true.loss, atol=1e-12)


def test_non_uniform_samples_and_the_inverse():
    rng = np.random.default_rng(0)
    phi = np.sort(rng.uniform(0, 2 * np.pi, 40))
    force = 1.0 + 2.0 * (0.8 * np.sin(phi) + 0.3 * np.cos(phi))
    m = fourier_moduli(phi, force, 2.0)
    assert (m.f0, m.storage[0], m.loss[0]) == pytest.approx((1.0, 0.8, 0.3))
    np.testing.assert_allclose(m.force(phi), force, atol=1e-12)


def test_scaling_to_another_amplitude_keeps_moduli():
    m = Moduli(0.1, [1.0], [0.5], amplitude=0.2).scaled(1.0)
    assert m.force(np.pi / 2) == pytest.approx(0.1 + 1.0)


def test_basis_loops_agree_with_their_moduli():
    phi = 2 * np.pi * np.arange(64) / 64
    e = EllipticBasis(0.3, 1.1, 0.4, amplitude=0.8)
    m = e.moduli(harmonics=2)
    assert (m.f0, m.storage[0], m.loss[0]) == pytest.approx((0.3, 1.1, 0.4))
    assert abs(m.storage[1]) < 1e-12
    h = HarmonicBasis.from_moduli(m)
    np.testing.assert_allclose(h.force(phi), e.force(phi), atol=1e-12)
    s = SampledBasis(tuple(phi), tuple(e.force(phi)), 0.8)
    assert s.moduli().storage[0] == pytest.approx(1.1, rel=1e-3)
    assert float(s.force(2 * np.pi + phi[3])) == pytest.approx(e.force(phi[3]))


def test_too_few_samples_is_an_error():
    with pytest.raises(ValueError, match="cannot determine"):
        fourier_moduli([0.0, 1.0], [1.0, 2.0], 1.0, harmonics=1)
