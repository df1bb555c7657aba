"""Random streams: counter-based, so a draw depends only on (seed, step, stream, site).

A Monte Carlo draw is ``counter_hash(key, step, stream, site)``: splitmix64's finaliser of a
counter built from the step, the stream (which decision it is) and the site, offset by a
64-bit key derived from the scenario's seed (``seed_key``). Nothing depends on the order in
which threads visit sites, so the same seed gives the same result for any thread count, and
the Taichi kernel (``kernels/crossbridge.py``) and the NumPy twin draw identical numbers.
Replicas get independent 32-bit seeds from ``replica_seed`` (NumPy's ``SeedSequence``).
Seeded designs (``unit_design``: a Latin hypercube or a scrambled Sobol' sequence) place a
sampled sweep's points and a fit's starting points.
"""

from __future__ import annotations

import numpy as np

GOLDEN = np.uint64(0x9E3779B97F4A7C15)
MIX1 = np.uint64(0xBF58476D1CE4E5B9)
MIX2 = np.uint64(0x94D049BB133111EB)
LOW32 = np.uint64(0xFFFFFFFF)
TWO_M32 = 2.0**-32
STREAM_DECIDE, STREAM_STRAIN = 0, 1


def mix64(z: np.ndarray) -> np.ndarray:
    """splitmix64's finaliser on uint64 arrays (wrapping arithmetic)."""
    z = (z ^ (z >> np.uint64(30))) * MIX1
    z = (z ^ (z >> np.uint64(27))) * MIX2
    return z ^ (z >> np.uint64(31))


def counter_hash(key: int, step: int, stream: int, sites: np.ndarray) -> np.ndarray:
    """The kernel's ``counter_hash`` for many sites at once."""
    counter = (np.uint64((step * 4 + stream) % 2**64) << np.uint64(32)) | sites.astype(np.uint64)
    return mix64(np.uint64(key) + counter * GOLDEN)


def seed_key(seed: int, purpose: int = 0) -> int:
    """64-bit stream key of a seed (``purpose`` separates e.g. equilibration from the run)."""
    z = np.array([(seed * 0x9E3779B97F4A7C15 + purpose * 0xD1B54A32D192ED03 + 1) % 2**64],
                 dtype=np.uint64)
    return int(mix64(z)[0])


def replica_seed(seed: int, replica: int) -> int:
    """Independent 32-bit seed for replica ``replica`` of a scenario with root ``seed``."""
    return int(np.random.SeedSequence([seed, replica]).generate_state(1)[0])


def unit_design(mode: str, points: int, dims: int, seed: int) -> np.ndarray:
    """``points`` × ``dims`` points in [0, 1)^dims: a Latin hypercube (each column has one
    point in each of the ``points`` bins of width 1/points) or a scrambled Sobol' sequence
    (``points`` a power of 2), from ``scipy.stats.qmc`` with a generator seeded by ``seed``."""
    import inspect

    from scipy.stats import qmc

    if mode not in ("lhs", "sobol"):
        raise ValueError(f"mode: expected 'lhs' or 'sobol', got {mode!r}")
    engine = qmc.LatinHypercube if mode == "lhs" else qmc.Sobol
    # a Generator (not an int) gives the same draws under scipy's old `seed` and new `rng`
    name = "rng" if "rng" in inspect.signature(engine).parameters else "seed"
    sampler = engine(dims, **{name: np.random.default_rng(seed)})
    if mode == "sobol":
        return sampler.random_base2(points.bit_length() - 1)
    return sampler.random(points)
