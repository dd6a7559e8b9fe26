"""Regression tests for what the k21aud audit found (hostile input, a newcomer's first hour).

Each test failed before its fix; see CHANGELOG.md (found by the k21aud audit).
"""

from __future__ import annotations

from pathlib import Path

import pytest
from test_cli import run


def test_draw_scale_inf_is_one_line(tmp_path: Path) -> None:
    result = run("draw", "<a b>", "--scale", "inf", "-o", str(tmp_path / "m.png"))
    assert result.exit_code == 2
    assert "templan: error: scale must be a positive finite number, not inf" in result.stderr
    assert not (tmp_path / "m.png").exists()


def test_studio_client_that_disconnects_mid_body_is_no_server_error() -> None:
    """A page that goes away while sending a body (a closed tab) gets a quiet 400:
    starlette's ClientDisconnect escaped the app and printed a traceback in the
    studio's terminal for every such request."""
    import asyncio

    from templan.studio import create_app

    app = create_app(actions=["a", "b"])
    messages = iter(
        [
            {"type": "http.request", "body": b'{"demo": [', "more_body": True},
            {"type": "http.disconnect"},
        ]
    )
    sent: list[dict[str, object]] = []

    async def receive() -> dict[str, object]:
        return next(messages)

    async def send(message: dict[str, object]) -> None:
        sent.append(message)

    scope = {
        "type": "http",
        "asgi": {"version": "3.0"},
        "http_version": "1.1",
        "method": "POST",
        "scheme": "http",
        "path": "/api/demos",
        "raw_path": b"/api/demos",
        "query_string": b"",
        "root_path": "",
        "headers": [(b"host", b"127.0.0.1"), (b"content-type", b"application/json")],
        "client": ("127.0.0.1", 5000),
        "server": ("127.0.0.1", 8765),
    }
    asyncio.run(app(scope, receive, send))  # raised ClientDisconnect before the fix
    start = next(m for m in sent if m["type"] == "http.response.start")
    assert start["status"] == 400


def test_ctrl_c_while_the_command_line_loads_is_quiet(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """Ctrl+C in the first half second (the imports) printed a traceback of the
    imports; the entry point now loads the command line inside its own try."""
    import importlib.abc
    import sys

    from templan.__main__ import run

    class Interrupted(importlib.abc.MetaPathFinder):
        def find_spec(self, name: str, path: object, target: object = None) -> None:
            if name == "templan.cli":
                raise KeyboardInterrupt
            return None

    monkeypatch.delitem(sys.modules, "templan.cli", raising=False)
    monkeypatch.setattr(sys, "meta_path", [Interrupted(), *sys.meta_path])
    assert run() == 130
    assert capsys.readouterr().err == "templan: interrupted\n"


def test_console_script_is_the_quiet_entry_point() -> None:
    root = Path(__file__).resolve().parent.parent
    text = (root / "pyproject.toml").read_text()
    scripts = text.split("[project.scripts]", 1)[1].split("\n[", 1)[0]
    assert 'templan = "templan.__main__:run"' in scripts


@pytest.mark.parametrize(
    "args",
    [
        ("diff", "-", "-"),
        ("domain", "count", "-", "-"),
        ("domain", "lint", "-", "-"),
    ],
)
def test_stdin_given_twice_is_a_usage_error(args: tuple[str, ...]) -> None:
    """The second read of stdin found it empty and blamed the input
    ('<stdin>: the file is empty', 'empty domain file')."""
    result = run(*args, input="actions: {a: {}}\n" if "domain" in args else "<a b>\n")
    assert result.exit_code == 2
    assert "standard input (-) can be read only once" in result.stderr
    assert "empty" not in result.stderr


def test_teach_interactive_refuses_demos_on_stdin() -> None:
    """The answers come from stdin: with the demos there too, the session
    silently stopped after 0 answers (exit 0)."""
    result = run("teach", "--interactive", "-", input="a b c\nb a c\n")
    assert result.exit_code == 2
    assert "answers come from standard input" in result.stderr


def test_teach_interactive_takes_a_shipped_example_by_name(tmp_path: Path) -> None:
    """'templan teach --interactive series1' said 'series1: No such file or directory'."""
    result = run("teach", "--interactive", "series1", "-o", str(tmp_path / "m.json"), input="q\n")
    assert result.exit_code == 0, result.stderr
    assert result.stdout.strip() == "{<[a b c d] e f g> {h i j <k l>}}"
    missing = run("teach", "--interactive", "seris1", input="q\n")
    assert missing.exit_code == 2
    assert missing.stderr == (
        "templan: error: seris1: no such file (did you mean the shipped example 'series1'?)\n"
    )


def test_experiment_target_takes_a_shipped_example_by_name() -> None:
    """'--target series1' was click's three-line 'File does not exist' usage error."""
    result = run("experiment", "--target", "series1", "--runs", "2", "--json")
    assert result.exit_code == 0, result.stderr
    missing = run("experiment", "--target", "nosuch.txt", "--runs", "2")
    assert missing.exit_code == 2
    assert missing.stderr == "templan: error: nosuch.txt: no such file\n"


def test_check_log_files_take_a_shipped_example_by_name() -> None:
    result = run("check", "{<[a b c d] e f g> {h i j <k l>}}", "--report", "-", "series1")
    assert result.exit_code == 0, result.stderr
    assert '"traces": 3' in result.stdout


def test_missing_checkout_path_hints_at_the_shipped_example() -> None:
    """Paths from a checkout (domains/tea/domain.yaml, as in the docs) got no hint
    after pip install: the stem 'domain' names no example, its folder does."""
    for args in (("domain", "count"), ("teach",), ("show",)):
        result = run(*args, "nowhere/domains/tea/domain.yaml")
        assert result.exit_code == 2
        assert "did you mean the shipped example 'tea'?" in result.stderr, args


def test_help_examples_do_not_need_a_checkout() -> None:
    """Every --help example runs from any folder after pip install: none names a
    file of the repository (domains/..., tests/data/...)."""
    import click

    from templan.cli import cli

    stack: list[click.Command] = [cli]
    while stack:
        command = stack.pop()
        assert "domains/" not in (command.help or ""), command.name
        assert "tests/data" not in (command.help or ""), command.name
        if isinstance(command, click.Group):
            stack.extend(command.commands.values())


@pytest.mark.parametrize(
    "args",
    [
        ("learn", "{data}/ok.txt", "-o", "{out}"),
        ("draw", "<a b>", "-o", "{out}"),
        ("check", "<a b>", "--report", "{out}", "{data}/ok.txt"),
        ("teach", "--interactive", "{data}/ok.txt", "-o", "{out}"),
        ("experiment", "--runs", "2", "--plot", "{out}"),
    ],
)
@pytest.mark.parametrize("out", ["", "folder"])
def test_output_to_an_empty_name_or_a_folder_is_one_line(
    args: tuple[str, ...], out: str, tmp_path: Path
) -> None:
    """-o DIR was click's three-line usage error; -o '' said only 'cannot write it:
    Is a directory', naming no file."""
    (tmp_path / "ok.txt").write_text("a b\nb a\n")
    (tmp_path / "folder").mkdir()
    target = str(tmp_path / out) if out else ""
    argv = [a.format(data=tmp_path, out=target) for a in args]
    result = run(*argv, input="q\n")
    assert result.exit_code == 2
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("templan: error: "), result.stderr
    assert ("the file name is empty" if not out else "is a directory, not a file") in lines[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["folder", "ok.txt"]


def test_write_to_an_empty_path_names_it() -> None:
    from templan._io import write_text

    with pytest.raises(FileNotFoundError, match="the file name is empty") as err:
        write_text("", "x")
    assert err.value.filename == "''"


@pytest.mark.parametrize("prefix", [5, None, 2.5])
def test_a_prefix_that_is_not_a_sequence_is_a_demo_error(prefix: object) -> None:
    """Executor(m, 5) and Domain.planner(5) raised "'int' object is not iterable"."""
    import templan
    from templan import DemoError, Executor

    with pytest.raises(DemoError, match="a prefix must be a sequence of action names"):
        Executor(templan.parse("<a b>"), prefix)  # type: ignore[arg-type]
    with pytest.raises(DemoError, match="a prefix must be a sequence of action names"):
        templan.load_domain("tea").planner(prefix)  # type: ignore[arg-type]
    assert templan.load_domain("tea").planner(iter(["get_cup"])).prefix == ("get_cup",)


@pytest.mark.parametrize(
    "text",
    [
        '{"format": "templan.tem", "version": 1, "actions": ["a", "b"], "model": "<a b>"}\n',
        '{\n  "format": "templan.tem"\n}\n',
        "<a {b c}>\n",
    ],
)
def test_learn_of_a_model_file_says_it_is_a_model(text: str, tmp_path: Path) -> None:
    """'templan learn model.json' (a newcomer's slip for show) said
    "bad action name '{\\"format\\":\\"templan.tem\\"'"."""
    path = tmp_path / "model.json"
    path.write_text(text)
    result = run("learn", str(path))
    assert result.exit_code == 2
    assert result.stderr == (
        f"templan: error: {path}:1: this looks like a model (JSON or bracket notation), not "
        f"demonstrations: `templan learn` reads demos, one a line; `templan show {path}` "
        "(and count, check, next, ...) reads a model\n"
    )


def test_learn_of_bad_names_still_suggests_sanitize(tmp_path: Path) -> None:
    path = tmp_path / "demos.txt"
    path.write_text("a [b\n")
    result = run("learn", str(path))
    assert "bad action name '[b'" in result.stderr and "--sanitize" in result.stderr


def test_studio_from_python_takes_a_shipped_example_by_name() -> None:
    """Studio("tea") (and serve("tea")) said "[Errno 2] No such file or directory:
    'tea'" from deep in the text reader, while `templan studio tea` and
    load_domain("tea") take the name."""
    from templan.studio import Studio

    studio = Studio("tea")
    assert studio.name == "tea" and len(studio.state()["actions"]) == 12
    assert Studio("series1").state()["source"]["kind"] == "demos"
    with pytest.raises(FileNotFoundError, match=r"no such file \(did you mean the shipped example"):
        Studio("seris1")


@pytest.mark.parametrize("command", ["plans", "sample", "teach", "count", "show", "check"])
def test_compact_with_long_action_names_is_refused(command: str, tmp_path: Path) -> None:
    """`templan plans --compact MODEL` of a model with names such as '18' printed
    every plan as one unreadable run of digits ('181617303119...')."""
    path = tmp_path / "model.json"
    assert run("learn", "--json", "-", input="a10 b20 c\nb20 a10 c\n").exit_code == 0
    path.write_text(run("learn", "--json", "-", input="a10 b20 c\nb20 a10 c\n").stdout)
    extra = ["a"] if command == "check" else []
    result = run(command, "--compact", str(path), *extra)
    assert result.exit_code == 2 and result.stdout == ""
    assert result.stderr == (
        f"templan: error: {path}: --compact needs one-character action names, and the model "
        "has 'a10': drop --compact\n"
    )


def test_strip_comment_is_the_documented_rule() -> None:
    """strip_comment() finds the comment with str.find (a look-behind regular
    expression read a 20 MB line at 15 MB/s): the same answers as the rule
    "# at the start of a line or after whitespace", on every short line of a
    few characters."""
    import itertools
    import re

    from templan.readers import strip_comment

    rule = re.compile(r"(?:^|(?<=\s))#")
    for n in range(7):
        for chars in itertools.product("a# \t\u00a0\x1c", repeat=n):
            line = "".join(chars)
            match = rule.search(line)
            assert strip_comment(line) == (line if match is None else line[: match.start()])


@pytest.mark.parametrize(
    ("demo", "ok"),
    [
        (["#a", "b"], False),
        (["a", "#b"], False),
        (["a#", "b"], True),
        (["a", "b#c"], True),
        (["a", "b\ud800"], False),
    ],
)
def test_names_starting_with_hash_or_holding_surrogates(demo: list[str], ok: bool) -> None:
    import templan

    if ok:
        assert templan.learn([demo]).actions == tuple(demo)
    else:
        with pytest.raises(templan.DemoError, match="bad action name"):
            templan.learn([demo])


@pytest.mark.parametrize("key", ["concept:name", "time:timestamp"])
def test_xes_event_with_an_attribute_twice_is_refused(key: str, tmp_path: Path) -> None:
    """An event with two concept:name (or time:timestamp) attributes silently
    kept the last, where a CSV header naming a column twice is refused."""
    from templan import DemoError
    from templan.readers import read_xes

    values = ("a", "c") if key == "concept:name" else ("2024-01-01", "2024-01-02")
    extra = "" if key == "concept:name" else '<string key="concept:name" value="a"/>'
    tag = "string" if key == "concept:name" else "date"
    path = tmp_path / "log.xes"
    path.write_text(
        "<log><trace>\n<event>"
        + extra
        + "".join(f'<{tag} key="{key}" value="{v}"/>' for v in values)
        + '</event>\n<event><string key="concept:name" value="b"/></event></trace></log>\n'
    )
    with pytest.raises(DemoError, match=f"log.xes:2: an event with two '{key}' attributes"):
        read_xes(str(path))


_HOLD_SCRIPT = """
import asyncio, os, signal, sys, time
from templan.studio import _run_until_interrupted

started = []

class Server:
    async def serve(self, sockets=None):
        started.append(True)
        await asyncio.sleep(30)

    def run(self, sockets=None):
        os.kill(os.getpid(), signal.SIGINT)  # Ctrl+C before asyncio.run has set up
        time.sleep(0.2)  # (a KeyboardInterrupt here, when it is not held back)
        asyncio.run(self.serve(sockets=sockets))

before = signal.pthread_sigmask(signal.SIG_BLOCK, set())
try:
    _run_until_interrupted(Server(), None)
except KeyboardInterrupt:
    pass
assert signal.pthread_sigmask(signal.SIG_BLOCK, set()) == before
print(started)
"""


def test_studio_holds_ctrl_c_until_the_server_coroutine_runs() -> None:
    """Ctrl+C just after the URL line came, 3 times in 10, while asyncio.run was
    still setting up: "RuntimeWarning: coroutine 'Server.serve' was never
    awaited" or "Task was destroyed but it is pending!" on stderr.  SIGINT is
    now held back in the main thread until the server's coroutine runs.  (In a
    process of its own: a signal sent to the process goes to any thread that
    does not block it, and the test suite leaves threads about.)"""
    import os
    import subprocess
    import sys

    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parent.parent)}
    done = subprocess.run(
        [sys.executable, "-c", _HOLD_SCRIPT], capture_output=True, text=True, env=env, timeout=60
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout == "[True]\n"


def test_studio_ctrl_c_right_after_start_is_quiet() -> None:
    import os
    import signal
    import subprocess
    import sys

    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parent.parent)}
    p = subprocess.Popen(
        [sys.executable, "-m", "templan", "studio", "tea", "--port", "0", "--no-save"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=env,
        text=True,
    )
    assert p.stdout is not None
    assert "templan studio: http://127.0.0.1:" in p.stdout.readline()
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130
    lines = [line for line in err.splitlines() if "is not saved" not in line]
    assert lines == ["templan: interrupted"], err


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (["--case", "c", "--activity", "c"], "the case id and the action are the same column 'c'"),
        (["--case", "c", "--activity", "a", "--timestamp", "a"], "the action and the timestamp"),
    ],
)
def test_csv_one_column_for_two_roles_is_refused(
    options: list[str], message: str, tmp_path: Path
) -> None:
    """`--case x --activity x` learned a model of one action named after a case
    ('1'), exit 0: every event was a case of its own."""
    path = tmp_path / "log.csv"
    path.write_text("c,a\n1,x\n1,y\n2,y\n2,x\n")
    result = run("learn", str(path), *options)
    assert result.exit_code == 2 and result.stdout == ""
    assert message in result.stderr
    assert run("learn", str(path), "--case", "c", "--activity", "a").stdout == "{x y}\n"


@pytest.mark.parametrize(
    ("directory", "message"), [("", "the folder name is empty"), ("f", "is a file")]
)
def test_examples_copy_to_an_empty_name_or_a_file_is_refused(
    directory: str, message: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """`templan examples --copy ''` copied every example into the current folder;
    `--copy FILE` was click's three-line usage error."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "f").write_text("x")
    result = run("examples", "--copy", directory)
    assert result.exit_code == 2 and message in result.stderr
    assert len(result.stderr.splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f"]


def test_learn_of_a_model_on_stdin_names_dash() -> None:
    result = run("learn", "-", input='{"format": "templan.tem", "model": "<a b>"}\n')
    assert "`templan show -`" in result.stderr


def test_json_model_with_a_key_twice_is_refused() -> None:
    """json.loads keeps the last of two equal keys: n_demos 1 then 2 read as 2."""
    from templan import TEM, ModelFormatError

    text = '{"format": "templan.tem", "version": 1, "actions": ["a", "b"], "model": "<a b>", '
    with pytest.raises(ModelFormatError, match="the key 'n_demos' is given twice"):
        TEM.from_json(text + '"n_demos": 1, "n_demos": 2}')
    assert TEM.from_json(text + '"n_demos": 2}').n_demos == 2
