"""Record or compare the outputs of every shipped scenario (refactoring guard).

    python tests/tools/golden.py record DIR [NAME ...]   # run shipped scenarios small, keep outputs
    python tests/tools/golden.py compare A B   # byte-compare two recordings

A recording holds, per scenario, ``summary.json`` without its ``timing`` block and every
CSV the run wrote (traces and tables). Figures are not compared (matplotlib versions differ),
only their names. The overrides keep each run under a minute on 2 cores.
"""

from __future__ import annotations

import filecmp
import json
import subprocess
import sys
from pathlib import Path

# Small sizes: every Monte Carlo scenario gets a smaller N (whole chains per group).
OVERRIDES = {
    "examples/crossbridge_basis": ["model.n=20000"],
    "paper/fig6_sarcomere": ["model.n=20000"],
}
# Keys whose values legitimately vary from run to run.
VOLATILE = {"timing"}


ROOT = Path(__file__).resolve().parents[2]


def shipped() -> list[str]:
    """Shipped scenario names that `run` runs (sweep files are `hybridloop sweep`'s)."""
    out = subprocess.run(
        [sys.executable, "-m", "hybridloop", "list"], check=True, capture_output=True, text=True
    ).stdout
    names = [line.split()[0] for line in out.splitlines() if line.strip()]
    return [n for n in names
            if "[sweep]" not in (ROOT / "scenarios" / f"{n}.toml").read_text()]


def _without_timing(value):
    """Drop wall-clock entries (``timing`` and any key that counts seconds), at any depth."""
    if isinstance(value, dict):
        return {k: _without_timing(v) for k, v in value.items()
                if k not in VOLATILE and "second" not in k}
    if isinstance(value, list):
        return [_without_timing(v) for v in value]
    return value


def record(dest: Path, names: list[str] | None = None) -> None:
    """Run the shipped scenarios (or only ``names``) and keep their comparable outputs."""
    dest.mkdir(parents=True, exist_ok=True)
    for name in names or shipped():
        run_dir = dest / "runs" / name.replace("/", "__")
        sets = [arg for kv in OVERRIDES.get(name, []) for arg in ("--set", kv)]
        cmd = [sys.executable, "-m", "hybridloop", "run", name, "--out", str(run_dir),
               "--quiet", "--threads", "2", "--overwrite", *sets]
        print("running", name, flush=True)
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        keep = dest / "keep" / name.replace("/", "__")
        keep.mkdir(parents=True, exist_ok=True)
        summary = json.loads((run_dir / "summary.json").read_text())
        summary = _without_timing(summary)
        (keep / "summary.json").write_text(json.dumps(summary, indent=1, sort_keys=True))
        for csv in sorted(run_dir.rglob("*.csv")):
            target = keep / csv.relative_to(run_dir)
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(csv.read_bytes())
        (keep / "figures.txt").write_text(
            "\n".join(sorted(str(p.relative_to(run_dir)) for p in run_dir.rglob("*.png")))
        )


def compare(a: Path, b: Path) -> int:
    bad = 0
    files_a = {p.relative_to(a / "keep") for p in (a / "keep").rglob("*") if p.is_file()}
    files_b = {p.relative_to(b / "keep") for p in (b / "keep").rglob("*") if p.is_file()}
    for missing in sorted(files_a ^ files_b):
        print("only in one recording:", missing)
        bad += 1
    for rel in sorted(files_a & files_b):
        if not filecmp.cmp(a / "keep" / rel, b / "keep" / rel, shallow=False):
            print("differs:", rel)
            bad += 1
    print(f"{len(files_a & files_b)} files compared, {bad} differences")
    return 1 if bad else 0


if __name__ == "__main__":
    if sys.argv[1:2] == ["record"]:
        record(Path(sys.argv[2]), sys.argv[3:])
    elif sys.argv[1:2] == ["compare"]:
        sys.exit(compare(Path(sys.argv[2]), Path(sys.argv[3])))
    else:
        sys.exit(__doc__)
