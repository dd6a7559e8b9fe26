"""CLI commands wired to the display and experiment modules: draw, explain, diff, experiment."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from click.testing import CliRunner

from templan.cli import cli

SERIES_1 = "{<[a b c d] e f g> {h i j <k l>}}"
ROOT = Path(__file__).resolve().parent.parent


def run(*args: str) -> tuple[int, str, str]:
    result = CliRunner().invoke(cli, list(args))
    return result.exit_code, result.stdout, result.stderr


def test_draw_svg_to_stdout_and_file(tmp_path: Path) -> None:
    code, out, _ = run("draw", SERIES_1)
    assert code == 0 and ET.fromstring(out).tag.endswith("svg")
    target = tmp_path / "m.svg"
    code, out, _ = run("draw", SERIES_1, "-o", str(target))
    assert code == 0 and out == "" and ET.fromstring(target.read_text()).tag.endswith("svg")


def test_draw_formats_from_suffix_and_option(tmp_path: Path) -> None:
    code, out, _ = run("draw", SERIES_1, "--format", "mermaid")
    assert code == 0 and out.startswith("flowchart")
    dot = tmp_path / "m.dot"
    assert run("draw", SERIES_1, "-o", str(dot))[0] == 0
    assert dot.read_text().lstrip().startswith("digraph")
    code, _, err = run("draw", SERIES_1, "-o", str(tmp_path / "m.jpg"))
    assert code == 2 and "cannot tell the format" in err
    assert not (tmp_path / "m.jpg").exists()


def test_draw_a_domain() -> None:
    code, out, _ = run("draw", str(ROOT / "domains" / "tea" / "domain.yaml"))
    assert code == 0 and ET.fromstring(out).tag.endswith("svg")


def test_explain() -> None:
    code, out, _ = run("explain", SERIES_1)
    assert code == 0 and "96 valid plans" in out and out.endswith("\n") and not out.endswith("\n\n")
    code, out, _ = run("explain", SERIES_1, "--json")
    data = json.loads(out)
    assert data["model"] == SERIES_1 and any("in any order" in line for line in data["explanation"])


def test_diff_exit_codes_and_json() -> None:
    code, out, _ = run("diff", "<a b c d>", "<{a b} c d>")
    assert code == 1 and "new r-group {a b}" in out
    code, out, _ = run("diff", "{a b c}", "{c b a}")
    assert code == 0
    code, out, _ = run("diff", "<a b c d>", "<{a b} c d>", "--json")
    data = json.loads(out)
    assert data["equal"] is False and data["added"] and data["removed"] == []
    code, _, err = run("diff", "<a b>", "<a c>")
    assert code == 2 and "templan: error:" in err


def test_experiment_short_run_is_deterministic() -> None:
    code, out, _ = run("experiment", "--runs", "5", "--seed", "3", "--json")
    assert code == 0
    first = json.loads(out)
    again = json.loads(run("experiment", "--runs", "5", "--seed", "3", "--json")[1])
    assert first["counts"] == again["counts"] and len(first["counts"]) == 5
    code, out, _ = run("experiment", "--runs", "3")
    assert code == 0 and "thesis" in out


def test_experiment_bad_target(tmp_path: Path) -> None:
    bad = tmp_path / "demos.txt"
    bad.write_text("a b c\na b\n")
    code, _, err = run("experiment", "--target", str(bad), "--runs", "2")
    assert code == 2 and "demos.txt" in err


def test_studio_command_help_and_bad_input(tmp_path: Path) -> None:
    code, out, _ = run("studio", "--help")
    assert code == 0 and "127.0.0.1" in out and "Examples:" in out
    bad = tmp_path / "broken.yaml"
    bad.write_text("actions: [\n")
    code, _, err = run("studio", str(bad), "--port", "0")
    assert code == 2 and "broken.yaml" in err


def test_studio_serves_and_stops() -> None:
    """The real console command binds loopback, prints its URL and serves the page."""
    import subprocess
    import sys
    import time
    import urllib.request

    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "templan",
            "studio",
            str(ROOT / "domains/tea/domain.yaml"),
            "--port",
            "0",
            "--json",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        lines = []
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            line = proc.stdout.readline()  # type: ignore[union-attr]
            lines.append(line)
            if "}" in line:
                break
        url = json.loads("".join(lines))["url"]
        assert url.startswith("http://127.0.0.1:")
        opener = urllib.request.build_opener(urllib.request.ProxyHandler({}))
        with opener.open(url + "api/state", timeout=30) as response:
            state = json.loads(response.read())
        assert "actions" in state
    finally:
        proc.terminate()
        proc.communicate(timeout=30)  # also closes the pipes


def test_teach_interactive_with_piped_answers(tmp_path: Path) -> None:
    demos = tmp_path / "demos.txt"
    demos.write_text("a b c d\n")
    saved = tmp_path / "model.json"
    result = CliRunner().invoke(
        cli, ["teach", "--interactive", str(demos), "-o", str(saved)], input="y\nn\nq\n"
    )
    assert result.exit_code == 0, result.stderr
    assert result.stdout == "{a b c d}\n"
    assert "Question 1" in result.stderr and "valid?" in result.stderr
    from templan import TEM, parse

    assert TEM.from_json(saved.read_text()) == parse("{a b c d}")


def test_teach_options_need_interactive() -> None:
    code, _, err = run("teach", "<a b>", "--limit", "3")
    assert code == 2 and "--interactive" in err


def _write_log(path: Path, traces: list[list[str]]) -> None:
    lines = ["case:concept:name,concept:name,time:timestamp"]
    for case, trace in enumerate(traces):
        for step, action in enumerate(trace):
            lines.append(f"c{case},{action},2026-01-01T00:00:{step:02d}")
    path.write_text("\n".join(lines) + "\n")


def test_learn_on_dask_equals_local(tmp_path: Path) -> None:
    log = tmp_path / "log.csv"
    _write_log(log, [list("abcd"), list("badc"), list("abdc")])
    local = run("learn", str(log))
    dask = run("learn", "--engine", "dask", "--scheduler", "synchronous", str(log))
    assert local[0] == dask[0] == 0 and local[1] == dask[1] == "<{a b} {c d}>\n"
    code, _, err = run("learn", "--scheduler", "synchronous", str(log))
    assert code == 2 and "--engine dask" in err
    code, _, err = run("learn", "--engine", "dask", "--compact", str(log))
    assert code == 2 and "--compact" in err


def test_check_a_log_with_a_report(tmp_path: Path) -> None:
    log = tmp_path / "log.csv"
    _write_log(log, [list("abcd"), list("acbd"), list("badc")])
    report = tmp_path / "report.json"
    for engine in ("local", "dask"):
        args = ["check", "--engine", engine, "<{a b} {c d}>", str(log), "--report", str(report)]
        if engine == "dask":
            args += ["--scheduler", "synchronous"]
        code, out, _ = run(*args)
        assert code == 1 and out
        data = json.loads(report.read_text())
        assert data["traces"] == 3 and data["valid"] == 2
    code, _, err = run("check", "--engine", "local", "<a b>", str(tmp_path / "nope.csv"))
    assert code == 2 and "nope.csv" in err


def test_learn_with_floating_actions_and_outliers(tmp_path: Path) -> None:
    demos = tmp_path / "demos.txt"
    demos.write_text("a b c x d e f\nb a x c e d f\nx a b d c f e\nc a b e f d x\n")
    result = CliRunner().invoke(cli, ["learn", str(demos), "--floating", "x"])
    assert result.exit_code == 0, result.stderr
    assert result.stdout == "[{a b} c d e f] + floating x anywhere\n"
    assert "floating" in result.stderr
    result = CliRunner().invoke(cli, ["learn", str(demos), "--floating", "x", "--json"])
    data = json.loads(result.stdout)
    assert data["report"]["floating"][0]["action"] == "x"
    assert data["model"]["format"] == "templan-robust"
    result = CliRunner().invoke(cli, ["learn", str(demos), "--outliers", "1"])
    assert result.exit_code == 0 and "learned from" in result.stderr
    code, _, err = run("learn", str(demos), "--floating", "auto", "--engine", "dask")
    assert code == 2 and "--engine local" in err
    code, _, err = run("learn", str(demos), "--floating", "zz")
    assert code == 2 and "zz" in err


def test_robust_model_files_get_a_clear_error(tmp_path: Path) -> None:
    demos = tmp_path / "demos.txt"
    demos.write_text("a b c x d e f\nb a x c e d f\n")
    saved = tmp_path / "robust.json"
    assert run("learn", str(demos), "--floating", "x", "-o", str(saved))[0] == 0
    code, _, err = run("count", str(saved))
    assert code == 2 and "robust model" in err and "RobustTEM.from_json" in err


def test_hash_inside_a_name_is_not_a_comment(tmp_path: Path) -> None:
    demos = tmp_path / "demos.txt"
    demos.write_text("# two demos\nstep#1 step#2 step#3\nstep#3 step#2 step#1  # reversed\n")
    assert run("learn", str(demos))[1] == "{step#1 step#2 step#3}\n"
    teach = run("teach", "{step#1 step#2 step#3}")[1]
    result = CliRunner().invoke(cli, ["learn", "-"], input=teach)
    assert result.stdout == "{step#1 step#2 step#3}\n"
    model = tmp_path / "model.tem"
    model.write_text("{a#b c} # a comment\n")
    assert run("count", str(model))[1] == "2\n"


def test_learn_refuses_to_overwrite_its_input(tmp_path: Path) -> None:
    demos = tmp_path / "demos.txt"
    demos.write_text("a b c\nb a c\n")
    code, _, err = run("learn", str(demos), "-o", str(demos))
    assert code == 2 and "would overwrite" in err
    assert demos.read_text() == "a b c\nb a c\n"


@pytest.mark.parametrize(
    ("command", "reason"),
    [
        (["teach"], "the domain has no valid plan, so nothing can be shown"),
        (["domain", "sample"], "the domain has no valid plan to sample"),
        (["domain", "sample", "--json"], "the domain has no valid plan to sample"),
        (["domain", "next"], "the domain has no valid plan, so no action can come next"),
        (["domain", "next", "--json"], "the domain has no valid plan, so no action can come next"),
    ],
)
def test_a_domain_without_plans_is_named_in_the_error(
    tmp_path: Path, command: list[str], reason: str
) -> None:
    # The message came without the file (k20aud audit), unlike every other input error.
    path = tmp_path / "circle.yaml"
    path.write_text("actions:\n  a: {after: [b]}\n  b: {after: [a]}\n")
    code, out, err = run(*command, str(path))
    assert (code, out) == (2, "")
    assert err.startswith(f"templan: error: {path}: {reason}")
