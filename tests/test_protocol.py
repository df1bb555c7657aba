"""Protocols: switching-plane crossing times and pulse-train windows."""

import math

import numpy as np
import pytest

from hybridloop import PulseTrain
from hybridloop.core.protocol import phase_crossings


def test_phase_crossings_are_the_solutions_of_omega_t_equal_phase_mod_2pi():
    omega, phi = 2.0, math.radians(300)
    times = phase_crossings(phi, omega, 0.0, 10.0)
    np.testing.assert_allclose(times, (phi + 2 * np.pi * np.arange(times.size)) / omega)
    assert times[-1] < 10.0 <= times[-1] + np.pi
    # half-open: a crossing at t_start is in, one at t_stop is out
    assert phase_crossings(phi, omega, times[1], times[2]).tolist() == [pytest.approx(times[1])]


def test_pulse_train_switches_alternate_on_and_off():
    stim = PulseTrain(1.0, 0.0, math.radians(300), math.radians(40), omega=1.0)
    times = stim.switch_times(0.0, 4 * np.pi)
    assert times.size == 4
    before = stim(times - 1e-6)
    after = stim(times + 1e-6)
    assert np.all(before != after), "the stimulus jumps at every switch time"
    np.testing.assert_array_equal(after, [0.0, 1.0, 0.0, 1.0])  # off at 40°, on at 300°
