"""Draw every figure type at a small size and check it against docs/figures-checklist.md.

    python tests/tools/figure_gallery.py DIR [CASE ...]   # PNGs in DIR/<case>/, a report

Each case runs a shipped scenario small (or calls the figure function on a recording or on
synthetic sweep rows), keeps the figures the run saves, writes them as the runner does and
prints, per figure, its pixel size and the checklist items it fails. Used to review figure
changes by eye and by rule; the tests apply the same checks (tests/helpers/figure_checks.py).
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests"))

# case -> (shipped scenario, overrides)
RUNS = {
    "loops": ("examples/tunable_material_loops", ["run.cycles=2"]),
    "loops_crossbridge": ("examples/crossbridge_basis", ["model.n=4000", "run.replicas=2"]),
    "splice": ("paper/fig2bc_sheared_ellipse", []),
    "elements": ("paper/fig2a_elements", []),
    "shape_grid": ("paper/fig3b_shape_space", []),
    "traversal": ("paper/fig3c_maxwell", []),
    "loo_duration": ("examples/workloopR_duration", []),
    "loo_sculpin": ("paper/fig5_sculpin_synthetic", []),
    "flowchart": ("examples/flowchart_export", []),
    "flowchart_meanfield": ("paper/fig6_meanfield", []),
    "recorded_flowchart": ("examples/recorded_flowchart", []),
    "orbit": ("paper/figS1_hill_orbit", []),
    "work_map": ("examples/workmap_maxwell", []),
    "continuation": ("examples/continuation_phase", []),
    "continuation_frequency": ("examples/continuation_hill_frequency", []),
}
OTHER = ("analyze", "sweep_2axes", "sweep_3axes", "sweep_1axis")


def run_case(name: str) -> dict:
    """The figures of one case, by name."""
    if name in RUNS:
        return _run(*RUNS[name])
    return {"analyze": _analyze, "sweep_2axes": lambda: _sweep(
        "examples/crossbridge_phase_duration", "run"), "sweep_3axes": lambda: _sweep(
        "paper/fig6_validity_map", "comparison"), "sweep_1axis": lambda: _sweep(
        "examples/crossbridge_phase_duration", "run", ["stimulus.on=0,90,180,270"], one=True),
    }[name]()


def _run(scenario_name: str, overrides: list[str]) -> dict:
    import tempfile

    from hybridloop import load_scenario, run_scenario
    from hybridloop.workflows.runner import RunContext

    kept: dict = {}
    original = RunContext.save_figure

    def save(self, fig_name, fig):
        kept[fig_name] = fig
        return original(self, fig_name, fig)

    RunContext.save_figure = save
    try:
        scenario = load_scenario(ROOT / "scenarios" / f"{scenario_name}.toml", overrides)
        with tempfile.TemporaryDirectory() as tmp:
            run_scenario(scenario, Path(tmp) / "out")
    finally:
        RunContext.save_figure = original
    return kept


def _analyze() -> dict:
    from hybridloop.data.read import read_recording
    from hybridloop.figures.recordings import recording_figure

    rec = read_recording(ROOT / "tests" / "data" / "workloop.ddf")
    return {"workloop": recording_figure(rec, rec.analyze("lo", (2, 4)), "lo")}


def _sweep(scenario_name: str, record: str, over=(), one: bool = False) -> dict:
    import tempfile

    import matplotlib.pyplot as plt

    from hybridloop import load_scenario
    from hybridloop.sweep import figures as sweep_figures
    from hybridloop.sweep.plan import plan_sweep

    scenario = load_scenario(ROOT / "scenarios" / f"{scenario_name}.toml")
    plan = plan_sweep(scenario, list(over))
    if one:
        plan.axes = [a for a in plan.axes if a.key == "stimulus.on"]
        plan.points = [p for p in plan.points if p.values.get("duration") == 90.0]
    import helpers.figure_checks as figure_checks

    rows = figure_checks.synthetic_sweep_rows(plan, record)
    kept: dict = {}
    original = plt.close

    def keep(fig=None):
        if fig is not None and hasattr(fig, "savefig"):
            kept[f"fig{len(kept)}"] = fig
        return original(fig)

    import matplotlib.pyplot

    matplotlib.pyplot.close = keep
    try:
        with tempfile.TemporaryDirectory() as tmp:
            written = sweep_figures.sweep_figures(Path(tmp), plan, rows)
    finally:
        matplotlib.pyplot.close = original
    return dict(zip((Path(w).stem for w in written), kept.values(), strict=True))


def check(fig) -> list[str]:
    import helpers.figure_checks as fc

    failures = []
    for item in ("titled", "axes_have_units", "nothing_clipped", "fonts_readable", "size",
                 "legends_clear", "figure_texts_apart", "work_colours"):
        try:
            getattr(fc, f"assert_{item}")(fig)
        except AssertionError as exc:
            failures.append(f"{item}: {exc}")
    return failures


def main(argv: list[str]) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import helpers.figure_checks as fc

    dest = Path(argv[0])
    names = argv[1:] or [*RUNS, *OTHER]
    bad = 0
    for name in names:
        figures = run_case(name)
        (dest / name).mkdir(parents=True, exist_ok=True)
        for fig_name, fig in figures.items():
            path = dest / name / f"{fig_name}.png"
            fig.savefig(path, dpi=fc.SAVE_DPI, bbox_inches="tight")
            from PIL import Image

            size = Image.open(path).size
            failures = check(fig)
            bad += bool(failures)
            print(f"{name}/{fig_name}: {size[0]}x{size[1]} px, "
                  f"{len(fc.panels(fig))} panels: " + ("ok" if not failures else "FAIL"))
            for f in failures:
                print("    " + f)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
