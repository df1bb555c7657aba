"""Write the example recordings of docs/guide-own-recordings.md (run from anywhere).

    python scenarios/examples/own_recordings/make_recordings.py

A made-up muscle that obeys the splicing hypothesis exactly, so that every step of the
walk-through has a known answer: a stimulated basis loop F_A = F_A0 + ΔL (E′ sin φ + E″ cos φ)
and a passive one F_B, mixed by the activation a(t) that the project's twitch model builds
(``hybridloop.fitting.twitch``: the paper's twitch constants, three spikes 20 ms apart,
the exact periodic sum), plus 1 % Gaussian noise. 5 Hz, 10 mm rest length, 5 % strain,
1 kHz sampling; time in s, length in mm, force in mN. Nothing here is measured.

Files: ``trials/0?_onset*.csv``, six work loops recorded 10 min apart, first spike at 0°,
60°, …, 240°, then 0° again with the muscle 5 % weaker (the repeat that a time correction
needs); the 120° loop again as ``onset120.ddf`` (the Aurora Scientific text format);
``run_times.csv`` (when each trial was recorded, for ``analyze --run-times``);
``twitch.csv`` (an isometric twitch); ``basis_A.csv`` (constant stimulation), ``basis_B.csv``
(none) and ``isometric.csv`` (the 120° pulse train at constant length) for the recorded flow
chart.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hybridloop.fitting.twitch import Twitch, activations

HERE = Path(__file__).resolve().parent
RATE, FREQ, CYCLES = 1000.0, 5.0, 4          # Hz, Hz, cycles per work loop
L0, STRAIN = 10.0, 0.05                      # mm, ΔL/L0
F_A0, E_STORAGE, E_LOSS = 100.0, 60.0, 40.0  # mN, mN/mm, mN/mm (the stimulated basis loop)
F_B0, EB_STORAGE, EB_LOSS = 5.0, 20.0, 10.0  # the passive basis loop
ONSETS = (0, 60, 120, 180, 240, 0)           # degrees of the first spike, trial by trial
FATIGUE = 0.95                               # the last trial (the repeat) at 95 % of the force
SPIKES, INTERVAL = 3, 0.020                  # spikes per cycle, s between them
TWITCH = Twitch(3.39e-4, 2.99, 13.2).rescaled_time(1e-3)   # the paper's constants, in s
NOISE = 0.01                                 # of F_A0, per sample


def _basis(t: np.ndarray, f0: float, storage: float, loss: float) -> np.ndarray:
    phase = 2 * np.pi * FREQ * t
    dl = STRAIN * L0
    return f0 + dl * (storage * np.sin(phase) + loss * np.cos(phase))


def _spike_times(onset: float) -> np.ndarray:
    """One cycle's spikes, on the sample grid (a pulse is one sample of stimulus 1)."""
    first = np.round(np.radians(onset) / (2 * np.pi * FREQ) * RATE) / RATE
    return first + INTERVAL * np.arange(SPIKES)


def _stimulus(t: np.ndarray, spikes: np.ndarray, period: float) -> np.ndarray:
    stim = np.zeros_like(t)
    for k in range(int(round(t[-1] / period)) + 1):
        for s in spikes + k * period:
            stim[np.abs(t - s) < 0.5 / RATE] = 1.0
    return stim


def _write_csv(path: Path, columns: dict[str, np.ndarray]) -> None:
    rows = np.column_stack(list(columns.values()))
    np.savetxt(path, rows, delimiter=",", header=",".join(columns), comments="", fmt="%.6g")


def _write_ddf(path: Path, t: np.ndarray, length: np.ndarray, force: np.ndarray,
               stim: np.ndarray, onset: float) -> None:
    """The DMC v5.3 text layout that ``hybridloop.data.ddf`` reads: volts × scale + offset."""
    channels = ["AI0", "AI1", "AI2", "AI3", "AI4", "AI5", "AI6", "AI7", "AO0", "AO1"]
    scale = {"AI0": 1.0, "AI1": 500.0}
    row = lambda label, cells: "\t".join([label, *cells])  # noqa: E731
    head = ["DMCv5.3 Data File", f"Sample Frequency (Hz): {RATE:.0f}",
            "Calibration Data:", row("Channel", channels),
            row("Units", ["mm", "mN", "TTL", "", "", "", "", "", "mm", "mN"]),
            row("Scale (units/V)", [f"{scale.get(c, 1.0):.6f}" for c in channels]),
            row("Offset (volts)", ["0.000000"] * len(channels)), "Test Comments:", "",
            "Protocol Array:", "",
            f"0.000000\tStimulus-Train\tStimulator\t{_spike_times(onset)[0]:.3f}, "
            f"{1 / INTERVAL:.0f}, 1, {SPIKES}, {FREQ:g}",
            f"0.000000\tSine Wave\tLength Out\t{FREQ:g},{2 * STRAIN * L0:g},{CYCLES}",
            "0.000000\tStop", "", "Test Data in Volts:", "",
            row("Sample", channels + ["Stim"])]
    zeros = "\t".join(["0.000000"] * 8)
    lines = [f"{i}\t{length[i]:.6f}\t{force[i] / 500.0:.6f}\t{zeros}\t{int(stim[i])}"
             for i in range(t.size)]
    path.write_text("\n".join(head + lines) + "\n")


def main() -> None:
    rng = np.random.default_rng(2026)
    period = 1.0 / FREQ
    # t = 0 .. CYCLES periods, both ends at phase 0 (rest length, lengthening)
    t = np.arange(int(CYCLES * period * RATE) + 1) / RATE
    length = L0 + STRAIN * L0 * np.sin(2 * np.pi * FREQ * t)
    f_a = _basis(t, F_A0, E_STORAGE, E_LOSS)
    f_b = _basis(t, F_B0, EB_STORAGE, EB_LOSS)
    spike_sets = [_spike_times(onset) for onset in ONSETS]
    acts = activations(TWITCH, spike_sets, period, t, method="sum")
    (HERE / "trials").mkdir(exist_ok=True)
    names = []
    for k, (onset, spikes, a) in enumerate(zip(ONSETS, spike_sets, acts, strict=True)):
        scale = FATIGUE if k == len(ONSETS) - 1 else 1.0
        force = scale * (a * f_a + (1 - a) * f_b) + NOISE * F_A0 * rng.standard_normal(t.size)
        stim = _stimulus(t, spikes, period)
        names.append(f"{k + 1:02d}_onset{onset:03d}.csv")
        _write_csv(HERE / "trials" / names[-1],
                   {"time": t, "length": length, "force": force, "stimulus": stim})
        if onset == 120:
            _write_ddf(HERE / "onset120.ddf", t, length, force, stim, onset)
            iso = a * F_A0 + (1 - a) * F_B0 + NOISE * F_A0 * rng.standard_normal(t.size)
            _write_csv(HERE / "isometric.csv", {"time": t, "length": np.full_like(t, L0),
                                                "force": iso, "stimulus": stim})
    for name, force, level in (("basis_A", f_a, 1.0), ("basis_B", f_b, 0.0)):
        noisy = force + NOISE * F_A0 * rng.standard_normal(t.size)
        _write_csv(HERE / f"{name}.csv", {"time": t, "length": length, "force": noisy,
                                         "stimulus": np.full_like(t, level)})
    tt = np.arange(int(0.4 * RATE)) / RATE          # a twitch: one pulse at 50 ms
    stim = (np.abs(tt - 0.05) < 0.5 / RATE).astype(float)
    twitch = F_B0 + 0.3 * F_A0 * TWITCH.normalized()(tt - 0.05)
    _write_csv(HERE / "twitch.csv", {"time": tt, "length": np.full_like(tt, L0),
                                     "force": twitch + 0.2 * rng.standard_normal(tt.size),
                                     "stimulus": stim})
    (HERE / "run_times.csv").write_text(
        "File_ID,mtime\n" + "".join(f"{name},{600.0 * k:g}\n" for k, name in enumerate(names)))


if __name__ == "__main__":
    main()
