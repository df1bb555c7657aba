"""The README documents what the code does: the schema reference, the commands, the API."""

from __future__ import annotations

import re
from pathlib import Path

import hybridloop
from hybridloop.scenario.reference import readme_block, schema_markdown

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
REFERENCE = ROOT / "docs" / "scenario-reference.md"


def test_scenario_reference_is_current():
    assert readme_block(REFERENCE.read_text()) == schema_markdown().strip(), (
        "run `hybridloop schema --readme docs/scenario-reference.md`")


def test_every_exported_name_is_real_and_the_documented_api_exists():
    for name in hybridloop.__all__:
        assert hasattr(hybridloop, name), name
    for name in re.findall(r"hl\.(\w+)\(", README):
        assert hasattr(hybridloop, name), f"README documents hl.{name} which does not exist"


def test_the_readme_lists_every_exported_name():
    listed = set(re.findall(r"`(\w+)`", README))
    missing = sorted(set(hybridloop.__all__) - listed)
    assert not missing, f"add these exports to the README's API table: {missing}"


def test_ci_runs_the_readme_test_command():
    ci = (ROOT / ".ci" / "run").read_text()
    assert 'pip install ".[test]"' in README and 'pip install ".[test]"' in ci
    assert re.search(r"^pytest$", ci, re.M)


def test_the_readme_is_a_front_door():
    size = len(README.encode())
    assert size <= 16_384, f"README.md is {size} bytes: move detail into docs/"


def test_the_readme_names_every_command_and_benchmark():
    from hybridloop.cli.main import BENCHMARKS, build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    missing = [c for c in sub.choices if f"hybridloop {c}" not in README]
    assert not missing, f"add to the README's command list: {missing}"
    assert not [b for b in BENCHMARKS if b not in README.split("hybridloop bench", 1)[1]]
    code = "\n".join(re.findall(r"```bash\n(.*?)```", README, re.S))
    named = set(re.findall(r"`hybridloop (\w+)", README)) | set(
        re.findall(r"^hybridloop (\w+)", code, re.M))
    assert named <= set(sub.choices) | {"--version"}, named - set(sub.choices)


def test_the_readme_points_to_the_docs_index_near_its_top():
    assert "(docs/index.md)" in README[:2500]
