"""The paper's Fig 6 flow chart on recordings: predict work loops from two basis loops and
the isometric response to the pulse train, as ``workflows.flowchart`` does on the Monte Carlo.

Every sinusoidal record (basis A, basis B, each work loop) is phase-averaged over its kept
cycles on the grid φ_k = 2πk/n, phase from the least-squares sine fit of its length
(φ = 0: rest length, lengthening). For work loop i:

* its stimulus phase φ_s is that of the first train driving its kept cycles, and its
  window [φ_on, φ_off) runs from half a sample before the train's first rising edge to
  half a sample before the end of its last pulse (the samples under the stimulus);
* the isometric record (its own, or the one record for all) is aligned so that its
  first train falls at φ_s and phase-averaged over its whole cycles;
* from these, ``loops.prediction`` (the same code as the flow chart on a model) gives a(φ)
  normalised by the response's own range (the flow chart's "between zero and one") and,
  with isometric_A and isometric_B, by the isometric levels, a = (F − F_B,iso)/(F_A,iso −
  F_B,iso); and the candidates ``predicted``, ``predicted_levels``, ``spliced`` (F_A inside
  the window, F_B outside) and ``basis_A_alone``; each is compared with the work loop by
  Pearson r, net work (J and recording units), the work ratio and the RMS error relative
  to the work loop's force range.

Error bars: with ``analysis.bootstrap`` = B > 0, the kept cycles of every record (basis A
and B, the isometric response, each work loop) are resampled as whole cycles B times
(``data.bootstrap``, seeded by the scenario's ``seed``) and the whole chart is recomputed
on each draw (the window, the length and the isometric levels stay those of all cycles).
Every
comparison gets the standard deviation over the draws (``*_sem``, the Monte Carlo flow
chart's names) and the central 95 % of them (``*_interval``); the figure shades the
central 68 % of the draws about a(φ) and the predicted loop.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..core.errors import DataFileError
from ..core.phase import TWO_PI, phase_grid
from ..core.trace import Loop, Trace
from ..core.work import net_work
from ..data.bootstrap import BAND, LEVEL, Spread, band, draws, spread
from ..data.cycles import phase_rows
from ..data.recording import Recording
from ..data.stimulus import trains_in
from ..data.units import energy_unit
from ..figures.recorded_flowchart import recorded_flowchart_figure
from ..fitting.activation_sources import isometric_cycles, kept_cycles
from ..loops.prediction import CANDIDATES, compare, predict, row_values
from ..scenario.load import Scenario
from .runner import RunContext


@dataclass(frozen=True)
class AveragedRecord:
    """A sinusoidal record reduced to the mean of its kept cycles on the phase grid
    (``loop``: one cycle, ``core.trace.Loop``), with the length amplitude and the phase
    offset ψ (φ = ωt + ψ) of the sine fit over those cycles, and the force of each kept
    cycle (``cycles``: cycles × phases, whose mean is the loop's force)."""

    rec: Recording
    loop: Loop
    amplitude: float
    psi: float
    cycles: np.ndarray

    @property
    def name(self) -> str:
        return self.rec.name

    @property
    def length(self) -> np.ndarray:
        return self.loop.length

    @property
    def force(self) -> np.ndarray:
        return self.loop.force


class StimulusWindow(NamedTuple):
    """Phases (radians) of a work loop's stimulus: the train's first rising edge
    (``phase``), and the splice's window from ``on`` to ``off``."""

    phase: float
    on: float
    off: float


def recorded_flowchart(scenario: Scenario, ctx: RunContext) -> None:
    """Workflow of ``[analysis] type = "recorded-flowchart"``."""
    from ..data.read import parse_keep

    spec, n = scenario["analysis"], scenario["run"]["samples_per_cycle"]
    keep = parse_keep(spec["keep"], key="analysis.keep")

    def read(name: str):
        return _read(scenario.base_dir / name, spec)

    basis_a = _averaged(read(spec["basis_A"]), spec["cycles"], keep, n)
    omega = TWO_PI * basis_a.rec.frequency()
    basis_b = _averaged(read(spec["basis_B"]), spec["cycles"], keep, n, omega)
    works = [_averaged(read(f), spec["cycles"], keep, n, omega) for f in spec["work_loops"]]
    _same_amplitude([basis_a, basis_b, *works])
    iso = [read(f) for f in spec["isometric"]]
    levels = _levels(read, spec)
    mx, nf = basis_a.rec.si_factors()
    unit, joule = energy_unit(basis_a.rec.units["length"], basis_a.rec.units["force"])
    boot = Bootstrap(spec["bootstrap"], scenario["seed"], spec["activation_range"])
    results, rows, every, bands = {}, [], [], []
    for i, work in enumerate(works):
        curves, iso_cycles = _curves(work, basis_a, basis_b, iso[i if len(iso) > 1 else 0],
                                     omega, n, levels, spec)
        spreads, band = boot.spreads_and_bands(i, work, (basis_a, basis_b), iso_cycles,
                                               curves, levels, mx * nf)
        every.append(curves)
        bands.append(band)
        results[work.name] = _compare(ctx, work, curves, mx * nf, joule, rows, spreads)
        _write_trace(ctx, work, curves, omega, mx * nf)
    ctx.metrics.update({"frequency_hz": omega / TWO_PI, "work_unit": "J",
                        "bootstrap": {"draws": boot.count, "seed": boot.seed,
                                      "level": LEVEL, "band": BAND,
                                      "resampled": "whole kept cycles"},
                        "work_recording_unit": unit, "joule_per_recording_unit": joule,
                        "loops": results,
                        "units": {k: basis_a.rec.units[k] for k in ("length", "force")}})
    _write_table(ctx, rows)
    ctx.save_figure("recorded_flowchart", recorded_flowchart_figure(
        scenario.name, basis_a, basis_b, works, every, results, bands, BAND))


def _read(path: Path, spec: dict):
    from ..data.read import read_recording

    if not path.exists():
        raise DataFileError("no such file (paths are relative to the scenario file)",
                            file=str(path))
    options = {"time_unit": spec["time_unit"], "length_unit": spec["length_unit"],
               "force_unit": spec["force_unit"], "cycle_frequency": spec["frequency"] or None}
    rec = read_recording(path, spec["format"], **options)
    if spec["frequency"]:
        rec.cycle_frequency = spec["frequency"]
    return rec.with_gear_ratio(spec["gear_ratio"])


def _averaged(rec, definition: str, keep, n: int, omega: float | None = None
              ) -> AveragedRecord:
    if omega is not None:
        f = rec.frequency()
        if abs(TWO_PI * f - omega) > 0.01 * omega:
            raise DataFileError(f"cycle frequency {f:g} Hz differs from basis A's "
                                f"{omega / TWO_PI:g} Hz: the flow chart needs one frequency",
                                file=rec.file)
    bounds, psi = kept_cycles(rec, definition, keep)
    _, amplitude, _ = rec.sine_fit(bounds[0][0], bounds[-1][1])
    w = TWO_PI * rec.frequency()
    cycles = phase_rows(rec, bounds, w, psi, rec.force, n)
    loop = Loop(phase_grid(n), np.mean(phase_rows(rec, bounds, w, psi, rec.length, n), axis=0),
                np.mean(cycles, axis=0))
    return AveragedRecord(rec, loop, amplitude, psi, cycles)


def _same_amplitude(records: list[AveragedRecord]) -> None:
    ref = records[0].amplitude
    for c in records[1:]:
        if abs(c.amplitude - ref) > 0.02 * ref:
            raise DataFileError(f"length amplitude {c.amplitude:g} differs from basis A's "
                                f"{ref:g} by more than 2 %: basis and work loops need one "
                                "sinusoid", file=c.rec.file)


def _levels(read, spec: dict) -> tuple[float, float] | None:
    """The isometric force levels (F_A,iso, F_B,iso): the means of isometric_A and _B."""
    if not spec["isometric_A"]:
        return None
    return (float(np.mean(read(spec["isometric_A"]).force)),
            float(np.mean(read(spec["isometric_B"]).force)))


def stimulus_window(work: AveragedRecord, omega: float) -> StimulusWindow:
    """The first train driving the work loop's kept cycles: its rising edge, and the window
    from half a sample before that edge to half a sample before its last pulse ends."""
    from ..data.stimulus import trains

    rec = work.rec
    starts = trains_in(rec, 1, len(rec))
    if starts.size == 0:
        raise DataFileError("the work loop has no stimulus", file=rec.file)
    rise, end = next((r, e) for r, e in trains(rec) if r == starts[0])
    half = 0.5 / rec.sample_rate
    return StimulusWindow(*(float(np.mod(omega * t + work.psi, TWO_PI))
                            for t in (rise, rise - half, end - half)))


def _curves(work: AveragedRecord, a_loop: AveragedRecord, b_loop: AveragedRecord, iso,
            omega: float, n: int, levels: tuple[float, float] | None, spec: dict
            ) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """The candidates of ``loops.prediction`` for one work loop (one row each), with the
    isometric force, the basis loops and the stimulus window beside them; and the
    isometric response's cycles."""
    window = stimulus_window(work, omega)
    iso_cycles = isometric_cycles(iso, window.phase, omega, n)
    f_iso = np.mean(iso_cycles, axis=0)
    p = predict(a_loop.force, b_loop.force, f_iso, work.amplitude, (window.on, window.off),
                where=iso.file, levels=levels,
                levels_from=f"{spec['isometric_A']} and {spec['isometric_B']}",
                range_estimate=spec["activation_range"])
    out = {"activation": p["activation"][0], "isometric_force": f_iso,
           "spliced": p["spliced"][0], "predicted": p["predicted"][0],
           "basis_A_alone": p["basis_A_alone"][0], "basis_A": a_loop.force,
           "basis_B": b_loop.force, "window": np.array(window)}
    if "predicted_minmax" in p:
        out.update({"activation_minmax": p["activation_minmax"][0],
                    "predicted_minmax": p["predicted_minmax"][0],
                    "activation_order": p["activation_order"]})
    if levels is not None:
        out["activation_levels"] = p["activation_levels"][0]
        out["predicted_levels"] = p["predicted_levels"][0]
    return out, iso_cycles


class Bootstrap(NamedTuple):
    """``count`` draws of every record's kept cycles (0: no error bars), seeded by ``seed``;
    each draw's a(φ) normalised by ``range_estimate``, as the chart's own."""

    count: int
    seed: int
    range_estimate: str = "min-max"

    def spreads(self, index: int, work: AveragedRecord,
                basis: tuple[AveragedRecord, AveragedRecord], iso_cycles: np.ndarray,
                curves: dict, levels: tuple[float, float] | None, si: float
                ) -> dict[str, dict[str, Spread]]:
        """Per candidate, the ``Spread`` of each of ``loops.prediction.METRICS`` over the
        draws for work loop ``index`` (streams: 0, 1 the basis loops, then two per work
        loop: its isometric response and itself); empty when ``count`` is 0."""
        return self.spreads_and_bands(index, work, basis, iso_cycles, curves, levels, si)[0]

    def spreads_and_bands(self, index: int, work: AveragedRecord,
                          basis: tuple[AveragedRecord, AveragedRecord], iso_cycles: np.ndarray,
                          curves: dict, levels: tuple[float, float] | None, si: float
                          ) -> tuple[dict[str, dict[str, Spread]], dict[str, np.ndarray]]:
        """``spreads``, and per curve (each candidate and activation) the central ``BAND``
        of its draws phase by phase (2 × phases: low, high); both empty without draws."""
        if self.count == 0:
            return {}, {}
        a, b = (draws(r.cycles, self.count, self.seed, s) for s, r in enumerate(basis))
        iso = draws(iso_cycles, self.count, self.seed, 2 + 2 * index)
        loop = draws(work.cycles, self.count, self.seed, 3 + 2 * index)
        window = curves["window"]
        p = predict(a, b, iso, work.amplitude, (window[1], window[2]),
                    where=f"{work.rec.file}: a bootstrap draw of its isometric response",
                    levels=levels, levels_from="the isometric levels",
                    range_estimate=self.range_estimate)
        values = row_values(work.length, loop, p, scale=si)
        bands = {k: band(v) for k, v in p.items()
                 if k in CANDIDATES or k.startswith("activation") and v.ndim == 2}
        return ({kind: {m: spread(v) for m, v in metrics.items()}
                 for kind, metrics in values.items()}, bands)


def _sem(spreads: dict, metric: str, factor: float = 1.0) -> float | None:
    return spreads[metric].sem * factor if spreads else None


def _interval(spreads: dict, metric: str) -> list[float] | None:
    return [spreads[metric].low, spreads[metric].high] if spreads else None


def _compare(ctx: RunContext, work: AveragedRecord, curves: dict, si: float, joule: float,
             rows: list, spreads: dict[str, dict[str, Spread]]) -> dict:
    compared = compare(work.length, work.force, curves, scale=si)
    w_ref = next(iter(compared.values())).work_reference
    first = next(iter(spreads.values()), {})
    out = {"work_loop_net_work": w_ref, "work_loop_net_work_recording_units": w_ref / joule,
           "work_loop_net_work_sem": _sem(first, "work_reference"),
           "work_loop_net_work_interval": _interval(first, "work_reference"),
           "stimulus_phase_deg": float(np.degrees(curves["window"][0]))}
    if "activation_order" in curves:
        out["activation_fourier_order"] = int(curves["activation_order"][0])
    for kind, c in compared.items():
        sp = spreads.get(kind, {})
        row = {"r": c.r, "r_sem": _sem(sp, "r"), "r_interval": _interval(sp, "r"),
               "work_ratio": c.work_ratio, "work_ratio_sem": _sem(sp, "work_ratio"),
               "work_ratio_interval": _interval(sp, "work_ratio"),
               "rms_relative": c.rms_relative, "rms_relative_sem": _sem(sp, "rms_relative"),
               "net_work": c.work, "net_work_sem": _sem(sp, "work"),
               "net_work_interval": _interval(sp, "work"),
               "net_work_recording_units": c.work / joule,
               "net_work_recording_units_sem": _sem(sp, "work", 1.0 / joule)}
        ctx.compare(f"{work.name} {kind} vs work loop", row["r"], w_ref, c.work,
                    candidate=kind, pearson_r_sem=row["r_sem"],
                    net_work_reference_sem=out["work_loop_net_work_sem"],
                    net_work_predicted_sem=row["net_work_sem"], work_ratio=row["work_ratio"],
                    work_ratio_sem=row["work_ratio_sem"], rms_relative=row["rms_relative"])
        out[kind] = row
        rows.append({"loop": work.name, "candidate": kind, **row})
    return out


def _write_trace(ctx: RunContext, work: AveragedRecord, curves: dict, omega: float,
                 si: float) -> None:
    n = work.force.size
    extra = {k: v for k, v in curves.items()
             if k not in ("window", "activation_order") and v.size == n}
    trace = Trace(phase_grid(n) / omega, work.length, curves["activation"],
                  work.force, extra=extra)
    ctx.write_trace(f"{Path(work.name).stem}_loops", trace,
                    net_work=si * net_work(work.length, work.force),
                    columns_note="t = phase/ω within a cycle (s); stimulus column = a(φ); "
                                 "force = work loop")


def _write_table(ctx: RunContext, rows: list[dict]) -> None:
    """``tables/recorded_flowchart.csv``: one row per work loop and candidate, each value
    with its bootstrap standard error (empty without a bootstrap)."""
    def fmt(value: float | None, spec: str) -> str:
        return "" if value is None else format(value, spec)

    def bounds(r: dict) -> list[str]:
        interval = r["net_work_interval"] or (None, None)
        return [fmt(v, ".6e") for v in interval]

    ctx.write_table("tables/recorded_flowchart.csv",
                    ["loop", "candidate", "pearson_r", "pearson_r_sem", "work_ratio",
                     "work_ratio_sem", "rms_relative", "rms_relative_sem", "net_work_J",
                     "net_work_J_sem", "net_work_J_low", "net_work_J_high",
                     "net_work_recording_units", "net_work_recording_units_sem"],
                    ([r["loop"], r["candidate"], f"{r['r']:.6f}", fmt(r["r_sem"], ".6f"),
                      f"{r['work_ratio']:.6f}", fmt(r["work_ratio_sem"], ".6f"),
                      f"{r['rms_relative']:.6f}", fmt(r["rms_relative_sem"], ".6f"),
                      f"{r['net_work']:.6e}", fmt(r["net_work_sem"], ".6e"), *bounds(r),
                      f"{r['net_work_recording_units']:.6e}",
                      fmt(r["net_work_recording_units_sem"], ".6e")] for r in rows))
