"""Periodic steady-state detection at a Poincaré section against statistical noise."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hybridloop.core.trace import Trace
from hybridloop.loops.steady import cycle_noise, detect_steady, transient_cycles

OMEGA = 2 * math.pi  # period 1


def _trace(cycles: int, relax: float = 0.0, tau: float = 1.0, sigma: float = 0.0,
           drift: float = 0.0, seed: int = 0, dt: float = 0.01) -> Trace:
    """force = 0.5 + 0.2 sin(ωt) + relax·e^{−t/τ} + drift·t + white noise σ."""
    rng = np.random.default_rng(seed)
    t = dt * np.arange(int(round(cycles / dt)) + 1)
    force = 0.5 + 0.2 * np.sin(OMEGA * t) + relax * np.exp(-t / tau) + drift * t
    force = force + sigma * rng.standard_normal(t.size)
    return Trace(t, np.sin(OMEGA * t), 0.0, force, extra={"attached": force / 2})


def test_noise_estimate_is_the_sample_noise():
    tr = _trace(20, sigma=0.01)
    assert cycle_noise(tr, OMEGA, "force", first_cycle=5) == pytest.approx(0.01, rel=0.1)


@pytest.mark.parametrize("seed", range(5))
def test_transient_ends_where_the_relaxation_sinks_into_the_noise(seed):
    # relaxation e^{−k} at cycle k falls below the 4σ band (σ = 0.01) after k ≈ 3.2
    st = detect_steady(_trace(16, relax=1.0, sigma=0.01, seed=seed), OMEGA)
    assert st.reached
    assert 3 <= st.transient <= 5
    assert transient_cycles(_trace(16, relax=1.0, sigma=0.01, seed=seed), OMEGA) == \
        st.transient


def test_stationary_run_has_no_transient():
    assert transient_cycles(_trace(12, sigma=0.01, seed=3), OMEGA) == 0


def test_noise_free_relaxation_uses_the_tolerance_floor():
    # e^{−k} < 1e−3 · max|y| (≈ 1.5e−3 here) from k = 7 on
    st = detect_steady(_trace(14, relax=1.0), OMEGA, rtol=1e-3)
    assert st.transient in (6, 7) and st.reached


def test_drift_is_not_a_steady_state():
    st = detect_steady(_trace(16, sigma=0.01, drift=0.01), OMEGA)
    assert not st.reached


def test_too_few_cycles_after_the_transient():
    st = detect_steady(_trace(6, relax=1.0, tau=1.5, sigma=0.002), OMEGA)
    assert not st.reached


def test_crossbridge_activation_from_rest_is_a_transient():
    """From rest at ε = 0.15 the lattice activates over a few time units (period 4 here)."""
    from hybridloop.core.protocol import ConstantStimulus, SineLength
    from hybridloop.models.crossbridge import CrossbridgeModel, CrossbridgeParams

    length = SineLength(1.0, 2 * math.pi / 4.0)
    tr = CrossbridgeModel(CrossbridgeParams(n=20_000)).simulate(
        length, ConstantStimulus(0.15), t_stop=40.0, dt=0.05, seed=1)
    st = detect_steady(tr, length.omega)
    assert st.reached and 1 <= st.transient <= 4
    late = st.samples["attached"][st.transient:]
    assert abs(late.mean() - st.samples["attached"][0]) > 0.2  # from rest (0) to active


@pytest.mark.parametrize("cycles", [4, 5])
def test_a_drift_over_few_cycles_is_not_mistaken_for_noise(cycles):
    # 0.05 per cycle against σ = 0.001: with two cycles in the noise window the drift used
    # to be read as noise and the run declared steady at cycle 4
    st = detect_steady(_trace(cycles, sigma=0.001, drift=0.05), OMEGA, ("force",), min_tail=2)
    assert not st.reached
    assert np.isnan(cycle_noise(_trace(4, sigma=0.001), OMEGA, "force", first_cycle=2))
