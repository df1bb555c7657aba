"""Write the target CSVs of a fit scenario from the model itself, with hidden parameters.

    python tests/tools/fit_targets.py FILE.toml --set KEY=VALUE ... [--noise SD] [--seed N]
        [--samples N]

Every CSV that the scenario's ``[[analysis.targets]]`` and ``[[analysis.holdout]]`` name is
written (columns t, force; t from the start of the compared cycles) from the model run
with the ``--set`` values, plus Gaussian noise of s.d. ``--noise`` (seeded by ``--seed``),
``--samples`` per cycle (default 64). The shipped ``examples/fit_meanfield`` targets come
from the command its header gives.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))


def main(argv: list[str] | None = None) -> int:
    import hybridloop  # noqa: F401  (BLAS threads before NumPy)
    from hybridloop.scenario.load import load_scenario, toml_value
    from hybridloop.workflows.fit import model_targets, write_targets

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("file")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--noise", type=float, default=0.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--samples", type=int, default=64)
    args = parser.parse_args(argv)
    scenario = load_scenario(args.file)
    hidden = {}
    for item in args.set:
        key, _, value = item.partition("=")
        hidden[key.strip()] = toml_value(value)
    for k, group in enumerate(("targets", "holdout")):
        targets = model_targets(scenario, hidden, group=group, noise=args.noise,
                                seed=args.seed + k, samples=args.samples)
        write_targets(scenario.base_dir, targets)
        for name, t, _ in targets:
            print(f"{scenario.base_dir / name}: {t.size} samples")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
