"""The ``templan`` command line, driven through click's runner and the real console script."""

from __future__ import annotations

import inspect
import io
import json
import os
import random
import re
import shlex
import shutil
import subprocess
import sys
import time
from pathlib import Path

import click
import pytest
from click.testing import CliRunner, Result

import templan
from templan import cli as cli_module
from templan.cli import Busy, Progress, cli, main

ROOT = Path(__file__).resolve().parent.parent
DATA = Path(__file__).parent / "data" / "cli"
KITTING_MODEL = "<fetch_tray [pick_bolt pick_nut pick_washer] {scan seal} ship>"
KITTING_TREE = """\
s-group (in this order)
├── fetch_tray
├── u-group (in any order)
│   ├── pick_bolt
│   ├── pick_nut
│   └── pick_washer
├── r-group (in this order or reversed)
│   ├── scan
│   └── seal
└── ship
"""
SERIES1 = "{<[a b c d] e f g> {h i j <k l>}}"


def _runner() -> CliRunner:
    # click < 8.2 mixes stderr into stdout unless told not to.
    if "mix_stderr" in inspect.signature(CliRunner.__init__).parameters:
        return CliRunner(mix_stderr=False)  # pragma: no cover - old click
    return CliRunner()


def run(*args: str, input: str | bytes | None = None) -> Result:
    """Invoke the group in-process; exceptions would surface as exit code 1 (never expected)."""
    result = _runner().invoke(cli, list(args), input=input, catch_exceptions=False)
    assert "Traceback" not in result.stderr
    return result


def run_process(
    *args: str, input: str | None = None, env: dict[str, str] | None = None
) -> subprocess.CompletedProcess[str]:
    """Run ``python -m templan`` for real."""
    return subprocess.run(
        [sys.executable, "-m", "templan", *args],
        input=input,
        capture_output=True,
        text=True,
        cwd=ROOT,
        env={**os.environ, **(env or {})},
        timeout=120,
    )


def d(name: str) -> str:
    return str(DATA / name)


def all_commands() -> list[tuple[str, ...]]:
    out: list[tuple[str, ...]] = []
    stack: list[tuple[tuple[str, ...], click.Command]] = [((), cli)]
    while stack:
        path, command = stack.pop()
        out.append(path)
        if isinstance(command, click.Group):
            stack.extend((path + (name,), sub) for name, sub in command.commands.items())
    return sorted(out)


# -- the console script, help and version ---------------------------------------------------------
def test_readme_main_job_command() -> None:
    """`pip install . && templan learn templan/data/series1_demos.txt` (README)."""
    result = run_process("learn", "templan/data/series1_demos.txt")
    assert (result.returncode, result.stdout, result.stderr) == (0, SERIES1 + "\n", "")
    script = shutil.which("templan")
    assert script, "the package installs a `templan` console script"
    real = subprocess.run(
        [script, "learn", "templan/data/series1_demos.txt"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )
    assert (real.returncode, real.stdout) == (0, SERIES1 + "\n")


def test_version() -> None:
    for flag in ("--version", "-V"):
        result = run(flag)
        assert (result.exit_code, result.stdout) == (0, f"templan, version {templan.__version__}\n")


@pytest.mark.parametrize("path", all_commands(), ids=lambda p: " ".join(p) or "templan")
def test_every_command_has_help_with_examples(path: tuple[str, ...]) -> None:
    for flag in ("--help", "-h"):
        result = run(*path, flag)
        assert result.exit_code == 0
        assert "Examples:" in result.stdout
        assert "\n    templan " in result.stdout  # the examples keep their lines
    if path and path != ("domain",):
        assert "--json" in run(*path, "--help").stdout


def test_group_help_states_exit_codes_and_lists_commands() -> None:
    text = run("--help").stdout
    assert re.search(r"0 +done; the answer is yes", text)
    assert re.search(r"1 +the answer is no", text)
    assert re.search(r"2 +cannot answer: bad usage or bad input", text)
    assert re.search(r"3 +internal error", text)
    for name in ("learn", "show", "check", "next", "plans", "count", "sample", "teach", "domain"):
        assert re.search(rf"^  {name} ", text, re.MULTILINE)


def test_usage_errors_exit_2() -> None:
    assert run().exit_code == 0  # a bare group prints its help (test_cli_usage.py)
    for args in (
        ["nope"],
        ["learn"],
        ["check", "<a b>"],
        ["plans", "<a b>", "--limit", "-1"],
        ["sample", "<a b>", "--seed", "x"],
    ):
        result = run(*args)
        assert result.exit_code == 2, args
        assert "Usage:" in result.stderr and result.stdout == ""
    # a missing file is bad input, not bad usage: one line
    result = run("learn", "missing.txt")
    assert (result.exit_code, result.stderr) == (2, "templan: error: missing.txt: no such file\n")


def test_main_returns_exit_codes(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["count", "<{a b} c>"]) == 0
    assert capsys.readouterr().out == "2\n"
    assert main(["check", "<{a b} c>", "a", "c", "b"]) == 1
    assert main(["count", "<{a b} c"]) == 2
    assert "templan: error: model '<{a b} c', position 0" in capsys.readouterr().err
    assert main(["nope"]) == 2
    assert main(["--version"]) == 0


# -- learn ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["kitting.txt", "kitting.csv", "kitting.xes"])
def test_learn_text_csv_xes_give_the_same_model(name: str) -> None:
    result = run("learn", d(name))
    assert (result.exit_code, result.stdout, result.stderr) == (0, KITTING_MODEL + "\n", "")


def test_learn_compact_stdin_and_several_files(tmp_path: Path) -> None:
    result = run("learn", "--compact", d("series1_compact.txt"))
    assert result.stdout == "{<[abcd]efg>{hij<kl>}}\n"
    piped = run("learn", "-", input=(DATA / "kitting.txt").read_text())
    assert piped.stdout == KITTING_MODEL + "\n"
    first = tmp_path / "one.txt"
    first.write_text("fetch_tray pick_bolt pick_nut pick_washer scan seal ship\n")
    both = run("learn", str(first), d("kitting.csv"))
    assert both.stdout == KITTING_MODEL + "\n"
    assert run("learn", "-", "-", input="a\n").exit_code == 2


def test_learn_locates_an_error_in_a_later_file(tmp_path: Path) -> None:
    first = tmp_path / "one.txt"
    first.write_text("a b c\nb a c\n")
    second = tmp_path / "two.csv"
    second.write_text("case:concept:name,concept:name\nk1,c\nk2,a\nk1,b\nk2,b\nk1,a\nk2,b\n")
    for extra in ([], ["--outliers", "1"]):
        result = run("learn", str(first), str(second), *extra)
        assert result.exit_code == 2 and result.stdout == ""
        assert f"{second}:7: case 'k2': repeated action 'b' (first at line 5)" in result.stderr


def test_learn_csv_from_a_pipe_named_as_a_path(tmp_path: Path) -> None:
    log = tmp_path / "ok.csv"
    log.write_text("case:concept:name,concept:name\nx,a\ny,b\nx,b\ny,a\n")
    result = subprocess.run(  # a pipe, named by a path: read once, not twice
        f"cat {log} | {sys.executable} -m templan learn --format csv /dev/stdin",
        shell=True,
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=60,
    )
    assert (result.returncode, result.stdout, result.stderr) == (0, "{a b}\n", "")


def test_learn_lifecycle_filter(tmp_path: Path) -> None:
    log = tmp_path / "life.csv"
    rows = ["case:concept:name,concept:name,lifecycle:transition"]
    for case, order in (("c1", "abc"), ("c2", "bac")):
        for a in order:
            rows += [f"{case},{a},start", f"{case},{a},complete"]
    log.write_text("\n".join(rows) + "\n")
    failed = run("learn", str(log))
    assert failed.exit_code == 2 and "repeated action 'a'" in failed.stderr
    assert run("learn", str(log), "--lifecycle", "complete").stdout == "<{a b} c>\n"
    text = run("learn", d("kitting.txt"), "--lifecycle", "complete")
    assert text.exit_code == 2 and "--lifecycle applies to CSV and XES files only" in text.stderr
    empty = run("learn", str(log), "--lifecycle", " ")
    assert empty.exit_code == 2 and "name a transition" in empty.stderr
    dask = run("learn", str(log), "--lifecycle", "complete", "--engine", "dask")
    assert dask.exit_code == 2 and "--lifecycle goes with --engine local" in dask.stderr


def test_learn_custom_columns_and_format_override(tmp_path: Path) -> None:
    args = ["--case", "Order", "--activity", "Step", "--timestamp", "Seq", "--sanitize"]
    result = run("learn", d("orders.csv"), *args)
    assert result.stdout == "<check_stock {pack_box print_label} hand_over>\n"
    renamed = tmp_path / "orders.log"
    shutil.copy(d("orders.csv"), renamed)
    assert run("learn", str(renamed), "--format", "csv", *args).stdout == result.stdout
    tab = tmp_path / "t.txt"
    tab.write_text("case:concept:name\tconcept:name\nx\ta\nx\tb\n")
    assert run("learn", str(tab), "--format", "csv", "--delimiter", "\\t").stdout == "<a b>\n"


def test_learn_output_json_round_trips(tmp_path: Path) -> None:
    out = tmp_path / "model.json"
    result = run("learn", d("kitting.txt"), "-o", str(out))
    assert (result.exit_code, result.stdout) == (0, KITTING_MODEL + "\n")
    data = json.loads(out.read_text())
    assert data == templan.learn(templan.readers.read_text(d("kitting.txt"))).to_dict()
    assert data["n_demos"] == 3
    assert run("learn", "--json", d("kitting.txt")).stdout == out.read_text()
    assert run("learn", d("kitting.txt"), "-o", "-").stdout == out.read_text()
    assert out.read_text() == (DATA / "kitting.json").read_text()
    assert oct(out.stat().st_mode & 0o777) != oct(0o600)  # not the temporary file's mode
    assert run("show", str(out)).stdout == KITTING_TREE


def test_learn_writes_nothing_on_failure(tmp_path: Path) -> None:
    bad = tmp_path / "bad.txt"
    bad.write_text("a b c\nb a a\n")
    out = tmp_path / "model.json"
    out.write_text("previous")
    result = run("learn", str(bad), "-o", str(out))
    assert result.exit_code == 2 and result.stdout == ""
    assert out.read_text() == "previous"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.txt", "model.json"]
    fresh = tmp_path / "new.json"
    assert run("learn", str(bad), "-o", str(fresh)).exit_code == 2
    assert not fresh.exists()
    missing_dir = run("learn", d("kitting.txt"), "-o", str(tmp_path / "no" / "m.json"))
    assert missing_dir.exit_code == 2
    assert f"the folder {tmp_path / 'no'} does not exist" in missing_dir.stderr


BAD_DEMOS = [
    (
        "rep.txt",
        "a b c\nb a a\n",
        r"rep\.txt:2: position 2: repeated action 'a' \(first at position 1\)",
    ),
    (
        "miss.txt",
        "a b c\n\nb a\n",
        r"miss\.txt:3: missing action 'c' \(the demo has 2 of 3 actions\)",
    ),
    (
        "unk.txt",
        "pick place\nplace pick plase\n",
        r"unk\.txt:2: position 2: unknown action 'plase' \(did you mean 'place'\?\)",
    ),
    (
        "brk.txt",
        "a[1] b\n",
        r"brk\.txt:1: position 0: bad action name 'a\[1\]' \(names are .*; "
        r"--sanitize replaces them by '_'\)",
    ),
    ("empty.txt", "# nothing\n", r"empty\.txt: no demonstrations in the file"),
    ("bin.txt", b"a b\n\xff\n", r"bin\.txt:2: not UTF-8 text"),
    (
        "rep.csv",
        "case:concept:name,concept:name\n1,x\n1,y\n2,y\n2,y\n",
        r"rep\.csv:5: case '2': repeated action 'y' \(first at line 4\)",
    ),
    (
        "unk.csv",
        "case:concept:name,concept:name\n1,x\n1,y\n2,y\n2,z\n",
        r"unk\.csv:5: case '2': unknown action 'z'",
    ),
    (
        "miss.csv",
        "case:concept:name,concept:name\n1,x\n1,y\n2,y\n",
        r"miss\.csv:4: case '2': missing action 'x'",
    ),
    (
        "space.csv",
        "case:concept:name,concept:name\n1,check stock\n",
        r"space\.csv:2: case '1': bad action name 'check stock'.*--sanitize",
    ),
    (
        "cols.csv",
        "id,act\n1,x\n",
        r"cols\.csv:1: no case id column 'case:concept:name' \(the columns are 'id', 'act'\)",
    ),
    (
        "time.csv",
        "case:concept:name,concept:name,time:timestamp\n1,x,noon\n",
        r"time\.csv:2: cannot read the timestamp 'noon'",
    ),
    (
        "bad.xes",
        "<log>\n<trace>\n<event>\n</trace>\n</log>\n",
        r"bad\.xes:4: not well-formed XML \(mismatched tag",
    ),
    (
        "rep.xes",
        '<log><trace><string key="concept:name" value="t1"/>\n'
        '<event><string key="concept:name" value="a"/></event>\n'
        '<event><string key="concept:name" value="a"/></event>\n</trace></log>\n',
        r"rep\.xes:3: case 't1': repeated action 'a' \(first at line 2\)",
    ),
    (
        "noact.xes",
        "<log><trace>\n<event></event>\n</trace></log>\n",
        r"noact\.xes:2: event without a 'concept:name' attribute",
    ),
]


@pytest.mark.parametrize(("name", "content", "message"), BAD_DEMOS, ids=[b[0] for b in BAD_DEMOS])
def test_learn_bad_input_is_one_line_exit_2(
    tmp_path: Path, name: str, content: str | bytes, message: str
) -> None:
    path = tmp_path / name
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content)
    result = run("learn", str(path))
    assert result.exit_code == 2 and result.stdout == ""
    lines = result.stderr.splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("templan: error: ")
    assert re.search(message, lines[0]), lines[0]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--compact", d("kitting.csv")], "--compact applies to text files only"),
        (["--case", "x", d("kitting.txt")], "--case applies to CSV and XES files only"),
        (["--delimiter", ";", d("kitting.xes")], "--delimiter applies to CSV files only"),
        (["--format", "json", d("kitting.txt")], "Invalid value for '--format'"),
    ],
)
def test_learn_options_that_do_not_fit_the_format(args: list[str], message: str) -> None:
    result = run("learn", *args)
    assert result.exit_code == 2 and message in result.stderr


# -- show -----------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["kitting.json", "kitting.tem", "kitting.yaml"])
def test_show_any_model_input(name: str) -> None:
    result = run("show", d(name))
    assert (result.exit_code, result.stdout, result.stderr) == (0, KITTING_TREE, "")


def test_show_notation_string_stdin_and_json() -> None:
    assert run("show", KITTING_MODEL).stdout == KITTING_TREE
    assert run("show", "-", input=(DATA / "kitting.json").read_text()).stdout == KITTING_TREE
    assert run("show", "-", input=KITTING_MODEL).stdout == KITTING_TREE
    assert run("show", "--compact", "<{ab}c>").stdout.splitlines()[-1] == "└── c"
    data = json.loads(run("show", "--json", "<{a b} c>").stdout)
    assert data == {
        "model": "<{a b} c>",
        "actions": ["a", "b", "c"],
        "count": 2,
        "nodes": [
            {"depth": 0, "kind": "s", "size": 3, "children": 2},
            {"depth": 1, "kind": "r", "size": 2, "children": 2},
            {"depth": 2, "kind": "action", "name": "a"},
            {"depth": 2, "kind": "action", "name": "b"},
            {"depth": 1, "kind": "action", "name": "c"},
        ],
    }


def test_compact_json_output_is_compact() -> None:
    assert json.loads(run("show", "--compact", "--json", "<{ab}c>").stdout)["model"] == "<{ab}c>"
    explained = json.loads(run("explain", "--compact", "--json", "<{ab}c>").stdout)
    assert explained["model"] == "<{ab}c>"


def test_show_falls_back_to_ascii_when_stdout_cannot_encode_boxes() -> None:
    result = run_process("show", "<{a b} c>", env={"PYTHONIOENCODING": "cp1252"})
    assert result.returncode == 0
    assert result.stdout.splitlines() == [
        "s-group (in this order)",
        "|-- r-group (in this order or reversed)",
        "|   |-- a",
        "|   \\-- b",
        "\\-- c",
    ]


def test_show_deep_trees() -> None:
    depth = 3000  # nested r-groups: a tree ~n deep, printed without recursion
    text = "".join(f"{{a{i} " for i in range(depth)) + "z" + "}" * depth
    lines = run("show", text).stdout.splitlines()
    assert len(lines) == 2 * depth + 1 and lines[-1].endswith("└── z")
    assert run("show", "<a>").stdout == "a\n"


# -- check ----------------------------------------------------------------------------------------
def test_check_valid_and_invalid_plans() -> None:
    ok = run("check", d("kitting.json"), "fetch_tray pick_nut pick_bolt pick_washer seal scan ship")
    assert (ok.exit_code, ok.stdout, ok.stderr) == (0, "OK\n", "")
    words = ["fetch_tray", "pick_nut", "pick_bolt", "scan", "pick_washer", "seal", "ship"]
    bad = run("check", d("kitting.json"), *words)
    assert bad.exit_code == 1
    model = templan.parse(KITTING_MODEL)
    assert bad.stdout == str(model.check(words)) + "\n"
    assert bad.stdout.startswith("position 3: 'scan' splits apart [pick_bolt pick_nut pick_washer]")
    unknown = run("check", "<{a b} c>", "a", "x", "c")
    assert (unknown.exit_code, unknown.stdout) == (
        1,
        "position 1: unknown action 'x' (did you mean 'b'?)\n",
    )
    assert run("check", "--compact", "<{ab}c>", "bac").exit_code == 0


def test_check_json_is_plan_check_to_dict() -> None:
    model = templan.parse("<{a b} c>")
    for plan, code in ((["b", "a", "c"], 0), (["a", "c", "b"], 1), (["a", "a"], 1)):
        result = run("check", "--json", "<{a b} c>", *plan)
        assert result.exit_code == code
        assert json.loads(result.stdout) == model.check(plan).to_dict()


def test_check_plans_from_stdin() -> None:
    plans = "b a c\n# a comment\n\na c b\na,b,c\n"
    result = run("check", "<{a b} c>", "-", input=plans)
    assert result.exit_code == 1
    assert result.stdout == (
        "<stdin>:1: OK\n"
        "<stdin>:4: position 1: 'c' splits apart {a b} (expected 'b')\n"
        "<stdin>:5: OK\n"
    )
    good = run("check", "<{a b} c>", "-", input="a b c\nb a c\n")
    assert (good.exit_code, good.stdout) == (0, "<stdin>:1: OK\n<stdin>:2: OK\n")
    data = json.loads(run("check", "--json", "<{a b} c>", "-", input=plans).stdout)
    model = templan.parse("<{a b} c>")
    assert data == [
        {"line": 1, **model.check(["b", "a", "c"]).to_dict()},
        {"line": 4, **model.check(["a", "c", "b"]).to_dict()},
        {"line": 5, **model.check(["a", "b", "c"]).to_dict()},
    ]


@pytest.mark.parametrize(
    ("args", "input", "message"),
    [
        (["check", "<a b>", "-"], "# no plan\n", "templan: error: <stdin>: no plans"),
        (["check", "<a b>", "a", "-"], "", "- alone"),
        (["check", "-", "-"], "a b\n", "cannot both come from stdin"),
    ],
)
def test_check_stdin_errors(args: list[str], input: str, message: str) -> None:
    result = run(*args, input=input)
    assert result.exit_code == 2 and message in result.stderr


def test_check_on_a_domain_uses_its_model_and_says_so() -> None:
    result = run(
        "check", d("kitting.yaml"), "fetch_tray pick_nut pick_bolt pick_washer scan seal ship"
    )
    assert (result.exit_code, result.stdout) == (0, "OK\n")
    assert "is a domain: using its task model only" in result.stderr


# -- next -----------------------------------------------------------------------------------------
def test_next() -> None:
    first = run("next", d("kitting.json"))
    assert (first.exit_code, first.stdout) == (0, "fetch_tray\n")
    after = run("next", d("kitting.json"), "fetch_tray", "pick_nut")
    assert after.stdout == "pick_bolt\npick_washer\n"
    model = templan.parse(SERIES1)
    assert run("next", SERIES1).stdout.split() == list(model.executor().valid_next())
    data = json.loads(run("next", "--json", "<{a b} c>", "b").stdout)
    assert data == {"prefix": ["b"], "next": ["a"], "done": False}
    assert run("next", "--compact", "<{ab}c>", "b").stdout == "a\n"


def test_next_after_a_complete_plan() -> None:
    result = run("next", "<{a b} c>", "b", "a", "c")
    assert (result.exit_code, result.stdout) == (0, "")
    assert "the plan is complete" in result.stderr
    data = json.loads(run("next", "--json", "<{a b} c>", "b a c").stdout)
    assert data == {"prefix": ["b", "a", "c"], "next": [], "done": True}


@pytest.mark.parametrize(
    ("prefix", "message"),
    [
        (
            ["a", "c"],
            "templan: error: prefix, position 1: 'c' is not valid here: it would split apart "
            "{a b}; valid next: b",
        ),
        (["a", "x"], "templan: error: prefix, position 1: unknown action 'x'"),
        (
            ["a", "bb"],
            "templan: error: prefix, position 1: unknown action 'bb' (did you mean 'b'?)",
        ),
        (
            ["a", "a"],
            "templan: error: prefix, position 1: 'a' is not valid here: it was already executed; "
            "valid next: b",
        ),
    ],
)
def test_next_invalid_prefix_exit_2(prefix: list[str], message: str) -> None:
    result = run("next", "<{a b} c>", *prefix)
    assert (result.exit_code, result.stdout, result.stderr) == (2, "", message + "\n")


# -- plans, count, sample, teach ------------------------------------------------------------------
def test_plans() -> None:
    model = templan.parse(KITTING_MODEL)
    result = run("plans", d("kitting.json"))
    assert result.exit_code == 0
    assert result.stdout.splitlines() == [" ".join(p) for p in model.plans()]
    limited = run("plans", d("kitting.json"), "--limit", "5")
    assert limited.stdout.splitlines() == result.stdout.splitlines()[:5]
    assert run("plans", d("kitting.json"), "--limit", "0").stdout == ""
    data = json.loads(run("plans", "--json", d("kitting.json"), "--limit", "3").stdout)
    assert data == [list(p) for p in list(model.plans())[:3]]
    assert json.loads(run("plans", "--json", "<a b>", "--limit", "0").stdout) == []
    assert run("plans", "--compact", "<{ab}c>").stdout == "abc\nbac\n"
    many = run("plans", SERIES1)
    assert len(many.stdout.splitlines()) == 96 == len(set(many.stdout.splitlines()))


def test_count(tester_demos: list[list[str]]) -> None:
    assert run("count", d("kitting.json")).stdout == "12\n"
    assert json.loads(run("count", "--json", SERIES1).stdout) == {"count": 96}
    tester = templan.learn(tester_demos)
    text = "\n".join(" ".join(demo) for demo in tester_demos)
    model_json = run("learn", "--json", "-", input=text).stdout
    assert run("count", "-", input=model_json).stdout == f"{tester.count()}\n"


def test_sample_is_uniform_with_a_seed_and_reproducible() -> None:
    model = templan.parse(SERIES1)
    result = run("sample", SERIES1, "-n", "20", "--seed", "7")
    rng = random.Random(7)
    expected = [" ".join(model.sample(rng)) for _ in range(20)]
    assert result.stdout.splitlines() == expected
    assert run("sample", SERIES1, "-n", "20", "--seed", "7").stdout == result.stdout
    assert all(model.accepts(line.split()) for line in expected)
    assert len(run("sample", SERIES1).stdout.splitlines()) == 1
    assert run("sample", SERIES1, "-n", "0").stdout == ""
    data = json.loads(run("sample", "--json", SERIES1, "-n", "2", "--seed", "7").stdout)
    assert data == [line.split() for line in expected[:2]]


def test_teach_output_relearns_the_model() -> None:
    text = "{[a b c] <d e f g> {h <j k> l}}"
    demos = run("teach", text).stdout
    assert len(demos.splitlines()) == 3
    assert run("learn", "-", input=demos).stdout == text + "\n"
    data = json.loads(run("teach", "--json", text).stdout)
    assert data == [list(p) for p in templan.parse(text).teaching_set()]
    assert run("teach", "--compact", "<{ab}c>").stdout == "abc\nbac\n"


# -- bad model inputs -----------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("<a\n {b c]\n", r"m\.tem:2:6: '\]' closes the '\{' opened at 2:2$"),
        ("a b c\nb a c\n", r"m\.tem:2:1: action 'b' appears twice .*is it demonstrations\?"),
        (
            '{"format": "templan.tem", "model": "<a b"}',
            r"m\.tem: model: unbalanced '<': never closed at position 0$",
        ),
        ('{"format": "other"}', r"m\.tem: format: expected 'templan.tem', got 'other'$"),
        ("\n# just a comment\n", r"m\.tem: the file is empty \(expected a model\)$"),
    ],
)
def test_bad_model_files_exit_2(tmp_path: Path, content: str, message: str) -> None:
    path = tmp_path / "m.tem"
    path.write_text(content)
    for command, extra in (
        ("show", []),
        ("count", []),
        ("plans", []),
        ("check", ["a"]),
        ("next", []),
        ("teach", []),
        ("sample", []),
    ):
        result = run(command, str(path), *extra)
        assert result.exit_code == 2 and result.stdout == ""
        lines = result.stderr.splitlines()
        assert len(lines) == 1 and lines[0].startswith("templan: error: ")
        assert re.search(message, lines[0]), lines[0]


def test_missing_model_and_notation_errors() -> None:
    missing = run("count", "nosuch.json")
    assert missing.exit_code == 2
    assert (
        missing.stderr
        == "templan: error: nosuch.json: no such file (and not a model in bracket notation)\n"
    )
    assert run("count", str(DATA)).exit_code == 2
    notation = run("count", "<{a b} c")
    assert (
        notation.stderr
        == "templan: error: model '<{a b} c', position 0: unbalanced '<': never closed\n"
    )
    twice = run("count", "<a b a>")
    assert twice.exit_code == 2 and "action 'a' appears twice" in twice.stderr


# -- domain ---------------------------------------------------------------------------------------
def test_domain_commands() -> None:
    dom = templan.domain.load_domain(d("kitting.yaml"))
    count = run("domain", "count", d("kitting.yaml"))
    assert (count.exit_code, count.stdout) == (0, f"{dom.count()}\n") and dom.count() == 3
    assert json.loads(run("domain", "count", "--json", d("kitting.yaml")).stdout) == {"count": 3}
    plans = run("domain", "plans", d("kitting.yaml"))
    assert plans.stdout.splitlines() == [" ".join(p) for p in dom.plans()]
    assert len(run("domain", "plans", d("kitting.yaml"), "--limit", "2").stdout.splitlines()) == 2
    assert json.loads(run("domain", "plans", "--json", d("kitting.yaml")).stdout) == [
        list(p) for p in dom.plans()
    ]
    nxt = run("domain", "next", d("kitting.yaml"), "fetch_tray")
    assert nxt.stdout == "pick_bolt\npick_washer\n"  # not pick_nut: it must come after pick_bolt
    assert json.loads(run("domain", "next", "--json", d("kitting.yaml")).stdout) == {
        "prefix": [],
        "next": ["fetch_tray"],
        "done": False,
    }
    dead = run("domain", "next", d("kitting.yaml"), "fetch_tray", "pick_nut")
    assert dead.exit_code == 2
    assert dead.stderr.startswith(
        "templan: error: prefix, position 1: 'pick_nut' is not valid here"
    )
    via_stdin = run("domain", "count", "-", input=(DATA / "kitting.yaml").read_text())
    assert via_stdin.stdout == "3\n"


def test_domain_validate() -> None:
    dom = templan.domain.load_domain(d("kitting.yaml"))
    good = "fetch_tray pick_bolt pick_washer pick_nut scan seal ship"
    bad = "fetch_tray pick_nut pick_bolt pick_washer scan seal ship"
    assert run("domain", "validate", d("kitting.yaml"), good).stdout == "OK\n"
    result = run("domain", "validate", d("kitting.yaml"), bad)
    assert result.exit_code == 1
    assert result.stdout == str(dom.validate(bad.split())) + "\n"
    assert "'pick_nut' must come after pick_bolt" in result.stdout
    data = json.loads(run("domain", "validate", "--json", d("kitting.yaml"), bad).stdout)
    assert data == dom.validate(bad.split()).to_dict()
    many = run("domain", "validate", d("kitting.yaml"), "-", input=f"{good}\n{bad}\n")
    assert many.exit_code == 1
    assert many.stdout.splitlines()[0] == "<stdin>:1: OK"
    assert many.stdout.splitlines()[1].startswith(
        "<stdin>:2: position 1: 'pick_nut' must come after"
    )


def test_domain_lint() -> None:
    clean = run("domain", "lint", d("kitting.yaml"))
    assert (clean.exit_code, clean.stdout) == (0, "")
    broken = run("domain", "lint", d("broken.yaml"), d("inconsistent.yaml"))
    assert broken.exit_code == 1
    lines = broken.stdout.splitlines()
    assert f"{d('broken.yaml')}:4: error: precedence cycle: a -> b -> a" in lines[0]
    assert any(
        line.startswith(f"{d('inconsistent.yaml')}:4: error: 'b' after 'c' contradicts")
        for line in lines
    )
    for line in lines:
        assert re.match(r"^[^:]+\.yaml(:\d+)?: (error|warning|info): ", line), line
    data = json.loads(run("domain", "lint", "--json", d("inconsistent.yaml")).stdout)
    assert [e["kind"] for e in data] == [
        x.kind for x in templan.domain.load_domain(d("inconsistent.yaml")).diagnose()
    ]
    assert data[0]["line"] == 4 and data[0]["severity"] == "error"
    unreadable = run("domain", "lint", d("unreadable.yaml"), d("kitting.yaml"))
    assert unreadable.exit_code == 2
    problems = _load_problems("unreadable.yaml")
    assert [(p.line, p.reason[:25]) for p in problems] == [
        (4, "unknown action 'nope' in "),
        (5, "unknown key 'requirse' in"),
    ]
    assert unreadable.stdout.splitlines() == [
        f"{d('unreadable.yaml')}:{p.line}: error: {p.reason}" for p in problems
    ]


def _load_problems(name: str) -> list[templan.DomainError]:
    with pytest.raises(templan.DomainError) as info:
        templan.domain.load_domain(d(name))
    return info.value.problems


@pytest.mark.parametrize("command", [["count"], ["plans"], ["next"], ["validate", "a"]])
def test_domain_bad_files_exit_2(command: list[str]) -> None:
    args = ["domain", command[0], d("unreadable.yaml"), *command[1:]]
    result = run(*args)
    assert result.exit_code == 2 and result.stdout == ""
    assert result.stderr.splitlines() == [
        f"templan: error: {p.location()}: {p.reason}" for p in _load_problems("unreadable.yaml")
    ]
    assert result.stderr.startswith(f"templan: error: {d('unreadable.yaml')}:4:15: unknown action")
    missing = run("domain", command[0], "nosuch.yaml", *command[1:])
    assert missing.exit_code == 2 and "nosuch.yaml" in missing.stderr


# -- internal errors, interrupts, broken pipes ----------------------------------------------------
def test_internal_error_exit_3_with_traceback(monkeypatch: pytest.MonkeyPatch) -> None:
    def boom(self: object) -> int:
        raise RuntimeError("boom")

    monkeypatch.setattr(templan.TEM, "count", boom)
    result = _runner().invoke(cli, ["count", "<a b>"])
    assert result.exit_code == 3
    assert "Traceback (most recent call last)" in result.stderr
    assert "RuntimeError: boom" in result.stderr
    assert "internal error (a bug in templan)" in result.stderr
    assert main(["count", "<a b>"]) == 3


def test_interrupt_exit_130(monkeypatch: pytest.MonkeyPatch) -> None:
    def stop(self: object) -> int:
        raise KeyboardInterrupt

    monkeypatch.setattr(templan.TEM, "count", stop)
    result = _runner().invoke(cli, ["count", "<a b>"])
    assert result.exit_code == 130 and "interrupted" in result.stderr


def test_broken_pipe_exits_quietly() -> None:
    big = "[" + " ".join(f"a{i}" for i in range(9)) + "]"  # 9! = 362880 plans
    process = subprocess.Popen(
        [sys.executable, "-m", "templan", "plans", big],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        cwd=ROOT,
    )
    assert process.stdout is not None and process.stderr is not None
    first = process.stdout.readline()
    process.stdout.close()
    err = process.stderr.read()
    process.stderr.close()
    code = process.wait(timeout=120)
    assert first.startswith(b"a0 a1")
    assert (code, err) == (141, b"")


# -- progress -------------------------------------------------------------------------------------
class FakeTerminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_is_silent_off_a_terminal_and_shows_on_one(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    quiet = io.StringIO()
    with Progress("learning", 10, stream=quiet) as bar:
        assert not bar.enabled
        for _ in bar.iterate(range(10)):
            pass
    assert quiet.getvalue() == ""
    monkeypatch.setattr(cli_module, "PROGRESS_DELAY", 0.0)
    screen = FakeTerminal()
    with Progress("learning", 3, stream=screen) as bar:
        for _ in bar.iterate(range(3)):
            time.sleep(0.11)
    assert "learning" in screen.getvalue() and "100%" in screen.getvalue()
    unknown = FakeTerminal()
    with Progress("plans", None, stream=unknown) as bar:
        for _ in bar.iterate(range(3)):
            time.sleep(0.11)
    assert "plans" in unknown.getvalue()
    short = FakeTerminal()
    monkeypatch.setattr(cli_module, "PROGRESS_DELAY", 60.0)
    with Progress("quick", 3, stream=short) as bar:
        for _ in bar.iterate(range(3)):
            time.sleep(0.11)
    assert short.getvalue() == ""  # short work shows nothing


def test_busy_shows_elapsed_time_on_a_terminal_only() -> None:
    screen = FakeTerminal()
    with Busy("counting", stream=screen, delay=0.0):
        time.sleep(0.3)
    assert "\rcounting ... 0s" in screen.getvalue()
    assert screen.getvalue().endswith("\r")  # the line is wiped afterwards
    quiet = io.StringIO()
    with Busy("counting", stream=quiet, delay=0.0):
        time.sleep(0.05)
    assert quiet.getvalue() == ""


@pytest.mark.skipif(sys.platform == "win32", reason="pseudo-terminals are POSIX")
def test_learn_shows_a_progress_bar_on_a_terminal_and_nothing_when_piped(tmp_path: Path) -> None:
    import pty

    log = tmp_path / "big.csv"
    rng = random.Random(1)
    actions = [f"x{i}" for i in range(12)]
    rows = ["case:concept:name,concept:name"]
    for case in range(1500):
        order = actions[:]
        rng.shuffle(order[2:6])
        rows.extend(f"c{case},{a}" for a in order)
    log.write_text("\n".join(rows) + "\n")
    code = (
        "import sys, templan.cli as c; c.PROGRESS_DELAY = 0.0; "
        f"sys.exit(c.main(['learn', {str(log)!r}]))"
    )
    master, slave = pty.openpty()
    process = subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=slave, cwd=ROOT
    )
    os.close(slave)
    chunks = []
    while True:
        try:
            chunk = os.read(master, 4096)
        except OSError:  # the child closed the terminal
            break
        if not chunk:
            break
        chunks.append(chunk)
    os.close(master)
    out, _ = process.communicate(timeout=120)
    assert process.returncode == 0
    model = out.decode().strip()
    terminal = b"".join(chunks).decode()
    assert "learning" in terminal and "100%" in terminal  # one bar: bytes of both CSV passes
    piped = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120
    )
    assert (piped.returncode, piped.stdout.strip(), piped.stderr) == (0, model, "")


# -- the documentation ----------------------------------------------------------------------------
def _console_blocks(text: str) -> list[list[tuple[str, str]]]:
    """``(command, expected output)`` pairs of every ```console block."""
    blocks = []
    for body in re.findall(r"```console\n(.*?)```", text, re.DOTALL):
        pairs: list[tuple[str, str]] = []
        for line in body.splitlines(keepends=True):
            if line.startswith("$ "):
                pairs.append((line[2:].rstrip("\n"), ""))
            else:
                assert pairs, "a console block starts with a command"
                command, output = pairs[-1]
                pairs[-1] = (command, output + line)
        blocks.append(pairs)
    return blocks


def test_docs_cli_console_examples_are_true(tmp_path: Path) -> None:
    """Every ``$ command`` in docs/cli.md prints exactly what the page shows.

    Commands run in bash from a scratch folder that sees the repository's
    ``templan``, ``domains`` and ``tests`` folders, with ``templan`` bound
    to ``python -m templan``; stdout and stderr are shown merged, as in a
    terminal, and ``echo $?`` shows the exit code of the command before.
    """
    page = (ROOT / "docs" / "cli.md").read_text()
    blocks = _console_blocks(page)
    assert len(blocks) >= 5
    for name in ("templan", "domains", "tests"):
        (tmp_path / name).symlink_to(ROOT / name)
    prelude = f'templan() {{ {shlex.quote(sys.executable)} -m templan "$@"; }}\n'
    for block in blocks:
        # One shell per block, so files written by one command are there for the next.
        script = prelude + "rc=0\n"
        for i, (command, _) in enumerate(block):
            # Restore the previous exit status after the marker, for `echo $?`.
            script += f"echo @@templan-docs-{i}@@\n(exit $rc)\n{{ {command}\n}} 2>&1\nrc=$?\n"
        result = subprocess.run(
            ["bash", "-c", script],
            capture_output=True,
            text=True,
            cwd=tmp_path,
            timeout=300,
            env={**os.environ, "COLUMNS": "100"},
        )
        pieces = re.split(r"@@templan-docs-\d+@@\n", result.stdout)[1:]
        assert len(pieces) == len(block), result.stderr
        for (command, expected), got in zip(block, pieces):
            assert got == expected, f"$ {command}"


@pytest.mark.parametrize(
    "path", sorted(ROOT.glob("domains/*/domain.yaml")), ids=lambda p: p.parent.name
)
def test_every_shipped_domain_through_the_cli(path: Path) -> None:
    dom = templan.domain.load_domain(str(path))
    assert run("domain", "lint", str(path)).exit_code == 0
    assert run("domain", "count", str(path)).stdout == f"{dom.count()}\n"
    first = next(iter(dom.plans()))
    assert run("domain", "validate", str(path), *first).stdout == "OK\n"
    assert run("domain", "next", str(path)).stdout.split() == list(dom.planner().valid_next())
    assert run("show", str(path)).stdout == dom.model.to_tree_text()


def test_shipped_domains_exist() -> None:
    assert len(list(ROOT.glob("domains/*/domain.yaml"))) >= 5
