"""The mean-field lattice's Lawson integrator: order, stability where RK4 fails, conservation,
and the defect guard (``hybridloop/models/meanfield/lawson.py``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hybridloop.core.errors import HybridloopError
from hybridloop.core.protocol import PulseTrain, SineLength
from hybridloop.models.meanfield.batch import integrate, make_plan
from hybridloop.models.meanfield.lawson import LawsonTables, cluster_basis
from hybridloop.models.meanfield.rhs import Lattice, MeanfieldParams, anchor_grid

LOW, HIGH = math.exp(-5.0), 0.15
PERIOD = 4.0
OMEGA = 2 * math.pi / PERIOD


def lattice(closure: str = "runs") -> Lattice:
    """Coarse pivots (fast) but the default max_gap, so the long-gap split is as stiff as in
    the paper's runs (rate ≈ 0.15 · 1500)."""
    p = MeanfieldParams(closure=closure, exact=12, ratio=1.5, max_cluster=40)
    return Lattice(p, anchor_grid(p, -1.0, 1.0))


def steady(lat: Lattice) -> np.ndarray:
    from hybridloop.models.meanfield.model import MeanfieldModel

    model = MeanfieldModel(lat.params, reach=(-1.0, 1.0))
    return model.steady_state(model.lattice(-1.0, 1.0), LOW, 0.0)


def run(lat, x, dt, method, t1=PERIOD, samples=10):
    stim = PulseTrain(HIGH, LOW, math.radians(40), math.radians(200), OMEGA)
    plan = make_plan(stim, 0.0, t1, dt, samples=samples * round(t1 / PERIOD))
    return integrate(lat, x, [plan], [SineLength(1.0, OMEGA)], method=method)


@pytest.fixture(scope="module")
def reference():
    lat = lattice()
    x = steady(lat)
    return lat, x, run(lat, x, 0.0025, "rk4")  # RK4 error ~(0.0025/0.05)^4 below Lawson's


@pytest.mark.slow
def test_lawson_converges_at_fourth_order(reference):
    """Force at 10 phases over a pulse-train cycle against fine RK4: halving dt from 0.2
    divides the error by >= 8 twice (order >= 3, approaching the 16 of fourth order), and
    dt = 0.1 is within 5e-4 of the force range (measured 2.7e-4 on this fast T = 4 cycle)."""
    lat, x, ref = reference
    errors = [np.max(np.abs(run(lat, x, dt, "lawson").force[0] - ref.force[0]))
              for dt in (0.2, 0.1, 0.05)]
    assert errors[0] / errors[1] >= 8 and errors[1] / errors[2] >= 8, errors
    span = np.ptp(ref.force[0])
    assert errors[1] < 5e-4 * span


def test_lawson_is_stable_where_rk4_is_not(reference):
    """dt = 0.1 is 8.5 times RK4's stability limit for this lattice
    (dt·(ε·max_gap + 3) < 2.7 → dt < 0.0118): RK4 blows up (an error, not a wrong
    answer), Lawson keeps the work within 1e-3 of the reference (measured 5.2e-4)."""
    lat, x, ref = reference
    with pytest.raises(HybridloopError, match="not finite|conservation"):
        run(lat, x, 0.1, "rk4")
    out = run(lat, x, 0.1, "lawson")
    assert abs(out.work[0] - ref.work[0]) < 1e-3 * abs(ref.work[0])


@pytest.mark.parametrize("closure", ["gaps", "runs"])
def test_lawson_keeps_every_invariant_and_the_sign(closure):
    """Sites, strain mass − attached fraction (and clusters − gaps) to round-off after 25
    Lawson steps of 0.2 through four switches, every component >= 0; the defect before
    projection (the local error's trace in the invariants) is reported and small."""
    lat = lattice(closure)
    x = steady(lat)
    out = run(lat, x, 0.2, "lawson", t1=5.0)
    drift = lat.invariant_rows @ (out.X[:, 0] - x)
    assert np.max(np.abs(drift)) < 1e-12
    assert np.all(out.X >= 0.0)
    assert 0.0 < out.defect < 1e-3


def test_too_long_a_step_is_an_error_not_an_answer(reference):
    """Steps of 1 (a quarter period): the defect exceeds the limit and the run is refused."""
    lat, x, _ = reference
    with pytest.raises(HybridloopError, match="reduce run.dt"):
        run(lat, x, 1.0, "lawson", samples=0)


def test_gap_exponentials_depend_on_the_plan_only():
    """Full steps share one exact exponential (λ_g = 1); shorter steps at switches take the
    nearest τ_k = (h/2)·2^(−k/16), so λ_g stays within 2^(±1/32) of 1."""
    lat = lattice()
    stim = PulseTrain(HIGH, LOW, math.radians(37), math.radians(211), OMEGA)
    plan = make_plan(stim, 0.0, PERIOD, 0.1)
    tab = LawsonTables(lat, [plan])
    choice = tab.choices[0]
    full = np.isclose(plan.h, plan.h.max(), rtol=1e-12)
    assert np.all(choice.lam[full] == 1.0)
    used = choice.entry >= 0
    assert np.all(np.abs(np.log2(choice.lam[used & ~full])) <= 1 / 32 + 1e-12)
    assert len(set(choice.entry[full])) == 2  # one per stimulus level


def test_cluster_eigenbasis_reproduces_expm():
    from scipy.linalg import expm

    lat = lattice()
    V, Vinv, lam = cluster_basis(lat)
    D = lat.cluster_fragmentation
    assert np.allclose(np.triu(V), V) and np.allclose(np.triu(Vinv), Vinv)
    for tau in (0.01, 0.3, 2.0):
        assert np.max(np.abs((V * np.exp(tau * lam)) @ Vinv - expm(tau * D))) < 1e-12


def test_floquet_multiplier_is_the_observed_contraction():
    """Newton's orbit on the Poincaré section (Lawson return map): the largest multiplier's
    modulus is the rate at which plain iteration approaches the fixed point (ratio of
    successive distances, within 5 %), and the orbit's work equals the iterated one."""
    from hybridloop.models.meanfield.model import MeanfieldModel
    from hybridloop.models.meanfield.orbit import find_orbit

    model = MeanfieldModel(lattice().params, reach=(-1.0, 1.0))
    period = 10.0
    omega = 2 * math.pi / period
    system = model.system(SineLength(1.0, omega),
                          PulseTrain(HIGH, LOW, math.radians(45), math.pi, omega))
    res = find_orbit(model, system, math.radians(45), model.initial_state(system),
                     dt=model.dt_default, tolerance=1e-12, max_cycles=12)
    d = np.asarray(res.distances)
    usable = d[(d > 1e-10)]
    ratios = usable[2:] / usable[1:-1]
    assert ratios[-1] == pytest.approx(res.max_abs_multiplier, rel=0.05)
    _, works = model.periodic_orbits([system], 0.0)
    assert res.work == pytest.approx(works[0], rel=1e-4)  # sections 45° and 0°: grids differ


def test_work_map_workflow_equals_the_orbits_it_maps(tmp_path):
    """``analysis.type = "work-map"`` on the mean field (through the runner, as the CLI does):
    the cell at the paper's pulse (φ_A 45°, φ_B 180°) is the work of that periodic orbit, and
    the frequency sweep's value at the scenario's ω is the same orbit's."""
    import json

    from hybridloop.models.meanfield.model import MeanfieldModel
    from hybridloop.scenario.load import load_scenario
    from hybridloop.scenario.shipped import find_scenario
    from hybridloop.workflows.runner import run_scenario

    sets = ["analysis.grid=8", "analysis.frequencies=2", "analysis.omega_min=0.15707963267948966",
            "model.exact=12", "model.ratio=1.5", "model.max_cluster=40"]
    scenario = load_scenario(find_scenario("examples/meanfield_workmap"), sets)
    folder = run_scenario(scenario, tmp_path / "wm")
    table = np.loadtxt(folder / "work_map.csv", delimiter=",", skiprows=1)
    cell = table[(table[:, 0] == 45) & (table[:, 1] == 180), 2]
    model = MeanfieldModel(lattice().params, reach=(-1.0, 1.0))
    omega = 2 * math.pi / 40.0
    system = model.system(SineLength(1.0, omega),
                          PulseTrain(HIGH, LOW, math.radians(45), math.pi, omega))
    work = model.periodic_orbits([system], 0.0)[1][0]
    assert cell[0] == pytest.approx(work, rel=1e-6)
    sweep = json.loads((folder / "summary.json").read_text())["metrics"]["frequency_sweep"]
    assert sweep["net_work"][0] == pytest.approx(work, rel=1e-6)
