"""The shipped examples (templan/examples.py): names, copies, and the installed wheel."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from click.testing import CliRunner

import templan
from templan import DomainError, UnknownExampleError
from templan.cli import cli
from templan.examples import copy_examples, example_path, hint, list_examples, resolve

ROOT = Path(__file__).resolve().parent.parent


def test_every_domain_folder_and_demo_file_is_an_example() -> None:
    found = {e.name: e for e in list_examples()}
    folders = sorted(p.parent.name for p in (ROOT / "domains").glob("*/domain.yaml"))
    assert [e.name for e in list_examples() if e.kind == "domain"] == folders
    demo_files = sorted(p.name for p in (ROOT / "templan" / "data").glob("*_demos.txt"))
    assert sorted(e.path.name for e in found.values() if e.kind == "demos") == demo_files
    for example in found.values():
        assert example.path.is_file() and example.description, example


def test_a_name_loads_the_same_domain_as_its_file() -> None:
    for name in ("tea", "robot_kitting"):
        by_name = templan.load_domain(name)
        by_file = templan.load_domain(ROOT / "domains" / name / "domain.yaml")
        assert by_name.model == by_file.model
        assert by_name.demonstrations == by_file.demonstrations
    assert templan.load_domain("tea").count() == 24


def test_a_file_or_folder_of_that_name_wins(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "tea").mkdir()
    (tmp_path / "tea" / "domain.yaml").write_text("actions: {x: {}, y: {after: [x]}}\n")
    assert resolve("tea") == os.path.join("tea", "domain.yaml")
    assert templan.load_domain("tea").model.actions == ("x", "y")
    (tmp_path / "series1").write_text("a b\n")
    assert resolve("series1") == "series1"
    assert resolve("sub/tea") == "sub/tea"  # a path is never an example name
    assert resolve("-") == "-"


def test_unknown_names_suggest_a_close_example() -> None:
    with pytest.raises(UnknownExampleError, match=r"no shipped example 'tae' \(did you mean 'tea'"):
        example_path("tae")
    with pytest.raises(UnknownExampleError, match="the examples are bookshelf_assembly, "):
        example_path("zzzzzz")
    with pytest.raises(DomainError, match="did you mean the shipped example 'tea'"):
        templan.load_domain("tee")
    assert (
        hint("robot_kiting.yaml", "domain") == "did you mean the shipped example 'robot_kitting'?"
    )
    assert hint("domain.yaml") == ""
    assert hint("my_own_thing.yaml") == ""


def test_copy_writes_every_file_and_never_half(tmp_path: Path) -> None:
    written = copy_examples(tmp_path, ["tea", "series1", "tea"])
    assert [p.relative_to(tmp_path).as_posix() for p in written] == [
        "tea/domain.yaml",
        "tea/README.md",
        "series1_demos.txt",
    ]
    assert (tmp_path / "tea" / "domain.yaml").read_bytes() == example_path("tea").read_bytes()
    (tmp_path / "tea" / "README.md").write_text("mine")
    with pytest.raises(FileExistsError, match="--force"):
        copy_examples(tmp_path, ["pcr_setup", "tea"])
    assert not (tmp_path / "pcr_setup").exists()  # checked before anything is written
    assert (tmp_path / "tea" / "README.md").read_text() == "mine"
    with pytest.raises(UnknownExampleError):
        copy_examples(tmp_path / "new", ["pcr_setup", "nope"])
    assert not (tmp_path / "new").exists()
    copy_examples(tmp_path, ["tea"], overwrite=True)
    assert (tmp_path / "tea" / "README.md").read_text() != "mine"
    everything = copy_examples(tmp_path / "all")
    assert len(everything) == 2 * sum(e.kind == "domain" for e in list_examples()) + 2


def _run(*args: str) -> tuple[int, str, str]:
    result = CliRunner().invoke(cli, list(args), catch_exceptions=False)
    return result.exit_code, result.stdout, result.stderr


def test_cli_lists_and_copies(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    code, out, err = _run("examples")
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert [line.split()[0] for line in lines] == [e.name for e in list_examples()]
    assert lines[-1].split()[:2] == ["tester", "demos"]
    code, out, _ = _run("examples", "tea", "--json")
    assert json.loads(out) == [
        {
            "name": "tea",
            "kind": "domain",
            "path": str(example_path("tea")),
            "description": "Make a cup of tea with milk and sugar.",
        }
    ]
    monkeypatch.chdir(tmp_path)
    code, out, _ = _run("examples", "tea", "--copy", "mine")
    assert code == 0 and out.splitlines() == [
        os.path.join("mine", "tea", "domain.yaml"),
        os.path.join("mine", "tea", "README.md"),
    ]
    code, out, err = _run("examples", "tea", "--copy", "mine")
    assert code == 2 and out == ""
    assert err == f"templan: error: {os.path.join('mine', 'tea', 'domain.yaml')}: exists " + (
        "(overwrite it with --force)\n"
    )
    assert _run("examples", "tea", "--copy", "mine", "--force")[0] == 0
    code, _, err = _run("examples", "te")
    assert code == 2 and err.startswith("templan: error: no shipped example 'te' (did you mean")


def test_cli_commands_take_example_names() -> None:
    assert _run("domain", "count", "tea")[1] == "24\n"
    code, out, err = _run("count", "tea")
    assert (code, out) == (0, "144\n") and "is a domain" in err
    assert _run("learn", "series1")[1] == "{<[a b c d] e f g> {h i j <k l>}}\n"
    code, _, err = _run("show", "tester")
    assert code == 2 and "a shipped demo file, not a model (templan learn tester" in err
    code, _, err = _run("count", "te_a")
    assert code == 2 and "did you mean the shipped example 'tea'?" in err


def test_the_wheel_ships_the_examples(tmp_path: Path) -> None:
    """Build the wheel, unpack it as pip would, and use the examples from another directory."""
    from hatchling.builders.wheel import WheelBuilder

    (wheel,) = WheelBuilder(str(ROOT)).build(directory=str(tmp_path), versions=["standard"])
    site = tmp_path / "site"
    with zipfile.ZipFile(wheel) as archive:
        names = archive.namelist()
        archive.extractall(site)
    for path in sorted((ROOT / "domains").rglob("*")):
        if path.is_file():
            assert f"templan/data/domains/{path.relative_to(ROOT / 'domains').as_posix()}" in names
    assert not any(n.startswith("domains/") for n in names)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {**os.environ, "PYTHONPATH": str(site)}
    code = (
        "import templan; print(templan.__file__); print(templan.load_domain('tea').count())\n"
        "from templan.examples import example_path; print(example_path('series1'))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=elsewhere, env=env, capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr
    where, count, series1 = out.stdout.splitlines()
    assert where.startswith(str(site)) and count == "24" and series1.startswith(str(site))
    learned = subprocess.run(
        [sys.executable, "-m", "templan", "learn", "series1"],
        cwd=elsewhere,
        env=env,
        capture_output=True,
        text=True,
    )
    assert learned.stdout == "{<[a b c d] e f g> {h i j <k l>}}\n", learned.stderr


def test_the_examples_page_states_the_counts() -> None:
    """docs/examples.md: one row per example, with its true numbers."""
    from templan.readers import read_demos

    page = (ROOT / "docs" / "examples.md").read_text()
    rows = {}
    for line in page.splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if line.startswith("| `"):
            rows[cells[0].strip("`")] = cells
    assert sorted(rows) == sorted(e.name for e in list_examples())
    for example in list_examples():
        _, kind, actions, model_plans, valid, _ = rows[example.name]
        assert kind == example.kind
        if example.kind == "domain":
            domain = templan.load_domain(example.name)
            expected = [len(domain.model.actions), domain.model.count(), domain.count()]
            assert [int(actions), int(model_plans), int(valid)] == expected
        else:
            model = templan.learn(read_demos(str(example.path)))
            assert int(actions) == len(model.actions)
            assert model_plans in ("", str(model.count())) and valid == ""
