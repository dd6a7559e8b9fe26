"""Regression tests for what the k22aud audit found (hostile input, a newcomer's first hour).

Each test failed before its fix; see CHANGELOG.md (found by the k22aud audit).
"""

from __future__ import annotations

from pathlib import Path

import pytest
from test_cli import run


@pytest.mark.parametrize(
    "args",
    [
        ("domain", "plans"),
        ("domain", "count"),
        ("domain", "sample"),
        ("domain", "next"),
        ("domain", "best"),
        ("teach",),
    ],
)
def test_budget_error_names_the_domain_file(args: tuple[str, ...]) -> None:
    """Only `domain count` named the file when its budget ran out; plans, sample,
    next, best and teach said 'plans stopped after 2 states' about no file."""
    result = run(*args, "--max-states", "1", "robot_kitting")
    assert result.exit_code == 2
    lines = result.stderr.splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("templan: error: robot_kitting: "), lines[0]
    assert "stopped after" in lines[0] and "--max-states 10" in lines[0]


def test_output_to_a_special_file_says_why(tmp_path: Path) -> None:
    """-o /proc/version said 'No such file or directory' of a file that exists
    (the temporary file beside it could not be made): the reason names the folder."""
    import os

    if os.path.isfile("/proc/version"):  # Linux: the real thing
        result = run("learn", "series1", "-o", "/proc/version")
        assert result.exit_code == 2
        assert result.stderr == (
            "templan: error: /proc/version: cannot write it: the folder /proc takes no new "
            "files (No such file or directory: a special file system such as /proc or /sys?)\n"
        )
    missing = tmp_path / "nowhere" / "m.json"
    result = run("learn", "series1", "-o", str(missing))
    assert result.exit_code == 2
    assert result.stderr == (
        f"templan: error: {missing}: cannot write it: the folder {missing.parent} does not exist\n"
    )


def test_write_that_cannot_make_its_temporary_file_names_the_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import errno
    import os

    from templan._io import write_text

    real_open = os.open

    def refuse(path: str, flags: int, mode: int = 0o777) -> int:
        if path.endswith(".templan.tmp"):
            raise OSError(errno.EACCES, "Permission denied", path)
        return real_open(path, flags, mode)

    monkeypatch.setattr(os, "open", refuse)
    with pytest.raises(PermissionError) as err:
        write_text(tmp_path / "m.json", "x")
    assert err.value.filename.endswith("m.json")
    assert err.value.strerror == (
        f"cannot write it: no permission to create a file in the folder {tmp_path} "
        "(Permission denied)"
    )
    assert ".templan.tmp" not in str(err.value)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("cost", "message"),
    [
        (
            "9" * 10_000,
            "cost of 'a' must be a number from 0 to 1.8e+308, found a whole number of "
            "10,000 digits",
        ),
        (
            "1e308",
            "cost of 'a' must be a number, found the text '1e308' (YAML reads a number with "
            "an exponent only with a '.' and a signed exponent: write 1.0e+308)",
        ),
        ("1.0e+999", "cost of 'a' must be a finite number >= 0, found inf"),
        ("1e999", "cost of 'a' must be a number from 0 to 1.8e+308, found '1e999'"),
    ],
    ids=["10000-digits", "1e308", "1.0e+999", "1e999"],
)
def test_a_cost_that_is_no_usable_number_says_why(cost: str, message: str, tmp_path: Path) -> None:
    """A cost of 10,000 digits said 'must be a number, found a string' (PyYAML's int
    refused it past Python's 4,300-digit limit); 1e308 said the same."""
    path = tmp_path / "d.yaml"
    path.write_text(f"actions:\n  a: {{cost: {cost}}}\n  b: {{}}\n")
    result = run("domain", "best", str(path))
    assert result.exit_code == 2
    assert result.stderr == f"templan: error: {path}:2:13: {message}\n"


def test_a_cost_too_large_to_print_is_refused_from_python() -> None:
    """Domain.from_dict took a cost of 10**5000, and printing the best plans then
    failed with Python's 'Exceeds the limit (4300 digits)' ValueError."""
    from templan import Domain, DomainError

    with pytest.raises(DomainError, match="found a whole number of 5,001 digits"):
        Domain.from_dict({"actions": {"a": {"cost": 10**5000}, "b": {}}})
    with pytest.raises(DomainError, match="found a negative whole number of 5,001 digits"):
        Domain.from_dict({"actions": {"a": {"cost": -(10**5000)}, "b": {}}})
    top = Domain.from_dict({"actions": {"a": {"cost": 10**308}, "b": {}}})
    assert top.best_plans()[0].cost == 10**308


def test_readers_take_a_shipped_example_by_name() -> None:
    """read_demos("series1") said 'No such file or directory' while `templan learn
    series1`, load_domain("tea"), read_model("tea") and Studio("series1") take names."""
    import templan
    from templan import readers
    from templan.scale import read_log

    model = "{<[a b c d] e f g> {h i j <k l>}}"
    for read in (readers.read_demos, readers.read_text):
        source = read("series1")
        assert source.path == "series1" and len(source) == 3
        assert str(templan.learn(source.demos)) == model
    assert len(list(readers.iter_demos("tester"))) == 3
    assert len(list(readers.iter_text("series1"))) == 3
    assert str(templan.learn_dask("series1")) == model
    assert templan.check_log(templan.parse(model), "series1").valid == 3
    assert len(list(read_log("series1"))) == 3
    with pytest.raises(FileNotFoundError, match=r"did you mean the shipped example 'series1'"):
        readers.read_demos("seris1")
    with pytest.raises(FileNotFoundError, match=r"did you mean the shipped example 'series1'"):
        templan.check_log(templan.parse(model), "seris1")
    with pytest.raises(templan.DemoError, match=r"a shipped domain, not a file of demonstrations"):
        readers.read_demos("tea")
    with pytest.raises(FileNotFoundError, match="No such file or directory"):
        readers.read_demos("nothing-like-an-example.txt")


def test_a_file_named_like_an_example_wins(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from templan import readers

    monkeypatch.chdir(tmp_path)
    (tmp_path / "series1").write_text("x y\ny x\n")
    assert readers.read_demos("series1").demos == [["x", "y"], ["y", "x"]]


def _log(rows: int, bad: int, cell: str, newline: str = "\n") -> str:
    """A CSV log of `rows` events whose line `bad` (1 is the header) has `cell` as activity."""
    lines = ["case:concept:name,concept:name,time:timestamp"]
    for k in range(rows):
        lines.append(f"{k // 6},a{k % 6},2020-01-01T00:00:0{k % 6}")
    lines[bad - 1] = f"{(bad - 2) // 6},{cell},2020-01-01T00:00:00"
    return newline.join(lines) + newline


@pytest.mark.parametrize("newline", ["\n", "\r\n"])
@pytest.mark.parametrize("bad", [6, 9_001])
@pytest.mark.parametrize("stream", [False, True])
def test_an_unclosed_csv_quote_is_reported_where_it_opens(
    bad: int, newline: str, stream: bool, tmp_path: Path
) -> None:
    """A quote left open ran on to csv's field size limit and was reported there:
    'log.csv:5072: malformed CSV: field larger than field limit' for a quote on line 6."""
    from templan import DemoError
    from templan.readers import iter_csv, read_csv

    path = tmp_path / "log.csv"
    path.write_text(_log(18_000, bad, '"a1'), newline="")
    with pytest.raises(DemoError) as err:
        if stream:
            list(iter_csv(str(path)))
        else:
            read_csv(str(path))
    message = str(err.value)
    assert message.startswith(f"{path}:{bad}: malformed CSV: a quoted field that starts on "), (
        message
    )
    assert "field larger than field limit" in message and "closing quote missing" in message


def test_an_unclosed_csv_quote_at_the_end_says_so(tmp_path: Path) -> None:
    path = tmp_path / "log.csv"
    path.write_text(
        'case:concept:name,concept:name,time:timestamp\n1,a,2020-01-01\n1,"b,2020-01-02\n'
        "1,c,2020-01-03\n2,a,2020-01-01\n"
    )
    result = run("learn", str(path))
    assert result.exit_code == 2
    assert result.stderr == (
        f"templan: error: {path}:3: expected at least 3 fields (up to column 'time:timestamp'),"
        " found 2 (a quoted field on line 3 runs on to line 5: is a closing quote missing?)\n"
    )


LONG = (1 << 24) + 10  # just over templan.readers.MAX_LINE


@pytest.mark.parametrize("fmt", ["text", "csv", "csv-quoted"])
def test_a_line_too_long_is_refused_without_reading_it_whole(fmt: str, tmp_path: Path) -> None:
    """A 200 MB single line took ~1 GB of memory (and /dev/zero all there is): lines are
    read at most 16 MiB at a time and a longer one is an error naming its file and line."""
    import tracemalloc

    from templan import DemoError
    from templan.readers import read_demos

    path = tmp_path / ("d.txt" if fmt == "text" else "d.csv")
    with open(path, "w") as f:
        if fmt == "text":
            f.write("a b\nb a\n")
        else:
            f.write("case:concept:name,concept:name\n1,a\n1,b\n")
            if fmt == "csv-quoted":
                f.write('2,"b"\n')  # from here on, csv.reader reads
        f.write("x" * LONG + "\n")
    line = 3 if fmt == "text" else 4 if fmt == "csv" else 5
    tracemalloc.start()
    try:
        with pytest.raises(DemoError) as err:
            read_demos(str(path))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    what = "line" if fmt == "text" else "CSV line"
    assert str(err.value).startswith(f"{path}:{line}: {what} longer than 16 MiB"), err.value
    assert peak < 4 * LONG  # one line's worth (characters take up to 4 bytes), not more


def test_model_and_domain_files_have_a_size_limit(tmp_path: Path) -> None:
    """`templan show /dev/zero` and `templan domain count /dev/zero` read until memory ran out."""
    from templan.readers import MAX_MODEL_FILE

    big = tmp_path / "big.txt"
    with open(big, "wb") as f:
        f.truncate(MAX_MODEL_FILE + 1)  # sparse: no disk used
    result = run("show", str(big))
    assert result.exit_code == 2
    assert result.stderr == (
        f"templan: error: {big}: longer than 64 MiB (67,108,864 bytes), the most templan reads "
        "as a model or domain file\n"
    )
    domain = tmp_path / "big.yaml"
    big.rename(domain)
    result = run("domain", "count", str(domain))
    assert result.exit_code == 2
    assert result.stderr == (
        f"templan: error: {domain}: the file is longer than 64 MiB (67,108,864 bytes), the most "
        "templan reads as a domain\n"
    )


def test_an_xes_log_on_one_line_is_read_in_pieces(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """XES written on one line is common: it is fed to the parser in pieces, not refused."""
    from templan import readers

    events = "".join(
        f'<trace><string key="concept:name" value="t{t}"/>'
        + "".join(f'<event><string key="concept:name" value="{a}"/></event>' for a in order)
        + "</trace>"
        for t, order in enumerate(["abc", "bac"])
    )
    path = tmp_path / "log.xes"
    path.write_text(f'<?xml version="1.0" encoding="UTF-8"?><log>{events}</log>\n<bad')
    monkeypatch.setattr(readers, "_XML_PIECE", 7)
    with pytest.raises(readers.DemoError, match=r"log\.xes:2: "):
        readers.read_xes(str(path))
    path.write_text(f'<?xml version="1.0" encoding="UTF-8"?><log>{events}</log>\n')
    assert readers.read_xes(str(path)).demos == [["a", "b", "c"], ["b", "a", "c"]]


def _tree_text_reference(model: object, max_indent: int) -> str:
    """to_tree_text the obvious way: each line's guides from the whole path to the root."""
    from templan._tree import LEAF
    from templan.draw._common import MEANING
    from templan.draw.text import _SPELLED

    tree = model._require()  # type: ignore[attr-defined]

    def label(v: int) -> str:
        k = tree.kind[v]
        return tree.names[v] if k == LEAF else f"{_SPELLED[k]} ({MEANING[k]})"

    out = [label(tree.root)]
    stack = [
        (v, [], j == len(tree.children[tree.root]) - 1)
        for j, v in enumerate(tree.children[tree.root])
    ][::-1]
    while stack:
        v, path, is_last = stack.pop()  # path: is-last flags of the ancestors below the root
        guides = ["    " if flag else "│   " for flag in path]
        shown = guides[max(0, len(guides) - (max_indent - 1)) :]
        prefix = ("┆   " if len(shown) < len(guides) else "") + "".join(shown)
        out.append(prefix + ("└── " if is_last else "├── ") + label(v))
        kids = tree.children[v]
        if kids is not None:
            for j in range(len(kids) - 1, -1, -1):
                stack.append((kids[j], [*path, is_last], j == len(kids) - 1))
    return "\n".join(out) + "\n"


def test_tree_text_builds_each_prefix_once() -> None:
    """`templan show` of a 9 MB single-line model took 6 s of CPU, a third of it in
    to_tree_text walking up to 23 ancestors for every line; each group's guides are
    now made once. Same text as the obvious way, on random and deep models."""
    import random

    import templan
    from templan.draw import to_tree_text

    rng = random.Random(22)
    for _ in range(200):
        n = rng.randint(2, 40)
        demos = [list(map(str, range(n)))]
        for _ in range(rng.randint(1, 3)):
            demo = demos[0][:]
            i, j = sorted(rng.sample(range(n + 1), 2))
            demo[i:j] = demo[i:j][::-1] if rng.random() < 0.5 else rng.sample(demo[i:j], j - i)
            demos.append(demo)
        model = templan.learn(demos)
        for max_indent in (1, 2, 3, 24):
            assert to_tree_text(model, max_indent=max_indent) == _tree_text_reference(
                model, max_indent
            )
    deep = templan.parse("{" * 60 + " ".join(f"a{i}}}" for i in range(60)))
    for max_indent in (1, 5, 24, 100):
        assert to_tree_text(deep, max_indent=max_indent) == _tree_text_reference(deep, max_indent)


def test_a_file_name_with_nul_or_of_the_wrong_type_is_a_clear_error() -> None:
    """read_demos('a\\0b') and load_domain('a\\0b') raised open()'s bare 'embedded null
    byte' ValueError, and read_model(5) "'int' object is not iterable"."""
    import templan
    from templan import readers

    for read in (readers.read_demos, readers.read_model):
        with pytest.raises(FileNotFoundError, match="a file name cannot hold a NUL character"):
            read("a\0b")
    with pytest.raises(templan.DomainError, match=r"^a\\0b: cannot read the domain file: a file"):
        templan.load_domain("a\0b")
    with pytest.raises(TypeError, match=r"read_model\(\) takes a file name, '-' or bracket"):
        readers.read_model(5)  # type: ignore[arg-type]
    with pytest.raises(templan.NotationError, match="bad action name"):
        readers.read_model("<a\0 b>")  # notation, not a file name


def test_docs_commands_need_no_checkout() -> None:
    """docs/best.md, drawing.md, studio.md and scaling.md ran commands on
    domains/... and tests/data/... files, which a pip-installed user does not have
    (docs/cli.md says its tests/data/cli files are a checkout's; it is not checked)."""
    import re

    root = Path(__file__).resolve().parent.parent
    pages = [root / "README.md", *sorted((root / "docs").glob("*.md"))]
    found = []
    for page in pages:
        if page.name in ("changelog.md", "cli.md"):
            continue
        text = page.read_text()
        code = re.findall(r"```[a-z]*\n(.*?)```", text, re.DOTALL)
        code += re.findall(r"^    (\S.*)$", text, re.MULTILINE)
        code += re.findall(r"`(templan [^`]*)`", text)
        for snippet in code:
            for line in snippet.splitlines():
                if "domains/" in line or "tests/data" in line:
                    found.append(f"{page.name}: {line.strip()}")
    assert found == []


def test_json_nested_too_deep_is_not_called_invalid(tmp_path: Path) -> None:
    """A valid JSON model file nested 100,000 deep said 'not valid JSON: maximum
    recursion depth exceeded while decoding a JSON array from a unicode string'."""
    path = tmp_path / "deep.json"
    path.write_text('{"format": "templan.tem", "actions": ' + "[" * 100_000 + "]" * 100_000 + "}")
    result = run("show", str(path))
    assert result.exit_code == 2
    assert result.stderr == (
        f"templan: error: {path}: JSON nested too deeply to read (a model file nests 2 levels: "
        "an object holding a list of names)\n"
    )


def test_a_domain_with_thousands_of_problems_says_so_in_twenty_lines(tmp_path: Path) -> None:
    """initial: [f, f, ... 100,000 times] printed 99,999 error lines."""
    from templan import DomainError, load_domain

    path = tmp_path / "d.yaml"
    path.write_text("actions:\n  a: {}\n  b: {}\ninitial: [" + ", ".join(["f"] * 1000) + "]\n")
    result = run("domain", "count", str(path))
    assert result.exit_code == 2
    lines = result.stderr.splitlines()
    assert len(lines) == 21
    assert lines[0] == f"templan: error: {path}:4:14: 'f' is listed twice in initial"
    assert lines[-1] == (
        f"templan: error: {path}: ... and 979 more problems (DomainError.problems lists them all)"
    )
    with pytest.raises(DomainError) as err:
        load_domain(str(path))
    assert len(err.value.problems) == 999


def test_check_report_reads_text_logs_like_the_demo_reader(tmp_path: Path) -> None:
    """`templan check --report` read text logs with open(): bad UTF-8 was an internal
    error with a traceback (exit 3), a byte order mark made the first action unknown
    (the valid trace counted invalid), and a line was read whole however long."""
    import json

    model = "{<[a b c d] e f g> {h i j <k l>}}"
    bom = tmp_path / "bom.txt"
    bom.write_bytes(b"\xef\xbb\xbfa b c d e f g h i j k l\n")
    result = run("check", model, "--report", "-", str(bom))
    assert result.exit_code == 0, result.stderr
    assert json.loads(result.stdout)["valid"] == 1
    bad = tmp_path / "bad.txt"
    bad.write_bytes(b"a b c d e f g h i j k l\n\xff\n")
    result = run("check", model, "--report", "-", str(bad))
    assert result.exit_code == 2
    assert result.stderr == f"templan: error: {bad}:2: not UTF-8 text (byte 0xff at column 1)\n"
    long = tmp_path / "long.txt"
    long.write_text("a " * ((1 << 23) + 8) + "\n")
    result = run("check", model, "--report", "-", str(long))
    assert result.exit_code == 2
    assert result.stderr.startswith(f"templan: error: {long}:1: line longer than 16 MiB")


def test_an_unclosed_quote_in_the_csv_header_says_so(tmp_path: Path) -> None:
    path = tmp_path / "log.csv"
    path.write_text('"case:concept:name,concept:name\n1,a\n1,b\n')
    result = run("learn", str(path))
    assert result.exit_code == 2
    assert result.stderr.endswith(
        "(a quoted field on line 1 runs on to line 3: is a closing quote missing?)\n"
    )
