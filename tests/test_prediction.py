"""The flow chart's predictor (``loops.prediction``), on closed forms: elliptic basis loops
F = F0 + ΔL (E' sin φ + E'' cos φ) on L = ΔL sin φ, whose net work is −π E'' ΔL², and
activations whose normalisations are known."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hybridloop.core.errors import DegenerateProtocolError
from hybridloop.core.phase import phase_grid
from hybridloop.core.protocol import in_window
from hybridloop.loops.prediction import (
    CANDIDATES,
    SmallAmplitude,
    compare,
    level_activation,
    predict,
    range_activation,
    smoothed_response,
    truncation_order,
)

N = 128
PHI = phase_grid(N)
WINDOW = (math.radians(45.0), math.radians(180.0))


def ellipse(amplitude: float, f0: float, storage: float, loss: float) -> np.ndarray:
    return f0 + amplitude * (storage * np.sin(PHI) + loss * np.cos(PHI))


def test_range_activation_maps_each_row_to_0_1():
    iso = np.stack([3.0 + 2.0 * np.sin(PHI), -1.0 + 0.5 * np.cos(PHI)])
    a = range_activation(iso, "here")
    np.testing.assert_allclose(a[0], (np.sin(PHI) + 1) / 2, atol=1e-12)
    np.testing.assert_allclose(a[1], (np.cos(PHI) + 1) / 2, atol=1e-12)


def test_a_flat_isometric_response_is_refused_naming_period_and_replica():
    iso = np.stack([1.0 + np.sin(PHI), np.full(N, 0.25), 2.0 + np.sin(PHI)])
    with pytest.raises(DegenerateProtocolError) as err:
        range_activation(iso, "T = 40: the isometric protocol")
    assert str(err.value).startswith("T = 40: the isometric protocol, replica 2 of 3: the "
                                     "isometric force does not change (from 0.25 to 0.25)")
    with pytest.raises(DegenerateProtocolError, match=r"^iso\.csv: the isometric force"):
        range_activation(np.full(N, 3.0), "iso.csv")  # one row: no replica named


def test_a_response_with_nan_is_refused_not_normalised_to_nan():
    iso = 1.0 + np.sin(PHI)
    iso[5] = np.nan
    with pytest.raises(DegenerateProtocolError, match="does not change"):
        range_activation(iso, "x")


def test_level_activation_and_equal_levels():
    iso = np.stack([0.2 + 0.1 * np.sin(PHI), 0.3 + 0.1 * np.sin(PHI)])
    a = level_activation(iso, [0.4, 0.5], [0.1, 0.1], "T = 10")
    np.testing.assert_allclose(a[0], (0.1 + 0.1 * np.sin(PHI)) / 0.3, atol=1e-12)
    np.testing.assert_allclose(a[1], (0.2 + 0.1 * np.sin(PHI)) / 0.4, atol=1e-12)
    with pytest.raises(DegenerateProtocolError, match=r"^T = 10, replica 2 of 2: the "
                                                      r"isometric force levels .* equal"):
        level_activation(iso, [0.4, 0.1], [0.1, 0.1], "T = 10")
    with pytest.raises(DegenerateProtocolError, match=r"replica 2 of 2: .* equal \(0\.1\)"):
        level_activation(iso, [0.4, 0.1], 0.1, "T = 10")  # one level B for all


def test_predict_gives_eq_10_the_splice_and_basis_a_per_row():
    f_a = np.stack([ellipse(1.0, 1.0, 0.5, 0.3), ellipse(1.0, 1.2, 0.4, 0.2)])
    f_b = np.stack([ellipse(1.0, 0.1, 0.2, 0.1), ellipse(1.0, 0.0, 0.3, 0.0)])
    iso = np.stack([0.1 + 0.9 * np.sin(PHI / 2) ** 2, 0.3 + np.cos(PHI) ** 2])
    out = predict(f_a, f_b, iso, 1.0, WINDOW, where="w", levels=([1.0, 1.5], [0.1, 0.2]))
    a = range_activation(iso, "w")
    on = in_window(PHI, *WINDOW)
    np.testing.assert_allclose(out["predicted"], a * f_a + (1 - a) * f_b, atol=1e-12)
    np.testing.assert_allclose(out["spliced"], np.where(on, f_a, f_b), atol=1e-12)
    np.testing.assert_array_equal(out["basis_A_alone"], f_a)
    a_lev = (iso - np.array([[0.1], [0.2]])) / np.array([[0.9], [1.3]])
    np.testing.assert_allclose(out["activation_levels"], a_lev, atol=1e-12)
    np.testing.assert_allclose(out["predicted_levels"], a_lev * f_a + (1 - a_lev) * f_b,
                               atol=1e-12)
    # the default range is the paper's min/max, so no predicted_minmax beside it
    assert set(CANDIDATES) - set(out) == {"predicted_small", "spliced_small", "predicted_minmax"}
    without = predict(f_a[0], f_b[0], iso[0], 1.0, WINDOW, where="w")
    assert "predicted_levels" not in without and "activation_levels" not in without
    np.testing.assert_array_equal(without["predicted"][0], out["predicted"][0])


def test_small_amplitude_loops_of_a_linear_material_predict_the_large_ones():
    """A linear material's loop scales with ΔL: its moduli at ΔL = 0.25 rebuild the ΔL = 1
    loop, so the small-amplitude candidates equal the large ones."""
    moduli_a, moduli_b = (1.0, 0.5, 0.3), (0.1, 0.2, 0.1)
    small = SmallAmplitude(ellipse(0.25, *moduli_a), ellipse(0.25, *moduli_b), 0.25, 1)
    iso = 0.1 + np.sin(PHI / 2) ** 2
    out = predict(ellipse(1.0, *moduli_a), ellipse(1.0, *moduli_b), iso, 1.0, WINDOW,
                  where="w", small=small)
    np.testing.assert_allclose(out["predicted_small"], out["predicted"], atol=1e-12)
    np.testing.assert_allclose(out["spliced_small"], out["spliced"], atol=1e-12)


def test_compare_against_closed_forms():
    length = 0.5 * np.sin(PHI)
    work = np.stack([ellipse(0.5, 0.0, 1.0, -0.4), ellipse(0.5, 0.0, 1.0, -0.6)])
    curves = {"predicted": work.copy(), "spliced": 2 * work, "not a candidate": work}
    c = compare(length, work, curves, scale=1e-3)
    assert list(c) == ["predicted", "spliced"]
    exact = c["predicted"]
    assert exact.r == pytest.approx(1.0, abs=1e-12) and exact.rms_relative < 1e-12
    assert exact.work_ratio == pytest.approx(1.0, abs=1e-12)
    # W = −π E'' ΔL² per row (E'' = −0.4, −0.6), times the scale; the trapezoid rule on N
    # phases gives it times sin(h)/h, h = 2π/N (the polygon's area)
    h = 2 * math.pi / N
    w_rows = [1e-3 * math.pi * 0.25 * e * math.sin(h) / h for e in (0.4, 0.6)]
    assert exact.work_reference == pytest.approx(np.mean(w_rows), rel=1e-12)
    assert exact.work_reference_sem == pytest.approx(np.std(w_rows, ddof=1) / math.sqrt(2),
                                                     rel=1e-9)
    doubled = c["spliced"]
    assert doubled.work_ratio == pytest.approx(2.0, rel=1e-12)
    assert doubled.work_ratio_sem == pytest.approx(0.0, abs=1e-12)
    assert doubled.r == pytest.approx(1.0, abs=1e-12)
    one = compare(length, work[0], {"predicted": 0.5 * work[0]})["predicted"]
    assert one.r_sem is None and one.work_sem is None and one.work_ratio_sem is None
    assert one.work_ratio == pytest.approx(0.5, rel=1e-12)


# -- the smoothed range ---------------------------------------------------------------------
def _pulse_response(phi: np.ndarray) -> np.ndarray:
    """A smooth periodic response with every harmonic (decaying geometrically)."""
    return np.exp(2.0 * np.cos(phi - 1.0))


def test_truncation_order_finds_the_order_of_a_trigonometric_polynomial_in_noise():
    """Harmonics 1..3 of amplitude ~1 and noise 0.01 per sample on 256 phases: the order is
    3 unless a noise harmonic passes the threshold (about 5 % of seeds)."""
    phi = phase_grid(256)
    clean = 1.0 + np.sin(phi) + 0.5 * np.cos(2 * phi) + 0.8 * np.sin(3 * phi + 0.3)
    rng = np.random.default_rng(0)
    rows = clean + 0.01 * rng.standard_normal((200, 256))
    order = truncation_order(rows)
    assert np.all(order >= 3)
    assert np.mean(order == 3) >= 0.85


def test_a_response_without_noise_keeps_its_range():
    """Noiseless: the truncation drops only what is below roundoff, so the smoothed and the
    min/max predictions agree."""
    f_a, f_b = ellipse(1.0, 1.0, 0.5, 0.3), ellipse(1.0, 0.1, 0.2, 0.1)
    iso = 0.1 + 0.9 * np.sin(PHI / 2) ** 2
    out = predict(f_a, f_b, iso, 1.0, WINDOW, where="w", range_estimate="smoothed")
    np.testing.assert_allclose(out["activation"], out["activation_minmax"], atol=1e-9)
    np.testing.assert_allclose(out["predicted"], out["predicted_minmax"], atol=1e-9)
    paper = predict(f_a, f_b, iso, 1.0, WINDOW, where="w")  # the default: the paper's
    assert "predicted_minmax" not in paper and "activation_order" not in paper
    np.testing.assert_array_equal(paper["activation"], range_activation(iso, "w"))
    with pytest.raises(ValueError, match="range_estimate must be one of"):
        predict(f_a, f_b, iso, 1.0, WINDOW, where="w", range_estimate="max")


def test_the_smoothed_range_is_not_bent_by_noise():
    """200 noisy phase averages (noise 3 % of the range per phase) of a response with every
    harmonic: the min/max of the raw rows overstates the range (the extremes of noise), the
    smoothed range is within a fifth of that error, and its bias is below 1 %."""
    phi = phase_grid(256)
    clean = _pulse_response(phi)
    true_range = clean.max() - clean.min()
    rng = np.random.default_rng(1)
    rows = clean + 0.03 * true_range * rng.standard_normal((200, 256))
    raw = rows.max(axis=1) - rows.min(axis=1)
    smooth, order = smoothed_response(rows)
    fitted = smooth.max(axis=1) - smooth.min(axis=1)
    raw_error = np.mean(raw / true_range - 1)
    assert raw_error > 0.05  # the noise's extremes widen the raw range
    assert abs(np.mean(fitted / true_range - 1)) < 0.2 * raw_error
    assert abs(np.mean(fitted / true_range - 1)) < 0.01
    assert np.all((order >= 3) & (order < 30))
