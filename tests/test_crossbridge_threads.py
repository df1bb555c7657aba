"""1 and 2 CPU threads give the same run: counter-based random numbers, a synchronous update
and a fixed reduction order (per-segment partial sums added serially).

Taichi's thread count is fixed at initialisation, so each count runs in its own process.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import numpy as np

SCRIPT = textwrap.dedent("""
    import json, math, sys
    import numpy as np
    from hybridloop.core.runtime import init_taichi
    init_taichi(threads=int(sys.argv[1]))
    from hybridloop.models.crossbridge import CrossbridgeModel, CrossbridgeParams
    from hybridloop.core.protocol import PulseTrain, SineLength
    # 100,000 motors: several domains, so both threads take part
    model = CrossbridgeModel(CrossbridgeParams(n=100_000))
    length = SineLength(1.0, 2 * math.pi / 4.0)
    stim = PulseTrain(0.15, math.exp(-5), 0.5, 3.0, length.omega)
    run = model.start(length, stim, dt=0.05, seed=11)
    trace = run.advance(length, stim, 6.0)
    flags, anchor = run.state()
    print(json.dumps({"force": trace.force.tolist(), "flags": np.flatnonzero(flags).tolist(),
                      "anchor": anchor[flags == 1].tolist()}))
""")


def _run(threads: int, cwd) -> dict:
    # cwd outside the source tree: `python -c` puts the working directory first on sys.path,
    # and the source tree's hybridloop/ lacks hybridloop.kernels (installed from kernels/)
    out = subprocess.run([sys.executable, "-c", SCRIPT, str(threads)], capture_output=True,
                         text=True, check=True, timeout=300, cwd=cwd)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_one_and_two_threads_agree(tmp_path):
    one, two = _run(1, tmp_path), _run(2, tmp_path)
    assert one["flags"] == two["flags"]
    assert len(one["flags"]) > 10_000  # an activated lattice was compared
    np.testing.assert_allclose(two["force"], one["force"], rtol=1e-9, atol=0)
    assert one["force"] == two["force"]  # in fact bit for bit
    assert one["anchor"] == two["anchor"]
