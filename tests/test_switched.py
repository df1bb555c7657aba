"""Switched-system abstractions and the NumPy/SciPy reference integrators."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hybridloop.core.errors import HybridloopError
from hybridloop.core.protocol import PulseTrain, SineLength
from hybridloop.models.viscoelastic import ViscoelasticModel, exact_cycle_work, maxwell_state
from hybridloop.switched.integrate import integrate, integrate_scipy
from hybridloop.switched.jumps import Projection, UserJump
from hybridloop.switched.modes import FunctionMode, LinearMode
from hybridloop.switched.system import (
    StateGuard,
    Switch,
    SwitchedSystem,
    constant_system,
    pulse_train_system,
)

LENGTH = SineLength(1.0, 1.0, 0.0)


def _nonlinear_mode(name="N", a=1.0):
    """dx/dt = −a x − x³ + v(t): smooth and nonlinear; F = x + L."""
    return FunctionMode(name, 1, lambda t, x, L, v: np.array([-a * x[0] - x[0] ** 3 + v]),
                        lambda t, x, L, v: x[0] + L,
                        jac_fun=lambda t, x, L, v: np.array([[-a - 3 * x[0] ** 2]]))


def _follower():
    """x follows the imposed length: dx/dt = v, so x(t) = sin t from x(0) = 0."""
    return LinearMode("M", [[0.0]], [[0.0, 0.0, 1.0]], [1.0], [0.0, 0.0, 0.0])


def test_rk4_has_order_four_on_a_smooth_segment():
    system = constant_system(_nonlinear_mode(), LENGTH)
    ref = solve_ivp(lambda t, y: [-y[0] - y[0] ** 3 + math.cos(t)], (0, 3), [0.5], rtol=1e-13,
                    atol=1e-14, method="DOP853").y[0, -1]
    errors = [abs(integrate(system, [0.5], 0.0, 3.0, dt=h).x_final[0] - ref)
              for h in (0.2, 0.1, 0.05)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((orders > 3.7) & (orders < 4.3)), orders


def test_segment_exact_stepping_keeps_order_four_across_switches():
    # The force and its vector field jump at the switches; because the switching times are
    # step boundaries, the cycle's net work still converges at fourth order.
    model = ViscoelasticModel(maxwell_state(1.0, 1.0, 0.5), maxwell_state(0.0, 0.5, 1.0))
    stim = PulseTrain(1.0, 0.0, 0.7, 4.1, 1.0)
    system = model.system(LENGTH, stim)
    exact = exact_cycle_work(model, LENGTH, stim)
    x_star = _fixed_point(system)
    errors = [abs(integrate(system, [x_star], 0.0, 2 * np.pi, dt=2 * np.pi / n).work - exact)
              for n in (24, 48, 96)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 3.6), (errors, orders)


def _fixed_point(system):
    sol = integrate_scipy(system, [0.0], 0.0, 2 * np.pi, rtol=1e-12, atol=1e-14)
    one = integrate_scipy(system, [1.0], 0.0, 2 * np.pi, rtol=1e-12, atol=1e-14)
    m = one.x_final[0] - sol.x_final[0]
    return sol.x_final[0] / (1 - m)


def test_switch_times_lie_in_the_half_open_interval():
    sw = Switch(math.radians(90), 2.0)
    times = sw.times(0.0, 2 * np.pi)
    assert np.allclose(times, [np.pi / 4, np.pi / 4 + np.pi])
    assert sw.times(np.pi / 4, np.pi / 4 + 1e-3).size == 1  # start included
    assert sw.times(0.0, np.pi / 4).size == 0  # end excluded
    assert sw(np.pi / 4, None) == pytest.approx(0.0, abs=1e-15)


def test_located_guard_events_have_zero_residual_and_match_scipy():
    # Nonlinear mode; when x rises through 0.3 it is reset to 0.3 − 0.5 x² (a user map).
    guard = StateGuard(lambda t, y: y[0] - 0.3, direction=1.0, name="threshold",
                       jump=UserJump(lambda t, x: np.array([0.3 - 0.5 * x[0] ** 2])))
    system = SwitchedSystem({"N": _nonlinear_mode()}, LENGTH, guards=(guard,))
    ours = integrate(system, [0.0], 0.0, 12.0, dt=0.02)
    theirs = integrate_scipy(system, [0.0], 0.0, 12.0, rtol=1e-12, atol=1e-14)
    assert len(ours.events) == len(theirs.events) >= 3
    for a, b in zip(ours.events, theirs.events, strict=True):
        assert abs(a.guard_value) < 1e-13
        assert abs(guard(a.t, a.x_minus)) < 1e-13
        assert a.t == pytest.approx(b.t, abs=1e-6)
        assert a.x_plus[0] == pytest.approx(0.3 - 0.5 * 0.09, abs=1e-12)
    assert ours.x_final[0] == pytest.approx(theirs.x_final[0], abs=1e-6)


def test_a_double_crossing_inside_one_step_is_found():
    # x = sin t stays above 0.999 for only 0.089 time units; the step is 0.5.
    both = StateGuard(lambda t, y: y[0] - 0.999, direction=0.0, name="peak")
    system = SwitchedSystem({"M": _follower()}, LENGTH, guards=(both,))
    sol = integrate(system, [0.0], 0.0, 2 * np.pi, dt=0.5)
    up, down = np.pi / 2 - math.acos(0.999), np.pi / 2 + math.acos(0.999)
    assert [e.direction for e in sol.events] == [1.0, -1.0]
    assert sol.events[0].t == pytest.approx(up, abs=2e-3)
    assert sol.events[1].t == pytest.approx(down, abs=2e-3)
    falling = StateGuard(both.fun, direction=-1.0, name="peak")
    system = SwitchedSystem({"M": _follower()}, LENGTH, guards=(falling,))
    events = integrate(system, [0.0], 0.0, 2 * np.pi, dt=0.5).events
    assert [e.direction for e in events] == [-1.0]


def test_section_crossings_are_recorded_without_changing_the_trajectory():
    mode = _nonlinear_mode()
    plain = integrate(constant_system(mode, LENGTH), [0.2], 0.0, 10.0, dt=0.1)
    section = StateGuard(lambda t, y: y[0], direction=0.0, name="x=0")
    watched = integrate(SwitchedSystem({"N": mode}, LENGTH, guards=(section,)), [0.2], 0.0,
                        10.0, dt=0.1)
    assert watched.x_final[0] == plain.x_final[0]
    assert watched.work == plain.work
    assert len(watched.events) >= 2
    assert all(e.kind == "section" and abs(e.guard_value) < 1e-12 for e in watched.events)


def test_a_terminal_guard_stops_the_integration():
    stop = StateGuard(lambda t, y: y[0] - 0.5, direction=1.0, terminal=True, name="stop")
    sol = integrate(SwitchedSystem({"M": _follower()}, LENGTH, guards=(stop,)), [0.0], 0.0,
                    10.0, dt=0.1)
    assert sol.terminated
    assert sol.t_final == pytest.approx(math.asin(0.5), abs=1e-5)


def test_linear_mode_orbit_is_its_periodic_solution():
    model = ViscoelasticModel(maxwell_state(1.0, 2.0, 0.7, neutral_length=0.3),
                              maxwell_state(0.0, 0.5, 1.0))
    mode = model.A.mode("A")
    length = SineLength(0.8, 1.7, 0.2)
    t0 = 0.4
    system = constant_system(mode, length)
    times = t0 + np.linspace(0, 2 * np.pi / 1.7, 9, endpoint=False)
    sol = integrate(system, mode.orbit(length, t0), t0, t0 + 2 * np.pi / 1.7, dt=0.005,
                    samples=times)
    expected = np.array([mode.orbit(length, t) for t in times])
    assert np.abs(sol.x - expected).max() < 1e-10


def test_projection_jump_lands_on_the_target_orbit_with_zero_jacobian():
    model = ViscoelasticModel(maxwell_state(1.0, 1.0, 1.0), maxwell_state(0.0, 0.5, 1.0),
                              jump="projection")
    stim = PulseTrain(1.0, 0.0, 0.5, 3.5, 1.0)
    system = model.system(LENGTH, stim)
    sol = integrate(system, [5.0], 0.0, 2 * np.pi, dt=0.01, variational=True)
    on = next(e for e in sol.events if e.name == "P_A")
    assert np.allclose(on.x_plus, system.modes["A"].orbit(LENGTH, on.t), atol=1e-14)
    assert np.all(sol.monodromy == 0.0)  # every start lands on the same orbit
    assert isinstance(system.switches[0].jump, Projection)


def test_numpy_and_scipy_references_agree_across_switches():
    model = ViscoelasticModel(maxwell_state(1.0, 1.0, 0.5), maxwell_state(0.0, 0.5, 1.0))
    system = pulse_train_system(model.A.mode("A"), model.B.mode("B"), LENGTH,
                                PulseTrain(1.0, 0.0, 0.5, 4.0, 1.0))
    a = integrate(system, [0.3], 0.0, 6 * np.pi, dt=0.01)
    b = integrate_scipy(system, [0.3], 0.0, 6 * np.pi, rtol=1e-11, atol=1e-13)
    assert a.x_final[0] == pytest.approx(b.x_final[0], abs=1e-9)
    assert a.work == pytest.approx(b.work, abs=1e-9)
    assert [e.name for e in a.events] == [e.name for e in b.events] == ["P_A", "P_B"] * 3


def test_modes_must_share_one_state_dimension():
    with pytest.raises(HybridloopError, match="dimension"):
        SwitchedSystem({"A": _follower(), "B": LinearMode("B", np.eye(2), np.zeros((2, 3)),
                                                          [1, 0], [0, 0, 0])}, LENGTH)
