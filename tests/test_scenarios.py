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


# ------------------------------------------------------------------ the model registry

def test_model_capabilities_come_from_the_registry():
    from hybridloop.scenario.catalog import model_types

    assert model_types() == ("crossbridge", "crossbridge-meanfield", "elements", "hill",
                             "linear", "maxwell", "sls")
    # the mean field is a switched system (orbits, work maps, poincare) but its orbits are
    # not continued (the continuation needs a parametrised NumPy return map)
    assert model_types("switched") == ("crossbridge-meanfield", "hill", "maxwell", "sls")
    assert model_types("continuation") == ("hill", "maxwell", "sls")
    assert model_types("flowchart") == ("crossbridge", "crossbridge-meanfield")
    with pytest.raises(ValueError, match="capability"):
        model_types("orbits")


def test_every_model_class_matches_its_declared_capabilities():
    from hybridloop.models.base import SwitchedModel
    from hybridloop.scenario.catalog import model_types

    paths = {"linear": "paper/fig2bc_sheared_ellipse", "elements": "paper/fig2a_elements",
             "maxwell": "examples/workmap_maxwell", "hill": "paper/figS1_hill_orbit",
             "crossbridge": "examples/crossbridge_basis",
             "crossbridge-meanfield": "paper/fig6_meanfield"}
    for name, shipped in paths.items():
        model = load_scenario(ROOT / "scenarios" / f"{shipped}.toml").model()
        assert isinstance(model, SwitchedModel) == (name in model_types("switched")), name
        ensemble = hasattr(model, "new_run")
        assert ensemble == (name in model_types("flowchart")), name


def test_checks_name_the_model_types_of_the_registry():
    from hybridloop.scenario.load import scenario_from_text

    with pytest.raises(ScenarioError, match=r"key 'model.type': analysis 'continuation' needs a "
                       r"model whose orbits can be continued \(one of hill, maxwell, sls\), got "
                       r"'crossbridge-meanfield'"):
        scenario_from_text('name = "x"\n[model]\ntype = "crossbridge-meanfield"\n'
                           '[length]\ntype = "sine"\n[stimulus]\ntype = "constant"\n'
                           'value = 0.1\n[analysis]\ntype = "continuation"\n'
                           'parameter = "length.omega"\nstart = 0.1\nstop = 0.2\n')
    with pytest.raises(ScenarioError, match=r"the flowchart analysis needs an ensemble model "
                       r"\(one of crossbridge, crossbridge-meanfield\), got 'maxwell'"):
        scenario_from_text('name = "x"\n[model]\ntype = "maxwell"\n[length]\ntype = "sine"\n'
                           '[stimulus]\ntype = "pulse-train"\non = 0.0\noff = 90.0\n'
                           '[analysis]\ntype = "flowchart"\n')


def test_the_readme_lists_every_model_type_with_its_capabilities():
    from hybridloop.scenario.reference import MODELS_END, MODELS_START, model_types_markdown

    readme = (ROOT / "README.md").read_text()
    block = readme.split(MODELS_START, 1)[1].split(MODELS_END, 1)[0].strip()
    assert block == model_types_markdown(), "run `hybridloop schema --readme README.md`"
    from hybridloop.scenario.catalog import model_types, model_variant

    for name in model_types():
        entry = next(p for p in block.split("; ") if f"`{name}`" in p)
        for capability in model_variant(name).capabilities:
            assert capability in entry.split(":")[-1], (name, capability)


# ------------------------------------------------------------------ text to scenario

def test_text_overrides_mapping_and_strings_give_the_same_scenario():
    from hybridloop.scenario.load import scenario_from_text

    path = ROOT / "scenarios" / "paper" / "fig3b_shape_space.toml"
    text = path.read_text()
    by_strings = scenario_from_text(text, source=path, overrides=["analysis.n=3"])
    by_mapping = scenario_from_text(text, source=path, overrides={"analysis.n": 3})
    assert by_strings.data == by_mapping.data == load_scenario(path, ["analysis.n=3"]).data
    with pytest.raises(ScenarioError, match=r"^shown\.toml: key 'analysis.n'"):
        scenario_from_text(text, source=path, overrides={"analysis.n": 1}, shown="shown.toml")
    with pytest.raises(ScenarioError, match=r"^x: malformed TOML"):
        scenario_from_text("a = = 1", shown="x")


def test_an_override_without_a_place_in_the_schema_is_named():
    path = ROOT / "scenarios" / "paper" / "fig3b_shape_space.toml"  # no [model] table
    with pytest.raises(ScenarioError, match=r"key 'model.bogus': set by --set, but the scenario "
                       r"has no \[model\] table: set model.type too"):
        load_scenario(path, ["model.bogus=1"])
    basis = ROOT / "scenarios" / "examples" / "crossbridge_basis.toml"
    with pytest.raises(ScenarioError, match=r"key 'model.bogus': unknown key"):
        load_scenario(basis, ["model.bogus=1"])
    with pytest.raises(ScenarioError, match=r"key 'run.dtt': unknown key"):
        load_scenario(path, ["run.dtt=0.1"])
    # a legal override that creates the table is no error
    assert load_scenario(path, ['model.type="linear"'])["model"]["type"] == "linear"


def test_shipped_names_are_shown_as_typed():
    from hybridloop.scenario.shipped import load_named

    with pytest.raises(ScenarioError) as err:
        load_named("paper/fig3b_shape_space", ["analysis.n=1"])
    assert str(err.value).startswith("paper/fig3b_shape_space: key 'analysis.n'")
    assert str(scenario_root()) not in str(err.value)


@pytest.mark.parametrize("value", [1e15, -1e15])
def test_the_physical_bound_is_inclusive(value):
    path = ROOT / "scenarios" / "paper" / "fig3b_shape_space.toml"
    assert load_scenario(path, [f"length.offset={value!r}"])["length"]["offset"] == value
    with pytest.raises(ScenarioError, match="magnitude at most 1e"):
        load_scenario(path, [f"length.offset={value * 1.01!r}"])
