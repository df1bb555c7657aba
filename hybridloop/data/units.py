"""Units of recorded files: a small table of SI prefixes for time, length and force.

Every file a scenario reads (recordings, twitch and isometric files, run-time tables) is
converted with these factors: time to s, length to m and force to N when work or timing
is computed. ``u`` and the two Unicode micro signs (U+00B5 µ, U+03BC μ) all mean 1e-6.
Work is reported in J and, next to it, in the recording's own units (force·length, e.g.
``nN·nm``); ``energy_unit`` names that product and its factor to J.
"""

from __future__ import annotations

import math

PREFIXES = {"": 1.0, "k": 1e3, "c": 1e-2, "m": 1e-3, "u": 1e-6, "µ": 1e-6, "μ": 1e-6,
            "n": 1e-9, "p": 1e-12}
# base symbol and the prefixes each quantity accepts (the units a lab or a model writes)
_BASES = {"time": ("s", ("", "m", "u", "µ", "μ", "n")),
          "length": ("m", ("", "c", "m", "u", "µ", "μ", "n")),
          "force": ("N", ("", "k", "m", "u", "µ", "μ", "n", "p"))}
_EXTRA = {"length": {"inch": 0.0254, "in": 0.0254}}
KINDS = tuple(_BASES)


def table(kind: str) -> dict[str, float]:
    """Unit name → factor to SI for one quantity ("time", "length" or "force")."""
    base, prefixes = _BASES[kind]
    out = {p + base: PREFIXES[p] for p in prefixes}
    out.update(_EXTRA.get(kind, {}))
    return out


TIME_UNITS, LENGTH_UNITS, FORCE_UNITS = table("time"), table("length"), table("force")
_TABLES = {"time": TIME_UNITS, "length": LENGTH_UNITS, "force": FORCE_UNITS}


def choices(kind: str) -> tuple[str, ...]:
    """The accepted names (for a schema's ``choices`` or an argparse option)."""
    return tuple(_TABLES[kind])


def si_factor(kind: str, unit: str) -> float:
    """SI value of one ``unit`` of ``kind``; ``ValueError`` naming the accepted units."""
    units = _TABLES[kind]
    if unit not in units:
        raise ValueError(f"{kind} unit must be one of {', '.join(units)}, got {unit!r}")
    return units[unit]


def known(kind: str, unit: str) -> bool:
    return unit in _TABLES[kind]


def energy_unit(length_unit: str, force_unit: str) -> tuple[str, float]:
    """``("nN·nm", 1e-18)``: the name of force × length and its value in J. A product that
    is a named SI prefix of J (mN·mm = µJ) says so: ``"mN·mm (µJ)"``."""
    factor = si_factor("length", length_unit) * si_factor("force", force_unit)
    name = f"{force_unit}·{length_unit}"
    named = {1.0: "J", 1e-3: "mJ", 1e-6: "µJ", 1e-9: "nJ", 1e-12: "pJ", 1e-15: "fJ",
             1e-18: "aJ", 1e-21: "zJ", 1e-24: "yJ"}
    for value, symbol in named.items():
        if math.isclose(factor, value, rel_tol=1e-12) and symbol != name:
            return f"{name} ({symbol})", factor
    return name, factor
