"""Write the target CSVs of a fit scenario from the model itself, with hidden parameters.

    python tests/tools/fit_targets.py FILE.toml --set KEY=VALUE ... [--noise SD] [--seed N]
        [--samples N] [--monte-carlo N]

Every CSV that the scenario's ``[[analysis.targets]]`` and ``[[analysis.holdout]]`` name is
written (columns t, force; t from the start of the compared cycles) from the model run
with the ``--set`` values, plus Gaussian noise of s.d. ``--noise`` (seeded by ``--seed``),
``--samples`` per cycle (default 64). ``--monte-carlo N`` runs the crossbridge Monte Carlo
of N motors instead of a mean-field scenario's model (the lattice keys C, D, E, K, distance
carried over; one replica of seed ``--seed``): the cross-model fit of docs/fit.md. The
shipped ``examples/fit_meanfield`` targets come from the command its header gives.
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
    parser.add_argument("--monte-carlo", type=int, default=0, metavar="N")
    args = parser.parse_args(argv)
    scenario = load_scenario(args.file)
    hidden = {}
    for item in args.set:
        key, _, value = item.partition("=")
        hidden[key.strip()] = toml_value(value)
    for k, group in enumerate(("targets", "holdout")):
        if args.monte_carlo:
            targets = monte_carlo_targets(scenario, hidden, group, args.monte_carlo,
                                          args.seed, args.samples)
        else:
            targets = model_targets(scenario, hidden, group=group, noise=args.noise,
                                    seed=args.seed + k, samples=args.samples)
        write_targets(scenario.base_dir, targets)
        for name, t, _ in targets:
            print(f"{scenario.base_dir / name}: {t.size} samples")
    return 0


def monte_carlo_targets(scenario, hidden: dict, group: str, n: int, seed: int,
                        samples: int) -> list:
    """The targets of ``group`` from the Monte Carlo sarcomere (N = ``n``, one replica)."""
    import numpy as np

    from hybridloop.scenario.load import validate
    from hybridloop.workflows.fit import compared_cycles

    lattice = {k: scenario["model"][k] for k in ("C", "D", "E", "K", "distance")}
    spec, out = scenario["analysis"], []
    for item in spec[group]:
        if "file" not in item:
            continue
        sc = scenario.replace(**{**hidden, **item["set"]})
        raw = {key: sc.data[key] for key in ("name", "length", "stimulus")}
        raw["model"] = {"type": "crossbridge", "n": n, **lattice,
                        **{k.split(".", 1)[1]: v for k, v in hidden.items()
                           if k.startswith("model.")}}
        mc = validate(raw)
        length, total = mc.length_protocol(), sc["run"]["cycles"]
        trace = mc.model().simulate(length, mc.stimulus_protocol(),
                                    t_stop=total * length.period, dt=mc["run"]["dt"], seed=seed)
        response = compared_cycles(trace.t, trace.length, trace.force, length, total,
                                   spec["cycles"])
        t = length.period * np.arange(spec["cycles"] * samples) / samples
        out.append((item["file"], t, response.at(t)))
    return out


if __name__ == "__main__":
    raise SystemExit(main())
