"""Where the activation a(φ) of a recorded loop set comes from, and the lag applied to it.

Sources (``data.activation.source``):

* ``"twitch-file"``: a twitch fitted to an isometric twitch recording, superposed over the
  stimulus spikes (``fitting.twitch``); ``"parameters"``: the same with given twitch constants;
* ``"column"``: a column of each recording (a calcium trace, a model's thin-filament
  drive), phase-averaged like the force and divided by one common maximum over the set;
* ``"isometric-file"``: isometric recordings under the same stimulus, one per loop or one
  for all: each is phase-aligned so that its first train falls at the loop's stimulus
  phase, phase-averaged over its whole cycles, and normalised to 0..1 by the common range
  of the set, (F − min)/(max − min): the paper's Fig 6 construction.

Any source can be passed through a first-order lag τ·da/dt = s − a; its periodic steady
solution is ``â_k = ŝ_k/(1 + i k ω τ)`` for the Fourier coefficients of the sampled cycle
(exact for the trigonometric interpolant of the samples). An onset delay d shifts a
measured source the same way (``â_k·e^{−i k ω d}``); for twitch sources it shifts the
spikes.

Options that apply to some sources only default to unset (None): an option set for a
source it does not apply to is refused, naming the key to drop; ``effective`` fills the
defaults of the unset ones.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..core.errors import DataFileError, ScenarioError

SOURCES = ("parameters", "twitch-file", "column", "isometric-file")
TWITCH_SOURCES = ("parameters", "twitch-file")
APPLIES = {"twitch": ("twitch-file",), "fit_latency": ("twitch-file",),
           "c": ("parameters",), "k": ("parameters",), "tau": ("parameters",),
           "latency": ("parameters",), "periodic": TWITCH_SOURCES,
           "spike_interval": TWITCH_SOURCES, "column": ("column",),
           "isometric": ("isometric-file",)}
DEFAULTS = {"twitch": "", "fit_latency": False, "c": 3.39e-4, "k": 2.99, "tau": 13.2,
            "latency": 0.0, "periodic": "offset", "spike_interval": 0.0, "column": "",
            "isometric": [], "lag": 0.0, "fit_lag": False}
NEEDS = {"twitch-file": "twitch", "column": "column", "isometric-file": "isometric"}
LONG_PULSE = 5e-3  # s: longer than any electrical stimulus pulse; counted as one spike?


def effective(act: dict) -> dict:
    """The activation table with the defaults of every unset (None) option filled in."""
    return {**DEFAULTS, **{k: v for k, v in act.items() if v is not None}}


def check(act: dict, prefix: str = "data.activation") -> None:
    """Refuse an option set explicitly for a source it does not apply to; require the
    file or column a source needs."""
    source = act["source"]
    for key, sources in APPLIES.items():
        if act.get(key) not in (None, "", []) and source not in sources:  # "" clears
            which = " or ".join(f'"{s}"' for s in sources)
            raise ScenarioError(f"applies to source = {which} only, not to source = "
                                f"\"{source}\": drop {prefix}.{key}", key=f"{prefix}.{key}")
    need = NEEDS.get(source)
    if need and not act.get(need):
        raise ScenarioError(f"source = \"{source}\" needs {prefix}.{need}",
                            key=f"{prefix}.{need}")


def spectral(a: np.ndarray, omega: float, lag: float = 0.0, delay: float = 0.0
             ) -> np.ndarray:
    """Periodic steady output of τ·da/dt = s − a (τ = ``lag``, s), delayed by ``delay`` (s),
    for one cycle ``s`` sampled at phases 2πk/n."""
    if lag <= 0.0 and delay == 0.0:
        return np.asarray(a, dtype=float).copy()
    n = a.size
    k = np.fft.rfftfreq(n, 1.0 / n)  # harmonic numbers 0, 1, ..., n/2
    gain = np.exp(-1j * k * omega * delay) / (1.0 + 1j * k * omega * max(lag, 0.0))
    if n % 2 == 0:  # the Nyquist term must stay real: keep its real part
        gain[-1] = gain[-1].real
    return np.fft.irfft(np.fft.rfft(a) * gain, n)


def column_activations(recs, bounds, omega: float, psis, column: str, n_phase: int
                       ) -> tuple[np.ndarray, ...]:
    """Phase-averaged ``column`` of each recording, divided by the set's common maximum."""
    from ..data.cycles import phase_average

    curves = []
    for rec, b, psi in zip(recs, bounds, psis, strict=True):
        if column not in rec.extra:
            have = ", ".join(rec.extra) or "none besides time, length, force, stimulus"
            raise DataFileError(f"no column {column!r} for data.activation.column (other "
                                f"columns: {have})", file=rec.file)
        curves.append(phase_average(rec, b, omega, psi, rec.extra[column], n_phase))
    top = max(float(np.max(c)) for c in curves)
    if not top > 0:
        raise DataFileError(f"column {column!r} is nowhere positive: it cannot be "
                            "normalised by its maximum")
    return tuple(c / top for c in curves)


def isometric_response(rec, stimulus_phase: float, omega: float, n_phase: int
                       ) -> np.ndarray:
    """Phase-averaged force of an isometric recording whose first train is placed at
    ``stimulus_phase`` (rad), over its whole cycles."""
    return np.mean(isometric_cycles(rec, stimulus_phase, omega, n_phase), axis=0)


def isometric_cycles(rec, stimulus_phase: float, omega: float, n_phase: int) -> np.ndarray:
    """The whole cycles (cycles × phases) whose mean is ``isometric_response``."""
    from ..data.cycles import phase_rows, phase_zero_bounds
    from ..data.stimulus import trains

    found = trains(rec)
    if not found:
        raise DataFileError("the isometric recording has no stimulus (a column stimulus "
                            "with pulses > 0.5 is needed to align it)", file=rec.file)
    psi = stimulus_phase - omega * found[0].start
    return phase_rows(rec, phase_zero_bounds(rec, omega, psi), omega, psi, rec.force, n_phase)


def normalised(curves: list[np.ndarray]) -> tuple[np.ndarray, ...]:
    """(F − min)/(max − min) with the common minimum and maximum of the set."""
    lo = min(float(np.min(c)) for c in curves)
    hi = max(float(np.max(c)) for c in curves)
    if not hi > lo:
        raise DataFileError("the isometric force does not change: no activation")
    return tuple((c - lo) / (hi - lo) for c in curves)


def isometric_activations(paths: list[Path], read, phases: list[float], omega: float,
                          n_phase: int) -> tuple[np.ndarray, ...]:
    """a_i(φ) from one isometric file per loop, or one file shifted to each loop's phase."""
    if len(paths) not in (1, len(phases)):
        raise ScenarioError(f"expected one isometric file, or one per loop ({len(phases)}), "
                            f"got {len(paths)}", key="data.activation.isometric")
    recs = [read(p) for p in paths]
    curves = [isometric_response(recs[i if len(recs) > 1 else 0], phi, omega, n_phase)
              for i, phi in enumerate(phases)]
    return normalised(curves)


def warn_long_pulses(recs, act: dict) -> None:
    """A pulse longer than any electrical stimulus counted as one spike says so."""
    import warnings

    from ..data.stimulus import longest_pulse

    if act["spike_interval"] > 0:
        return
    for rec in recs:
        longest = longest_pulse(rec)
        if longest > LONG_PULSE:
            warnings.warn(f"{rec.file}: a stimulus pulse lasts {1e3 * longest:.3g} ms and "
                          "counts as one spike; set data.activation.spike_interval (ms) to "
                          "count it as a train", UserWarning, stacklevel=2)
            return


def kept_cycles(rec, definition: str, keep) -> tuple[list[tuple[int, int]], float]:
    """The kept cycles' sample ranges (``keep``: text or cycle numbers, None for every
    whole cycle) and the phase offset ψ of the sine fitted over them (the phase reference
    of ``loop_from_recording``)."""
    from ..data.cycles import select_cycles

    sel = select_cycles(rec, definition, keep)
    return sel.kept_bounds, rec.sine_fit(*sel.span).psi


def measured_activations(act: dict, recs, loops, section: dict, keep, base_dir: Path,
                         n_phase: int, read) -> tuple[np.ndarray, ...]:
    """s_i(φ) of a "column" or "isometric-file" source on the loops' phase grid."""
    omega = 2 * np.pi * recs[0].frequency()
    if act["source"] == "column":
        kept = [kept_cycles(rec, section["cycles"], keep) for rec in recs]
        return column_activations(recs, [k[0] for k in kept], omega, [k[1] for k in kept],
                                  act["column"], n_phase)
    paths = [base_dir / name for name in act["isometric"]]
    for path in paths:
        if not path.exists():
            raise DataFileError("no such file (data.activation.isometric is relative to the "
                                "scenario file)", file=str(path))
    return isometric_activations(paths, read, [lp.stimulus_phase for lp in loops], omega,
                                 n_phase)


def fit_report(data, folds, full) -> dict:
    """Summary entries: every fitted parameter that ended at a bound (all-loop fit and each
    fold), and the works restated in the recording's own units."""
    from ..data.units import energy_unit, known

    at_bound = [{"fit": "all loops", "parameter": name, "bound": side,
                 "value": full.params[name]} for name, side in full.at_bound.items()]
    for fold in folds:
        at_bound += [{"fit": f"without {data.loops[fold.held_out].name}", "parameter": name,
                      "bound": side, "value": fold.fit.params[name]}
                     for name, side in fold.fit.at_bound.items()]
    out: dict = {"parameters_at_bound": at_bound}
    if known("length", data.length_unit) and known("force", data.force_unit):
        unit, factor = energy_unit(data.length_unit, data.force_unit)
        out["work_recording_units"] = {
            "unit": unit, "joule_per_unit": factor,
            "measured": {data.loops[f.held_out].name: f.work_measured / factor for f in folds},
            "predicted": {data.loops[f.held_out].name: f.work_predicted / factor
                          for f in folds}}
    return out
