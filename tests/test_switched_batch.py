"""The Taichi batch integrator against the NumPy reference and the closed forms."""

import math

import numpy as np
import pytest

from hybridloop.core.errors import HybridloopError
from hybridloop.core.protocol import PulseTrain, SineLength
from hybridloop.loops.shape import shape_from_moduli
from hybridloop.models.hill import HillModel, HillState
from hybridloop.models.viscoelastic import (
    MaxwellArm,
    ViscoelasticModel,
    ViscoelasticState,
    exact_cycle_work,
    maxwell_state,
)
from hybridloop.switched.batch import periodic_orbits, run_batch
from hybridloop.switched.integrate import integrate
from hybridloop.switched.jumps import UserJump
from hybridloop.switched.system import StateGuard, SwitchedSystem, pulse_train_system

LENGTH = SineLength(1.0, 1.0, 0.0)


def _sls():
    a = ViscoelasticState(1.0, 0.3, (MaxwellArm(1.0, 0.5), MaxwellArm(2.0, 4.0)), 0.1)
    b = ViscoelasticState(0.2, 0.1, (MaxwellArm(0.5, 1.0), MaxwellArm(0.3, 0.6)), 0.0)
    return ViscoelasticModel(a, b)


def test_taichi_batch_matches_the_numpy_reference_step_for_step():
    model = _sls()
    stims = [PulseTrain(1.0, 0.0, 0.4, 3.9, 1.0), PulseTrain(1.0, 0.0, 5.0, 1.0, 1.0)]
    systems = [model.system(LENGTH, s) for s in stims]
    x0 = np.array([[0.1, -0.2], [0.5, 0.0]])
    n, dt, sample_dt = 100, 2 * np.pi / 100, 0.37
    samples = int(3 * 2 * np.pi / sample_dt)
    res = run_batch(systems, x0, 0.0, 3, steps_per_cycle=n, samples=samples, sample_dt=sample_dt)
    for b, system in enumerate(systems):
        works, forces, states, modes = [], [], [], []
        x = x0[b]
        for c in range(3):  # the kernel's steps restart at each cycle: so do these
            t0, t1 = 2 * np.pi * c, 2 * np.pi * (c + 1)
            ts = res.t[b][(res.t[b] >= t0 - 1e-12) & (res.t[b] < t1 - 1e-12)]
            sol = integrate(system, x, t0, t1, dt=dt, samples=ts)
            works.append(sol.work)
            forces.extend(sol.force)
            states.extend(sol.x)
            modes.extend(sol.mode)
            x = sol.x_final
        assert np.abs(res.x[b] - x).max() < 1e-13
        assert np.abs(res.work[b] - works).max() < 1e-13
        assert np.abs(res.force[b] - forces).max() < 1e-12
        assert np.abs(res.states[b] - states).max() < 1e-12
        assert list(np.array(res.mode_names)[res.mode[b]]) == modes


def test_taichi_hill_output_matches_the_numpy_reference():
    model = HillModel(HillState(1.0, 0.03), HillState(0.5, 0.05), dynamics="first-order",
                      jump="identity")
    length = SineLength(0.15, 1.5 * np.pi, 1.0)
    stim = PulseTrain(1.0, 0.0, math.asin(0.5), math.asin(0.4) + np.pi, length.omega)
    system = model.system(length, stim)
    T = system.period
    res = run_batch([system], [[0.7]], 0.0, 1, steps_per_cycle=300, samples=40,
                    sample_dt=T / 40)
    ref = integrate(system, [0.7], 0.0, T, dt=T / 300, samples=res.t[0])
    assert np.abs(res.force[0] - ref.force).max() < 1e-12
    assert res.work[0, 0] == pytest.approx(ref.work, abs=1e-12)
    assert np.ptp(res.force[0]) > 0.3  # the Hill force really varies over the cycle


def test_periodic_orbits_reach_the_exact_work_of_the_maxwell_body():
    model = ViscoelasticModel(maxwell_state(1.0, 1.0, 0.5), maxwell_state(0.0, 0.5, 2.0))
    rng = np.random.default_rng(3)
    stims = [PulseTrain(1.0, 0.0, a, b, 1.0) for a, b in rng.uniform(0, 2 * np.pi, (12, 2))]
    _, works = periodic_orbits([model.system(LENGTH, s) for s in stims], 0.0,
                               steps_per_cycle=512)
    exact = [exact_cycle_work(model, LENGTH, s) for s in stims]
    assert np.abs(works - exact).max() < 1e-9


def _eq9(a, b, dL, phi_a, phi_b):
    """Eq. 9 of the paper written out (independent of hybridloop.loops.shape)."""
    (fa, sa, la), (fb, sb, lb) = a, b
    span = (phi_b - phi_a) % (2 * np.pi)
    beta = 0.5 * span + 0.25 * (np.sin(2 * (phi_a + span)) - np.sin(2 * phi_a))
    la_, lb_ = np.sin(phi_a), np.sin(phi_b)
    de_s, de_l = dL * (sa - sb) / (fa - fb), dL * (la - lb) / (fa - fb)
    w_n = (la_ - lb_) + 0.5 * de_s * (la_**2 - lb_**2) - de_l * beta
    return w_n * dL * (fa - fb) - np.pi * lb * dL**2


def test_instantaneous_splice_work_map_equals_the_shape_space_closed_form():
    # With projection jumps the Maxwell body's periodic orbit is the splice of its two
    # basis ellipses, so its work is eq. 9 at every protocol and frequency.
    model = ViscoelasticModel(maxwell_state(1.0, 1.0, 0.5), maxwell_state(0.2, 0.5, 2.0),
                              jump="projection")
    rng = np.random.default_rng(7)
    cases = [(SineLength(0.8, w, 0.1), a, b) for w, a, b in zip(
        np.geomspace(0.2, 5.0, 16), rng.uniform(0, 2 * np.pi, 16), rng.uniform(0, 2 * np.pi, 16),
        strict=True)]
    systems = [model.system(L, PulseTrain(1.0, 0.0, a, b, L.omega)) for L, a, b in cases]
    _, works = periodic_orbits(systems, 0.0, steps_per_cycle=1024)
    for (L, a, b), w in zip(cases, works, strict=True):
        ba, bb = model.bases(L)
        moduli = ((ba.f0, ba.storage, ba.loss), (bb.f0, bb.storage, bb.loss))
        assert w == pytest.approx(_eq9(*moduli, L.amplitude, a, b), abs=1e-10)
        lead = shape_from_moduli(ba.f0, bb.f0, ba.storage, bb.storage, ba.loss, bb.loss,
                                 L.amplitude, a, b)
        assert w == pytest.approx(lead.W_n, abs=1e-10)


def test_identity_jumps_depart_from_the_splice_when_relaxation_is_not_fast():
    slow = ViscoelasticModel(maxwell_state(1.0, 1.0, 1.0), maxwell_state(0.0, 0.5, 1.0))
    stim = PulseTrain(1.0, 0.0, math.radians(30), math.radians(225), 1.0)
    _, (w_identity,) = periodic_orbits([slow.system(LENGTH, stim)], 0.0, steps_per_cycle=256)
    ba, bb = slow.bases(LENGTH)
    splice = shape_from_moduli(ba.f0, bb.f0, ba.storage, bb.storage, ba.loss, bb.loss, 1.0,
                               stim.phi_on, stim.phi_off).W_n
    assert abs(w_identity - splice) > 0.03  # the splice is 7 times the true work here
    assert w_identity == pytest.approx(exact_cycle_work(slow, LENGTH, stim), abs=1e-8)


def test_the_batch_refuses_what_it_cannot_integrate():
    model = _sls()
    system = model.system(LENGTH, PulseTrain(1.0, 0.0, 0.4, 3.9, 1.0))
    guarded = SwitchedSystem(system.modes, LENGTH, system.switches,
                             (StateGuard(lambda t, y: y[0], jump=UserJump(lambda t, x: x)),))
    with pytest.raises(HybridloopError, match="state guards"):
        run_batch([guarded], [[0.0, 0.0]], 0.0, 1, steps_per_cycle=10)
    user = pulse_train_system(system.modes["A"], system.modes["B"], LENGTH,
                              PulseTrain(1.0, 0.0, 0.4, 3.9, 1.0))
    object.__setattr__(user.switches[0], "jump", UserJump(lambda t, x: 2 * x))
    with pytest.raises(HybridloopError, match="affine"):
        run_batch([user], [[0.0, 0.0]], 0.0, 1, steps_per_cycle=10)


def test_iterated_batch_orbits_reach_the_affine_solution():
    """``batch_orbits``'s two variants on one batch: iterating the return maps (the mean-field
    batch's way) converges to the fixed points and works that the affine solve gives exactly."""
    from hybridloop.switched.batch import TaichiCycles
    from hybridloop.switched.poincare import batch_orbits

    class Iterated(TaichiCycles):
        affine = False

        def initial_states(self):
            return np.zeros((len(self.systems), self.systems[0].dim))

    model = _sls()
    systems = [model.system(LENGTH, PulseTrain(1.0, 0.0, a, b, 1.0))
               for a, b in ((0.4, 3.9), (5.0, 1.0), (2.0, 2.5))]
    x_exact, w_exact = batch_orbits(TaichiCycles(systems, 0.0, steps_per_cycle=128))
    x_iter, w_iter = batch_orbits(Iterated(systems, 0.0, steps_per_cycle=128), tol=1e-13,
                                  max_cycles=400)
    assert np.abs(x_iter - x_exact).max() < 1e-10
    assert np.abs(w_iter - w_exact).max() < 1e-10
