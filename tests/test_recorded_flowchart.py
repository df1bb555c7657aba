"""The flow chart on recordings: the Monte Carlo flow chart writes its protocols as CSV
recordings (ms, nm, pN) and ``recorded-flowchart`` on them reproduces its comparisons.

Scale: N = 2,000 crossbridges, one replica (groups = 1), T = 20, 128 phases: the written
records are the replica's 3 averaged steady cycles, each as simulated, so the recorded flow
chart sees the flow chart's own data and must give the same numbers up to the 12 digits
written; its bootstrap over those cycles sees their real spread.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from hybridloop.core.work import net_work
from hybridloop.scenario.load import load_scenario, validate
from hybridloop.workflows.runner import run_scenario

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "scenarios" / "examples" / "recorded_flowchart.toml"
SCALES = {"time_unit": "ms", "length_unit": "nm", "force_unit": "pN", "time_scale": 2.0,
          "length_scale": 10.0, "force_scale": 3.0}


def _raw():
    return {
        "name": "fc_export",
        "model": {"type": "crossbridge", "n": 2000, "groups": 1, "equilibrate": 20.0},
        "length": {"type": "sine", "amplitude": 1.0},
        "stimulus": {"type": "pulse-train", "high": 0.15, "low": math.exp(-5), "on": 45.0,
                     "off": 180.0},
        "run": {"dt": 0.05, "samples_per_cycle": 128},
        "analysis": {"type": "flowchart", "periods": [20.0], "small_amplitude": 0.0,
                     "max_cycles": 4, "steady_cycles": 1, "activation_range": "smoothed",
                     "export": {"recordings": True, **SCALES}},
    }


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("rfc")
    folder = run_scenario(validate(_raw()), base / "flowchart")
    recorded = base / "flowchart" / "recordings" / "T20"
    again = run_scenario(load_scenario(recorded / "recorded_flowchart.toml"), base / "rec")
    return {"flowchart": json.loads((folder / "summary.json").read_text()),
            "recorded": json.loads((again / "summary.json").read_text()),
            "folder": folder, "recorded_folder": again, "files": recorded}


def test_recorded_flowchart_reproduces_the_flowchart_comparisons(runs):
    mc = runs["flowchart"]["metrics"]["frequencies"][0]
    rec = runs["recorded"]["metrics"]["loops"]["work_loop.csv"]
    for kind in ("predicted", "predicted_minmax", "spliced", "predicted_levels",
                 "basis_A_alone"):
        assert rec[kind]["r"] == pytest.approx(mc[kind]["r"], abs=1e-3), kind
        assert rec[kind]["work_ratio"] == pytest.approx(mc[kind]["work_ratio"], rel=0.01), kind
        assert rec[kind]["rms_relative"] == pytest.approx(mc[kind]["rms_relative"], rel=0.01)
    # net work in the recording's units: 10 nm × 3 pN per model unit (k·d·d)
    assert rec["predicted"]["net_work_recording_units"] == pytest.approx(
        30.0 * mc["predicted"]["net_work"], rel=1e-6)
    assert runs["recorded"]["metrics"]["work_recording_unit"] == "pN·nm (zJ)"
    assert rec["predicted"]["net_work"] == pytest.approx(
        1e-21 * rec["predicted"]["net_work_recording_units"], rel=1e-12)
    assert rec["stimulus_phase_deg"] == pytest.approx(45.0, abs=360 / 128)
    assert (runs["recorded_folder"] / "figures" / "recorded_flowchart.png").exists()
    with open(runs["recorded_folder"] / "tables" / "recorded_flowchart.csv") as fh:
        table = list(csv.DictReader(fh))
    assert [r["candidate"] for r in table] == ["predicted", "predicted_minmax",
                                               "predicted_levels", "spliced", "basis_A_alone"]
    # the export writes the 3 simulated cycles: the bootstrap's standard error of the work
    # loop's net work is that of a mean of 3 (population SD/√3 of the cycles' works, read
    # from the file; 200 draws estimate it to ~10 %)
    assert runs["recorded"]["metrics"]["bootstrap"]["draws"] == 200
    with open(runs["files"] / "work_loop.csv") as fh:
        rows = np.array([[float(v) for v in r[:3]] for r in list(csv.reader(fh))[1:]])
    works = [net_work(np.append(c[:, 1], c[0, 1]), np.append(c[:, 2], c[0, 2]))
             for c in rows[:-1].reshape(3, 128, 3)]  # nm × pN = 1e-21 J
    assert 1e-21 * np.std(works) / math.sqrt(3) == pytest.approx(
        rec["work_loop_net_work_sem"], rel=0.25)
    for kind in ("predicted", "spliced"):
        assert rec[kind]["net_work_sem"] > 0
        low, high = rec[kind]["net_work_interval"]
        assert low <= rec[kind]["net_work"] <= high
    assert float(table[0]["net_work_J_sem"]) == pytest.approx(rec["predicted"]["net_work_sem"],
                                                              rel=1e-6)
    named = [c for c in runs["recorded"]["comparisons"] if c["candidate"] == "spliced"][0]
    assert named["net_work_predicted_sem"] == rec["spliced"]["net_work_sem"]


def test_isometric_file_activation_equals_the_flowchart_a(runs):
    """data.activation.source = "isometric-file" on the written work loop and isometric
    response gives the flow chart's min/max a(φ) (traces/T20_loops.csv, column
    activation_minmax: the source normalises by the raw range, as the paper does)."""
    from hybridloop.workflows.leave_one_out import build_loopset

    files = runs["files"]
    raw = {"name": "iso", "data": {
        "type": "files", "files": [str(files / "work_loop.csv")] * 3, "cycles": "sine",
        "time_unit": "ms", "length_unit": "nm", "force_unit": "pN",
        "activation": {"source": "isometric-file", "isometric": [str(files / "isometric.csv")]}},
        "analysis": {"type": "leave-one-out"}, "run": {"samples_per_cycle": 128}}
    data, _ = build_loopset(validate(raw))
    with open(runs["folder"] / "traces" / "T20_loops.csv") as fh:
        rows = [r for r in csv.reader(fh) if r and not r[0].startswith("#")]
    head = rows[0]
    a_mc = np.array([float(r[head.index("activation_minmax")]) for r in rows[1:]])
    assert data.method == "isometric-file"
    np.testing.assert_allclose(data.measured[0], a_mc, atol=2e-6)  # the trace prints 7 digits


def test_written_records_hold_whole_sine_cycles_in_the_chosen_units(runs):
    from hybridloop.data.recording import read_csv

    rec = read_csv(runs["files"] / "basis_A.csv", time_unit="ms", length_unit="nm",
                   force_unit="pN")
    assert len(rec.cycle_bounds("sine")) == 3
    assert rec.frequency() == pytest.approx(1.0 / (20.0 * 2e-3), rel=1e-6)  # T·2 ms
    assert rec.si_factors() == (1e-9, 1e-12)


def test_shipped_example_runs_on_its_files(tmp_path):
    folder = run_scenario(load_scenario(EXAMPLE), tmp_path / "example")
    summary = json.loads((folder / "summary.json").read_text())
    loop = summary["metrics"]["loops"]["work_loop.csv"]
    assert set(loop) >= {"predicted", "spliced", "predicted_levels", "basis_A_alone"}
    assert loop["predicted"]["r"] > loop["basis_A_alone"]["r"]


def _copy_with(files: Path, dest: Path, name: str, force) -> Path:
    """The exported recordings in ``dest``, with file ``name``'s force column replaced by
    ``force(rows)`` (the rows as read)."""
    import shutil

    shutil.copytree(files, dest)
    with open(files / name, newline="") as fh:
        rows = list(csv.reader(fh))
    for row, value in zip(rows[1:], force(rows[1:]), strict=True):
        row[2] = f"{value:.12g}"
    with open(dest / name, "w", newline="") as fh:
        csv.writer(fh).writerows(rows)
    return dest / "recorded_flowchart.toml"


def test_a_flat_isometric_recording_is_one_error_naming_it(runs, tmp_path):
    """The check of ``loops.prediction`` (shared with the Monte Carlo flow chart): no run
    folder, one message naming the isometric file."""
    from hybridloop.core.errors import HybridloopError

    toml = _copy_with(runs["files"], tmp_path / "flat", "isometric.csv",
                      lambda rows: [0.25] * len(rows))
    with pytest.raises(HybridloopError) as err:
        run_scenario(load_scenario(toml), tmp_path / "out")
    assert str(err.value).startswith(f"{tmp_path / 'flat' / 'isometric.csv'}: the isometric "
                                     "force does not change (from 0.25 to 0.25)")
    assert not (tmp_path / "out").exists()


def test_equal_isometric_levels_are_one_error_naming_both_files(runs, tmp_path):
    from hybridloop.core.errors import HybridloopError

    with open(runs["files"] / "isometric_A.csv", newline="") as fh:
        level_a = float(list(csv.reader(fh))[1][2])
    toml = _copy_with(runs["files"], tmp_path / "levels", "isometric_B.csv",
                      lambda rows: [level_a] * len(rows))
    with pytest.raises(HybridloopError) as err:
        run_scenario(load_scenario(toml), tmp_path / "out")
    assert str(err.value).startswith("isometric_A.csv and isometric_B.csv: the isometric "
                                     "force levels at high and low stimulus are equal")
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_recorded_flowchart_on_exported_cycles_agrees_within_the_combined_error_bars(
        tmp_path):
    """Four replicas (groups = 4 of 1,500 crossbridges) and 4 exported cycles: for every
    candidate, the recorded flow chart on the exported replica-mean cycles (bootstrap over
    them) and the simulated one (replica standard error) give net work and r within 3
    combined standard errors (a false failure has probability < 0.3 % per number if the
    two are unbiased estimates of one value)."""
    raw = _raw()
    raw["model"].update(n=6000, groups=4)
    raw["analysis"].update(max_cycles=8, steady_cycles=2)
    raw["analysis"]["export"]["cycles"] = 4
    folder = run_scenario(validate(raw), tmp_path / "flowchart")
    again = run_scenario(load_scenario(folder / "recordings" / "T20" / "recorded_flowchart.toml"),
                         tmp_path / "rec")
    mc = json.loads((folder / "summary.json").read_text())["metrics"]["frequencies"][0]
    rec = json.loads((again / "summary.json").read_text())["metrics"]["loops"]["work_loop.csv"]
    joule = 30e-21  # one model work unit (k·d·d) in J at 10 nm and 3 pN per model unit
    kinds = ("predicted", "predicted_minmax", "predicted_levels", "spliced", "basis_A_alone")
    for kind in kinds:
        assert rec[kind]["net_work_sem"] > 0 and mc[kind]["net_work_sem"] > 0
        combined = math.hypot(joule * mc[kind]["net_work_sem"], rec[kind]["net_work_sem"])
        assert abs(rec[kind]["net_work"] - joule * mc[kind]["net_work"]) <= 3 * combined, kind
        combined_r = math.hypot(mc[kind]["r_sem"], rec[kind]["r_sem"])
        assert abs(rec[kind]["r"] - mc[kind]["r"]) <= 3 * combined_r, kind
