"""Poincaré return maps: fixed points, monodromy, multipliers, convergence, the CLI."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from hybridloop.cli.main import cli
from hybridloop.core.protocol import PulseTrain, SineLength
from hybridloop.models.viscoelastic import MaxwellArm, ViscoelasticModel, ViscoelasticState
from hybridloop.switched.integrate import saltation
from hybridloop.switched.jumps import UserJump
from hybridloop.switched.modes import FunctionMode
from hybridloop.switched.poincare import fd_monodromy, find_orbit, return_map
from hybridloop.switched.system import StateGuard, Switch, SwitchedSystem, pulse_train_system

LENGTH = SineLength(1.0, 1.0, 0.0)
SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def _two_arm_model(jump="identity"):
    a = ViscoelasticState(1.0, 0.3, (MaxwellArm(1.0, 2.0), MaxwellArm(2.0, 1.5)))
    b = ViscoelasticState(0.0, 0.1, (MaxwellArm(0.5, 3.0), MaxwellArm(0.3, 0.6)), 0.2)
    return ViscoelasticModel(a, b, jump)


def _nonlinear_mode(name, a, b):
    """A coupled, non-normal, nonlinear 2-D field driven by the length velocity."""
    def rhs(t, x, L, v):
        return np.array([-a * x[0] - x[0] ** 3 + v, x[0] - b * x[1] + 0.3 * x[0] * x[1]])

    def jac(t, x, L, v):
        return np.array([[-a - 3 * x[0] ** 2, 0.0], [1.0 + 0.3 * x[1], -b + 0.3 * x[0]]])

    return FunctionMode(name, 2, rhs, lambda t, x, L, v: x[0] + x[1] + L, jac_fun=jac)


def _nonlinear_system():
    stim = PulseTrain(1.0, 0.0, 0.5, 3.6, 1.0)
    system = pulse_train_system(_nonlinear_mode("A", 0.3, 0.25),
                                _nonlinear_mode("B", 0.15, 0.4), LENGTH, stim)
    squash = UserJump(lambda t, x: np.array([x[0], 0.5 * x[1] + 0.2 * x[0] ** 2]))
    return SwitchedSystem(system.modes, LENGTH, (system.switches[0], Switch(
        stim.phi_off, 1.0, "B", squash, "P_B")), default_mode="B")


def test_maxwell_multipliers_equal_the_closed_form():
    model = _two_arm_model()
    stim = PulseTrain(1.0, 0.0, math.radians(40), math.radians(250), 1.0)
    system = model.system(LENGTH, stim)
    res = find_orbit(system, stim.phi_on, model.initial_state(system), dt=0.01)
    # Diagonal linear ODE with piecewise-constant rates: μ_i = exp(−∮ k_i/c_i dt).
    t_a = math.radians(210)
    expected = [math.exp(-(1.0 / 2.0 * t_a + 0.5 / 3.0 * (2 * np.pi - t_a))),
                math.exp(-(2.0 / 1.5 * t_a + 0.3 / 0.6 * (2 * np.pi - t_a)))]
    assert np.allclose(np.sort(res.multipliers.real), np.sort(expected), rtol=1e-9)
    assert np.allclose(np.sort(model.multipliers(stim)), np.sort(expected), rtol=1e-12)
    assert np.all(res.multipliers.imag == 0)
    assert res.slowest_time_constant == pytest.approx(-2 * np.pi / math.log(max(expected)))
    assert res.residual < 1e-12


def test_multipliers_do_not_depend_on_the_section():
    system = _nonlinear_system()
    x0 = np.array([0.1, 0.0])
    found = [find_orbit(system, phase, x0, dt=0.01, transient=5)
             for phase in (0.5, 2.0, 3.6, 5.5)]
    reference = np.sort_complex(found[0].multipliers)
    assert np.min(np.abs(reference)) > 1e-4  # both directions contract, neither vanishes
    for res in found[1:]:
        assert np.allclose(np.sort_complex(res.multipliers), reference, rtol=1e-7, atol=1e-10)
    works = [res.work for res in found]
    assert np.ptp(works) < 1e-9  # the same orbit, whatever the section


def test_monodromy_agrees_with_finite_differences_of_the_return_map():
    system = _nonlinear_system()
    res = find_orbit(system, 1.0, [0.0, 0.0], dt=0.01)
    M_fd = fd_monodromy(system, res.fixed_point, 1.0, dt=0.01)
    assert np.abs(res.monodromy - M_fd).max() < 1e-7
    assert np.abs(M_fd).max() > 1e-2


def _guarded_system():
    """Mode A until x₁ rises through 0.2 (state guard, nonlinear reset), B until φ = 0."""
    reset = UserJump(lambda t, x: np.array([0.2 + 0.3 * x[1], 0.8 * x[1] - 0.1]))
    guard = StateGuard(lambda t, y: y[0] - 0.2, direction=1.0, target="B",
                       jump=reset, name="threshold", modes=("A",))
    back = Switch(0.0, 1.0, "A", name="P_0")
    return SwitchedSystem({"A": _nonlinear_mode("A", 1.0, 0.7),
                           "B": _nonlinear_mode("B", 0.4, 1.2)}, LENGTH, (back,), (guard,),
                          default_mode="B")


def test_saltation_matrices_make_the_monodromy_of_a_state_guard_exact():
    system = _guarded_system()
    res = find_orbit(system, 0.0, [0.0, 0.0], dt=0.005, mode="B")
    M_fd = fd_monodromy(system, res.fixed_point, 0.0, dt=0.005, mode="B")
    assert np.abs(res.monodromy - M_fd).max() < 1e-6
    _, _, sol = return_map(system, res.fixed_point, 0.0, dt=0.005, mode="B")
    ev = next(e for e in sol.events if e.kind == "guard")
    assert abs(ev.guard_value) < 1e-13
    guard = system.guards[0]
    S = saltation(system, guard, ev.t, ev.x_minus, ev.x_plus, "A", "B", guard.jump)
    # the correction term matters: without it the monodromy would be wrong
    assert np.abs(S - guard.jump.jacobian(ev.t, ev.x_minus)).max() > 0.05


def test_cycles_to_converge_follow_the_slowest_multiplier():
    model = _two_arm_model()
    stim = PulseTrain(1.0, 0.0, math.radians(40), math.radians(250), 3.0)
    length = SineLength(1.0, 3.0, 0.0)
    system = model.system(length, stim)
    res = find_orbit(system, stim.phi_on, model.initial_state(system), dt=0.005,
                     tolerance=1e-8)
    assert res.max_abs_multiplier > 0.3  # slow: many cycles
    assert res.cycles_to_converge is not None and res.cycles_to_converge > 5
    assert abs(res.cycles_to_converge - res.cycles_predicted) <= 2
    d = res.distances
    ratios = d[-4:] / d[-5:-1]
    assert np.allclose(ratios, res.max_abs_multiplier, rtol=1e-2)


def test_a_projection_splice_is_reached_in_one_cycle():
    model = _two_arm_model("projection")
    stim = PulseTrain(1.0, 0.0, math.radians(40), math.radians(250), 1.0)
    system = model.system(LENGTH, stim)
    res = find_orbit(system, math.radians(100), np.array([3.0, -2.0]), dt=0.01)
    assert np.all(res.multipliers == 0)
    assert res.cycles_to_converge == 1
    assert np.allclose(res.fixed_point, system.modes["A"].orbit(LENGTH, math.radians(100)),
                       atol=1e-9)


def test_cli_poincare_json_reports_the_closed_form(capsys, tmp_path):
    scenario = SCENARIOS / "examples" / "workmap_maxwell.toml"
    png = tmp_path / "orbit.png"
    rc = cli(["poincare", str(scenario), "--json", "--section", "100", "--png", str(png),
              "--set", "model.B.viscosity=1.0"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("section_deg", "fixed_point", "multipliers", "max_abs_multiplier",
                "cycles_to_converge"):
        assert key in out
    assert out["section_deg"] == pytest.approx(100.0)
    t_a = math.radians(225 - 30)
    mu = math.exp(-(1.0 / 0.5 * t_a + 0.5 / 1.0 * (2 * np.pi - t_a)))
    assert out["multipliers"] == [[pytest.approx(mu, rel=1e-8), 0.0]]
    assert out["max_abs_multiplier"] == pytest.approx(mu, rel=1e-8)
    assert png.stat().st_size > 10000


def test_cli_poincare_text_and_errors(capsys):
    rc = cli(["poincare", "paper/figS1_hill_orbit", "--no-png"])
    text = capsys.readouterr().out
    assert rc == 0
    assert "fixed point          0.5" in text and "multipliers          0" in text
    rc = cli(["poincare", str(SCENARIOS / "paper" / "fig2bc_sheared_ellipse.toml"), "--no-png"])
    err = capsys.readouterr().err
    assert rc == 2
    assert "model.type" in err and "switched model" in err and len(err.strip().splitlines()) == 1


def test_the_chord_variant_of_the_one_finder_reaches_the_same_orbit():
    """``solve_orbit`` steered by a sampler's data: with ``chord`` (the mean-field variant's
    Newton, which keeps ∂P/∂x while the iteration contracts) on the nonlinear reference system
    it reaches the fixed point and multipliers that full Newton reaches."""
    from hybridloop.switched.poincare import ReferenceSampler, solve_orbit

    class Chord(ReferenceSampler):
        chord = True
        max_newton = 40

    system = _nonlinear_system()
    full = solve_orbit(ReferenceSampler(system, 1.0, 0.01), [0.0, 0.0])
    chord = solve_orbit(Chord(system, 1.0, 0.01), [0.0, 0.0])
    assert np.abs(chord.fixed_point - full.fixed_point).max() < 1e-9
    assert np.allclose(np.sort_complex(chord.multipliers), np.sort_complex(full.multipliers),
                       atol=1e-8)
    assert chord.work == pytest.approx(full.work, rel=1e-9)


def test_a_newton_failure_names_the_sampler():
    """A sampler's ``label`` prefixes the finder's one-line error."""
    from hybridloop.core.errors import HybridloopError
    from hybridloop.switched.poincare import ReferenceSampler, solve_orbit

    class Named(ReferenceSampler):
        label = "test orbit"

    with pytest.raises(HybridloopError, match=r"^test orbit: Newton's method did not converge "
                                              r"in 1 steps"):
        solve_orbit(Named(_nonlinear_system(), 1.0, 0.01), [3.0, -2.0], transient=0,
                    max_newton=1)
