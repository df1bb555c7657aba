"""The Hill-type model of Methods E, its corrected formulas and its activation dynamics."""

import math

import numpy as np
import pytest

from hybridloop.core.protocol import IsometricLength, PulseTrain, SineLength, SpikeTrain
from hybridloop.loops.splice import splice
from hybridloop.models.hill import (
    HillModel,
    HillState,
    force_length,
    force_velocity,
    hill_force,
    passive_compression,
    recruitment,
    twitch,
    unit_peak_c,
)
from hybridloop.switched.batch import periodic_orbits
from hybridloop.switched.poincare import find_orbit

FIG_S1 = SineLength(0.15, 1.5 * np.pi, 1.0)  # l(t) = 1 + 0.15 sin(3πt/2)
PHI_A, PHI_B = math.asin(0.5), math.asin(0.4) + math.pi


def test_recruitment_is_zero_without_activation_and_saturates():
    l = np.linspace(0.8, 1.2, 9)
    assert np.all(recruitment(0.0, l) == 0.0)  # the printed formula would give 1 − e
    assert np.all(recruitment(20.0, l) > 1 - 1e-12)
    a = np.linspace(0, 3, 50)
    assert np.all(np.diff(recruitment(a, 1.0)) > 0)


def test_thick_filament_compression_vanishes_at_its_rest_length():
    assert passive_compression(0.79) == pytest.approx(0.0, abs=1e-15)
    assert passive_compression(0.7) < 0 < passive_compression(0.9)  # resists compression
    assert passive_compression(3.0) == pytest.approx(0.02, rel=1e-6)


def test_force_length_and_force_velocity_shapes():
    assert force_length(1.0) == pytest.approx(1.0)
    assert force_length(0.8) < 1 and force_length(1.2) < 1
    l = np.array([0.85, 1.0, 1.15])
    assert np.allclose(force_velocity(l, 0.0), 1.0)
    assert np.all(force_velocity(l, -0.5) < 1.0)  # shortening (v = dl/dt < 0) weakens
    assert np.all(force_velocity(l, 0.5) > 1.0)  # lengthening strengthens
    eps = 1e-9
    assert np.allclose(force_velocity(l, eps), force_velocity(l, -eps), atol=1e-8)
    # tension sign: active muscle at optimal length pulls (F > 0, contracting)
    assert hill_force(1.0, 1.0, 0.0) > 0.4


def test_unit_peak_twitch_and_the_papers_fitted_constants():
    c = unit_peak_c(3, 13.2)
    t = np.linspace(0, 200, 20001)
    assert twitch(t, c, 3, 13.2).max() == pytest.approx(1.0, rel=1e-6)
    assert t[np.argmax(twitch(t, c, 3, 13.2))] == pytest.approx(3 * 13.2, abs=0.02)
    # Methods C: c = 3.39e-4, k = 2.99, τ = 13.2 ms scale the twitch to peak 1 (to 1 %)
    assert (3.39e-4 * twitch(t, 1.0, 2.99, 13.2)).max() == pytest.approx(1.0, abs=0.015)


@pytest.mark.slow
def test_the_twitch_cascade_is_the_impulse_response_c_t_k_exp():
    for k in (0, 3):
        model = HillModel(HillState(1.0), HillState(0.0), dynamics="twitch", twitch_stages=k,
                          twitch_tau=0.0132)
        omega = 2 * np.pi / 0.4
        trace = model.simulate(IsometricLength(1.0, omega), SpikeTrain(0.0, 1, 0.02, omega),
                               t_stop=0.3, dt=2e-4)
        expected = twitch(trace.t, model.c, k, 0.0132)
        peak = expected.max()
        assert np.abs(trace.extra["activation"] - expected).max() < 1e-6 * max(peak, 1)
        if k:
            assert peak == pytest.approx(1.0, rel=1e-3)


@pytest.mark.slow
def test_instant_activation_gives_exactly_the_splice_of_the_basis_loops():
    model = HillModel(HillState(1.0), HillState(0.5))
    stim = PulseTrain(1.0, 0.0, PHI_A, PHI_B, FIG_S1.omega)
    trace = model.simulate(FIG_S1, stim, t_stop=2 * FIG_S1.period, dt=FIG_S1.period / 400)
    cycle = trace.window(FIG_S1.period, 2 * FIG_S1.period + 1e-9)
    a = np.where(stim(cycle.t) > 0.5, 1.0, 0.5)  # the state the protocol asks for
    expected = hill_force(a, cycle.length, FIG_S1.velocity(cycle.t))
    assert np.abs(cycle.force - expected).max() < 1e-12
    basis_a, basis_b = model.bases(FIG_S1, n=2**15)
    spliced = splice(basis_a, basis_b, PHI_A, PHI_B, n=2**15, offset=1.0)
    _, (w,) = periodic_orbits([model.system(FIG_S1, stim)], 0.0, steps_per_cycle=2048)
    assert w == pytest.approx(spliced.net_work, abs=2e-5)  # trapezoid error at the jumps
    assert w < 0 and basis_a.loop(512).net_work < basis_b.loop(512).net_work < 0


def test_first_order_activation_multiplier_and_fast_limit():
    stim = PulseTrain(1.0, 0.0, PHI_A, PHI_B, FIG_S1.omega)
    tau_a, tau_b = 0.05, 0.2
    model = HillModel(HillState(1.0, tau_a), HillState(0.5, tau_b), dynamics="first-order",
                      jump="identity")
    system = model.system(FIG_S1, stim)
    res = find_orbit(system, PHI_A, model.initial_state(system), dt=FIG_S1.period / 400)
    t_a = (PHI_B - PHI_A) / FIG_S1.omega
    expected = math.exp(-t_a / tau_a - (FIG_S1.period - t_a) / tau_b)
    assert res.multipliers[0].real == pytest.approx(expected, rel=1e-9)
    fast = HillModel(HillState(1.0, 1e-4), HillState(0.5, 1e-4), dynamics="first-order",
                     jump="identity")
    instant = HillModel(HillState(1.0), HillState(0.5))
    _, works = periodic_orbits([fast.system(FIG_S1, stim), ], 0.0, steps_per_cycle=8192)
    _, exact = periodic_orbits([instant.system(FIG_S1, stim)], 0.0, steps_per_cycle=8192)
    assert works[0] == pytest.approx(exact[0], abs=2e-4)
    assert abs(res.work - exact[0]) > 1e-3  # a 50–200 ms lag changes the loop
