"""The kernel against the slow, obviously-correct per-motor implementation.

``reference_simulate`` shares no code with the kernel or its NumPy twin: neighbours are
searched without a cap, β is the five cases of the Methods, strains are advanced by
``x += ΔL`` and random numbers come from NumPy's generator. Agreement is statistical: the
phase-binned work loop under a pulse train (ε between 0.15 and e^−5) with a sinusoid.
Both sides simulate independent periodic rings of 200 sites.
"""

from __future__ import annotations

import math

import numpy as np

from hybridloop.core.protocol import PulseTrain, SineLength
from hybridloop.models.crossbridge import CrossbridgeModel, CrossbridgeParams
from hybridloop.models.crossbridge_numpy import reference_simulate

PERIOD, DT, RING = 10.0, 0.1, 200
LENGTH = SineLength(1.0, 2 * math.pi / PERIOD)
# switches at t = 1 and t = 5 of each cycle: step boundaries, where both codes agree on ε
STIM = PulseTrain(0.15, math.exp(-5), math.radians(36.0), math.radians(180.0), LENGTH.omega)
BINS = 8


def _binned(t: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Mean of the samples of cycles 2–6 in each eighth of the cycle."""
    keep = (t > PERIOD) & (t <= 6 * PERIOD)
    phase_bin = np.floor(((t[keep] - 1e-9) % PERIOD) / PERIOD * BINS).astype(int)
    return np.array([values[keep][phase_bin == b].mean() for b in range(BINS)])


def test_kernel_agrees_with_reference_loop():
    ref = []
    for seed in range(10):
        out = reference_simulate(CrossbridgeParams(n=RING).kernel_config(), LENGTH, STIM,
                                 t_stop=6 * PERIOD, dt=DT, seed=seed)
        ref.append([_binned(out["t"], out["force"]), _binned(out["t"], out["attached"])])
    ref = np.array(ref)  # (replica, observable, bin)
    model = CrossbridgeModel(CrossbridgeParams(n=RING * 200, chain=RING))
    kern = []
    for seed in range(2):
        tr = model.simulate(LENGTH, STIM, t_stop=6 * PERIOD, dt=DT, seed=seed)
        kern.append([_binned(tr.t, tr.force), _binned(tr.t, tr.extra["attached"])])
    kern = np.array(kern)
    se_ref = ref.std(axis=0, ddof=1) / math.sqrt(ref.shape[0])
    # each kernel replica holds 200 rings: its spread is estimated by rescaling the
    # reference's per-ring spread (the kernel replicas agree with each other far closer)
    se_kern = ref.std(axis=0, ddof=1) / math.sqrt(200 * kern.shape[0])
    z = (ref.mean(axis=0) - kern.mean(axis=0)) / np.hypot(se_ref, se_kern)
    assert np.all(np.abs(z) < 4), z
    # the comparison has power: the loop's force varies by many standard errors over a cycle
    assert np.ptp(kern.mean(axis=0)[0]) > 10 * se_ref[0].max()


def test_attachment_strains_have_variance_one_over_d():
    """One step from rest, isometric at L = 0: every attached motor has just attached, so
    its strain is a fresh draw from N(0, 1/D); a wrong D (e.g. 70) is 20 SE away."""
    from hybridloop.core.protocol import ConstantStimulus, IsometricLength
    from hybridloop.models.crossbridge import CrossbridgeRun

    for D in (100.0, 40.0):
        run = CrossbridgeRun(CrossbridgeParams(n=20_000, D=D), seed=5, dt=0.5)
        run.advance(IsometricLength(0.0), ConstantStimulus(1.0), 0.5)
        flags, anchor = run.state()
        x = anchor[flags == 1]
        assert x.size > 5000  # p = 1 − e^{−0.5} of the motors
        se = (1 / D) * math.sqrt(2 / x.size)
        assert abs(np.var(x) - 1 / D) < 4 * se
        assert abs(np.mean(x)) < 4 * math.sqrt(1 / D / x.size)
