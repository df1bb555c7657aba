"""Mean-field crossbridge lattice: closed form, conservation, kernel vs reference, monodromy,
and the Monte Carlo (stored reference numbers and a reduced live run)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from hybridloop.core.errors import ScenarioError
from hybridloop.core.protocol import ConstantStimulus, IsometricLength, PulseTrain, SineLength
from hybridloop.models.meanfield.batch import integrate, make_plan
from hybridloop.models.meanfield.ops import Pivots, pivots
from hybridloop.models.meanfield.rhs import (
    Lattice,
    MeanfieldParams,
    anchor_grid,
    bernoulli_state,
    huxley_closed_form,
)
from hybridloop.models.meanfield.steady import steady_state

LOW, HIGH = math.exp(-5.0), 0.15
DATA = Path(__file__).parent / "data" / "meanfield_mc.json"


def small(closure: str, **kw) -> MeanfieldParams:
    """A coarse discretisation (fast) that keeps every rule of the model."""
    return MeanfieldParams(closure=closure, **{"exact": 12, "ratio": 1.5, "max_gap": 600,
                                               "max_cluster": 40, **kw})


def test_huxley_closed_form_numbers():
    """ε = 1, the paper's D, E, K: I0 = K e^{E + E²/2D}, ρ = I0/(1 + I0), T = ρ(1 + E/D)."""
    cf = huxley_closed_form(MeanfieldParams())
    assert cf["attached"] == pytest.approx(0.35333, abs=5e-6)
    assert cf["tension"] == pytest.approx(0.35686, abs=5e-6)


@pytest.mark.parametrize("closure", ["gaps", "runs"])
def test_steady_state_at_eps_one_is_the_huxley_model(closure):
    p = MeanfieldParams(closure=closure, max_gap=120)
    lat = Lattice(p, anchor_grid(p, 0.0, 0.0))
    x = steady_state(lat, bernoulli_state(lat, 0.35), 1.0, 0.0)
    cf = huxley_closed_form(p)
    assert float(lat.attached(x[:, None])[0]) == pytest.approx(cf["attached"], abs=1e-8)
    assert float(lat.tension(x[:, None], 0.0)[0]) == pytest.approx(cf["tension"], abs=1e-8)


def test_pivots_conserve_count_and_length():
    piv = Pivots(pivots(0, 10, 400, 1.3), 1)
    y = np.arange(0, 400)
    lo, hi, w_lo, w_hi = piv.assign(y)
    assert np.allclose(w_lo + w_hi, 1.0)
    assert np.allclose(w_lo * piv.x[lo] + w_hi * piv.x[hi], y)
    # beyond the last pivot: the sites y + 1 are kept on the last pivot
    lo, hi, w_lo, w_hi = piv.assign(np.array([500]))
    assert lo[0] == hi[0] == piv.size - 1 and w_lo[0] * 401 == pytest.approx(501)


@pytest.mark.parametrize("closure", ["gaps", "runs"])
def test_conservation_through_switches_and_length_changes(closure):
    """Sites = 1 and strain mass = attached fraction (from the lattice) to round-off (gaps
    longer than max_gap would lose their count: none get there in this run). Classical RK4:
    the Lawson step projects onto these invariants, so only the right-hand side itself can
    show that it keeps them."""
    p = small(closure, max_gap=1500)
    lat = Lattice(p, anchor_grid(p, -1.0, 1.0))
    x = bernoulli_state(lat, 0.2)
    omega = 2 * math.pi / 4.0
    stim = PulseTrain(HIGH, LOW, math.radians(45), math.pi, omega)
    plan = make_plan(stim, 0.0, 6.0, 0.01)
    out = integrate(lat, x, [plan], [SineLength(1.0, omega)], engine="numpy", method="rk4")
    sites, mass = lat.invariants(out.X)
    assert abs(sites[0]) < 1e-12 and abs(mass[0]) < 1e-12
    assert lat.strain_mass(out.X)[0] == pytest.approx(out.attached[0][-1], abs=1e-12)
    assert np.all(out.X > -1e-12)


@pytest.mark.slow  # compiles one put and one get kernel per group of fields (~10 s)
def test_kernel_transfers_are_exact_round_trips():
    """Every field of every transfer group (``put``/``get``, one flat buffer per dtype) reads
    back bit for bit what was written: the flat offsets and the row-major index decomposition
    of 1-, 2- and 3-dimensional fields agree with NumPy's."""
    from hybridloop.kernels.meanfield_lawson import LawsonBatch, LawsonConfig

    from hybridloop.core.runtime import init_taichi
    from hybridloop.models.meanfield.taichi_driver import _get, _put

    init_taichi(default_fp="f64")
    kern = LawsonBatch(LawsonConfig(4, 5, 3, 7, 2, 6, entries=2, levels=2))  # smallest sizes
    rng = np.random.default_rng(7)
    for group, names in kern.GROUPS.items():
        arrays = {}
        for name in names:
            field = getattr(kern, name)
            arrays[name] = (rng.integers(-99, 99, field.shape, dtype=np.int32)
                            if "i32" in str(field.dtype) else rng.standard_normal(field.shape))
        _put(kern, group, arrays)
        back = _get(kern, group)
        for name in names:
            assert np.array_equal(back[name], arrays[name]), (group, name)


@pytest.mark.parametrize("closure,method", [pytest.param("gaps", "lawson", marks=pytest.mark.slow),
                                            ("runs", "lawson"), ("runs", "rk4")])
def test_kernel_matches_numpy_reference(closure, method):
    p = small(closure)
    lat = Lattice(p, anchor_grid(p, -1.0, 1.0))
    x = np.stack([bernoulli_state(lat, 0.2), bernoulli_state(lat, 0.3)], axis=1)
    omegas = (2 * math.pi / 3.0, 2 * math.pi / 5.0)
    stims = [PulseTrain(HIGH, LOW, math.radians(45), math.pi, w) for w in omegas]
    plans = [make_plan(s, 0.0, 3.0, 0.02) for s in stims]
    lengths = [SineLength(1.0, w) for w in omegas]
    ref = integrate(lat, x, plans, lengths, engine="numpy", method=method)
    ker = integrate(lat, x, plans, lengths, engine="taichi", method=method)
    assert np.max(np.abs(ref.X - ker.X)) < 1e-12
    assert np.allclose(ref.work, ker.work, rtol=0, atol=1e-12)
    for a, b in zip(ref.force, ker.force, strict=True):
        assert np.max(np.abs(a - b)) < 1e-12


@pytest.mark.slow
@pytest.mark.parametrize("method", ["lawson", "rk4"])
def test_monodromy_matches_finite_differences(method):
    """Kernel central differences of the return map vs the exact derivative (complex step)
    of the NumPy reference's discrete map, on a short pulse-train cycle."""
    from hybridloop.models.meanfield.model import MeanfieldModel
    from hybridloop.models.meanfield.orbit import monodromy_complex_step, monodromy_fd

    model = MeanfieldModel(small("runs", max_cluster=20, strain_margin=0.4, integrator=method))
    omega = 2 * math.pi / 2.0
    system = model.system(SineLength(0.5, omega), PulseTrain(HIGH, LOW, 0.8, 3.0, omega))
    x = model.initial_state(system)
    exact = monodromy_complex_step(model, system, x, 0.0, 0.02)
    fd = monodromy_fd(model, system, x, 0.0, 0.02, central=True)
    assert np.max(np.abs(exact - fd)) < 1e-6 * max(1.0, np.max(np.abs(exact)))
    # the monodromy keeps the invariants: perturbations of sites are not damped
    assert np.allclose(model.lattice(-0.5, 0.5).site_weights @ exact,
                       model.lattice(-0.5, 0.5).site_weights, atol=1e-9)


def _mc_reference() -> dict:
    """Richardson-extrapolated Monte Carlo isometric numbers (tests/data/meanfield_mc.json)."""
    d = json.loads(DATA.read_text())
    runs = d["runs"]
    out = {}
    for key in runs["0.01"]["isometric"]:
        vals = {}
        for q in ("tension", "attached"):
            a = np.array(runs["0.02"]["isometric"][key][q])
            b = np.array(runs["0.01"]["isometric"][key][q])
            ext = 2 * b - a
            vals[q] = (float(ext.mean()), float(ext.std(ddof=1) / math.sqrt(ext.size)))
        out[float(key)] = vals
    return out


@pytest.mark.skipif(not DATA.exists() or "0.01" not in json.loads(DATA.read_text())["runs"],
                    reason="no stored Monte Carlo reference")
@pytest.mark.slow
@pytest.mark.parametrize("closure", ["gaps", "runs"])
def test_isometric_steady_state_against_stored_monte_carlo(closure):
    """Within 4 % at every ε of the stored N = 500,000 Monte Carlo (dt → 0 by Richardson),
    the tolerance measured in docs/meanfield.md (worst miss ~3 % at ε = e^-5)."""
    from hybridloop.models.meanfield.model import MeanfieldModel

    model = MeanfieldModel(MeanfieldParams(closure=closure, max_gap=1500))
    lat = model.lattice(0.0, 0.0)
    for eps, ref in _mc_reference().items():
        x = model.steady_state(lat, eps, 0.0)
        tension = float(lat.tension(x[:, None], 0.0)[0])
        assert tension == pytest.approx(ref["tension"][0], rel=0.04), eps


def test_reduced_live_monte_carlo_at_high_eps():
    """N = 40,000 (4 rings), dt 0.02 and 0.01 → Richardson; ε = 0.15 tension within
    1.5 % + 4 SE of the mean field (the stored N = 500,000 comparison is within 1 %)."""
    from hybridloop.models.crossbridge import CrossbridgeParams, CrossbridgeRun
    from hybridloop.models.meanfield.model import MeanfieldModel

    params = CrossbridgeParams(n=40_000, groups=4)
    levels = []
    for dt in (0.02, 0.01):
        run = CrossbridgeRun(params, 3, dt)
        run.equilibrate(0.0, HIGH, 30.0)
        tr = run.advance(IsometricLength(0.0), ConstantStimulus(HIGH), 10.0)
        levels.append(np.array([tr.extra[f"force_g{g}"][1:].mean() for g in range(4)]))
    ext = 2 * levels[1] - levels[0]
    se = ext.std(ddof=1) / 2.0
    model = MeanfieldModel(MeanfieldParams(max_gap=600))
    lat = model.lattice(0.0, 0.0)
    mf = float(lat.tension(model.steady_state(lat, HIGH, 0.0)[:, None], 0.0)[0])
    assert abs(mf - ext.mean()) < 0.015 * mf + 4 * se


@pytest.mark.parametrize("integrator,dt,stimulus,key", [
    ("rk4", 0.05, "pulse-train", "run.dt"),  # 0.05 · (0.15 · 600 + 3) = 4.65 >= 2.7
    ("lawson", 0.6, "pulse-train", "run.dt"),
    ("lawson", 0.1, "sampled", "model.integrator"),
])
def test_unusable_step_is_a_scenario_error(integrator, dt, stimulus, key):
    from hybridloop.scenario.specs.meanfield import check

    model = {"max_gap": 600, "engine": "taichi", "integrator": integrator}
    scenario = {"stimulus": {"type": stimulus, "high": 0.15, "low": LOW},
                "run": {"dt": dt}}
    with pytest.raises(ScenarioError, match=key.replace(".", r"\.")):
        check(model, scenario)
    legal = {"lawson": 0.1, "rk4": 0.01}[integrator]  # the same model at its default step
    check(model, {**scenario, "run": {"dt": legal},
                  "stimulus": {"type": "pulse-train", "high": 0.15, "low": LOW}})


@pytest.mark.parametrize("integrator, dt", [("lawson", 0.1), ("rk4", 0.01)])
def test_the_default_step_follows_the_integrator(tmp_path, integrator, dt):
    """``run.dt`` left out: the chosen integrator's step (RK4 at 0.1 would be refused)."""
    from hybridloop.scenario.load import load_scenario

    path = tmp_path / "mf.toml"
    path.write_text(f"""
name = "mf"
description = "test"
[model]
type = "crossbridge-meanfield"
integrator = "{integrator}"
[length]
type = "sine"
[stimulus]
type = "pulse-train"
high = 0.15
low = {LOW}
on = 45.0
off = 180.0
""")
    assert load_scenario(path)["run"]["dt"] == dt


def _richardson(a, b):
    a, b = np.asarray(a), np.asarray(b)
    se = np.sqrt(4 * b.std(axis=0, ddof=1) ** 2 + a.std(axis=0, ddof=1) ** 2) / math.sqrt(
        a.shape[0])
    return (2 * b - a).mean(axis=0), se


@pytest.mark.skipif(not DATA.exists() or "0.01" not in json.loads(DATA.read_text())["runs"],
                    reason="no stored Monte Carlo reference")
def test_switch_transients_against_stored_monte_carlo():
    """RMS error < 5 % of each transient's range (measured: 0.8 % on, 1.6 % off)."""
    from hybridloop.models.meanfield.model import MeanfieldModel

    runs = json.loads(DATA.read_text())["runs"]
    t = np.array(runs["0.01"]["transient"]["t"])
    ref, _ = _richardson(runs["0.02"]["transient"]["tension"],
                         runs["0.01"]["transient"]["tension"])
    pulse = PulseTrain(HIGH, LOW, 2 * math.pi * 0.1, 2 * math.pi * 0.5, 2 * math.pi / 100.0)
    model = MeanfieldModel()
    tr = model.simulate(IsometricLength(0.0), pulse, t_stop=100.0, dt=model.dt_default)
    f = np.interp(t, tr.t, tr.force)
    for window in ((t >= 10) & (t < 50), t >= 50):
        span = ref[window].max() - ref[window].min()
        assert np.sqrt(np.mean((f[window] - ref[window]) ** 2)) < 0.05 * span


@pytest.mark.skipif(not DATA.exists() or "0.01" not in json.loads(DATA.read_text())["runs"],
                    reason="no stored Monte Carlo reference")
@pytest.mark.slow
def test_fig6_work_loop_at_t40_against_stored_monte_carlo():
    """The periodic work loop at T = 40: r >= 0.99 and W within 3 SEM + 2 % (measured:
    r 0.9998, W 0.1203 against 0.1204 ± 0.0012)."""
    from hybridloop.models.meanfield.model import MeanfieldModel

    runs = json.loads(DATA.read_text())["runs"]
    a, b = runs["0.02"]["loops"]["40"], runs["0.01"]["loops"]["40"]
    ref, _ = _richardson(a["work_loop"]["force"], b["work_loop"]["force"])
    w_ref, w_se = _richardson(a["work_loop"]["net_work"], b["work_loop"]["net_work"])
    omega = 2 * math.pi / 40.0
    model = MeanfieldModel(reach=(-1.0, 1.0))
    system = model.system(SineLength(1.0, omega),
                          PulseTrain(HIGH, LOW, math.radians(45), math.pi, omega))
    x, w = model.periodic_orbits([system], 0.0)
    tr = model.new_run(0, model.dt_default)
    tr.load(x[0])
    trace = tr.advance(system.length, system.stimulus, 40.0)
    from hybridloop.core.work import pearson_r

    force = trace.loop(omega, 0, len(ref)).force
    assert pearson_r(ref, force) >= 0.99
    assert abs(w[0] - w_ref) < 3 * w_se + 0.02 * abs(w_ref)
