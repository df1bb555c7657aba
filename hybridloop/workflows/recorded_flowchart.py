"""The paper's Fig 6 flow chart on recordings: predict work loops from two basis loops and
the isometric response to the pulse train, as ``workflows.flowchart`` does on the Monte Carlo.

Every sinusoidal record (basis A, basis B, each work loop) is phase-averaged over its kept
cycles on the grid φ_k = 2πk/n, phase from the least-squares sine fit of its length
(φ = 0: rest length, lengthening). For work loop i:

* its stimulus phase φ_s is that of the first train driving its kept cycles, and its
  window [φ_on, φ_off) runs from half a sample before the train's first rising edge to
  half a sample before the end of its last pulse (the samples under the stimulus);
* a(φ): the isometric record (its own, or the one record for all) is aligned so that its
  first train falls at φ_s, phase-averaged over its whole cycles and normalised by its
  own range to 0..1 (the flow chart's "between zero and one"); with isometric_A and
  isometric_B, also by the isometric levels, a = (F − F_B,iso)/(F_A,iso − F_B,iso);
* candidates, as in the flow chart: ``spliced`` (F_A inside the window, F_B outside),
  ``predicted`` = a·F_A + (1 − a)·F_B, ``predicted_levels`` and ``basis_A_alone``; each is
  compared with the work loop by Pearson r, net work (J and recording units), the work
  ratio and the RMS error relative to the work loop's force range.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.errors import DataFileError
from ..core.phase import TWO_PI, phase_grid
from ..core.trace import Trace
from ..core.work import net_work, pearson_r, relative_rms_error
from ..data.cycles_sine import phase_average, trains_in
from ..data.units import energy_unit
from ..figures.recorded_flowchart import recorded_flowchart_figure
from ..fitting.activation_sources import isometric_response, kept_cycles
from ..loops.splice import interpolated_splice, splice
from ..scenario.load import Scenario
from .runner import RunContext

CANDIDATES = ("predicted", "predicted_levels", "spliced", "basis_A_alone")


@dataclass
class Cycle:
    """A record phase-averaged on the grid: length, force, amplitude, phase offset ψ."""

    name: str
    length: np.ndarray
    force: np.ndarray
    amplitude: float
    psi: float
    rec: object


def recorded_flowchart(scenario: Scenario, ctx: RunContext) -> None:
    """Workflow of ``[analysis] type = "recorded-flowchart"``."""
    from ..data.read import parse_keep

    spec, n = scenario["analysis"], scenario["run"]["samples_per_cycle"]
    keep = parse_keep(spec["keep"], key="analysis.keep")

    def read(name: str):
        return _read(scenario.base_dir / name, spec)

    basis_a = _cycle(read(spec["basis_A"]), spec["cycles"], keep, n)
    omega = TWO_PI * basis_a.rec.frequency()
    basis_b = _cycle(read(spec["basis_B"]), spec["cycles"], keep, n, omega)
    works = [_cycle(read(f), spec["cycles"], keep, n, omega) for f in spec["work_loops"]]
    _same_amplitude([basis_a, basis_b, *works])
    iso = [read(f) for f in spec["isometric"]]
    levels = None
    if spec["isometric_A"]:
        levels = (float(np.mean(read(spec["isometric_A"]).force)),
                  float(np.mean(read(spec["isometric_B"]).force)))
    mx, nf = basis_a.rec.si_factors()
    unit, joule = energy_unit(basis_a.rec.units["length"], basis_a.rec.units["force"])
    results, rows, every = {}, [], []
    for i, work in enumerate(works):
        curves = _curves(work, basis_a, basis_b, iso[i if len(iso) > 1 else 0], omega, n,
                         levels)
        every.append(curves)
        results[work.name] = _compare(ctx, work, curves, mx * nf, joule, rows)
        _write_trace(ctx, work, curves, omega, mx * nf)
    ctx.metrics.update({"frequency_hz": omega / TWO_PI, "work_unit": "J",
                        "work_recording_unit": unit, "joule_per_recording_unit": joule,
                        "loops": results,
                        "units": {k: basis_a.rec.units[k] for k in ("length", "force")}})
    _write_table(ctx, rows)
    ctx.save_figure("recorded_flowchart", recorded_flowchart_figure(
        scenario.name, basis_a, basis_b, works, every, results))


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


def _cycle(rec, definition: str, keep, n: int, omega: float | None = None) -> Cycle:
    if omega is not None:
        f = rec.frequency()
        if abs(TWO_PI * f - omega) > 0.01 * omega:
            raise DataFileError(f"cycle frequency {f:g} Hz differs from basis A's "
                                f"{omega / TWO_PI:g} Hz: the flow chart needs one frequency",
                                file=rec.file)
    bounds, psi = kept_cycles(rec, definition, keep)
    _, amplitude, _ = rec.sine_fit(bounds[0][0], bounds[-1][1])
    w = TWO_PI * rec.frequency()
    return Cycle(rec.name, phase_average(rec, bounds, w, psi, rec.length, n),
                 phase_average(rec, bounds, w, psi, rec.force, n), amplitude, psi, rec)


def _same_amplitude(cycles: list[Cycle]) -> None:
    ref = cycles[0].amplitude
    for c in cycles[1:]:
        if abs(c.amplitude - ref) > 0.02 * ref:
            raise DataFileError(f"length amplitude {c.amplitude:g} differs from basis A's "
                                f"{ref:g} by more than 2 %: basis and work loops need one "
                                "sinusoid", file=c.rec.file)


def stimulus_window(work: Cycle, omega: float) -> tuple[float, float, float]:
    """(φ_s, φ_on, φ_off) of the first train driving the work loop's kept cycles."""
    from ..data.cycles_sine import trains

    rec = work.rec
    starts = trains_in(rec, 1, len(rec))
    if starts.size == 0:
        raise DataFileError("the work loop has no stimulus", file=rec.file)
    rise, end = next((r, e) for r, e in trains(rec) if r == starts[0])
    half = 0.5 / rec.sample_rate
    phase = [float(np.mod(omega * t + work.psi, TWO_PI)) for t in (rise, rise - half,
                                                                  end - half)]
    return phase[0], phase[1], phase[2]


def _curves(work: Cycle, a_loop: Cycle, b_loop: Cycle, iso, omega: float, n: int,
            levels) -> dict[str, np.ndarray]:
    from ..loops.basis import SampledBasis

    grid = phase_grid(n)
    phi_s, phi_on, phi_off = stimulus_window(work, omega)
    f_iso = isometric_response(iso, phi_s, omega, n)
    span = float(np.ptp(f_iso))
    if not span > 0:
        raise DataFileError("the isometric force does not change: no activation",
                            file=iso.file)
    a = (f_iso - f_iso.min()) / span
    ba = SampledBasis(tuple(grid), tuple(a_loop.force), work.amplitude)
    bb = SampledBasis(tuple(grid), tuple(b_loop.force), work.amplitude)
    out = {"activation": a, "isometric_force": f_iso,
           "spliced": splice(ba, bb, phi_on, phi_off, n).force,
           "predicted": interpolated_splice(ba, bb, a).force,
           "basis_A_alone": a_loop.force.copy(), "basis_A": a_loop.force,
           "basis_B": b_loop.force, "window": np.array([phi_s, phi_on, phi_off])}
    if levels is not None:
        a_levels = (f_iso - levels[1]) / (levels[0] - levels[1])
        out["activation_levels"] = a_levels
        out["predicted_levels"] = interpolated_splice(ba, bb, a_levels).force
    return out


def _compare(ctx: RunContext, work: Cycle, curves: dict, si: float, joule: float,
             rows: list) -> dict:
    w_ref = si * net_work(work.length, work.force)
    out = {"work_loop_net_work": w_ref, "work_loop_net_work_recording_units": w_ref / joule,
           "stimulus_phase_deg": float(np.degrees(curves["window"][0]))}
    for kind in CANDIDATES:
        if kind not in curves:
            continue
        cand = curves[kind]
        w = si * net_work(work.length, cand)
        row = {"r": pearson_r(work.force, cand), "work_ratio": w / w_ref,
               "rms_relative": relative_rms_error(work.force, cand), "net_work": w,
               "net_work_recording_units": w / joule}
        ctx.compare(f"{work.name} {kind} vs work loop", row["r"], w_ref, w,
                    candidate=kind, work_ratio=row["work_ratio"],
                    rms_relative=row["rms_relative"])
        out[kind] = row
        rows.append({"loop": work.name, "candidate": kind, **row})
    return out


def _write_trace(ctx: RunContext, work: Cycle, curves: dict, omega: float, si: float) -> None:
    n = work.force.size
    extra = {k: v for k, v in curves.items() if k != "window" and v.size == n}
    trace = Trace(phase_grid(n) / omega, work.length, curves["activation"],
                  work.force, extra=extra)
    ctx.write_trace(f"{Path(work.name).stem}_loops", trace,
                    net_work=si * net_work(work.length, work.force),
                    columns_note="t = phase/ω within a cycle (s); stimulus column = a(φ); "
                                 "force = work loop")


def _write_table(ctx: RunContext, rows: list[dict]) -> None:
    """``tables/recorded_flowchart.csv``: one row per work loop and candidate."""
    ctx.write_table("tables/recorded_flowchart.csv",
                    ["loop", "candidate", "pearson_r", "work_ratio", "rms_relative",
                     "net_work_J", "net_work_recording_units"],
                    ([r["loop"], r["candidate"], f"{r['r']:.6f}", f"{r['work_ratio']:.6f}",
                      f"{r['rms_relative']:.6f}", f"{r['net_work']:.6e}",
                      f"{r['net_work_recording_units']:.6e}"] for r in rows))


