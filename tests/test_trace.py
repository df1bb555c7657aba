"""Trace and Loop: CSV round trip, cycle extraction and phase resampling."""

import numpy as np
import pytest

from hybridloop import Loop, Trace


def sine_trace(omega=2.0, cycles=3, n=3000):
    t = np.linspace(0, cycles * 2 * np.pi / omega, n)
    return Trace(t, np.sin(omega * t), 0.0, np.cos(omega * t), extra={"x": t**2})


def test_csv_round_trip(tmp_path):
    tr = sine_trace()
    tr.to_csv(tmp_path / "a.csv")
    back = Trace.from_csv(tmp_path / "a.csv")
    np.testing.assert_allclose(back.force, tr.force, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(back.extra["x"], tr.extra["x"], rtol=1e-9)
    assert list(back.columns())[:4] == ["t", "length", "stimulus", "force"]


def test_loop_extraction_resamples_on_phase():
    tr = sine_trace()
    assert tr.n_cycles(2.0) == 3
    lp = tr.loop(2.0, 1, n_phase=64)
    np.testing.assert_allclose(lp.length, np.sin(lp.phase), atol=1e-5)
    # the 64-gon inscribed in the ellipse encloses (n/2)·sin(2π/n)
    assert lp.net_work == pytest.approx(-32 * np.sin(2 * np.pi / 64), rel=1e-4)
    with pytest.raises(ValueError, match="cover"):
        tr.loop(2.0, 5)


def test_mean_loop_and_standard_error():
    phase = 2 * np.pi * np.arange(8) / 8
    loops = [Loop(phase, np.sin(phase), np.full(8, v)) for v in (1.0, 2.0, 3.0)]
    mean, sem = Loop.mean(loops)
    np.testing.assert_allclose(mean.force, 2.0)
    np.testing.assert_allclose(sem.force, 1.0 / np.sqrt(3))


def test_mismatched_columns_are_refused():
    with pytest.raises(ValueError, match="shape"):
        Trace([0, 1, 2], [0, 1], 0, 0)
