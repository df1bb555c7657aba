"""Folds and period doublings located by continuation against independent references."""

from __future__ import annotations

import numpy as np
import pytest
from helpers.bifurcation_systems import (
    ball_family,
    ball_fold,
    ball_period_doubling,
    ball_period_one,
    duffing_family,
    harmonic_balance_folds,
)

from hybridloop.switched.branch import Settings
from hybridloop.switched.continuation import continue_branch, period_two_branch
from hybridloop.switched.sensitivity import cycle_map

DUFFING = (0.05, 1.0, 0.1, 0.1)  # δ, α, β, γ: hardening, hysteresis between two folds


@pytest.mark.slow
def test_duffing_folds_match_harmonic_balance():
    low, high = harmonic_balance_folds(*DUFFING)  # 7 odd harmonics: spectrally accurate
    st = Settings(1.0, 1.2, 0.01, 1e-5, 0.02, 200, dt=0.03, transient=40)
    branch = continue_branch(duffing_family(*DUFFING), [0.0, 0.0], st)
    folds = sorted(s.point.p for s in branch.special if s.kind == "fold")
    assert len(folds) == 2, branch.special
    assert folds[0] == pytest.approx(low, abs=1e-3)
    assert folds[1] == pytest.approx(high, abs=1e-3)
    # between the folds the middle branch is unstable: a multiplier beyond +1
    middle = [pt for pt in branch.points if folds[0] < pt.p < folds[1] and not pt.stable]
    assert middle and all(pt.multipliers[0].real > 1.0 for pt in middle)


@pytest.mark.slow
def test_bouncing_ball_period_doubling_at_the_published_location():
    # Tufillaro et al. 1986: Γ_PD = √((π(1−e)/(1+e))² + (2(1+e²)/(1+e)²)²)
    e = 0.5
    family = ball_family(e)
    st = Settings(1.2, 1.7, 0.02, 1e-5, 0.05, 100, dt=0.01, transient=0)
    branch = continue_branch(family, ball_period_one(1.2, e), st)
    doublings = [s for s in branch.special if s.kind == "period-doubling"]
    assert len(doublings) == 1
    pd = doublings[0].point
    assert pd.p == pytest.approx(ball_period_doubling(e), abs=1e-6)
    assert np.min(np.abs(pd.multipliers + 1.0)) < 1e-6
    # det of the impact map is e²: the other multiplier is −e² at the doubling
    assert np.prod(pd.multipliers).real == pytest.approx(e * e, abs=1e-9)
    before = [pt for pt in branch.points if pt.p < pd.p]
    after = [pt for pt in branch.points if pt.p > pd.p + 1e-6]
    assert all(pt.stable for pt in before) and not any(pt.stable for pt in after)

    second = period_two_branch(family, branch, doublings[0], st, epsilon=0.01)
    assert second.cycles == 2 and len(second.points) >= 3
    for pt in second.points:
        once = cycle_map(family, pt.x, pt.p, dt=st.dt).px
        twice = cycle_map(family, once, pt.p, dt=st.dt).px
        assert np.linalg.norm(twice - pt.x) < 1e-9  # a period-2 orbit ...
        assert np.linalg.norm(once - pt.x) > 1e-4  # ... that is not period 1
        assert pt.p > pd.p  # born on the side where period 1 is unstable (supercritical)


@pytest.mark.slow
def test_bouncing_ball_fold_where_the_period_one_orbit_is_born():
    # Γ = π(1−e)/(1+e): the unstable (impact before the table's top speed) and the stable
    # orbit meet; the branch turns back there
    e = 0.5
    st = Settings(1.3, 1.0, 0.02, 1e-5, 0.05, 100, dt=0.01, transient=0)
    branch = continue_branch(ball_family(e), ball_period_one(1.3, e, stable=False), st)
    folds = [s for s in branch.special if s.kind == "fold"]
    assert len(folds) == 1
    assert folds[0].point.p == pytest.approx(ball_fold(e), abs=1e-8)
    assert branch.stop_reason == "reached start (Gamma = 1.3)"
