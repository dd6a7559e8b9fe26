"""What a newcomer meets on the command line: help, missing files, one message per typo."""

from __future__ import annotations

import glob
import json
import random
import shlex
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import click
import pytest
from click.testing import CliRunner

import templan
from templan.cli import cli, main
from templan.examples import copy_examples, list_examples

ROOT = Path(__file__).resolve().parent.parent
TEA = str(ROOT / "domains" / "tea" / "domain.yaml")
TEA_MODEL = (
    "<[get_teabag get_cup put_teabag_in_cup <fill_kettle boil_water>] pour_water steep "
    "[remove_teabag add_milk add_sugar] stir serve>"
)


def run(*args: str, input: str | None = None) -> tuple[int, str, str]:
    result = CliRunner().invoke(cli, list(args), input=input, catch_exceptions=False)
    return result.exit_code, result.stdout, result.stderr


def test_bare_templan_prints_help_and_succeeds() -> None:
    code, out, err = run()
    assert code == 0 and err == ""
    assert out.startswith("Usage: cli [OPTIONS] COMMAND") and "examples" in out
    code, out, _ = run("domain")
    assert code == 0 and out.startswith("Usage: cli domain [OPTIONS] COMMAND")
    bare = subprocess.run([sys.executable, "-m", "templan"], capture_output=True, text=True)
    assert bare.returncode == 0 and bare.stdout.startswith("Usage: templan") and bare.stderr == ""


def test_a_missing_file_is_one_line(tmp_path: Path) -> None:
    for args in (
        ["learn", "nosuch.txt"],
        ["learn", str(ROOT / "README.md"), "nosuch.txt"],
        ["studio", "nosuch.yaml"],
    ):
        code, out, err = run(*args)
        assert (code, out) == (2, ""), args
        assert err == "templan: error: nosuch.txt: no such file\n".replace(
            "nosuch.txt", args[-1]
        ), args
    code, _, err = run("learn", str(tmp_path))
    assert code == 2 and err == f"templan: error: {tmp_path}: is a directory, not a file\n"
    code, _, err = run("learn", "serie1")
    assert (
        err
        == "templan: error: serie1: no such file (did you mean the shipped example 'series1'?)\n"
    )
    assert main(["learn", "nosuch.txt"]) == 2


def test_learn_reads_a_domain_files_demonstrations(tmp_path: Path) -> None:
    code, out, err = run("learn", TEA)
    assert (code, out, err) == (0, TEA_MODEL + "\n", "")
    assert run("learn", "tea")[1] == TEA_MODEL + "\n"
    with open(TEA) as handle:
        assert run("learn", "--format", "domain", "-", input=handle.read())[1] == TEA_MODEL + "\n"
    code, out, _ = run("learn", TEA, "--outliers", "1", "--json")
    assert code == 0 and json.loads(out)["report"]["outliers"] == []
    # with a demo file of other actions: the error names the file and line
    other = tmp_path / "other.txt"
    other.write_text("a b c\n")
    code, _, err = run("learn", TEA, str(other))
    assert code == 2 and err.startswith(f"templan: error: {other}:1: ")
    bare = tmp_path / "bare.yaml"
    bare.write_text("actions: {a: {}, b: {}}\n")
    code, _, err = run("learn", str(bare))
    assert err == f"templan: error: {bare}: the domain has no demonstrations to learn from\n"
    code, _, err = run("learn", TEA, "--compact")
    assert code == 2 and "--compact applies to text files only" in err


def test_lint_json_gives_the_line_of_a_demonstration_warning(tmp_path: Path) -> None:
    path = tmp_path / "d.yaml"
    path.write_text(
        "initial: [hand_empty]\n"
        "actions:\n"
        "  grasp: {requires: [hand_empty], adds: [holding], deletes: [hand_empty]}\n"
        "  release: {requires: [holding], adds: [hand_empty], deletes: [holding]}\n"
        "  wave: {}\n"
        "demonstrations:\n"
        "  - [grasp, release, wave]\n"
        "  - [wave,\n"
        "     release, grasp]\n"
    )
    code, out, _ = run("domain", "lint", "--json", str(path))
    (entry,) = [e for e in json.loads(out) if e["kind"] == "demo-invalid"]
    assert code == 1 and (entry["line"], entry["column"]) == (9, 6)  # 'release' of demo 2
    assert entry["message"].startswith("demonstration 2 breaks the domain: position 1: 'release'")
    code, out, _ = run("domain", "lint", str(path))
    assert f"{path}:9: warning: demonstration 2 breaks the domain" in out


# -- every example in every --help runs --------------------------------------------------------
def _help_examples() -> list[tuple[str, str]]:
    """``(command, example line)`` for every line of every ``Examples:`` paragraph."""
    found = []
    stack: list[tuple[str, click.Command]] = [("templan", cli)]
    while stack:
        path, command = stack.pop()
        lines = (command.help or "").splitlines()
        inside = False
        for line in lines:
            text = line.strip()
            if text == "Examples:":
                inside = True
            elif inside and text and text != "\b":
                found.append((path, text))
            elif inside:
                inside = False
        if isinstance(command, click.Group):
            stack.extend((f"{path} {name}", sub) for name, sub in command.commands.items())
    return sorted(found)


HELP_EXAMPLES = _help_examples()

#: The files the examples name, as a newcomer might have them: demos and a model of the
#: actions a b c d, logs, plans, two models to compare, a small domain, and the shipped
#: domains copied out.
_CUP = """\
initial: [hand_empty]
actions:
  pickup_cup: {requires: [hand_empty], adds: [holding_cup], deletes: [hand_empty]}
  place_cup: {requires: [holding_cup], adds: [hand_empty, cup_placed], deletes: [holding_cup]}
  pour_water: {requires: [cup_placed]}
demonstrations:
  - [pickup_cup, place_cup, pour_water]
"""
_EVENT = '<event><string key="concept:name" value="{}"/>' + (
    '<string key="lifecycle:transition" value="{}"/></event>'
)
_XES = (
    '<log xes.version="1.0">\n<trace><string key="concept:name" value="t1"/>\n'
    + _EVENT.format("pick up", "start")
    + _EVENT.format("pick up", "complete")
    + _EVENT.format("put down", "complete")
    + "\n</trace>\n</log>\n"
)


def _write_fixtures(folder: Path) -> None:
    import gzip

    pm4py_log = "case:concept:name,concept:name,time:timestamp\n" + "".join(
        f"{case},{a},2024-01-01T00:0{i}:00\n"
        for case, plan in (("c1", "abcd"), ("c2", "bacd"))
        for i, a in enumerate(plan)
    )
    files = {
        "demos.txt": "a b c d\nb a c d\n",
        "thesis.txt": "abcd\nbacd\n",
        "model.json": templan.parse("<{a b} c d>").to_json(),
        "before.json": templan.parse("<a b c d>").to_json(),
        "after.json": templan.parse("<{a b} c d>").to_json(),
        "plans.txt": "a b c d\nb a c d\nc a b d\n",
        "log.csv": "case_id,activity\n1,a\n1,b\n2,b\n2,a\n",
        "logs/part-1.csv": pm4py_log,
        "logs/part-2.csv": pm4py_log.replace("c1,", "c3,").replace("c2,", "c4,"),
        "domain.yaml": _CUP,
    }
    for name, text in files.items():
        (folder / name).parent.mkdir(parents=True, exist_ok=True)
        (folder / name).write_text(text)
    (folder / "log.xes.gz").write_bytes(gzip.compress(_XES.encode()))
    # domains/NAME/domain.yaml as in a checkout, or after `templan examples --copy domains`
    copy_examples(folder / "domains", [e.name for e in list_examples() if e.kind == "domain"])
    import pandas as pd

    pd.read_csv(folder / "logs" / "part-1.csv").to_parquet(folder / "logs" / "part-1.parquet")


def _run_line(line: str, folder: Path) -> list[tuple[list[str], int, str, str]]:
    """Run one example line in `folder`: pipes, < and > as a shell would; templan in-process."""
    data: str | None = None
    runs = []
    for segment in line.split(" | "):
        if not segment.startswith("templan "):
            data = subprocess.run(
                ["bash", "-c", segment], cwd=folder, capture_output=True, text=True, check=True
            ).stdout
            continue
        words = iter(shlex.split(segment)[1:])
        args: list[str] = []
        output: Path | None = None
        for word in words:
            if word == "<":
                data = (folder / next(words)).read_text()
            elif word == ">":
                output = folder / next(words)
            elif "*" in word:
                matches = sorted(glob.glob(word, root_dir=folder))
                assert matches, f"{word} matches nothing"
                args.extend(matches)
            else:
                args.append(word)
        result = CliRunner().invoke(cli, args, input=data, catch_exceptions=False)
        if output is not None:
            output.write_text(result.stdout)
        runs.append((args, result.exit_code, result.stdout, result.stderr))
        data = result.stdout
    return runs


def test_the_help_examples_cover_every_command() -> None:
    commands = {path for path, _ in HELP_EXAMPLES}
    stack: list[tuple[str, click.Command]] = [("templan", cli)]
    while stack:
        path, command = stack.pop()
        assert path in commands, f"{path} --help has no examples"
        if isinstance(command, click.Group):
            stack.extend((f"{path} {name}", sub) for name, sub in command.commands.items())


@pytest.mark.parametrize(("command", "line"), HELP_EXAMPLES, ids=[x for _, x in HELP_EXAMPLES])
def test_every_help_example_runs(
    command: str, line: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Each example of ``--help`` runs as written: exit code 0 or 1 (an answer), no error.

    It runs in a folder holding the files the examples name (see
    ``_write_fixtures``); the studio's server is replaced by a stub that
    returns at once (its own tests start the real one).
    """
    import templan.studio

    started: list[object] = []

    def serve(source: object, **options: object) -> None:
        started.append(source)

    monkeypatch.setattr(templan.studio, "serve", serve)
    monkeypatch.setattr(templan.studio, "require_extra", lambda: None)
    _write_fixtures(tmp_path)
    monkeypatch.chdir(tmp_path)
    assert line.split()[0] in ("templan", "printf"), line
    runs = _run_line(line, tmp_path)
    assert runs
    for args, code, _, err in runs:
        assert code in (0, 1), f"templan {' '.join(args)} exited with {code}: {err}"
        assert "error" not in err.lower(), err
    if "studio" in line:
        assert len(started) == 1


def test_sample_streams_like_plans() -> None:
    """`sample -n HUGE | head -2` prints at once and stops: nothing waits for all draws."""
    model = "{<[a b c d] e f g> {h i j <k l>}}"
    for command in (["sample", "-n", "100000000", "--seed", "1"], ["plans"]):
        start = time.monotonic()
        result = subprocess.run(
            f"{sys.executable} -m templan {shlex.join(command)} '{model}' | head -2",
            shell=True,
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert len(result.stdout.splitlines()) == 2 and result.stderr == "", result.stderr
        assert time.monotonic() - start < 60  # drawing them all would take an hour
    # the same plans as drawing them one by one
    rng = random.Random(1)
    tem = templan.parse(model)
    expected = [" ".join(tem.sample(rng)) for _ in range(3000)]
    assert run("sample", "-n", "3000", "--seed", "1", model)[1].splitlines() == expected
    data = json.loads(run("sample", "-n", "3", "--seed", "1", "--json", model)[1])
    assert [" ".join(p) for p in data] == expected[:3]


def test_output_batches_start_at_once() -> None:
    from templan.cli import _chunks

    def slow(n: int) -> Iterator[int]:
        for i in range(n):
            if i == 3:
                time.sleep(0.15)
            yield i

    assert list(_chunks(range(5), 2)) == [[0], [1, 2], [3, 4]]
    assert list(_chunks(slow(6), 1000, wait=0.1)) == [[0], [1, 2, 3], [4, 5]]
    assert list(_chunks([], 10)) == []


def test_diff_json_is_structured_and_the_domain_note_comes_once() -> None:
    code, out, err = run("diff", "--json", "<a b c d>", "<{a b} c d>")
    data = json.loads(out)
    assert code == 1 and err == ""
    assert data["added"] == [
        {
            "change": "added",
            "actions": ["a", "b"],
            "before": None,
            "after": {"kind": "r", "notation": "{a b}"},
            "message": "+ new r-group {a b}",
        }
    ]
    code, out, _ = run("diff", "--json", "<[a b c] d>", "<{a b c} d>")
    (change,) = json.loads(out)["changed"]
    assert change["change"] == "kind" and change["actions"] == ["a", "b", "c"]
    assert (change["before"]["kind"], change["after"]["kind"]) == ("u", "r")
    assert change["after"]["notation"] == "{a b c}"
    code, out, err = run("diff", TEA, TEA)
    assert code == 0 and err.count("templan:") == 1 and "both are domains" in err
    code, out, err = run("diff", TEA, TEA_MODEL)
    assert code == 0 and err == f"templan: {TEA} is a domain: comparing task models only " + (
        "(preconditions are not compared)\n"
    )


def test_domain_validate_one_typo_one_message() -> None:
    plan = (
        "get_teabag get_cup put_teabag_in_cup fill_kettle boil_watr pour_water steep "
        "remove_teabag add_milk add_sugar stir serve"
    ).split()
    code, out, _ = run("domain", "validate", "tea", *plan)
    assert (code, out) == (
        1,
        "position 4: unknown action 'boil_watr' (did you mean 'boil_water'?)\n",
    )
    code, out, _ = run("check", "tea", *plan)
    assert (code, out) == (
        1,
        "position 4: unknown action 'boil_watr' (did you mean 'boil_water'?)\n",
    )
    code, out, _ = run("check", "{<[a b c d] e f g> {h i j <k l>}}", "abcdefghijkl")
    assert out == (
        "position 0: unknown action 'abcdefghijkl' "
        "(12 actions written together? separate them with spaces)\n"
    )
