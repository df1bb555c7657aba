"""Continuation of spliced periodic orbits: exact derivatives, closed forms, single-orbit runs."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from hybridloop import load_scenario
from hybridloop.core.protocol import IsometricLength
from hybridloop.models.viscoelastic import exact_cycle_work
from hybridloop.switched.branch import Settings
from hybridloop.switched.continuation import continue_branch
from hybridloop.switched.modes import FunctionMode
from hybridloop.switched.poincare import find_orbit
from hybridloop.switched.sensitivity import Family, cycle_map
from hybridloop.switched.system import SwitchedSystem
from hybridloop.workflows.continuation import scenario_family

ROOT = Path(__file__).resolve().parents[1]
MAXWELL = ROOT / "scenarios" / "examples" / "workmap_maxwell.toml"
HILL = ROOT / "scenarios" / "examples" / "continuation_hill_frequency.toml"


def _maxwell(dt: float = 0.002):
    return load_scenario(MAXWELL, [f"run.dt={dt}"])


@pytest.mark.parametrize("key, p", [("length.omega", 1.3), ("stimulus.on", 40.0),
                                    ("stimulus.off", 200.0), ("model.A.viscosity", 0.7),
                                    ("length.amplitude", 0.8)])
def test_parameter_derivative_is_the_derivative_of_the_return_map(key, p):
    # ∂P/∂p from the switching-time sensitivity vs central differences of the simulated map
    # (the difference quotient is only a check: its own error is O(h²) + step-count jumps)
    scenario = _maxwell(0.001)
    family = scenario_family(scenario, key)
    x = np.array([0.3])
    mv = cycle_map(family, x, p, dt=0.001)
    h = 1e-4 * max(1.0, abs(p))
    fd = (cycle_map(family, x, p + h, dt=0.001).px - cycle_map(family, x, p - h, dt=0.001).px
          ) / (2 * h)
    assert mv.dp == pytest.approx(fd, rel=1e-5, abs=1e-9)


def _closed_forms(scenario, key, point):
    sc = scenario.replace(**{key: point.p})
    model, length, stim = sc.model(), sc.length_protocol(), sc.stimulus_protocol()
    return exact_cycle_work(model, length, stim), model.multipliers(stim)[0]


@pytest.mark.parametrize("key, start, stop", [
    pytest.param("length.omega", 0.8, 1.6, marks=pytest.mark.slow),
    pytest.param("stimulus.on", 20.0, 120.0, marks=pytest.mark.slow),
    ("stimulus.off", 180.0, 300.0)])
def test_maxwell_branch_matches_the_closed_forms(key, start, stop):
    # multiplier exp(−(Δt_A/τ_A + Δt_B/τ_B)) and the exact piecewise net work, to 1e-8
    scenario = _maxwell()
    family = scenario_family(scenario, key)
    step = (stop - start) / 4
    st = Settings(start, stop, step, step * 1e-3, step, 20, dt=0.002)
    branch = continue_branch(family, [0.0], st)
    assert branch.stop_reason.startswith("reached stop")
    assert branch.points[-1].p == pytest.approx(stop, abs=1e-12)
    assert len(branch.points) >= 5
    for point in branch.points:
        work, mu = _closed_forms(scenario, key, point)
        assert point.work == pytest.approx(work, abs=1e-8)
        assert point.multipliers[0].real == pytest.approx(mu, abs=1e-8)
        assert point.stable


@pytest.mark.slow
def test_fixed_duty_moves_both_planes_and_the_section():
    scenario = _maxwell()
    family = scenario_family(scenario, "stimulus.on", fixed_duty=True)
    st = Settings(30.0, 150.0, 30.0, 0.01, 30.0, 20, dt=0.002)
    branch = continue_branch(family, [0.0], st)
    duty = (225.0 - 30.0)
    for point in branch.points:
        sc = scenario.replace(**{"stimulus.on": point.p % 360,
                                 "stimulus.off": (point.p + duty) % 360})
        work = exact_cycle_work(sc.model(), sc.length_protocol(), sc.stimulus_protocol())
        assert point.work == pytest.approx(work, abs=1e-8)


@pytest.mark.slow
def test_hill_branch_equals_single_orbit_runs():
    # the branch points are the orbits find_orbit gives at the same ω (same RK4 steps)
    scenario = load_scenario(HILL)
    family = scenario_family(scenario, "length.omega")
    st = Settings(3.0, 9.0, 1.0, 1e-3, 2.0, 20, dt=scenario["run"]["dt"])
    branch = continue_branch(family, [0.5], st)
    assert branch.stop_reason.startswith("reached stop")
    for point in branch.points:
        sc = scenario.replace(**{"length.omega": point.p})
        system = sc.model().system(sc.length_protocol(), sc.stimulus_protocol())
        single = find_orbit(system, math.radians(60.0), sc.model().initial_state(system),
                            dt=sc["run"]["dt"], max_cycles=2)
        assert point.work == pytest.approx(single.work, abs=1e-8)
        assert np.allclose(point.multipliers, single.multipliers, atol=1e-8)
        assert np.allclose(point.x, single.fixed_point, atol=1e-8)


def _rotation_family() -> Family:
    # x' = (p I + β J) x + b cos ωt: multipliers exp((p ± iβ) T), a Neimark–Sacker point at 0
    beta, omega = 1.3, 1.0

    def make(p):
        A = np.array([[p, -beta], [beta, p]])
        mode = FunctionMode("m", 2, lambda t, x, L, v: A @ x + np.array([math.cos(omega * t), 0]),
                            lambda t, x, L, v: x[0], lambda t, x, L, v: A)
        return SwitchedSystem({"m": mode}, IsometricLength(0.0, omega))

    return Family(make, lambda p: 0.0, "p")


def test_neimark_sacker_point_of_a_linear_rotation():
    st = Settings(-0.2, 0.15, 0.1, 1e-5, 0.1, 20, dt=0.02, transient=0)
    branch = continue_branch(_rotation_family(), [0.0, 0.0], st)
    kinds = [(s.kind, s.point.p) for s in branch.special]
    assert [k for k, _ in kinds] == ["neimark-sacker"]
    # RK4's own multiplier crosses the circle where |R(h(p ± iβ))| = 1: p ≈ 0 to O(h⁴)
    assert kinds[0][1] == pytest.approx(0.0, abs=1e-6)
    assert branch.points[0].stable and not branch.points[-1].stable


@pytest.mark.slow
def test_structure_change_stops_the_branch_where_a_section_guard_is_grazed():
    # a non-resetting guard x = 0.5 is crossed once the forced response's amplitude b/|iω − a|
    # exceeds 0.5; the branch stops there with the reason named
    from hybridloop.switched.system import StateGuard

    def make(b):
        mode = FunctionMode("m", 1, lambda t, x, L, v: [-x[0] + b * math.cos(t)],
                            lambda t, x, L, v: x[0], lambda t, x, L, v: [[-1.0]])
        guard = StateGuard(lambda t, y: y[0] - 0.5, direction=1.0, name="level")
        return SwitchedSystem({"m": mode}, IsometricLength(0.0, 1.0), guards=(guard,))

    family = Family(make, lambda p: 0.0, "b")
    st = Settings(0.2, 1.2, 0.1, 1e-6, 0.1, 50, dt=0.01, transient=0)
    branch = continue_branch(family, [0.0], st)
    assert "switching structure changed" in branch.stop_reason
    p = float(branch.stop_reason.split("≈ ")[1].split(":")[0])
    # amplitude of the periodic response of x' = −x + b cos t is b/√2
    assert p == pytest.approx(0.5 * math.sqrt(2.0), abs=1e-5)
