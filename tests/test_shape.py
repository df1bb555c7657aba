"""Shape space (eqs. 3–9, Methods A) against numerically integrated loops."""

import numpy as np
import pytest

from hybridloop import DegenerateProtocolError, net_work
from hybridloop.core.protocol import window_bounds
from hybridloop.loops.shape import (
    from_coordinates,
    harmonic_factors,
    harmonic_shape,
    moduli_from_coordinates,
    shape_coordinates,
    shape_from_moduli,
)

N = 20001  # samples per piece: trapezoid error O(N^-2) on smooth pieces


def closed_path(phi_a, phi_b, inside, outside):
    """(ℓ, F) around one cycle, with both junctions sampled exactly on both pieces."""
    start, stop = window_bounds(phi_a, phi_b)
    on = np.linspace(start, stop, N)
    off = np.linspace(stop, start + 2 * np.pi, N)
    return (np.concatenate([np.sin(on), np.sin(off)]),
            np.concatenate([inside(on), outside(off)]))


def random_protocols(rng, count):
    while count:
        a, b = rng.uniform(0, 2 * np.pi, 2)
        if abs(np.sin(a) - np.sin(b)) > 0.05 and abs(np.sin(a) + np.sin(b)) > 0.05:
            count -= 1
            yield a, b


def test_w_net_equals_the_integrated_nondimensional_loop():
    rng = np.random.default_rng(11)
    for phi_a, phi_b in random_protocols(rng, 25):
        ds, dl = rng.normal(scale=1.5, size=2)
        c = shape_coordinates(ds, dl, phi_a, phi_b)
        L, f = closed_path(phi_a, phi_b, lambda p: 1 + ds * np.sin(p) + dl * np.cos(p),
                           lambda p: 0 * p)
        assert net_work(L, f) == pytest.approx(c.w_net, abs=1e-7)
        assert c.w_net == pytest.approx(c.w0 + c.w_storage + c.w_loss)
        assert (c.x, c.y) == pytest.approx((c.w_storage / c.w0, c.w_loss / c.w0))


def test_dimensional_net_work_formula_equals_the_integrated_spliced_loop():
    rng = np.random.default_rng(12)
    for phi_a, phi_b in random_protocols(rng, 25):
        FA, FB, EsA, EsB, ElA, ElB = rng.normal(size=6)
        dL = rng.uniform(0.2, 2.0)
        shape = shape_from_moduli(FA, FB, EsA, EsB, ElA, ElB, dL, phi_a, phi_b)
        L, F = closed_path(phi_a, phi_b,
                           lambda p: FA + dL * (EsA * np.sin(p) + ElA * np.cos(p)),
                           lambda p: FB + dL * (EsB * np.sin(p) + ElB * np.cos(p)))
        assert net_work(dL * L, F) == pytest.approx(shape.W_n, abs=1e-6)


def test_inverse_map_round_trips_and_rebuilds_the_loop():
    phi_a, phi_b = np.pi / 6, 5 * np.pi / 4
    for x, y in [(-0.8, 0.3), (0.5, -1.2), (0.0, 0.0)]:
        ds, dl = moduli_from_coordinates(x, y, phi_a, phi_b)
        c = shape_coordinates(ds, dl, phi_a, phi_b)
        assert (c.x, c.y) == pytest.approx((x, y))
        assert from_coordinates(x, y, phi_a, phi_b).w_net == pytest.approx(c.w0 * (1 + x + y))


def test_printed_fig3b_protocol_values():
    c = shape_coordinates(1.0, 1.0, np.pi / 6, 5 * np.pi / 4)
    assert c.l_a == pytest.approx(0.5)
    assert c.l_b == pytest.approx(-np.sqrt(0.5))
    assert c.w0 == pytest.approx(0.5 + np.sqrt(0.5))
    # β = ∫_{π/6}^{5π/4} cos²φ dφ = [φ/2 + sin 2φ/4]
    beta = (5 * np.pi / 8 + 0.25) - (np.pi / 12 + np.sin(np.pi / 3) / 4)
    assert c.beta == pytest.approx(beta)


def test_window_wraps_through_two_pi():
    wrap = shape_coordinates(0.4, 0.2, 5.5, 1.0)
    L, f = closed_path(5.5, 1.0, lambda p: 1 + 0.4 * np.sin(p) + 0.2 * np.cos(p), lambda p: 0 * p)
    assert net_work(L, f) == pytest.approx(wrap.w_net, abs=1e-7)


@pytest.mark.parametrize(("phi_a", "phi_b", "cause"), [
    (np.pi / 6, 7 * np.pi / 6, "l_a \\+ l_b = 0"),   # the printed Methods B protocol
    (1.0, 1.0, "phi_a equals phi_b"),
    (0.3, np.pi - 0.3, "l_a = l_b"),
])
def test_degenerate_protocols_name_their_cause(phi_a, phi_b, cause):
    with pytest.raises(DegenerateProtocolError, match=cause):
        shape_coordinates(0.5, 0.5, phi_a, phi_b)


def test_harmonics_reduce_to_the_linear_formulas_for_k_1():
    rng = np.random.default_rng(3)
    for phi_a, phi_b in random_protocols(rng, 10):
        ds, dl = rng.normal(size=2)
        h = harmonic_shape([ds], [dl], phi_a, phi_b)
        c = shape_coordinates(ds, dl, phi_a, phi_b)
        assert h.alpha[0] == pytest.approx(0.5 * (c.l_b**2 - c.l_a**2))
        assert h.beta[0] == pytest.approx(c.beta)
        assert (h.w_storage[0], h.w_loss[0], h.w_net) == pytest.approx(
            (c.w_storage, c.w_loss, c.w_net))


def test_harmonic_work_equals_the_integrated_loop():
    rng = np.random.default_rng(5)
    for phi_a, phi_b in random_protocols(rng, 10):
        ds, dl = rng.normal(size=(2, 4))
        k = np.arange(1, 5)

        def inside(p, ds=ds, dl=dl):
            kp = np.multiply.outer(p, k)
            return 1 + np.sin(kp) @ ds + np.cos(kp) @ dl

        L, f = closed_path(phi_a, phi_b, inside, lambda p: 0 * p)
        assert net_work(L, f) == pytest.approx(harmonic_shape(ds, dl, phi_a, phi_b).w_net,
                                               abs=1e-6)


def test_harmonic_factors_match_quadrature():
    from scipy.integrate import quad

    alpha, beta = harmonic_factors(0.4, 4.0, 3)
    for k in (1, 2, 3):
        assert alpha[k - 1] == pytest.approx(quad(lambda p: np.sin(k * p) * np.cos(p), 0.4,
                                                  4.0)[0])
        assert beta[k - 1] == pytest.approx(quad(lambda p: np.cos(k * p) * np.cos(p), 0.4,
                                                 4.0)[0])


def test_splice_net_work_is_eq9_and_stays_finite_where_coordinates_do_not_exist():
    from hybridloop.loops.fourier import Moduli
    from hybridloop.loops.shape import splice_net_work

    ma, mb = Moduli(1.3, [0.7], [0.4], 0.8), Moduli(0.2, [0.3], [0.1], 0.8)
    for phi_a, phi_b in [(0.5, 4.0), (5.5, 1.0)]:
        assert splice_net_work(ma, mb, phi_a, phi_b) == pytest.approx(
            shape_from_moduli(1.3, 0.2, 0.7, 0.3, 0.4, 0.1, 0.8, phi_a, phi_b).W_n)
    # the printed Methods B protocol: no coordinates, but the work is the integrated loop's
    phi_a, phi_b = np.pi / 6, 7 * np.pi / 6
    L, F = closed_path(phi_a, phi_b, lambda p: ma.force(p), lambda p: mb.force(p))
    assert splice_net_work(ma, mb, phi_a, phi_b) == pytest.approx(net_work(0.8 * L, F), abs=1e-6)
