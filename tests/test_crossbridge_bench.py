"""The crossbridge bench's scaling probe and its report (numbers, not timings)."""

from __future__ import annotations

import numpy as np
import pytest

from hybridloop.core.random import GOLDEN, mix64


def test_probe_computes_the_hash_chain_of_every_task():
    """The probe's work is real (not optimised away): task t holds mix64 applied `rounds`
    times to t + GOLDEN, as the NumPy mixer computes it."""
    from hybridloop.core.runtime import init_taichi

    init_taichi()
    from hybridloop.kernels.crossbridge import ScalingProbe

    probe = ScalingProbe(5)
    probe.run(37)
    z = np.arange(5, dtype=np.uint64)
    for _ in range(37):
        z = mix64(z + np.uint64(GOLDEN))
    np.testing.assert_array_equal(probe.out.to_numpy(), z)


def test_scaling_report_divides_the_right_runs():
    from hybridloop.cli.bench.crossbridge import scaling

    one = {"taichi_motor_steps_per_s": 80e6, "probe_hashes_per_s": 400e6, "ratio": 10.0,
           "threads": 1, "ratio_cpu": 11.0}
    two = {"taichi_motor_steps_per_s": 144e6, "probe_hashes_per_s": 720e6, "ratio": 16.0,
           "threads": 2, "ratio_cpu": 9.0}
    r = scaling(one, two)
    assert r["scaling"] == pytest.approx(1.8)
    assert r["probe_scaling"] == pytest.approx(1.8)
    assert r["scaling_vs_probe"] == pytest.approx(1.0)
    assert r["ratio_per_thread"] == pytest.approx(8.0)
    assert r["ratio_1_thread"] == 10.0
    # CPU-time ratios are per busy thread as measured: not divided again
    assert (r["ratio_cpu_1_thread"], r["ratio_cpu_per_thread"]) == (11.0, 9.0)
