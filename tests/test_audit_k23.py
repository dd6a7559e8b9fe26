"""Regression tests for what the k23aud audit found (hostile input, a newcomer's first hour).

Each test failed before its fix; see CHANGELOG.md (found by the k23aud audit).
"""

from __future__ import annotations

import gzip
import random
from itertools import islice
from pathlib import Path

import pytest
from test_cli import run

import templan.check
from templan import DemoError, DomainError, load_domain, parse
from templan.draw import draw  # (`from templan import draw` rebinds templan.draw)
from templan.readers import _byte_lines, read_text, read_xes
from templan.robust import RobustTEM, check_prefix


# -- TEM.check of a plan that repeats one action ---------------------------------------------
def test_a_plan_that_repeats_one_action_is_one_problem() -> None:
    """check() kept one Problem per repeat: 2 million repeats took 1 GB."""
    model = parse("<a b c>")
    result = model.check(["a", "b", *["a"] * 200_000])
    assert [(p.position, p.action, p.reason, p.count) for p in result.problems] == [
        (2, "a", "repeated", 200_000),
        (None, "c", "missing", 1),
    ]
    assert str(result) == (
        "position 2: 'a' is repeated 200,000 times (first at position 0)\nmissing action 'c'"
    )
    assert result.to_dict()["problems"][0]["count"] == 200_000  # type: ignore[index]
    once = model.check(["a", "b", "a", "c"])
    assert str(once) == "position 2: 'a' is repeated (first at position 0)"
    assert once.problems[0].count == 1


def test_an_unknown_action_written_many_times_is_one_problem() -> None:
    model = parse("<a b c>")
    result = model.check(["a", "x", "b", "x", "x", "c", 7])
    assert [(p.position, p.action, p.count) for p in result.problems] == [
        (1, "x", 3),
        (6, "7", 1),
    ]
    assert str(result.problems[0]) == "position 1: unknown action 'x' (3 times)"


def test_robust_checks_summarise_repeats_too() -> None:
    robust = RobustTEM(parse("<a b c>"), floating={"x": ["a", "b", "c"]})
    result = robust.check(["a", "b", "c", "x", *["x"] * 50_000])
    assert [(p.position, p.reason, p.count) for p in result.problems] == [(4, "repeated", 50_000)]
    prefix = check_prefix(parse("<a b c>"), ["a", *["a"] * 50_000])
    assert [(p.position, p.reason, p.count) for p in prefix.problems] == [(1, "repeated", 50_000)]


def test_many_unknown_actions_are_not_quadratic(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every unknown action was compared with every missing one (difflib): a plan of
    4,000 unknown actions against a model of 1,000 took 8 s."""
    calls = []
    real = templan.errors.close_matches

    def counting(*args: object, **kwargs: object) -> list[str]:
        calls.append(1)
        return real(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(templan.errors, "close_matches", counting)
    model = parse("<" + " ".join(f"act{i}" for i in range(1000)) + ">")
    result = model.check([f"zz{i}" for i in range(3000)])
    assert len(calls) <= templan.check._EXPLAINED
    assert sum(p.reason == "unknown action" for p in result.problems) == 3000
    typo = model.check(["act0", "actt1", *[f"act{i}" for i in range(2, 1000)]])
    assert str(typo) == "position 1: unknown action 'actt1' (did you mean 'act1'?)"


def test_actions_written_together_are_still_found() -> None:
    model = parse("<pick place [grasp lift hold]>")
    assert str(model.check(["pick", "place", "grasplifthold"])) == (
        "position 2: unknown action 'grasplifthold' (3 actions written together? separate them "
        "with spaces)"
    )


# -- lines that end in CR only ------------------------------------------------------------------
def test_cr_only_lines_each_count_for_the_line_limit(tmp_path: Path) -> None:
    """A file whose lines end in CR only was one line for the 16 MiB limit (refused at
    line 1 when longer), and its errors named line 1."""
    path = tmp_path / "mac.txt"
    path.write_bytes(b"a b\r" * 5 + b"x" * 20 + b"\r" + b"a b\r")
    assert [n for n, _ in islice(_byte_lines(str(path), None, 12), 5)] == [1, 2, 3, 4, 5]
    with pytest.raises(DemoError, match=r"mac\.txt:6: line longer than"):
        list(_byte_lines(str(path), None, 12))
    path.write_bytes(b"a b\r" * 5 + b"a \xff\r")
    with pytest.raises(DemoError, match=r"mac\.txt:6: not UTF-8 text \(byte 0xff at column 3\)"):
        read_text(str(path))
    path.write_bytes(b"a b c\r" * 4 + b"a b b\r")
    result = run("learn", str(path))
    assert result.exit_code == 2
    assert f"{path}:5: position 2: repeated action 'b'" in result.stderr


@pytest.mark.parametrize("split", [False, True])
def test_line_ends_of_every_kind_cut_anywhere(tmp_path: Path, split: bool) -> None:
    """_byte_lines gives the lines of str.splitlines, numbered, whatever the read size."""
    rng = random.Random(23)
    path = tmp_path / "lines.txt"
    for _ in range(300):
        data = bytes(rng.choice(b"ab\r\n") for _ in range(rng.randrange(0, 30)))
        path.write_bytes(data)
        limit = rng.randrange(1, 8) if split else 64
        got = list(_byte_lines(str(path), None, limit, split=split))
        assert b"".join(raw for _, raw in got) == data
        lines = data.decode().splitlines(keepends=True)
        if split:  # pieces of a line share its number
            joined: dict[int, bytes] = {}
            for number, raw in got:
                joined[number] = joined.get(number, b"") + raw
            assert list(joined.values()) == [line.encode() for line in lines]
        else:
            assert got == [(k, line.encode()) for k, line in enumerate(lines, start=1)]
        assert [n for n, _ in got] == sorted(n for n, _ in got)


def test_an_xes_log_with_cr_only_lines_names_the_right_line(tmp_path: Path) -> None:
    path = tmp_path / "mac.xes"
    path.write_bytes(
        b'<?xml version="1.0"?>\r<log>\r<trace>\r<string key="concept:name" value="1"/>\r'
        b'<event><string key="concept:name" value="a"/></event>\r'
        b'<event><string key="concept:name" value="a"/></event>\r</trace>\r</log>\r'
    )
    result = run("learn", str(path))
    assert result.stderr == (
        f"templan: error: {path}:6: case '1': repeated action 'a' (first at line 5)\n"
    )


# -- an empty XES log ----------------------------------------------------------------------------
@pytest.mark.parametrize(("data", "what"), [(b"", "it is empty"), (b" \n\n", "only white space")])
def test_an_empty_xes_log_says_so(data: bytes, what: str, tmp_path: Path) -> None:
    """An empty XES file said 'not well-formed XML (no element found, column 1)'."""
    result = run("learn", "--format", "xes", "-", input=data)
    assert result.exit_code == 2
    assert result.stderr == f"templan: error: <stdin>: no events in the file ({what})\n"
    path = tmp_path / "e.xes.gz"
    path.write_bytes(gzip.compress(data))
    with pytest.raises(DemoError, match=rf"e\.xes\.gz: no events in the file \({what}\)$"):
        read_xes(str(path))
    path = tmp_path / "cut.xes"
    path.write_bytes(b"<log>")
    with pytest.raises(DemoError, match=r"cut\.xes:1: not well-formed XML \(no element found"):
        read_xes(str(path))


# -- domain files with thousands of unknown names -------------------------------------------------
def test_a_domain_with_thousands_of_unknown_names_is_not_quadratic(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Every unknown name looked for a close one among every action (difflib): 1,000
    actions each `after` a typo took 10.5 s CPU, 3,000 minutes."""
    from templan.domain import load

    calls = []
    real = load.close_matches

    def counting(*args: object, **kwargs: object) -> list[str]:
        calls.append(1)
        return real(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(load, "close_matches", counting)
    text = "actions:\n" + "".join(f"  act{i}: {{after: [actt{i}]}}\n" for i in range(1000))
    with pytest.raises(DomainError) as info:
        load_domain(text)
    assert len(calls) <= 20
    assert len(info.value.problems) == 1000
    lines = str(info.value).splitlines()
    assert lines[0] == (
        "<string>:2:18: unknown action 'actt0' in after of 'act0' (did you mean 'act0' or "
        "'act90' or 'act80'?)"
    )
    assert "did you mean" in lines[19]


def test_did_you_mean_goes_to_the_problems_shown_in_file_order() -> None:
    text = (
        "model: '<pick plac>'\n"  # found last, shown first
        "actions:\n  pick: {}\n  place: {after: [pik]}\n"
    )
    with pytest.raises(DomainError) as info:
        load_domain(text)
    assert str(info.value).splitlines() == [
        "<string>:1:8: unknown action 'plac' in model (did you mean 'place'?)",
        "<string>:1:8: model lacks 'place' (the model must have every action of 'actions')",
        "<string>:4:19: unknown action 'pik' in after of 'place' (did you mean 'pick'?)",
    ]


# -- the Python API with wrong types -------------------------------------------------------------
def test_draw_with_a_format_that_is_no_string_is_a_type_error() -> None:
    """draw(model, format=5) was AttributeError: 'int' object has no attribute 'lower'."""
    with pytest.raises(TypeError, match=r"format must be a str \(svg, png, .*\), not int"):
        draw(parse("<a b>"), format=5)  # type: ignore[call-overload]
    with pytest.raises(TypeError, match="not list"):
        draw(parse("<a b>"), format=["svg"])  # type: ignore[call-overload]


def test_robust_tem_of_no_model_is_a_type_error() -> None:
    """RobustTEM(None) was AttributeError: 'NoneType' object has no attribute '_require'."""
    with pytest.raises(TypeError, match=r"RobustTEM\(\) needs a templan\.TEM as its core, not str"):
        RobustTEM("<a b>")  # type: ignore[arg-type]
