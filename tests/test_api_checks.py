"""The Python API refuses nonsense with a ValueError or TypeError naming the argument."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from hybridloop import EllipticBasis, load_scenario, net_work, pearson_r, splice
from hybridloop.loops.fourier import fourier_moduli
from hybridloop.workflows.runner import run_scenario

ROOT = Path(__file__).resolve().parents[1]
A, B = EllipticBasis(1.0, 1.0, 0.5), EllipticBasis(0.0, 0.4, 0.2)
PHI = 2 * np.pi * np.arange(64) / 64


@pytest.mark.parametrize(("call", "error", "fragment"), [
    (lambda: splice(A, B, 0.0, 3.0, n=0), ValueError, "n must be an integer >= 2, got 0"),
    (lambda: splice(A, B, 0.0, 3.0, n=1.5), TypeError, "n must be an integer >= 2, got 1.5"),
    (lambda: splice(A, B, math.nan, 3.0), ValueError, "phi_a must be a finite number"),
    (lambda: fourier_moduli(PHI, np.sin(PHI), 1.0, harmonics=0), ValueError,
     "harmonics must be an integer >= 1, got 0"),
    (lambda: fourier_moduli(PHI, np.sin(PHI), math.nan), ValueError, "amplitude"),
    (lambda: fourier_moduli(PHI, np.full(64, math.nan), 1.0), ValueError,
     "force holds a non-finite sample (nan) at index 0"),
    (lambda: net_work([0.0, 1.0, math.nan], [1.0, 2.0, 3.0]), ValueError,
     "length holds a non-finite sample (nan) at index 2"),
    (lambda: net_work([0.0, 1.0, 2.0], [1.0, math.inf, 3.0]), ValueError, "force holds"),
    (lambda: pearson_r([1.0, math.nan], [1.0, 2.0]), ValueError, "a holds a non-finite"),
    (lambda: pearson_r([], []), ValueError, "a is empty"),
    (lambda: EllipticBasis(math.nan, 1.0, 0.5), ValueError, "f0 must be a finite number"),
    (lambda: EllipticBasis(1.0, 1.0, 0.5, amplitude=-1.0), ValueError, "amplitude must be >= 0"),
    (lambda: EllipticBasis(1.0, "stiff", 0.5), TypeError, "storage must be a finite number"),
    (lambda: load_scenario(ROOT / "scenarios/paper/fig3c_maxwell.toml", overrides="a=1"),
     TypeError, "overrides must be a list of 'KEY=VALUE' strings, got 'a=1' (write ['a=1'])"),
    (lambda: load_scenario(ROOT / "scenarios/paper/fig3c_maxwell.toml", overrides=[1]),
     TypeError, "got an item 1"),
    (lambda: run_scenario({"name": "x"}, "runs/x"), TypeError,
     "scenario must be a Scenario, got dict (load it with load_scenario(path)"),
], ids=["splice-n0", "splice-n1.5", "splice-nan-phase", "fourier-h0", "fourier-nan-amp",
        "fourier-nan-force", "net_work-nan", "net_work-inf", "pearson-nan", "pearson-empty",
        "basis-nan", "basis-negative-amplitude", "basis-str", "overrides-str",
        "overrides-int", "run_scenario-dict"])
def test_nonsense_is_refused_naming_the_argument(call, error, fragment):
    with pytest.raises(error) as info:
        call()
    assert fragment in str(info.value)


def test_sensible_calls_still_work():
    loop = splice(A, B, 0.0, np.pi, n=np.int64(128))  # NumPy integers are integers
    assert loop.force.size == 128
    assert pearson_r([1.0, 2.0, 3.0], [2.0, 4.0, 6.5]) > 0.99
    # a circle of radius 1 traversed counter-clockwise in (L, F): W = -∮F dL = +π (to O(h²))
    t = 2 * np.pi * np.arange(4096) / 4096
    assert net_work(np.cos(t), np.sin(t)) == pytest.approx(np.pi, rel=1e-5)


def test_an_error_message_is_one_line_whatever_the_key_holds():
    """Found by the property tests: a key holding \\x1e split the CLI's one line in two."""
    from hybridloop.core.errors import DataFileError, ScenarioError

    for odd in ("\x1e", "\n", "\r", "\u2028", "\x85", "\x00"):
        assert len(str(ScenarioError("unknown key", key=f"length.{odd}")).splitlines()) == 1
        assert len(str(DataFileError(f"bad {odd} cell", file="a.csv", line=3)).splitlines()) == 1
