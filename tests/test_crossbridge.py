"""The crossbridge ensemble: rules, closed form, NumPy twin, reproducibility, scenario keys."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate

from hybridloop.core.errors import ScenarioError
from hybridloop.core.protocol import ConstantStimulus, IsometricLength, PulseTrain, SineLength
from hybridloop.models.crossbridge import CrossbridgeModel, CrossbridgeParams, attach_tables
from hybridloop.models.crossbridge_numpy import beta_cases
from hybridloop.scenario.load import validate

LOW = math.exp(-5.0)


def test_tabulated_beta_is_the_five_cases():
    """β = ε^{max(0, min(i,C) + min(j,C) − C)/C}, the kernel's table, equals the Methods."""
    C = 11
    for eps in (0.15, LOW, 0.9):
        for i in range(0, C + 4):
            for j in range(0, C + 4):
                k = max(0, min(i, C) + min(j, C) - C)
                assert eps ** (k / C) == pytest.approx(beta_cases(i, j, eps, C), rel=1e-14)


def test_attach_table_integrates_across_a_switch():
    """A step holding a switch of ε gets 1 − exp(−Σ Δt_i ε_i^{k/C}) exactly."""
    dt, C = 0.1, 11
    stim = PulseTrain(high=0.15, low=LOW, phi_on=0.0, phi_off=math.pi, omega=1.0)
    step = 31  # [3.1, 3.2] holds the off switch at π
    table = attach_tables(stim, step, dt, 1, C)[0]
    k = np.arange(C + 1)
    before = math.pi - step * dt
    expected = 1 - np.exp(-(before * 0.15 ** (k / C) + (dt - before) * LOW ** (k / C)))
    np.testing.assert_allclose(table, expected, rtol=1e-12)


def _closed_form_eps1(dt: float, D: float = 100.0, E: float = 1.0, K: float = 0.2):
    """Attached fraction and tension of the isometric steady state at ε = 1.

    With ε = 1 every β is 1 and motors are independent two-state chains sampled after each
    step: a detached motor attaches with a = 1 − e^{−dt} and draws x ~ N(0, 1/D); an
    attached one detaches with b(x) = 1 − exp(−dt g(x)), x fixed (isometric). Balancing
    π_D a = ∫π_A(x) b(x) dx with π_A(x) = π_D a φ(x)/b(x) gives p = a E[1/b] / (1 + a E[1/b])
    and T = a E[(x+1)/b] / (1 + a E[1/b]); dt → 0 recovers p = E[1/g] / (1 + E[1/g]).
    """
    sd = 1 / math.sqrt(D)

    def phi(x):
        return math.exp(-0.5 * (x / sd) ** 2) / (sd * math.sqrt(2 * math.pi))

    def b(x):
        return -math.expm1(-dt * math.exp(-E * (x + 1)) / K)

    a = -math.expm1(-dt)
    inv_b = integrate.quad(lambda x: phi(x) / b(x), -12 * sd, 12 * sd)[0]
    x_inv_b = integrate.quad(lambda x: (x + 1) * phi(x) / b(x), -12 * sd, 12 * sd)[0]
    return a * inv_b / (1 + a * inv_b), a * x_inv_b / (1 + a * inv_b)


def test_closed_form_reduces_to_the_continuum_limit():
    g_inv = 0.2 * math.exp(1.0 + 1.0 / 200)  # E[1/g] for x ~ N(0, 1/100)
    p, T = _closed_form_eps1(1e-5)
    assert p == pytest.approx(g_inv / (1 + g_inv), rel=1e-4)
    assert T == pytest.approx(g_inv / (1 + g_inv) * 1.01, rel=1e-4)


def test_isometric_steady_state_at_eps_one_matches_closed_form():
    """Kernel within 4 standard errors of the exact discrete-time stationary state."""
    dt, replicas = 0.05, 6
    model = CrossbridgeModel(CrossbridgeParams(n=20_000))
    tension, attached = [], []
    for r in range(replicas):
        tr = model.simulate(IsometricLength(0.0), ConstantStimulus(1.0), t_stop=40.0, dt=dt,
                            seed=100 + r)
        keep = tr.t >= 10.0  # relaxation time 1/(1 + g) ≈ 0.35: long gone
        tension.append(tr.force[keep].mean())
        attached.append(tr.extra["attached"][keep].mean())
    p, T = _closed_form_eps1(dt)
    for values, exact in ((attached, p), (tension, T)):
        se = np.std(values, ddof=1) / math.sqrt(replicas)
        assert abs(np.mean(values) - exact) < 4 * se + 1e-12
    # the test can tell dt apart: the continuum value is many standard errors away
    p0, _ = _closed_form_eps1(1e-6)
    assert abs(np.mean(attached) - p0) > 4 * np.std(attached, ddof=1) / math.sqrt(replicas)


@pytest.mark.parametrize("distance, chain, n, C", [
    ("lattice", 0, 3000, 11), ("gaps", 100, 3000, 11),
    # an odd ring (hash pairs straddle the wrap) and another C (another threshold table)
    ("lattice", 0, 3001, 8)])
def test_kernel_equals_numpy_twin(distance, chain, n, C):
    """Same rules and random streams: identical attached states, forces to rounding."""
    params = CrossbridgeParams(n=n, C=C, distance=distance, chain=chain,
                               initial="equilibrated", equilibrate=3.0)
    length = SineLength(1.0, 2 * math.pi / 6.0)
    stim = PulseTrain(high=0.15, low=LOW, phi_on=math.radians(30), phi_off=math.radians(200),
                      omega=length.omega)
    taichi = CrossbridgeModel(params).start(length, stim, dt=0.05, seed=5)
    numpy_run = CrossbridgeModel(params.__class__(**{**params.__dict__, "engine": "numpy"}))
    twin = numpy_run.start(length, stim, dt=0.05, seed=5)
    a = taichi.advance(length, stim, 12.0)
    b = twin.advance(length, stim, 12.0)
    fa, anchor_a = taichi.state()
    fb, anchor_b = twin.state()
    assert np.array_equal(fa, fb)
    # anchors of the attached motors: equal up to libm's last-ulp differences (|a| < 3)
    np.testing.assert_allclose(anchor_a[fa == 1], anchor_b[fb == 1], rtol=0, atol=2e-15)
    np.testing.assert_allclose(a.force, b.force, rtol=1e-12, atol=1e-14)
    np.testing.assert_array_equal(a.extra["attached"], b.extra["attached"])
    assert 0.05 < a.extra["attached"][-1] < 0.6  # a non-trivial state was compared


def test_same_seed_same_trace_and_continuation():
    model = CrossbridgeModel(CrossbridgeParams(n=2000))
    length, stim = SineLength(1.0, 0.5), ConstantStimulus(0.15)
    one = model.simulate(length, stim, t_stop=6.0, dt=0.05, seed=3)
    two = model.simulate(length, stim, t_stop=6.0, dt=0.05, seed=3)
    other = model.simulate(length, stim, t_stop=6.0, dt=0.05, seed=4)
    np.testing.assert_array_equal(one.force, two.force)
    assert not np.array_equal(one.force, other.force)
    run = model.start(length, stim, dt=0.05, seed=3)
    first = run.advance(length, stim, 2.5)
    second = run.advance(length, stim, 6.0)
    joined = np.concatenate([first.force, second.force[1:]])
    np.testing.assert_array_equal(joined, one.force)


def test_interleaved_runs_keep_their_own_state():
    """Runs sharing one cached kernel swap their states in and out correctly."""
    model = CrossbridgeModel(CrossbridgeParams(n=2000))
    length, stim = IsometricLength(0.0), ConstantStimulus(0.15)
    alone = model.simulate(length, stim, t_stop=4.0, dt=0.05, seed=1)
    a = model.start(length, stim, dt=0.05, seed=1)
    b = model.start(length, stim, dt=0.05, seed=2)
    pieces = [a.advance(length, stim, 2.0), b.advance(length, stim, 2.0),
              a.advance(length, stim, 4.0)]
    np.testing.assert_array_equal(np.concatenate([pieces[0].force, pieces[2].force[1:]]),
                                  alone.force)


def test_attached_strains_follow_the_imposed_length():
    """Without detachment (K → ∞) every motor ends attached and T − L stays constant:
    T = (1/N) Σ (x_n + 1) with x_n = ξ_n + L(t) − L(t_attach,n)."""
    model = CrossbridgeModel(CrossbridgeParams(n=3000, K=1e15))
    length = SineLength(0.7, 0.4)
    tr = model.simulate(length, ConstantStimulus(1.0), t_stop=60.0, dt=0.05, seed=2)
    done = tr.t > 45.0
    assert np.all(tr.extra["attached"][done] == 1.0)
    offset = tr.force[done] - tr.length[done]
    np.testing.assert_allclose(offset, offset[0], atol=1e-12)
    np.testing.assert_allclose(tr.extra["mean_strain"][done] + 1.0, tr.force[done], rtol=1e-12)
    assert np.ptp(tr.force[done]) > 1.0  # the force did follow a 0.7-amplitude sine


def _scenario(**model):
    return {"name": "x", "model": {"type": "crossbridge", **model},
            "length": {"type": "sine", "omega": 1.0}, "stimulus": {"value": 0.15}}


def test_scenario_defaults_are_the_papers():
    s = validate(_scenario())
    assert (s["model"]["n"], s["model"]["D"], s["model"]["C"], s["model"]["E"],
            s["model"]["K"]) == (500_000, 100.0, 11, 1.0, 0.2)
    model = s.model()
    assert isinstance(model, CrossbridgeModel) and model.params.n == 500_000


@pytest.mark.parametrize("model, stim, key", [
    ({"n": 1000, "chain": 300}, {"value": 0.15}, "model.chain"),
    ({"n": 20}, {"value": 0.15}, "model.n"),
    ({"n": 1000}, {"value": -0.1}, "stimulus.value"),
    ({"distance": "far"}, {"value": 0.15}, "model.distance"),
])
def test_scenario_errors_name_the_key(model, stim, key):
    raw = _scenario(**model)
    raw["stimulus"] = stim
    with pytest.raises(ScenarioError) as err:
        validate(raw)
    assert err.value.key == key


def test_groups_are_independent_sub_ensembles():
    """groups = 4: four rings; their forces average to the total, and the kernel's groups
    match the NumPy twin's."""
    params = CrossbridgeParams(n=4000, groups=4)
    length, stim = SineLength(1.0, 1.0), ConstantStimulus(0.15)
    tr = CrossbridgeModel(params).simulate(length, stim, t_stop=5.0, dt=0.05, seed=8)
    twin = CrossbridgeModel(CrossbridgeParams(n=4000, groups=4, engine="numpy")).simulate(
        length, stim, t_stop=5.0, dt=0.05, seed=8)
    per_group = np.array([tr.extra[f"force_g{g}"] for g in range(4)])
    np.testing.assert_allclose(per_group.mean(axis=0), tr.force, rtol=1e-12)
    for g in range(4):
        np.testing.assert_allclose(twin.extra[f"force_g{g}"], tr.extra[f"force_g{g}"],
                                   rtol=1e-12)
    assert np.ptp(per_group[:, -1]) > 0  # the groups differ: independent randomness


@pytest.mark.parametrize("domain_sites", [1500, 40_000])
def test_domain_cut_does_not_change_the_run(monkeypatch, domain_sites):
    """Overlapped tiling: 26 or 1 domains per ring, ghost zones recomputed, same result as
    the NumPy twin bit for bit."""
    import hybridloop.kernels.crossbridge as kc

    import hybridloop.models.crossbridge as ce

    monkeypatch.setattr(kc, "DOMAIN_SITES", domain_sites)
    ce._ENGINES.clear()  # engines are cached by config; the cut is a module constant
    try:
        params = CrossbridgeParams(n=40_000, initial="equilibrated", equilibrate=2.0)
        assert params.kernel_config().domains == (26 if domain_sites == 1500 else 1)
        length = SineLength(1.0, 2 * math.pi / 5.0)
        stim = PulseTrain(0.15, LOW, 0.3, 2.5, length.omega)
        kern = CrossbridgeModel(params).simulate(length, stim, t_stop=3.0, dt=0.05, seed=9)
        twin = CrossbridgeModel(CrossbridgeParams(**{**params.__dict__, "engine": "numpy"}))
        ref = twin.simulate(length, stim, t_stop=3.0, dt=0.05, seed=9)
        np.testing.assert_array_equal(kern.extra["attached"], ref.extra["attached"])
        np.testing.assert_allclose(kern.force, ref.force, rtol=1e-12)
    finally:
        ce._ENGINES.clear()


def test_one_record_of_the_lattice_physics():
    """The Monte Carlo and the mean field take the lattice's physics from one record
    (``LatticeParams``): the same fields with the same defaults (N → ∞ aside), and each
    model's scenario keys have the record's defaults and units."""
    from hybridloop.models.lattice import LATTICE_FIELDS, LatticeParams
    from hybridloop.models.meanfield.rhs import MeanfieldParams
    from hybridloop.scenario.specs.crossbridge import FIELDS as MC_FIELDS
    from hybridloop.scenario.specs.meanfield import FIELDS as MF_FIELDS

    mc, mf, lattice = CrossbridgeParams(), MeanfieldParams(), LatticeParams()
    assert isinstance(mc, LatticeParams) and isinstance(mf, LatticeParams)
    assert mf.n == 0 and mc.n == lattice.n == 500_000
    for name, (unit, _) in LATTICE_FIELDS.items():
        if name != "n":
            assert getattr(mc, name) == getattr(mf, name) == getattr(lattice, name), name
        for params, spec in ((mc, MC_FIELDS), (mf, MF_FIELDS)):
            if name in spec:
                assert spec[name].default == getattr(params, name), name
                assert spec[name].unit == unit, name
    assert set(LATTICE_FIELDS) <= set(MC_FIELDS)
    assert {"C", "D", "E", "K", "distance", "equilibrate"} <= set(MF_FIELDS)
