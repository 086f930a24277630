"""The shipped configs from any directory: found by name, listed by `fcctl configs`, copied by
`fcctl init`, and every config path the docs and the `--help` texts give works from a
directory that is not the repository."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from fcctl.cli import app
from fcctl.comparisons import load_comparison
from fcctl.config import load_experiment
from fcctl.errors import ConfigError
from fcctl.schema.shipped import catalogue, find_shipped, first_sentence, shipped_configs
from fcctl.sensor_design import design_from_file
from fcctl.sweeps import load_sweep

runner = CliRunner()
REPO = Path(__file__).resolve().parents[1]
SHIPPED = shipped_configs()
#: A config path as the docs and help texts write it.
CONFIG_PATH = re.compile(r"configs/[A-Za-z0-9_./-]+?\.(?:yaml|urdf)")


def test_the_repository_configs_are_the_shipped_ones() -> None:
    ours = sorted(p.relative_to(REPO / "configs") for p in (REPO / "configs").rglob("*.*"))
    shipped = sorted(p.relative_to(SHIPPED) for p in SHIPPED.rglob("*.*"))
    assert ours == shipped
    for relative in ours:
        assert (REPO / "configs" / relative).read_bytes() == (SHIPPED / relative).read_bytes()


@pytest.mark.parametrize(
    "name",
    [
        "configs/paper/form_fit.yaml",
        "paper/form_fit.yaml",
        "paper/form_fit",
        "form_fit",
        "form_fit.yaml",
    ],
)
def test_a_shipped_config_is_found_by_each_form_of_its_name(name: str) -> None:
    assert find_shipped(name) == SHIPPED / "paper" / "form_fit.yaml"


@pytest.mark.parametrize("name", ["nope", "../configs/paper/form_fit.yaml", "/paper/form_fit"])
def test_no_shipped_config_for_other_names(name: str) -> None:
    assert find_shipped(name) is None


def test_an_ambiguous_file_name_is_not_guessed() -> None:
    # packet_loss.yaml is both a §2 experiment and a comparison: the folder must be given.
    assert find_shipped("packet_loss") is None
    assert find_shipped("section2/packet_loss") == SHIPPED / "section2" / "packet_loss.yaml"


def test_a_file_of_the_same_name_in_the_working_directory_wins(tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "paper").mkdir()
    own = tmp_path / "paper" / "form_fit.yaml"
    own.write_text("extends: paper/point_surface.yaml\nname: mine\n")
    loaded = load_experiment("paper/form_fit.yaml")
    assert loaded.config.name == "mine"  # the user's file, its base the shipped one
    assert loaded.source == "paper/form_fit.yaml"


def test_a_missing_config_names_the_shipped_ones_like_it(tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError) as caught:
        load_experiment("paper/formfit.yaml")
    assert str(caught.value.problems[0]) == (
        "paper/formfit.yaml: no such file, nor a shipped config (`fcctl configs` lists them); "
        "shipped configs like it: paper/form_fit.yaml"
    )


def test_first_sentence_skips_abbreviations() -> None:
    assert first_sentence("Paper §6, Fig. 9/10: the tool presses. Then more.") == (
        "Paper §6, Fig. 9/10: the tool presses."
    )
    assert first_sentence("no full stop") == "no full stop"


def test_fcctl_configs_lists_every_shipped_file_with_a_description() -> None:
    result = runner.invoke(app, ["configs", "--json"])
    assert result.exit_code == 0, result.output
    listed = json.loads(result.stdout)["configs"]
    files = sorted(p.relative_to(SHIPPED).as_posix() for p in SHIPPED.rglob("*.*"))
    assert sorted(c["name"] for c in listed) == files
    assert all(c["description"] and "\n" not in c["description"] for c in listed)
    kinds = {c["name"]: c["kind"] for c in listed}
    assert kinds["paper/point_surface.yaml"] == "experiment"
    assert kinds["sweeps/drift_vs_friction.yaml"] == "sweep"
    assert kinds["comparisons/interface_period.yaml"] == "comparison"
    assert kinds["sensors/large_scale_2x3.yaml"] == "sensor design"
    assert kinds["robots/kr210_r2700.urdf"] == "robot model"
    # The human table carries the same names, by kind, with the command that takes them.
    text = runner.invoke(app, ["configs"]).stdout
    assert "experiment (fcctl simulate):" in text and "sweep (fcctl sweep):" in text
    point_surface = next(c for c in listed if c["name"] == "paper/point_surface.yaml")
    assert point_surface["description"] in text
    assert point_surface["description"] == load_experiment().config.description


def test_fcctl_configs_filters_by_kind_and_refuses_an_unknown_one() -> None:
    result = runner.invoke(app, ["configs", "--kind", "sensor-design", "--json"])
    assert [c["name"] for c in json.loads(result.stdout)["configs"]] == [
        "sensors/large_scale_2x3.yaml"
    ]
    bad = runner.invoke(app, ["configs", "--kind", "robot"])
    assert bad.exit_code == 2
    assert "no shipped config of kind 'robot'; kinds: experiment, sweep" in bad.output


def _resolved(path: Path | str) -> dict:
    result = runner.invoke(app, ["validate", str(path), "--json"])
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout)["config"]


@pytest.mark.parametrize("resolve", [False, True])
def test_fcctl_init_copies_an_experiment_that_loads_as_the_shipped_one(
    resolve: bool, tmp_path, monkeypatch
) -> None:
    monkeypatch.chdir(tmp_path)
    flag = "--resolve" if resolve else "--keep-extends"
    result = runner.invoke(app, ["init", "examples/free_space", "mine", flag])
    assert result.exit_code == 0, result.output
    copy = tmp_path / "mine" / "free_space.yaml"
    assert result.stdout.strip() == f"wrote {Path('mine') / 'free_space.yaml'}"
    text = copy.read_text()
    assert ("extends:" in text) is not resolve
    if not resolve:
        assert "extends: paper/point_surface.yaml" in text  # a shipped name, not ../paper
    assert "../" not in text  # no reference relative to the shipped folder is left
    assert _resolved(copy) == _resolved(SHIPPED / "examples" / "free_space.yaml")


def test_fcctl_init_copies_sweeps_comparisons_and_designs_that_load(tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    for name in ("sweeps/drift_vs_friction", "comparisons/interface_period", "large_scale_2x3"):
        assert runner.invoke(app, ["init", name, "here"]).exit_code == 0
    copied = load_sweep(tmp_path / "here" / "drift_vs_friction.yaml")
    assert len(copied.runs) == len(load_sweep(SHIPPED / "sweeps/drift_vs_friction.yaml").runs)
    comparison = load_comparison(tmp_path / "here" / "interface_period.yaml")
    shipped = load_comparison(SHIPPED / "comparisons/interface_period.yaml")
    assert [r.slug for r in comparison.runs] == [r.slug for r in shipped.runs]
    design = design_from_file(tmp_path / "here" / "large_scale_2x3.yaml")
    shipped_design = design_from_file(SHIPPED / "sensors/large_scale_2x3.yaml")
    assert (design.stiffness_matrix == shipped_design.stiffness_matrix).all()


def test_fcctl_init_refuses_to_overwrite_and_unknown_names(tmp_path) -> None:
    assert runner.invoke(app, ["init", "form_fit", str(tmp_path)]).exit_code == 0
    again = runner.invoke(app, ["init", "form_fit", str(tmp_path)])
    assert again.exit_code == 2
    assert "exists; choose another directory or pass --overwrite" in again.output
    assert runner.invoke(app, ["init", "form_fit", str(tmp_path), "--overwrite"]).exit_code == 0
    unknown = runner.invoke(app, ["init", "formfit", str(tmp_path)])
    assert unknown.exit_code == 2
    assert "formfit: NAME: no shipped config of that name; did you mean paper/form_fit" in (
        unknown.output
    )


def _help_texts() -> str:
    commands = [c.name or c.callback.__name__ for c in app.registered_commands]
    texts = [runner.invoke(app, ["--help"]).output]
    texts += [runner.invoke(app, [name, "--help"]).output for name in commands]
    return "\n".join(" ".join(t.replace("│", " ").split()) for t in texts)


def _doc_texts() -> str:
    files = [REPO / "README.md", *sorted((REPO / "docs").rglob("*.md"))]
    return "\n".join(f.read_text(encoding="utf-8") for f in files)


def test_every_config_path_in_the_help_texts_and_docs_works_from_another_directory(
    tmp_path, monkeypatch
) -> None:
    paths = sorted(set(CONFIG_PATH.findall(_help_texts())) | set(CONFIG_PATH.findall(_doc_texts())))
    assert "configs/paper/point_surface.yaml" in paths and len(paths) >= 10
    monkeypatch.chdir(tmp_path)  # no configs/ here: every path must be found as shipped
    for path in paths:
        kind = path.split("/")[1]
        if kind == "sweeps":
            assert load_sweep(path).runs, path
        elif kind == "comparisons":
            assert load_comparison(path).runs, path
        elif kind == "sensors":
            assert design_from_file(path).stiffness_matrix.shape == (6, 6), path
        elif kind == "robots":
            assert find_shipped(path) is not None, path
        else:
            assert load_experiment(path).config.name, path


def test_the_catalogue_covers_every_shipped_folder() -> None:
    folders = {p.name for p in SHIPPED.iterdir() if p.is_dir()}
    assert {c.name.split("/")[0] for c in catalogue()} == folders
    assert all(c.kind != "file" for c in catalogue())


def test_a_design_from_a_shipped_name_names_the_file_it_was_computed_from(
    tmp_path, monkeypatch
) -> None:
    monkeypatch.chdir(tmp_path)
    result = runner.invoke(app, ["design-sensor", "sensors/large_scale_2x3", "-o", "out"])
    assert result.exit_code == 0, result.output
    header = (tmp_path / "out" / "sensor.yaml").read_text()
    assert str(SHIPPED.resolve() / "sensors" / "large_scale_2x3.yaml") in header
