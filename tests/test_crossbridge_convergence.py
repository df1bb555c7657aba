"""Time-step convergence of the crossbridge Monte Carlo on a sinusoidal loop (A = 1, T = 10).

The scheme is first order in dt (neighbours frozen over a step, one transition per motor
per step, strains of new motors set at the end of the step). Two checks:

- ε = 1 (no coupling): motors are independent, so the *expected* trajectory of the discrete
  scheme is a deterministic recursion on the density of attached anchors a = x − L. It is
  noise-free, shows the order exactly, and the Monte Carlo must match it at each dt;
- ε = e^−5 (the weakly activated state, the most dt-sensitive): Monte Carlo only; the
  successive differences at dt, dt/2, dt/4 must shrink by about 2 each.

Observable: the mean force over cycles 2–6 of six, taken from the samples themselves
(no resampling onto a phase grid, which would add its own O(dt²) error).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hybridloop.core.protocol import ConstantStimulus, SineLength
from hybridloop.models.crossbridge import CrossbridgeModel, CrossbridgeParams

PERIOD = 10.0
LENGTH = SineLength(1.0, 2 * math.pi / PERIOD)


def expected_mean_force(dt: float, D: float = 100.0, E: float = 1.0, K: float = 0.2,
                        cycles: int = 6) -> float:
    """Expectation of the discrete scheme at ε = 1 from rest, averaged like the Monte Carlo.

    Per step m (the kernel's order): attached anchors survive with exp(−dt g(a + L_{m+1}));
    the detached fraction at the start of the step attaches with 1 − e^{−dt}, its anchors
    distributed as N(−L_{m+1}, 1/D); the sample follows the step.
    """
    sd = 1 / math.sqrt(D)
    grid = np.arange(-1.0 - 8 * sd, 1.0 + 8 * sd, sd / 40)
    density, detached = np.zeros_like(grid), 1.0
    steps = int(round(PERIOD / dt))
    force = np.empty(steps * cycles)
    for m in range(force.size):
        L = float(LENGTH(dt * (m + 1)))
        survive = np.exp(-dt * np.exp(-E * (grid + L + 1)) / K)
        lost = float(np.sum(density * (1 - survive)))
        born = detached * -math.expm1(-dt)
        weights = np.exp(-0.5 * ((grid + L) / sd) ** 2)
        density = density * survive + born * weights / weights.sum()
        detached += lost - born
        force[m] = float(np.sum(density * (grid + L + 1)))
    return float(force[steps:].mean())


def monte_carlo(eps: float, dt: float, n: int, replicas: int, initial: str = "rest"):
    """Mean and standard error over replicas of the mean force over cycles 2–6."""
    model = CrossbridgeModel(CrossbridgeParams(n=n, initial=initial, equilibrate=60.0))
    steps = int(round(PERIOD / dt))
    values = []
    for r in range(replicas):
        tr = model.simulate(LENGTH, ConstantStimulus(eps), t_stop=6 * PERIOD, dt=dt,
                            seed=1000 + r)
        values.append(tr.force[1:][steps:6 * steps].mean())
    return float(np.mean(values)), float(np.std(values, ddof=1) / math.sqrt(replicas))


def test_expected_scheme_is_first_order():
    f = [expected_mean_force(dt) for dt in (0.2, 0.1, 0.05, 0.025)]
    d = np.diff(f)
    order = np.log2(d[:-1] / d[1:])
    np.testing.assert_allclose(order, 1.0, atol=0.06)


@pytest.mark.slow
def test_monte_carlo_matches_expected_scheme_at_three_steps():
    """The kernel follows its own scheme's expectation at each dt (within 4 SE), and the
    differences between step sizes are tens of standard errors: a first-order trend."""
    results = {dt: monte_carlo(1.0, dt, n=50_000, replicas=4) for dt in (0.2, 0.1, 0.05)}
    for dt, (mean, se) in results.items():
        assert abs(mean - expected_mean_force(dt)) < 4 * se
    (f1, s1), (f2, s2), (f3, s3) = results.values()
    d1, d2 = f1 - f2, f2 - f3
    err = math.hypot(s2, s3)
    assert d2 > 10 * err  # noise small against the differences
    ratio = d1 / d2
    assert 1.5 < ratio < 2.7  # first order: 2; zeroth: 1; second: 4


@pytest.mark.slow
def test_weakly_activated_loop_converges_at_first_order():
    """ε = e^−5 from an equilibrated state: the force falls by ~half as much at each halving
    of dt (measured at N = 100,000: 0.286, 0.209, 0.176, 0.160 for dt = 0.1 … 0.0125, i.e.
    about +100 % above the extrapolated dt → 0 limit 0.144 at dt = 0.1 and +17 % at 0.02)."""
    results = [monte_carlo(math.exp(-5), dt, n=50_000, replicas=3, initial="equilibrated")
               for dt in (0.1, 0.05, 0.025)]
    (f1, s1), (f2, s2), (f3, s3) = results
    d1, d2 = f1 - f2, f2 - f3
    assert d2 > 5 * math.hypot(s2, s3)
    assert 1.5 < d1 / d2 < 3.0
