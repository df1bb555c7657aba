"""Scenario files: the invalid corpus, every shipped scenario, overrides and the resolved file."""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers.corpus import INVALID, expected_fragment, stage

from hybridloop import ScenarioError, load_scenario
from hybridloop.scenario.load import parse_override
from hybridloop.scenario.shipped import scenario_root, shipped_scenarios

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted((ROOT / "scenarios").rglob("*.toml"))


def test_corpus_is_large_enough():
    assert len(INVALID) >= 15


@pytest.mark.parametrize("path", INVALID, ids=lambda p: p.name)
def test_invalid_scenario_is_rejected_with_its_message(path: Path):
    with pytest.raises(ScenarioError) as info:
        scenario = load_scenario(path)
        if stage(path) == "validate":
            from hybridloop.scenario.preflight import check_data_files

            check_data_files(scenario)
    message = str(info.value)
    assert expected_fragment(path) in message
    assert message.startswith(str(path)), "the message must name the file"
    assert "\n" not in message, "one line"


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_shipped_scenario_validates_and_round_trips(path: Path, tmp_path: Path):
    scenario = load_scenario(path)
    assert scenario.data["description"], "every shipped scenario says what it does"
    resolved = tmp_path / "scenario.toml"
    resolved.write_text(scenario.to_toml())
    again = load_scenario(resolved)
    assert again.data == scenario.data


def test_shipped_list_matches_the_source_tree():
    names = {name for name, _ in shipped_scenarios()}
    assert names == {p.relative_to(ROOT / "scenarios").with_suffix("").as_posix()
                     for p in SHIPPED}
    assert scenario_root().is_dir()


def test_override_is_validated_like_the_file():
    path = ROOT / "scenarios" / "paper" / "fig3b_shape_space.toml"
    assert load_scenario(path, ["analysis.n=3"])["analysis"]["n"] == 3
    with pytest.raises(ScenarioError, match=r"key 'analysis.n': expected an integer >= 2"):
        load_scenario(path, ["analysis.n=1"])
    with pytest.raises(ScenarioError, match="unknown key"):
        load_scenario(path, ["analysis.colour=3"])


def test_parse_override_reads_toml_values_and_falls_back_to_strings():
    assert parse_override("model.n=50000") == ("model.n", 50000)
    assert parse_override("run.discard=auto") == ("run.discard", "auto")
    assert parse_override("x.y=[1, 2.5]") == ("x.y", [1, 2.5])
    with pytest.raises(ScenarioError, match="KEY=VALUE"):
        parse_override("model.n")


def test_defaults_are_filled_in():
    scenario = load_scenario(ROOT / "scenarios" / "paper" / "fig3c_maxwell.toml")
    assert scenario["run"]["cycles"] == 10
    assert scenario["seed"] == 0
    assert scenario["length"]["offset"] == 0.0
