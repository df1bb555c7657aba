"""The bootstrap over kept cycles (``data.bootstrap``) and the error bars of the recorded
flow chart built on it.

References: identities of resampling (identical cycles, a seed's reproducibility), the
closed-form standard error of a mean (the bootstrap's tends to it times √((k − 1)/k)), and
the coverage of the 95 % intervals over repeated synthetic experiments with known noise,
checked against binomial bounds: the synthetic sculpin generator's cycles
(``fitting.loopsets``) and synthetic recordings of a flow chart whose noiseless answer is
computed by the same code.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hybridloop.core.phase import TWO_PI
from hybridloop.core.work import net_work
from hybridloop.data.bootstrap import draws, spread
from hybridloop.data.recording import Recording


def test_identical_cycles_give_draws_equal_to_the_cycle():
    row = np.sin(np.linspace(0, 6, 16))
    got = draws(np.tile(row, (5, 1)), 30, seed=3, stream=0)
    assert got.shape == (30, 16)
    assert np.allclose(got, row, rtol=0, atol=1e-15)


def test_draws_depend_only_on_seed_and_stream():
    cycles = np.random.default_rng(0).standard_normal((6, 8))
    same = draws(cycles, 50, seed=7, stream=2)
    assert np.array_equal(same, draws(cycles, 50, seed=7, stream=2))
    assert not np.array_equal(same, draws(cycles, 50, seed=7, stream=3))
    assert not np.array_equal(same, draws(cycles, 50, seed=8, stream=2))


def test_spread_is_the_standard_deviation_and_the_central_quantiles():
    values = np.arange(401, dtype=float)
    s = spread(values)
    assert s.sem == pytest.approx(float(np.std(values, ddof=1)), rel=1e-12)
    assert (s.low, s.high) == pytest.approx((10.0, 390.0), abs=1e-9)  # 2.5 % of 400
    assert s.covers(200.0) and not s.covers(391.0)
    with pytest.raises(ValueError, match="at least two draws"):
        spread([1.0])


def test_the_bootstrap_standard_error_of_a_phase_average_is_the_plain_one():
    """sem over 4,000 draws of k = 10 cycles against σ/√k·√((k − 1)/k) computed from the
    cycles themselves: the draws' standard deviation has a relative error of ~1 %."""
    k = 10
    cycles = np.random.default_rng(1).standard_normal((k, 32))
    boot = draws(cycles, 4000, seed=0, stream=0).std(axis=0, ddof=1)
    plain = cycles.std(axis=0, ddof=1) / math.sqrt(k) * math.sqrt((k - 1) / k)
    assert np.median(boot / plain) == pytest.approx(1.0, abs=0.03)
    assert np.all(np.abs(boot / plain - 1.0) < 0.1)


def _coverage_bounds(m: int, nominal: float) -> tuple[float, float]:
    """Four binomial standard deviations either side of ``nominal`` for ``m`` trials."""
    sd = math.sqrt(nominal * (1 - nominal) / m)
    return nominal - 4 * sd, nominal + 4 * sd


@pytest.mark.slow
def test_intervals_cover_the_net_work_of_synthetic_sculpin_loops():
    """300 experiments of 20 cycles, each cycle the generator's loop with its 2 % noise:
    the 95 % percentile interval of the cycle mean's net work covers the noiseless net
    work about 95 % of the time (a mean of 20 cycles: the bootstrap's (k − 1)/k and the
    t quantile put the expected coverage near 0.93)."""
    from hybridloop.fitting.loopsets import synthetic_sculpin
    from hybridloop.scenario.shipped import load_named

    section = dict(load_named("paper/fig5_sculpin_synthetic")["data"], phases=1)
    n_phase, k, m = 64, 20, 300
    truth_loop = synthetic_sculpin({**section, "noise": 0.0}, 0, n_phase)[0].loops[0]
    truth = net_work(truth_loop.length, truth_loop.force)
    covered, sems, works = 0, [], []
    for rep in range(m):
        loops = [synthetic_sculpin(section, rep * 1000 + c, n_phase)[0].loops[0]
                 for c in range(k)]
        cycles = np.array([lp.force for lp in loops])
        values = [net_work(truth_loop.length, f) for f in draws(cycles, 400, rep, 0)]
        s = spread(values)
        covered += s.covers(truth)
        sems.append(s.sem)
        works.append(net_work(truth_loop.length, cycles.mean(axis=0)))
    low, high = _coverage_bounds(m, 0.93)
    assert low <= covered / m <= high
    # the mean standard error matches the spread of the experiments' results
    assert np.mean(sems) == pytest.approx(np.std(works, ddof=1), rel=0.15)


# -- the recorded flow chart on synthetic recordings ----------------------------------------
FS, CYCLES, DL, N_PHASE = 128, 10, 0.1, 32


def _records(seed: int, noise: float) -> tuple[Recording, ...]:
    """Basis loops A and B, an isometric response and a work loop at 1 Hz with Gaussian
    noise (``noise`` per sample): the work loop is a·F_A + (1 − a)·F_B with a the
    isometric response normalised by its levels 0.2 and 0.7."""
    t = np.arange(CYCLES * FS + 1) / FS
    phi = np.mod(TWO_PI * t, TWO_PI)
    stim = ((phi >= np.radians(45)) & (phi < np.radians(180))).astype(float)
    f_a = 1.0 + 0.5 * np.sin(phi) + 0.3 * np.cos(phi)
    f_b = 0.1 + 0.1 * np.sin(phi) + 0.05 * np.cos(phi)
    a = 0.5 + 0.4 * np.sin(phi - 1.0) + 0.1 * np.sin(2 * phi)
    rng = np.random.default_rng(seed)

    def rec(name, force, s):
        return Recording(t, 1.0 + DL * np.sin(phi), force + noise * rng.standard_normal(t.size),
                         s, FS, file=name, cycle_frequency=1.0)

    zero = np.zeros_like(t)
    return (rec("A", f_a, zero), rec("B", f_b, zero), rec("iso", 0.2 + 0.5 * a, stim),
            rec("work", a * f_a + (1 - a) * f_b, stim))


def _chart(recs, count: int, seed: int = 0):
    """The recorded flow chart's comparisons and bootstrap spreads of one work loop."""
    from hybridloop.loops.prediction import compare
    from hybridloop.workflows import recorded_flowchart as rf

    a, b, iso, work = recs
    ba = rf._averaged(a, "sine", None, N_PHASE)
    omega = TWO_PI * ba.rec.frequency()
    bb = rf._averaged(b, "sine", None, N_PHASE, omega)
    wl = rf._averaged(work, "sine", None, N_PHASE, omega)
    levels = (0.7, 0.2)
    curves, iso_cycles = rf._curves(wl, ba, bb, iso, omega, N_PHASE, levels,
                                    {"isometric_A": "a", "isometric_B": "b",
                                     "activation_range": "smoothed"})
    spreads = rf.Bootstrap(count, seed, "smoothed").spreads(0, wl, (ba, bb), iso_cycles,
                                                            curves, levels, 1.0)
    return compare(wl.length, wl.force, curves), spreads


@pytest.mark.slow
def test_recorded_flowchart_intervals_cover_the_noiseless_comparisons():
    """60 synthetic experiments (10 cycles per record, noise 0.03 per sample): the
    intervals of the candidates that are linear in the records' means cover the noiseless
    chart's net work about 95 % of the time (expected ~0.91 with 10 cycles)."""
    truth = {k: c.work for k, c in _chart(_records(0, 0.0), 0)[0].items()}
    m = 60
    kinds = ("predicted", "predicted_levels", "spliced", "basis_A_alone")
    covered = dict.fromkeys(kinds, 0)
    for rep in range(m):
        _, spreads = _chart(_records(rep + 1, 0.03), 200, seed=rep)
        for kind in kinds:
            covered[kind] += spreads[kind]["work"].covers(truth[kind])
    low, high = _coverage_bounds(m, 0.91)
    for kind in kinds:
        assert low <= covered[kind] / m <= min(high, 1.0), (kind, covered)


def test_recorded_flowchart_without_noise_has_zero_spread():
    compared, spreads = _chart(_records(0, 0.0), 20)
    for kind, c in compared.items():
        assert spreads[kind]["work"].sem < 1e-12 * abs(c.work)
    assert _chart(_records(0, 0.0), 0)[1] == {}
