"""net_work and pearson_r against closed forms."""

import numpy as np
import pytest

from hybridloop import net_work, pearson_r, relative_rms_error


def test_counter_clockwise_circle_does_positive_work_equal_to_its_area():
    phi = np.linspace(0, 2 * np.pi, 4000, endpoint=False)
    # counter-clockwise in the (L, F) plane: L = r cos, F = r sin
    W = net_work(2.0 * np.cos(phi), 2.0 * np.sin(phi))
    assert W == pytest.approx(np.pi * 4.0, rel=1e-5)
    assert net_work(2.0 * np.cos(phi), -2.0 * np.sin(phi)) == pytest.approx(-W)


def test_damper_ellipse_absorbs_pi_c_omega_amplitude_squared():
    phi = np.linspace(0, 2 * np.pi, 1000, endpoint=False)
    dL, loss = 0.7, 1.3
    assert net_work(dL * np.sin(phi), dL * loss * np.cos(phi)) == pytest.approx(
        -np.pi * loss * dL**2, rel=1e-5)


def test_closing_segment_is_included():
    # unit right triangle traversed counter-clockwise: area 1/2, the last edge closes it
    assert net_work([0.0, 1.0, 0.0], [0.0, 0.0, 1.0]) == pytest.approx(0.5)
    assert net_work([0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]) == pytest.approx(0.5)


def test_pure_spring_does_no_work():
    phi = np.linspace(0, 2 * np.pi, 333, endpoint=False)
    assert abs(net_work(np.sin(phi), 3.0 * np.sin(phi) + 1.0)) < 1e-12


def test_pearson_r_is_the_standard_coefficient():
    rng = np.random.default_rng(4)
    a, b = rng.normal(size=50), rng.normal(size=50)
    assert pearson_r(a, b) == pytest.approx(np.corrcoef(a, b)[0, 1], abs=1e-12)
    assert pearson_r(a, 3 * a + 2) == pytest.approx(1.0)
    assert pearson_r(a, -a) == pytest.approx(-1.0)
    # the paper's printed formula (no square roots) is not scale-free: ours is
    assert pearson_r(10 * a, b) == pytest.approx(pearson_r(a, b))
    with pytest.raises(ValueError, match="constant"):
        pearson_r(a, np.ones(50))


def test_relative_rms_error():
    ref = np.array([0.0, 1.0, 2.0, 3.0])
    assert relative_rms_error(ref, ref + 0.3) == pytest.approx(0.1)


def test_winding_number_shades_self_intersecting_loops_by_sign():
    from hybridloop.figures.axes import winding_number

    # a figure eight: right lobe counter-clockwise (+1), left lobe clockwise (−1)
    phi = np.linspace(0, 2 * np.pi, 2000, endpoint=False)
    L, F = np.sin(phi), np.sin(phi) * np.cos(phi)
    px = np.array([0.5, -0.5, 0.0, 2.0])
    py = np.array([0.1, 0.1, 0.9, 0.0])
    w = np.round(winding_number(L, F, px, py))
    lobe_right = np.sign(net_work(L[phi < np.pi], F[phi < np.pi]))
    assert lobe_right != 0
    np.testing.assert_array_equal(w, [lobe_right, -lobe_right, 0, 0])


def _winding_by_angles(x, y, qx, qy):
    """The textbook reference: the sum of the angles each edge subtends, over 2π."""
    dx0, dy0 = x[None, :] - qx[:, None], y[None, :] - qy[:, None]
    dx1, dy1 = np.roll(dx0, -1, axis=1), np.roll(dy0, -1, axis=1)
    return np.arctan2(dx0 * dy1 - dy0 * dx1, dx0 * dx1 + dy0 * dy1).sum(axis=1) / (2 * np.pi)


@pytest.mark.parametrize("turns, direction", [(1, 1), (1, -1), (2, 1), (3, -1)])
def test_winding_number_on_a_grid_equals_the_angle_sum(turns, direction):
    """Closed forms (a circle wound ``turns`` times: ±turns inside, 0 outside), a figure
    eight with a spike, and every grid point against the angle sum, away from the curve."""
    from hybridloop.figures.axes import winding_number

    phi = np.linspace(0, 2 * np.pi * turns, 300 * turns, endpoint=False)
    L, F = np.cos(phi), direction * np.sin(phi)
    inside = winding_number(L, F, np.array([0.0, 0.3, 2.0]), np.array([0.0, -0.4, 0.0]))
    np.testing.assert_array_equal(inside, [direction * turns, direction * turns, 0])
    eight = np.sin(phi), np.sin(phi) * np.cos(phi) + 0.3 * (np.abs(phi - 1.0) < 0.05)
    gx, gy = np.meshgrid(np.linspace(-1.2, 1.2, 61), np.linspace(-0.8, 0.8, 47))
    for x, y in ((L, F), eight):
        fast = winding_number(x, y, gx, gy)
        assert fast.shape == gx.shape
        slow = _winding_by_angles(x, y, gx.ravel(), gy.ravel()).reshape(gx.shape)
        clear = _distance_to_polygon(x, y, gx, gy) > 1e-3  # exact on the curve is arbitrary
        np.testing.assert_allclose(fast[clear], slow[clear], atol=1e-6)
        assert set(np.unique(fast)) <= set(range(-turns, turns + 1))


def _distance_to_polygon(x, y, gx, gy):
    px, py = gx.ravel()[:, None], gy.ravel()[:, None]
    ax, ay = x[None, :], y[None, :]
    bx, by = np.roll(ax, -1, axis=1), np.roll(ay, -1, axis=1)
    t = np.clip(((px - ax) * (bx - ax) + (py - ay) * (by - ay))
                / np.maximum((bx - ax) ** 2 + (by - ay) ** 2, 1e-300), 0, 1)
    d = np.hypot(px - ax - t * (bx - ax), py - ay - t * (by - ay)).min(axis=1)
    return d.reshape(gx.shape)

