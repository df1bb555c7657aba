"""Twitch fit, superposition, the two periodic constructions and saturating summation."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from hybridloop.data.ddf import read_ddf
from hybridloop.fitting.twitch import (
    Twitch,
    activations,
    fit_recording,
    fit_twitch,
    offset_shift,
    periodic_response,
    saturate,
    superpose,
)

DATA = Path(__file__).resolve().parent / "data"
PAPER = Twitch(3.39e-4, 2.99, 13.2)  # Methods C, t in ms
SPIKES, PERIOD = np.array([0.0, 20.0, 40.0]), 200.0


def _delta_and_a0(tw: Twitch) -> tuple[float, float]:
    delta = offset_shift(tw, SPIKES, PERIOD)
    peak = superpose(tw, SPIKES, np.linspace(0, PERIOD, 200001)).max()
    return delta, float(superpose(tw, SPIKES, delta) / peak)


def test_paper_delta_and_a0_within_the_rounding_of_the_printed_constants():
    """The paper prints δ = 3.21 ms and a(0) = 0.00356 from c, k, τ printed to three
    digits. c cancels in the normalisation; k = 2.99 ± 0.005 and τ = 13.2 ± 0.05 ms move
    δ by ±2.4 % and a(0) by ±4 % (τ dominates: the 160 ms tail goes as e^(−t/τ)). The
    test requires the printed values inside the range spanned by the box of rounded
    constants, and the nominal values within that spread of them."""
    delta, a0 = _delta_and_a0(PAPER)
    corners = [_delta_and_a0(Twitch(c, k, tau)) for c, k, tau in itertools.product(
        (3.385e-4, 3.395e-4), (2.985, 2.995), (13.15, 13.25))]
    deltas, a0s = np.array(corners).T
    assert deltas.min() - 0.005 <= 3.21 <= deltas.max() + 0.005
    assert a0s.min() - 5e-6 <= 0.00356 <= a0s.max() + 5e-6
    assert abs(delta - 3.21) <= 0.5 * np.ptp(deltas) and abs(a0 - 0.00356) <= 0.5 * np.ptp(a0s)
    # the construction: a(0) = a(T), and a(0) is tiny but not zero
    assert superpose(PAPER, SPIKES, delta) == pytest.approx(superpose(PAPER, SPIKES,
                                                                      PERIOD + delta))
    normalized = periodic_response(PAPER, SPIKES, PERIOD, np.array([0.0, PERIOD - 1e-9]),
                                   "offset")
    assert normalized[0] == pytest.approx(normalized[1], rel=1e-6)


def test_exact_periodic_sum_equals_a_long_brute_force_run():
    t = np.linspace(0.0, PERIOD, 101, endpoint=False)
    exact = periodic_response(PAPER, SPIKES, PERIOD, t, "sum")
    history = np.concatenate([SPIKES + m * PERIOD for m in range(40)])
    brute = superpose(PAPER, history, t + 39 * PERIOD)
    assert np.allclose(exact, brute, rtol=1e-12, atol=1e-15)
    # the tails of earlier cycles make a(0) of the exact sum larger than the offset's
    fine = np.linspace(0.0, PERIOD, 20001, endpoint=False)
    a0_sum = exact[0] / periodic_response(PAPER, SPIKES, PERIOD, fine, "sum").max()
    a0_offset = _delta_and_a0(PAPER)[1]
    assert a0_sum > a0_offset > 0 and np.all(np.diff(exact[:5]) > 0)


def test_twitch_peak_and_time_units():
    assert PAPER.peak_time == pytest.approx(2.99 * 13.2)
    assert PAPER.normalized().peak == pytest.approx(1.0)
    assert PAPER.peak == pytest.approx(1.0, abs=0.02)  # the printed c normalises the peak
    seconds = PAPER.rescaled_time(1e-3)
    assert seconds(0.030) == pytest.approx(PAPER(30.0), rel=1e-12)
    assert seconds.peak_time == pytest.approx(PAPER.peak_time * 1e-3)


@pytest.mark.parametrize("latency", [False, True])
def test_fit_recovers_a_synthetic_twitch(latency):
    true = Twitch(1.0, 2.5, 0.008, 0.003 if latency else 0.0).normalized()
    t = np.arange(0.0, 0.4, 1e-4)
    rng = np.random.default_rng(7)
    force = 50.0 + 200.0 * true(t - 0.1) + rng.normal(0.0, 1.0, t.size)  # noise 0.5 % of peak
    fit = fit_twitch(t, force, 0.1, latency=latency)
    tw = fit.twitch
    assert tw.k == pytest.approx(2.5, rel=0.02)
    assert tw.tau == pytest.approx(0.008, rel=0.02)
    assert tw.latency == pytest.approx(0.003 if latency else 0.0, abs=2e-4)
    assert fit.baseline == pytest.approx(50.0, abs=0.2)
    assert fit.rms == pytest.approx(1.0 / fit.amplitude, rel=0.1)  # the noise, nothing more


def test_the_twitch_fit_refuses_a_work_loop_as_isometric_timing_does():
    from hybridloop import DataFileError

    with pytest.raises(DataFileError, match=r"workloop\.ddf: the length moves \(range 6\.33 mm"):
        fit_recording(read_ddf(DATA / "workloop.ddf"))


def test_fit_of_the_workloopR_twitch_is_close_to_its_timing():
    rec = read_ddf(DATA / "twitch.ddf")
    fit = fit_recording(rec)
    timing = rec.isometric_timing()
    assert fit.baseline == pytest.approx(223.1, abs=0.5)
    assert fit.amplitude == pytest.approx(timing["force_peak"] - fit.baseline, rel=1e-9)
    observed = timing["time_peak"] - timing["time_stim"]
    assert fit.twitch.peak_time == pytest.approx(observed, rel=0.25)
    assert fit.rms < 0.05


def test_common_normalisation_and_saturation():
    tw = Twitch(1.0, 2.0, 0.004).normalized()
    t = np.linspace(0, 1 / 28, 200, endpoint=False)
    pulses = [0.002 + np.arange(n) / 300.0 for n in (2, 4, 6)]
    linear = activations(tw, pulses, 1 / 28, t, "sum")
    peaks = [a.max() for a in linear]
    assert peaks[2] == pytest.approx(1.0) and peaks[0] < peaks[1] < peaks[2]
    sat = activations(tw, pulses, 1 / 28, t, "sum", saturation=3.0)
    for a, b in zip(linear, sat, strict=True):
        assert np.all(b >= a - 1e-15)  # concave map of [0, 1] onto itself
    s = np.linspace(0, 1, 11)
    assert np.allclose(saturate(s, 1e-12), s)
    assert saturate(np.array([0.0, 1.0]), 5.0) == pytest.approx([0.0, 1.0])
    assert saturate(np.array([0.5]), 3.0)[0] == pytest.approx((1 - np.exp(-1.5)) / (1 - np.exp(-3)))


def test_offset_fails_clearly_when_the_twitch_outlasts_the_period():
    slow = Twitch(1.0, 3.0, 50.0)
    with pytest.raises(ValueError, match="exact periodic sum"):
        offset_shift(slow, [0.0], 10.0)
