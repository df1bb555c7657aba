"""Idealized tunable elements and the Maxwell body (Figs 2–3, Methods B)."""

import numpy as np
import pytest

from hybridloop import ConstantStimulus, PulseTrain, SineLength
from hybridloop.loops.splice import splice
from hybridloop.models.materials import (
    ElementState,
    LinearState,
    TunableMaterial,
    maxwell_moduli,
    nyquist_frequencies,
)


def test_element_basis_moduli():
    length = SineLength(0.5, 2.0, offset=0.3)
    basis = ElementState(stiffness=2.0, neutral_length=0.1, viscosity=0.7, force=1.0).basis(
        length)
    assert basis.f0 == pytest.approx(1.0 + 2.0 * 0.2)
    assert basis.storage == pytest.approx(2.0)
    assert basis.loss == pytest.approx(0.7 * 2.0)
    assert basis.loop(2048).net_work == pytest.approx(-np.pi * 1.4 * 0.25, rel=1e-4)


def test_time_domain_switching_equals_the_splice():
    length = SineLength(1.0, 1.0)
    material = TunableMaterial(ElementState(1.0, 0.0, 0.6, 1.0), ElementState(0.3, 0.6, 0.15, 0))
    phi_a, phi_b = np.radians(30), np.radians(225)
    stim = PulseTrain(1.0, 0.0, phi_a, phi_b, 1.0)
    n = 720
    trace = material.simulate(length, stim, t_stop=4 * np.pi, dt=2 * np.pi / n)
    simulated = trace.loop(1.0, 1, n)
    spliced = splice(*material.bases(length), phi_a, phi_b, n=n)
    # equal except within one sample of the two jumps
    close = np.isclose(simulated.force, spliced.force, atol=1e-9)
    assert close.sum() >= n - 4


def test_constant_stimulus_mixes_states_linearly():
    length = SineLength(1.0, 1.0)
    m = TunableMaterial(LinearState(1.0, 1.0, 0.5), LinearState(0.0, 0.0, 0.0))
    trace = m.simulate(length, ConstantStimulus(0.25), t_stop=2 * np.pi, dt=0.01)
    np.testing.assert_allclose(trace.force, 0.25 * (1 + np.sin(trace.t) + 0.5 * np.cos(trace.t)))


def test_maxwell_moduli_closed_form_and_semicircle():
    w = np.array([0.1, 1.0, 10.0])
    es, el = maxwell_moduli(w)
    np.testing.assert_allclose(es, w**2 / (w**2 + 1))
    np.testing.assert_allclose(el, w / (w**2 + 1))
    np.testing.assert_allclose((es - 0.5) ** 2 + el**2, 0.25)
    es2, el2 = maxwell_moduli(w, stiffness=2.0, viscosity=4.0)
    np.testing.assert_allclose(es2, 2.0 * (2 * w) ** 2 / (1 + (2 * w) ** 2))
    np.testing.assert_allclose(el2, 2.0 * 2 * w / (1 + (2 * w) ** 2))


def test_nyquist_frequencies_are_evenly_spread_on_the_semicircle():
    es, el = maxwell_moduli(nyquist_frequencies(6))
    angles = np.arctan2(el, es - 0.5)
    np.testing.assert_allclose(np.diff(angles), np.diff(angles)[0])
    assert angles.min() > 0 and angles.max() < np.pi
