"""The README documents what the code does: the schema reference, the commands, the API."""

from __future__ import annotations

import re
from pathlib import Path

import hybridloop
from hybridloop.scenario.reference import readme_block, schema_markdown

README = (Path(__file__).resolve().parents[1] / "README.md").read_text()


def test_scenario_reference_is_current():
    assert readme_block(README) == schema_markdown().strip(), (
        "run `hybridloop schema --readme README.md`")


def test_every_exported_name_is_real_and_the_documented_api_exists():
    for name in hybridloop.__all__:
        assert hasattr(hybridloop, name), name
    for name in re.findall(r"hl\.(\w+)\(", README):
        assert hasattr(hybridloop, name), f"README documents hl.{name} which does not exist"


def test_ci_runs_the_readme_test_command():
    ci = (Path(__file__).resolve().parents[1] / ".ci" / "run").read_text()
    assert 'pip install ".[test]"' in README and 'pip install ".[test]"' in ci
    assert re.search(r"^pytest$", ci, re.M)
