"""The Monte Carlo flow chart's protocols written as recordings (``analysis.export``).

Per period, ``recordings/T<period>/`` receives one CSV per protocol (``time,length,force,
stimulus``; basis_A, basis_B, isometric, work_loop and, when run, small_A, small_B) and
the isometric force levels at constant high and low stimulus (isometric_A, isometric_B),
plus ``recorded_flowchart.toml``, a scenario that runs ``recorded-flowchart`` on them.

What is written is what the flow chart averages: the last ``cycles`` stationary cycles of
each protocol, each as it was simulated (the replica mean of that cycle on the flow chart's
``samples_per_cycle`` grid, phase 0 at t = 0), one after the other, with a closing sample at
the end so that the record holds exactly that many whole cycles. The closing sample repeats
the first: the record is then periodic, so whichever cycle a reader's boundaries give a
boundary sample to, its whole cycles hold every written sample once and average to the
flow chart's phase average. With the export on, every protocol runs and averages
max(``steady_cycles``, ``cycles``) stationary cycles (``scenario.specs.flowchart.averaged_cycles``),
so the recorded flow chart averages the same cycles as the simulated one, and its bootstrap
over them sees the real cycle-to-cycle spread. The isometric levels (isometric_A,
isometric_B) are one constant each, the mean of the equilibrated states. The stimulus
column is 1 where ε = high and 0 elsewhere.
Model units are converted with ``*_scale`` (the value of one model unit in the chosen
unit: e.g. time_scale = 2 with time_unit = "ms" if 1/k_a is 2 ms).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..core.protocol import in_window

HIGH = ("basis_A", "small_A")
LOW = ("basis_B", "small_B")


def export_recordings(ctx, export: dict, setup, period: float, measured: dict,
                      levels: dict) -> Path | None:
    """Write the recordings of one period (see the module docstring); their folder."""
    if not export["recordings"]:
        return None
    folder = f"recordings/T{period:g}"
    n = setup.n_phase
    index = np.arange(export["cycles"] * n + 1)
    phase = 2 * math.pi * index / n
    time = index * period / n
    pulse = in_window(phase, setup.phi_a, setup.phi_b).astype(float)
    for name, m in measured.items():
        stim = (np.ones_like(phase) if name in HIGH else np.zeros_like(phase)
                if name in LOW else pulse)
        cycles = m.cycles[-export["cycles"]:]
        force = np.append(cycles.ravel(), cycles[0, 0])
        _write(ctx, f"{folder}/{name}.csv", export, time, m.length[index % n], force, stim)
    for name, eps, stim in (("isometric_A", setup.high, 1.0), ("isometric_B", setup.low, 0.0)):
        level = float(np.mean(levels[eps]))
        _write(ctx, f"{folder}/{name}.csv", export, time, np.full(time.size, setup.offset),
               np.full(time.size, level), np.full(time.size, stim))
    ctx.write_text(f"{folder}/recorded_flowchart.toml", _scenario(ctx, export, period, n))
    return ctx.folder / folder


def _write(ctx, rel: str, export: dict, t, length, force, stim) -> None:
    rows = zip(t * export["time_scale"], length * export["length_scale"],
               force * export["force_scale"], stim, strict=True)
    ctx.write_table(rel, ["time", "length", "force", "stimulus"],
                    ([f"{a:.12g}", f"{b:.12g}", f"{c:.12g}", f"{s:g}"] for a, b, c, s in rows))


def _scenario(ctx, export: dict, period: float, n: int) -> str:
    name = f"{ctx.scenario.name}_recorded_T{period:g}".replace("/", "_")
    return "\n".join([
        f'name = "{name}"',
        f'description = "recorded-flowchart on the protocols of {ctx.scenario.name} '
        f'(T = {period:g}) written as recordings"',
        "", "[analysis]", 'type = "recorded-flowchart"',
        'basis_A = "basis_A.csv"', 'basis_B = "basis_B.csv"',
        'isometric = ["isometric.csv"]', 'work_loops = ["work_loop.csv"]',
        'isometric_A = "isometric_A.csv"', 'isometric_B = "isometric_B.csv"',
        f'time_unit = "{export["time_unit"]}"', f'length_unit = "{export["length_unit"]}"',
        f'force_unit = "{export["force_unit"]}"', 'cycles = "sine"',
        # normalise a(φ) as the simulated chart did, so the two compare like for like
        f'activation_range = "{ctx.scenario["analysis"]["activation_range"]}"',
        "", "[run]", f"samples_per_cycle = {n}", ""])
