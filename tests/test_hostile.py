"""Hostile and broken input (issue 16): no hang, no traceback, no clobbered file.

One regression test per reproduced problem, grouped like the issue: YAML
domains, dicts, readers, JSON and big numbers, names and notation, files
written by the command line, threads.  The fuzz suite over every reader is
in ``test_fuzz_readers.py``.
"""

from __future__ import annotations

import errno
import gzip
import inspect
import json
import math
import os
import random
import re
import signal
import stat
import subprocess
import sys
import tempfile
import threading
import time
import zlib
from pathlib import Path

import pytest
from click.testing import CliRunner, Result
from hypothesis import given, settings
from hypothesis import strategies as st

import templan
import templan._io
import templan._numbers
from templan import (
    TEM,
    BudgetExceededError,
    DemoError,
    DomainError,
    ModelFormatError,
    NotationError,
    learn,
    parse,
)
from templan._io import write_text
from templan._names import invisible
from templan._numbers import decimal_text, dumps_json, short_count
from templan.active import _save
from templan.cli import cli
from templan.domain import Domain, load_domain
from templan.readers import (
    _BRACKETS,
    iter_demos,
    read_csv,
    read_demos,
    read_model,
    read_text,
    read_xes,
)

ROOT = Path(__file__).resolve().parent.parent


def _runner() -> CliRunner:
    if "mix_stderr" in inspect.signature(CliRunner.__init__).parameters:
        return CliRunner(mix_stderr=False)  # pragma: no cover - old click
    return CliRunner()


def run(*args: str, input: str | bytes | None = None) -> Result:
    result = _runner().invoke(cli, list(args), input=input, catch_exceptions=False)
    assert "Traceback" not in result.stderr
    return result


def one_error_line(result: Result) -> str:
    """The single ``templan: error:`` line of a failed command (exit 2)."""
    assert result.exit_code == 2, (result.exit_code, result.stdout, result.stderr)
    lines = result.stderr.splitlines()
    assert len(lines) >= 1 and lines[0].startswith("templan: error: "), result.stderr
    return lines[0]


# -- YAML domains -------------------------------------------------------------------------------
ACTIONS = "actions: {a: {}}\n"


def billion_laughs(levels: int) -> str:
    """The classic: each level an anchored list of nine aliases of the one below."""
    lines = ['l0: &l0 ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    for i in range(1, levels):
        lines.append(f"l{i}: &l{i} [" + ",".join([f"*l{i - 1}"] * 9) + "]")
    return "\n".join(lines) + "\n" + ACTIONS


def test_yaml_alias_cycle_is_refused_at_once() -> None:
    start = time.perf_counter()
    with pytest.raises(DomainError) as err:
        load_domain("x: &a [*a]\n" + ACTIONS)
    assert time.perf_counter() - start < 5
    assert str(err.value).splitlines()[0] == (
        "<string>:1:4: YAML anchor &a is not allowed in a domain file (anchors and aliases"
        " are refused: write the value out)"
    )
    assert str(err.value).splitlines()[1].startswith("<string>:1:8: YAML alias *a is not")
    assert (err.value.line, err.value.column) == (1, 4)


def test_yaml_billion_laughs_is_refused_at_once() -> None:
    text = billion_laughs(9)
    assert len(text) < 600  # about 10^9 strings once expanded
    start = time.perf_counter()
    with pytest.raises(DomainError, match=r"^<string>:1:5: YAML anchor &l0 is not allowed"):
        load_domain(text)
    assert time.perf_counter() - start < 5


def test_yaml_alias_cycle_on_the_command_line(tmp_path: Path) -> None:
    path = tmp_path / "loop.yaml"
    path.write_text("x: &a [*a]\n" + ACTIONS)
    for command in (["show"], ["count"], ["domain", "count"], ["draw"]):
        line = one_error_line(run(*command, str(path)))
        assert line.startswith(f"templan: error: {path}:1:4: YAML anchor &a is not allowed")
    lint = run("domain", "lint", str(path))
    assert lint.exit_code == 2
    assert lint.stdout.startswith(f"{path}:1: error: YAML anchor &a is not allowed")


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("name: !!timestamp x\n", "<string>:1:7: 'x' is not a valid YAML !!timestamp"),
        ("name: !!bool maybe\n", "<string>:1:7: 'maybe' is not a valid YAML !!bool"),
        ("name: !!int x\n", "<string>:1:7: 'x' is not a valid YAML !!int"),
        ("name: !!float x\n", "<string>:1:7: 'x' is not a valid YAML !!float"),
        ("name: !!int 12\nactions: !!str {a: {}}\n", "<string>:2:10: YAML tag !!str does not fit"),
        ("name: !!map x\n", "<string>:1:7: YAML tag !!map does not fit a scalar"),
        ("name: \x07\n", "<string>:1:7: the character U+0007 is not allowed in YAML text"),
    ],
)
def test_yaml_odd_scalars_are_domain_errors(text: str, expected: str) -> None:
    with pytest.raises(DomainError) as err:
        load_domain(text + ("" if "actions" in text else ACTIONS))
    assert str(err.value).splitlines()[0].startswith(expected)


def test_yaml_scalars_that_only_look_like_dates_or_numbers_are_text() -> None:
    assert load_domain("name: 2024-13-45\n" + ACTIONS).name == "2024-13-45"
    assert load_domain("name: 1" + "0" * 5000 + "\n" + ACTIONS).name == "1" + "0" * 5000
    domain = load_domain("actions: {2024-02-30: {}, 2024-01-01: {after: [2024-02-30]}}\n")
    assert domain.precedences == (("2024-02-30", "2024-01-01"),)


@pytest.mark.parametrize("depth", [492, 493, 1000, 100_000])
@pytest.mark.parametrize("style", ["flow list", "flow map", "block"])
def test_yaml_deep_nesting_is_a_domain_error(depth: int, style: str) -> None:
    if style == "flow list":
        text = "x: " + "[" * depth + "]" * depth + "\n"
    elif style == "flow map":
        text = "x: " + "{a: " * depth + "1" + "}" * depth + "\n"
    else:
        text = "x:\n" + "".join(" " * (i + 1) + "-\n" for i in range(min(depth, 2000)))
    with pytest.raises(DomainError, match=r"YAML nested deeper than 100 levels"):
        load_domain(text + ACTIONS)


def test_yaml_nesting_that_a_domain_needs_is_fine() -> None:
    text = "x: " + "[" * 99 + "]" * 99 + "\n" + ACTIONS
    with pytest.raises(DomainError, match=r"^<string>:1:1: unknown key 'x'"):
        load_domain(text)


# -- Domain.from_dict -----------------------------------------------------------------------------
def test_from_dict_refuses_a_cyclic_dict() -> None:
    data: dict[str, object] = {"actions": {"a": {}}}
    data["x"] = data
    with pytest.raises(DomainError, match=r"^<domain>: x: this value contains itself"):
        Domain.from_dict(data)


def test_from_dict_refuses_a_cyclic_list() -> None:
    after: list[object] = []
    after.append(after)
    with pytest.raises(DomainError, match=r"actions\.a\.after\[0\]: this value contains itself"):
        Domain.from_dict({"actions": {"a": {"after": after}}})


def test_from_dict_refuses_an_exponential_dag_but_allows_sharing() -> None:
    laughs: object = ["lol"] * 9
    for _ in range(9):
        laughs = [laughs] * 9  # 9^10 strings, 10 lists
    with pytest.raises(DomainError, match="shares its lists or dicts so much"):
        Domain.from_dict({"actions": {"a": {}}, "x": laughs})
    shared: list[str] = ["ready"]
    spec = {"initial": ["ready"], "actions": {f"a{i}": {"requires": shared} for i in range(50)}}
    assert len(Domain.from_dict(spec).actions) == 50


def test_from_dict_deep_nesting_is_linear() -> None:
    nested: object = []
    for _ in range(100_000):
        nested = [nested]
    mapping: object = {}
    for _ in range(100_000):
        mapping = {"k": mapping}
    start = time.perf_counter()
    with pytest.raises(DomainError, match=r"^<domain>: x: unknown key 'x'"):
        Domain.from_dict({"actions": {"a": {}}, "x": nested})
    with pytest.raises(DomainError, match=r"actions\.k\.k: unknown key 'k' in action 'k'"):
        Domain.from_dict({"actions": mapping})
    assert time.perf_counter() - start < 60  # quadratic key paths took hours and ~10 GB


def test_from_dict_deep_key_paths_are_shortened() -> None:
    nested: object = "not a name list"
    for _ in range(1000):
        nested = {"k": nested}
    with pytest.raises(DomainError) as err:
        Domain.from_dict({"actions": {"a": {}}, "initial": [nested]})
    assert len(str(err.value)) < 300
    huge = {10**5000: 1}
    with pytest.raises(DomainError, match="an integer of 5001 digits"):
        Domain.from_dict({"actions": {"a": huge}})


# -- readers ------------------------------------------------------------------------------------
XES_EVENT = '<event><string key="concept:name" value="{}"/></event>'


def corrupt_gzip(data: bytes) -> bytes:
    """`data` gzipped, with the first byte flipped whose flip makes zlib itself fail."""
    packed = bytearray(gzip.compress(data, mtime=0))
    for i in range(10, len(packed) - 8):
        packed[i] ^= 0xFF
        try:
            gzip.decompress(bytes(packed))
        except zlib.error:
            return bytes(packed)
        except Exception:  # a CRC or length error: try another byte
            pass
        packed[i] ^= 0xFF
    raise AssertionError("no corruption found")  # pragma: no cover


@pytest.mark.parametrize(
    ("name", "data"),
    [
        ("demos.txt.gz", b"a b c\nb a c\n" * 50),
        ("log.csv.gz", b"case:concept:name,concept:name\n" + b"c1,a\nc1,b\nc2,b\nc2,a\n" * 50),
        (
            "log.xes.gz",
            (
                "<log>"
                + ("<trace>" + XES_EVENT.format("a") + XES_EVENT.format("b") + "</trace>\n") * 50
                + "</log>\n"
            ).encode(),
        ),
    ],
)
def test_corrupt_gzip_is_a_demo_error(tmp_path: Path, name: str, data: bytes) -> None:
    path = tmp_path / name
    path.write_bytes(corrupt_gzip(data))
    with pytest.raises(DemoError, match=rf"^{re.escape(str(path))}(:\d+)?: cannot read the file"):
        read_demos(str(path))
    with pytest.raises(DemoError, match="cannot read the file"):
        list(iter_demos(str(path)))
    line = one_error_line(run("learn", str(path)))
    assert "cannot read the file" in line and "Error -3" in line


@pytest.mark.parametrize(
    ("encoding", "why"),
    [
        ("bogus", "is unknown"),
        ("utf-7", "is not supported"),
        ("big5", "is not supported"),
        ("idna", "is not supported"),
    ],
)
def test_xes_with_an_unusable_encoding(tmp_path: Path, encoding: str, why: str) -> None:
    path = tmp_path / "log.xes"
    path.write_bytes(
        f'<?xml version="1.0" encoding="{encoding}"?>\n<log><trace>'.encode()
        + XES_EVENT.format("a").encode()
        + b"</trace></log>\n"
    )
    with pytest.raises(DemoError) as err:
        read_xes(str(path))
    assert str(err.value).startswith(
        f"{path}:1: cannot read the log: the encoding {encoding!r} {why}"
    )
    assert one_error_line(run("learn", str(path))).endswith("such as ISO-8859-1)")


def test_xes_in_a_single_byte_encoding_is_read(tmp_path: Path) -> None:
    path = tmp_path / "log.xes"
    path.write_bytes(
        b'<?xml version="1.0" encoding="ISO-8859-1"?>\n<log><trace>'
        + XES_EVENT.format("caf\xe9").encode("latin-1")
        + XES_EVENT.format("b").encode()
        + b"</trace></log>\n"
    )
    assert read_xes(str(path)).demos == [["caf\u00e9", "b"]]


def test_text_with_cr_only_line_endings(tmp_path: Path) -> None:
    path = tmp_path / "mac.txt"
    path.write_bytes(b"# old Mac\ra b c\rb a c\r\rc b a\r")
    source = read_text(str(path))
    assert source.demos == [list("abc"), list("bac"), list("cba")]
    assert source.lines == [2, 3, 5]
    mixed = tmp_path / "mixed.txt"
    mixed.write_bytes(b"a b c\r\nb a c\rc b a\nx\r")
    assert read_text(str(mixed)).lines == [1, 2, 3, 4]
    path.write_bytes(b"a b c\rb a \xff\r")
    with pytest.raises(DemoError, match=r"mac\.txt:2: not UTF-8 text \(byte 0xff at column 5\)"):
        read_text(str(path))
    path.write_bytes(b"a b c\rb a c\rc b a\r")
    assert run("learn", str(path)).stdout == "{{a b} c}\n"
    log = tmp_path / "mac.csv"  # the csv module reads lone CRs as line ends already
    log.write_bytes(b"case:concept:name,concept:name\rc1,a\rc1,b\rc2,b\rc2,a\r")
    assert read_csv(str(log)).event_lines == [[2, 3], [4, 5]]


def test_text_cr_only_error_names_the_right_line(tmp_path: Path) -> None:
    path = tmp_path / "mac.txt"
    path.write_bytes(b"a b c\rb a c\rc b b\r")
    result = run("learn", str(path))
    assert one_error_line(result) == (
        f"templan: error: {path}:3: position 2: repeated action 'b' (first at position 1)"
    )


@pytest.mark.parametrize(
    ("header", "what", "columns"),
    [
        ("case:concept:name,concept:name,concept:name", "activity", "2 and 3"),
        ("case:concept:name,concept:name,case:concept:name", "case id", "1 and 3"),
        ("case:concept:name,time:timestamp,concept:name,time:timestamp", "timestamp", "2 and 4"),
    ],
)
def test_csv_with_a_duplicate_column_name(
    tmp_path: Path, header: str, what: str, columns: str
) -> None:
    path = tmp_path / "log.csv"
    width = header.count(",") + 1
    path.write_text(header + "\n" + ",".join(["c1", "a", "1", "2"][:width]) + "\n")
    with pytest.raises(DemoError) as err:
        read_csv(str(path))
    name = {"activity": "concept:name", "case id": "case:concept:name"}.get(what, "time:timestamp")
    assert str(err.value) == (
        f"{path}:1: the header names the {what} column {name!r} twice (columns {columns});"
        " rename one of them"
    )


def test_csv_duplicate_of_an_unused_column_is_fine(tmp_path: Path) -> None:
    path = tmp_path / "log.csv"
    path.write_text("case:concept:name,concept:name,note,note\nc1,a,x,y\nc1,b,x,y\n")
    assert read_csv(str(path)).demos == [["a", "b"]]


@pytest.mark.parametrize(
    ("body", "expected"),
    [
        (
            "<trace>{a}<trace>{b}</trace></trace>",
            ":2: a <trace> inside a <trace>; XES puts every <trace> in the log",
        ),
        (
            "{z}<trace>{a}</trace>",
            ":2: an <event> directly under the <log>, outside any trace; XES puts every <event>"
            " in a trace",
        ),
        (
            "<trace><event>\n<string key='concept:name' value='a'/>{b}</event></trace>",
            ":4: an <event> inside an <event>; XES puts every <event> in a trace",
        ),
        (
            "<global scope='event'>{b}</global><trace>{a}</trace>",
            ":3: an <event> outside any trace; XES puts every <event> in a trace",
        ),
    ],
)
def test_xes_items_in_odd_places(tmp_path: Path, body: str, expected: str) -> None:
    path = tmp_path / "log.xes"
    events = {k: XES_EVENT.format(k) for k in "abz"}
    path.write_text(
        "<log>\n" + body.replace("{b}", "\n" + events["b"]).format(**events) + "\n</log>\n"
    )
    with pytest.raises(DemoError) as err:
        read_xes(str(path))
    assert str(err.value) == str(path) + expected


# -- JSON models and big numbers ------------------------------------------------------------------
def test_json_model_with_a_huge_integer(tmp_path: Path) -> None:
    for key, value in (("n_demos", "1" + "0" * 5000), ("version", "1" + "0" * 5000)):
        text = f'{{"format": "templan.tem", "{key}": {value}, "model": "<a b>"}}'
        with pytest.raises(ModelFormatError, match="an integer of 5,001 digits, far too large"):
            TEM.from_json(text)
        path = tmp_path / "model.json"
        path.write_text(text)
        assert one_error_line(run("show", str(path))) == (
            f"templan: error: {path}: an integer of 5,001 digits, far too large for a model file"
        )
    for data in (
        {"model": "<a b>", "n_demos": 10**5000},
        {"model": "<a b>", "version": -(10**5000)},
    ):
        with pytest.raises(ModelFormatError, match="an integer of 5001 digits"):
            TEM.from_dict(data)
    with pytest.raises(ModelFormatError, match=r"unknown key an integer of 5001 digits"):
        TEM.from_dict({10**5000: 1, "model": "a"})
    with pytest.raises(ModelFormatError, match="n_demos: expected a count from 0 to 2"):
        TEM.from_dict({"model": "<a b>", "n_demos": 2**63})


def exact_text(n: int) -> str:
    """`str(n)` with Python's digit limit lifted for this call only (the reference)."""
    old = sys.get_int_max_str_digits()
    sys.set_int_max_str_digits(0)
    try:
        return str(n)
    finally:
        sys.set_int_max_str_digits(old)


@pytest.mark.parametrize(
    "n",
    [0, 7, -7, 10**999, 10**1000 - 1, 10**1000, math.factorial(2000), -(2**100_000), 3**70_001],
    ids=lambda n: f"{'-' if n < 0 else ''}{n.bit_length()} bits",
)
def test_decimal_text_is_exact(n: int) -> None:
    limit = sys.get_int_max_str_digits()
    assert decimal_text(n) == exact_text(n)
    assert sys.get_int_max_str_digits() == limit


def test_short_count() -> None:
    assert short_count(10**30 - 1) == f"{10**30 - 1:,}"
    assert short_count(math.factorial(2000)) == "about 3.3 × 10^5735"  # noqa: RUF001
    assert short_count(2**100_000) == "about 1.0 × 10^30103"  # 9.99e30102 rounds up  # noqa: RUF001


def test_count_of_large_legitimate_models(tmp_path: Path) -> None:
    flat = tmp_path / "flat.tem"
    flat.write_text("[" + " ".join(f"a{i}" for i in range(2000)) + "]\n")
    n = 100_000
    chain = tmp_path / "chain.tem"
    chain.write_text("".join("{" + f"x{i} " for i in range(n)) + "z" + "}" * n + "\n")
    for path, expected in ((flat, math.factorial(2000)), (chain, 2 ** (n + 0))):
        assert run("count", str(path)).stdout == exact_text(expected) + "\n"
        data = run("count", "--json", str(path)).stdout
        assert f'"count": {exact_text(expected)}\n' in data
        shown = run("show", "--json", str(path)).stdout
        assert f'"count": {exact_text(expected)},\n' in shown
    assert "about 3.3 × 10^5735 valid plans" in run("explain", str(flat)).stdout  # noqa: RUF001
    assert run("plans", "--limit", "1", str(flat)).exit_code == 0
    domain = tmp_path / "flat.yaml"
    domain.write_text("actions:\n" + "".join(f"  a{i}: {{}}\n" for i in range(2000)))
    assert run("domain", "count", str(domain)).stdout == exact_text(math.factorial(2000)) + "\n"


def test_budget_error_with_a_huge_lower_bound() -> None:
    err = BudgetExceededError("count", states=5, max_states=5, lower_bound=math.factorial(2000))
    assert "at least about 10^5735 valid plans" in str(err)


# -- names and notation ---------------------------------------------------------------------------
def test_lone_surrogates_are_refused_where_names_are_validated(tmp_path: Path) -> None:
    with pytest.raises(DemoError, match="lone surrogate"):
        learn([["a", "\ud800"]])
    with pytest.raises(NotationError, match="lone surrogate"):
        parse("<a \udcff>")
    with pytest.raises(ModelFormatError, match="lone surrogate"):
        TEM.from_dict({"model": "<a \ud800>"})
    with pytest.raises(DomainError, match=r"^<string>:1:11: bad action name 'a\\ud800'"):
        load_domain('actions: {"a\\ud800": {}}\n')
    with pytest.raises(DomainError, match="lone surrogate"):
        Domain.from_dict({"actions": {"a": {"requires": ["\udc80"]}}})
    # A name from a command line in a non-UTF-8 locale arrives with surrogates.
    line = one_error_line(run("count", "<a \udcff>"))
    assert "lone surrogate" in line
    verdict = run("check", "<a b>", "a", "\udcff")  # a plan is judged, and printed escaped
    assert verdict.exit_code == 1 and "unknown action '\\udcff'" in verdict.stdout


INVISIBLE_NAMES = [
    ("gr\u200basp", 2, "U+200B ZERO WIDTH SPACE"),
    ("\u202egrasp", 0, "U+202E RIGHT-TO-LEFT OVERRIDE"),
    ("grasp\u2066", 5, "U+2066 LEFT-TO-RIGHT ISOLATE"),
    ("gr\ufeffasp", 2, "U+FEFF ZERO WIDTH NO-BREAK SPACE"),
    ("gra\u00adsp", 3, "U+00AD SOFT HYPHEN"),
    ("grasp\x00", 5, "U+0000 (a control character)"),
    ("gr\x7fasp", 2, "U+007F (a control character)"),
    ("gr\u200dasp", 2, "U+200D ZERO WIDTH JOINER"),  # a joiner between ASCII letters
    ("grasp\U000e0041", 5, "U+E0041 TAG LATIN CAPITAL LETTER A"),
]


@pytest.mark.parametrize(("name", "at", "character"), INVISIBLE_NAMES)
def test_invisible_characters_in_names_are_refused(
    tmp_path: Path, name: str, at: int, character: str
) -> None:
    # 'grasp' and 'gr\u200basp' print alike: two actions no one can tell apart.
    why = re.escape(f"it holds {character} at character {at}, an invisible character")
    with pytest.raises(DemoError, match=r"demo 1, position 1: bad action name .*" + why):
        learn([["lift", name, "grasp"]])
    with pytest.raises(NotationError, match=why) as err:
        parse(f"<lift {name}>")
    assert err.value.position == 6 + at
    with pytest.raises(DomainError, match=r"^<domain>: actions\..*: bad action name .*" + why):
        Domain.from_dict({"actions": {name: {}, "lift": {}}})
    with pytest.raises(DomainError, match=r"bad name .* in requires of 'lift' .*" + why):
        Domain.from_dict({"actions": {"lift": {"requires": [name]}}, "initial": ["x"]})
    path = tmp_path / "demos.txt"
    path.write_text(f"lift {name}\n{name} lift\n", encoding="utf-8")
    line = one_error_line(run("learn", str(path)))
    assert f"demos.txt:1: position 1: bad action name {templan.errors.short_repr(name)}" in line
    assert character in line and "--sanitize" in line
    assert (
        run("learn", str(path), "--sanitize").stdout.strip()
        == "{lift " + (name[:at] + "_" + name[at + 1 :]) + "}"
    )


def test_joiners_inside_words_of_scripts_that_need_them_are_names() -> None:
    persian = "\u0645\u06cc\u200c\u062e\u0648\u0627\u0647\u0645"  # a ZWNJ inside a word
    family = "\U0001f468\u200d\U0001f469\u200d\U0001f467"  # an emoji ZWJ sequence
    model = learn([[persian, family, "b"], ["b", family, persian]])
    assert set(model.actions) == {persian, family, "b"} and parse(str(model)) == model
    assert Domain.from_dict({"actions": {persian: {}, family: {"after": [persian]}}}).count() == 1


def test_a_domain_file_with_an_invisible_character_names_the_line(tmp_path: Path) -> None:
    path = tmp_path / "d.yaml"
    path.write_text("actions:\n  grasp: {}\n  gr\u200basp: {}\n", encoding="utf-8")
    line = one_error_line(run("domain", "count", str(path)))
    assert line.startswith(f"templan: error: {path}:3:3: bad action name 'gr\\u200basp'")
    # the key path of a dict escapes the character too, so it cannot turn the line around
    with pytest.raises(DomainError, match=r"^<domain>: actions\.a\\u202e: "):
        Domain.from_dict({"actions": {"a\u202e": {}}})


@pytest.mark.parametrize(
    ("text", "reason", "position"),
    [
        ("<a,,b>", "empty name between commas", 3),
        ("<a, ,b>", "empty name between commas", 4),
        ("<,a b>", "',' with no name before it", 1),
        ("<a b,>", "',' with no name after it", 4),
        ("a,", "',' with no name after it", 1),
        (",a", "',' with no name before it", 0),
        ("{a [b,,c]}", "empty name between commas", 6),
    ],
)
def test_commas_separate_two_names(text: str, reason: str, position: int) -> None:
    for compact in (False, True):
        with pytest.raises(NotationError) as err:
            parse(text.replace(" ", "") if compact else text, compact=compact)
        assert err.value.reason == reason
        if not compact:
            assert err.value.position == position
    assert str(parse("<a,b , {c,d}>")) == "<a b {c d}>"


def test_names_starting_with_a_hash_are_refused(tmp_path: Path) -> None:
    with pytest.raises(DemoError, match=r"position 1: bad action name '#b' \(a name cannot start"):
        learn([["a", "#b"]])
    assert str(learn([["a", "b#1"]])) == "<a b#1>"
    with pytest.raises(NotationError, match="cannot start with '#'"):
        parse("<a #b>")
    with pytest.raises(DomainError, match="bad action name '#b'"):
        load_domain('actions: {a: {}, "#b": {}}\n')
    log = tmp_path / "log.csv"
    log.write_text("case:concept:name,concept:name\nc1,#1\nc1,#2\n")
    line = one_error_line(run("learn", str(log)))
    assert "bad action name '#1' (a name cannot start with '#'" in line
    assert "--sanitize replaces them by '_'" in line
    assert run("learn", "--sanitize", str(log)).stdout == "<_1 _2>\n"


def test_a_notation_file_that_starts_like_json(tmp_path: Path) -> None:
    model = learn([['"a', "b"], ["b", '"a']])
    assert str(model) == '{"a b}'
    path = tmp_path / "quoted.tem"
    path.write_text(str(model) + "\n")
    assert read_model(str(path)).model == model
    assert run("count", "-", input=str(model) + "\n").stdout == "2\n"
    broken = tmp_path / "broken"
    broken.write_text('{"format": "templan.tem", "model": "<a b>"')
    assert "not valid JSON" in one_error_line(run("count", str(broken)))


NAME = st.text(
    st.characters(blacklist_categories=("Cs",), blacklist_characters="<>{}[],"),
    min_size=1,
    max_size=4,
).filter(
    lambda a: a[0] != "#" and not any(c.isspace() for c in a) and invisible(a) is None
)  # every name templan accepts: no whitespace, no invisible character


@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.lists(NAME, min_size=1, max_size=6, unique=True), st.randoms(use_true_random=False))
def test_what_templan_prints_it_reads_back(names: list[str], rng: random.Random) -> None:
    """Notation (file and stdin) and demo lines written by templan read back unchanged."""
    other = names[:]
    rng.shuffle(other)
    model = learn([names, other])
    text = str(model)
    assert read_model(text).model == model if _BRACKETS & set(text) else True
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "model.tem"
        path.write_text(text + "\n", encoding="utf-8")
        assert read_model(str(path)).model == model
        demos = Path(tmp) / "demos.txt"
        demos.write_text(
            "".join(" ".join(d) + "\n" for d in model.teaching_set()), encoding="utf-8"
        )
        assert learn(read_text(str(demos)).demos) == model
    result = run("count", "-", input=text + "\n")
    assert result.exit_code == 0 and result.stdout == f"{model.count()}\n"


def test_right_nested_s_groups_parse_in_linear_time() -> None:
    n = 100_000
    nested = "".join(f"<a{i} " for i in range(n)) + "z" + ">" * n
    flat = "<" + " ".join(f"a{i}" for i in range(n)) + " z>"

    def best(text: str) -> float:
        times = []
        for _ in range(2):
            start = time.perf_counter()
            model = parse(text)
            times.append(time.perf_counter() - start)
        assert len(model.actions) == n + 1 and model.count() == 1
        return min(times)

    assert str(parse(nested)) == flat
    # Nested text is twice as long and opens n groups: a few times the flat cost,
    # not the ~n/2 copies of the old merge (minutes at this size).
    assert best(nested) < 10 * best(flat)


# -- files written by the command line -------------------------------------------------------------
DEMOS = "a b c\nb a c\n"
MODEL_JSON = TEM.to_json(learn([list("abc"), list("bac")]))


def leftovers(directory: Path) -> list[str]:
    """Temporary files left beside the outputs."""
    return sorted(p.name for p in directory.iterdir() if p.name.endswith(".tmp"))


@pytest.fixture
def demos(tmp_path: Path) -> Path:
    path = tmp_path / "demos.txt"
    path.write_text(DEMOS)
    return path


@pytest.mark.parametrize(
    "command",
    [
        ["learn", "{demos}", "-o", "{out}"],
        ["draw", "{model}", "-o", "{out}", "--format", "svg"],
        ["check", "{model}", "{log}", "--report", "{out}"],
    ],
)
def test_outputs_follow_symlinks_and_keep_the_mode(
    tmp_path: Path, demos: Path, command: list[str]
) -> None:
    model = tmp_path / "model.json"
    model.write_text(MODEL_JSON)
    log = tmp_path / "log.csv"
    log.write_text("case:concept:name,concept:name\nc1,a\nc1,b\nc1,c\n")
    target = tmp_path / "real" / "out.json"
    target.parent.mkdir()
    target.write_text("old\n")
    target.chmod(0o600)
    link = tmp_path / "link.json"
    link.symlink_to(target)
    names = {"demos": str(demos), "model": str(model), "log": str(log), "out": str(link)}
    result = run(*(part.format(**names) for part in command))
    assert result.exit_code == 0, result.stderr
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert target.read_text() not in ("old\n", "")
    assert stat.S_IMODE(target.stat().st_mode) == 0o600
    assert leftovers(tmp_path) == leftovers(target.parent) == []


def test_outputs_keep_hard_links(tmp_path: Path, demos: Path) -> None:
    out = tmp_path / "model.json"
    out.write_text("old\n")
    other = tmp_path / "other-name.json"
    os.link(out, other)
    assert run("learn", str(demos), "-o", str(out)).exit_code == 0
    assert other.read_text() == out.read_text() == MODEL_JSON + "\n"
    assert os.path.samefile(out, other)


def test_outputs_write_through_a_fifo(tmp_path: Path, demos: Path) -> None:
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got: list[bytes] = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()))
    reader.start()
    try:
        result = run("learn", str(demos), "-o", str(fifo))
    finally:
        reader.join(timeout=30)
    assert result.exit_code == 0, result.stderr
    assert got == [(MODEL_JSON + "\n").encode()]
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert leftovers(tmp_path) == []


@pytest.mark.parametrize(
    ("text", "expected"),
    [("<{a b} c>\n", "2"), ("actions:\n  a: {}\n  b: {after: [a]}\n", "2")],
    ids=["notation", "domain"],
)
def test_a_model_read_from_a_fifo(tmp_path: Path, text: str, expected: str) -> None:
    # templan count <(templan learn ...): the model is a pipe, not a regular
    # file, and can be read only once (it used to be "no such file").
    fifo = tmp_path / "model"
    os.mkfifo(fifo)
    writer = threading.Thread(target=lambda: fifo.write_text(text), daemon=True)
    writer.start()
    try:
        result = run("count", str(fifo))
    finally:
        # Never blocks, and frees a writer still waiting for a reader.
        fd = os.open(fifo, os.O_RDONLY | os.O_NONBLOCK)
        try:
            writer.join(timeout=30)
        finally:
            os.close(fd)
    assert result.exit_code == 0, result.stderr
    assert result.stdout == expected + "\n"


def test_an_empty_device_as_a_model_is_an_empty_file() -> None:
    assert one_error_line(run("count", os.devnull)) == (
        f"templan: error: {os.devnull}: the file is empty (expected a model)"
    )


def test_a_limit_beyond_sys_maxsize_is_no_limit() -> None:
    # itertools.islice refuses a stop above sys.maxsize: it was an internal error.
    huge = str(10**30)
    assert run("plans", "<{a b} c>", "--limit", huge).stdout == "a b c\nb a c\n"
    assert len(run("domain", "plans", "tea", "--limit", huge).stdout.splitlines()) == 24
    assert len(list(load_domain("tea").plans(limit=10**30))) == 24


@pytest.mark.parametrize("sampler", [parse("<{a b} c>"), load_domain("tea")], ids=["TEM", "Domain"])
def test_sample_with_a_seed_for_the_generator(sampler: TEM | Domain) -> None:
    # model.sample(7): "'int' object has no attribute 'random'" from deep inside.
    with pytest.raises(TypeError, match=r"takes a random\.Random, such as random\.Random\(7\)"):
        sampler.sample(7)  # type: ignore[arg-type]
    assert sampler.sample(random.Random(7)) == sampler.sample(random.Random(7))


@pytest.mark.parametrize("command", [["check", "<{a b} c>"], ["domain", "validate", "tea"]])
def test_plans_on_stdin_that_are_not_utf8_are_bad_input(command: list[str]) -> None:
    # They were judged as plans of actions named with surrogates (exit 1).
    result = run(*command, "-", input=b"a b c\n\xff\xfe c\n")
    assert one_error_line(result) == (
        "templan: error: <stdin>:2: not UTF-8 text (byte 0xff at column 1)"
    )


def test_plans_on_stdin_get_the_verdict_of_one_plan() -> None:
    # The missing actions share one line, as for a plan given as words.
    result = run("check", "<{a b} c>", "-", input="a b c\nb\n")
    assert result.exit_code == 1
    assert result.stdout == "<stdin>:1: OK\n<stdin>:2: missing 2 actions: 'a', 'c'\n"
    assert run("check", "<{a b} c>", "b").stdout == "missing 2 actions: 'a', 'c'\n"


def test_a_full_device_names_the_file() -> None:
    # Linux's /dev/full answers every write with ENOSPC.
    line = one_error_line(run("draw", "<a b>", "-o", "/dev/full", "--format", "svg"))
    assert line == "templan: error: /dev/full: cannot write it: No space left on device"
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)


def test_a_full_disk_names_the_file_and_keeps_the_old_one(
    tmp_path: Path, demos: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "model.json"
    out.write_text("old\n")

    def full(fd: int, data: object) -> int:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "write", full)
    line = one_error_line(run("learn", str(demos), "-o", str(out)))
    assert line == f"templan: error: {out}: cannot write it: No space left on device"
    assert out.read_text() == "old\n" and leftovers(tmp_path) == []


def test_error_names_the_users_path_not_the_temporary_file(demos: Path) -> None:
    line = one_error_line(run("learn", str(demos), "-o", "/nonexistent/model.json"))
    assert line == (
        "templan: error: /nonexistent/model.json: cannot write it: the folder /nonexistent "
        "does not exist"
    )


def test_fsync_comes_before_the_rename(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    calls: list[str] = []
    real_fsync, real_replace = os.fsync, os.replace
    monkeypatch.setattr(os, "fsync", lambda fd: (calls.append("fsync"), real_fsync(fd))[1])
    monkeypatch.setattr(
        os, "replace", lambda a, b: (calls.append("replace"), real_replace(a, b))[1]
    )
    write_text(tmp_path / "out.txt", "data")
    assert calls[:2] == ["fsync", "replace"]
    assert (tmp_path / "out.txt").read_text() == "data"


def test_an_interrupted_write_leaves_no_temporary_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "out.txt"
    out.write_text("old")

    def interrupted(fd: int, data: object) -> None:
        raise KeyboardInterrupt  # what SIGINT does

    monkeypatch.setattr(templan._io, "_write_all", interrupted)
    with pytest.raises(KeyboardInterrupt):
        write_text(out, "new")
    assert out.read_text() == "old" and leftovers(tmp_path) == []


def _run_python(script: str) -> subprocess.CompletedProcess[str]:
    """Run `script` in a fresh interpreter that imports this checkout's templan."""
    return subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )


@pytest.mark.parametrize("signame", ["SIGTERM", "SIGHUP"])
def test_a_terminating_signal_removes_the_temporary_file(tmp_path: Path, signame: str) -> None:
    out = tmp_path / "out.txt"
    out.write_text("old")
    # The default disposition, whatever the caller's (nohup makes SIGHUP ignored).
    script = f"""
import os, signal, templan._io as io
signal.signal(signal.{signame}, signal.SIG_DFL)
def write_all(fd, data):
    os.write(fd, data[:3])
    os.kill(os.getpid(), signal.{signame})  # arrives in the middle of the write
    os.write(fd, data[3:])
io._write_all = write_all
io.write_text({str(out)!r}, "new content")
print("not reached")
"""
    child = _run_python(script)
    assert child.returncode == -getattr(signal, signame), child.stderr
    assert "not reached" not in child.stdout
    assert out.read_text() == "old" and leftovers(tmp_path) == []


def test_an_ignored_signal_stays_ignored_and_the_write_completes(tmp_path: Path) -> None:
    """Under nohup SIGHUP is ignored: the write must not install a handler that ends it."""
    out = tmp_path / "out.txt"
    out.write_text("old")
    script = f"""
import os, signal, templan._io as io
signal.signal(signal.SIGHUP, signal.SIG_IGN)
def write_all(fd, data):
    os.write(fd, data[:3])
    os.kill(os.getpid(), signal.SIGHUP)
    os.write(fd, data[3:])
io._write_all = write_all
io.write_text({str(out)!r}, "new content")
assert signal.getsignal(signal.SIGHUP) is signal.SIG_IGN
print("reached")
"""
    child = _run_python(script)
    assert child.returncode == 0, child.stderr
    assert "reached" in child.stdout
    assert out.read_text() == "new content" and leftovers(tmp_path) == []


def test_commands_refuse_to_overwrite_their_inputs(tmp_path: Path, demos: Path) -> None:
    model = tmp_path / "model.json"
    model.write_text(MODEL_JSON)
    log = tmp_path / "log.csv"
    log.write_text("case:concept:name,concept:name\nc1,a\nc1,b\nc1,c\n")
    link = tmp_path / "link.csv"
    link.symlink_to(log)
    hard = tmp_path / "hard.json"
    os.link(model, hard)
    cases = [
        (["check", str(model), str(log), "--report", str(log)], log),
        (["check", str(model), str(log), "--report", str(link)], log),
        (["check", str(model), str(log), "--report", str(hard)], model),
        (["draw", str(model), "-o", str(model)], model),
        (["draw", str(model), "-o", str(hard)], model),
        (["teach", "--interactive", str(demos), "-o", str(demos)], demos),
        (["learn", str(demos), "-o", str(demos)], demos),
        (["experiment", "--target", str(demos), "--plot", str(demos), "--runs", "1"], demos),
    ]
    before = {p: p.read_bytes() for p in (model, log, demos)}
    for command, victim in cases:
        line = one_error_line(run(*command, input="q\n"))
        assert "would overwrite" in line and "an input of this command" in line, line
        assert str(victim) in line or "itself" in line, line
        assert {p: p.read_bytes() for p in before} == before, command
    assert leftovers(tmp_path) == []


def test_active_save_uses_a_unique_temporary_file(tmp_path: Path) -> None:
    target = tmp_path / "model.json"
    mine = tmp_path / "model.json.tmp"
    mine.write_text("the user's own file")
    models = [learn([list("abcd"), list("dcba")]), learn([list("abcd"), list("badc")])]
    errors: list[BaseException] = []

    def save(model: TEM) -> None:
        try:
            for _ in range(30):
                _save(model, target, False)
        except BaseException as err:  # pragma: no cover - the failure this test is about
            errors.append(err)

    threads = [threading.Thread(target=save, args=(m,)) for m in models]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    assert TEM.from_json(target.read_text()) in models
    assert mine.read_text() == "the user's own file"
    assert leftovers(tmp_path) == ["model.json.tmp"]


def test_long_names_in_messages_are_shortened(tmp_path: Path) -> None:
    huge = "x" * 1_000_000
    for command in (["next", "<a b>", huge], ["count", f"<a {huge} {huge}>"]):
        line = one_error_line(run(*command))
        assert len(line) < 1100 and "xxx...xxx" in line, len(line)
    verdict = run("check", "<a b>", "a", huge)
    assert verdict.exit_code == 1 and len(verdict.stdout) < 1000
    path = tmp_path / "demos.txt"
    path.write_text(f"a {huge}\n{huge} a {huge}\n")
    assert len(one_error_line(run("learn", str(path)))) < 1100
    with pytest.raises(DemoError) as err:
        learn([["a", huge], [huge, "b"]])
    assert len(str(err.value)) < 300
    with pytest.raises(DomainError) as domain_err:
        load_domain(f"actions: {{a: {{after: [{huge}]}}}}\n")
    assert len(str(domain_err.value)) < 300


# -- threads ------------------------------------------------------------------------------------
def test_add_from_two_threads_loses_nothing() -> None:
    rng = random.Random(16)
    names = [f"a{i}" for i in range(300)]
    # Demos that keep some groups: blocks of 10 shuffled inside, the blocks shuffled.
    blocks = [names[i : i + 10] for i in range(0, 300, 10)]

    def demo() -> list[str]:
        order = blocks[:]
        rng.shuffle(order)
        return [a for block in order for a in rng.sample(block, len(block))]

    old = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)  # switch threads as often as possible
    try:
        for _ in range(5):
            work = [[demo() for _ in range(10)] for _ in range(2)]
            model = learn([names])
            barrier = threading.Barrier(2)

            def add_all(
                demos: list[list[str]], model: TEM = model, barrier: threading.Barrier = barrier
            ) -> None:
                barrier.wait()
                for d in demos:
                    model.add(d)

            threads = [threading.Thread(target=add_all, args=(w,)) for w in work]
            for t in threads:
                t.start()
            for t in threads:
                t.join()
            assert model.n_demos == 21
            expected = learn([names, *work[0], *work[1]])
            assert model == expected and str(model) == str(expected)
            for d in work[0] + work[1]:
                assert model.accepts(d)
            model._check()
    finally:
        sys.setswitchinterval(old)


def test_the_library_draw_writes_safely_too(tmp_path: Path) -> None:
    target = tmp_path / "picture.svg"
    target.write_text("old")
    target.chmod(0o640)
    link = tmp_path / "link.svg"
    link.symlink_to(target)
    templan.draw(parse("<a b>"), link)
    assert link.is_symlink() and "<svg" in target.read_text()
    assert stat.S_IMODE(target.stat().st_mode) == 0o640 and leftovers(tmp_path) == []


@pytest.mark.parametrize("encoder", [True, False], ids=["stdlib encoder", "swap tokens"])
def test_dumps_json_writes_big_integers_exactly(
    encoder: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(templan._numbers, "_EXACT_ENCODER", encoder)
    shared = {"c": 10**5000}
    cases: list[object] = [
        2**20000,
        [1, 2**20000],
        {"a": [1, {"b": 2**20000}], "d": (3, -(2**30000))},
        {"x": 1, "y": [[], {}]},
        {"s": [shared] * 3, "t": shared},  # a shared dict: copied once, written four times
        {"a": "@templan-int-0@0@templan-int-0@", "b": 10**5000},  # holds the marker itself
        [[[[[10**4400]]]]],
    ]
    for data in cases:
        expected = exact_json(data)
        assert dumps_json(data, indent=2, ensure_ascii=False) == expected
    assert shared == {"c": 10**5000}  # the input is not changed
    with pytest.raises(ValueError, match="Out of range float"):
        dumps_json({"a": float("nan")}, allow_nan=False)


def exact_json(data: object) -> str:
    old = sys.get_int_max_str_digits()
    sys.set_int_max_str_digits(0)
    try:
        return json.dumps(data, indent=2, ensure_ascii=False)
    finally:
        sys.set_int_max_str_digits(old)


@pytest.mark.parametrize("function", ["question_bound", "confirmation_questions"])
def test_question_counts_want_a_model(function: str) -> None:
    from templan import active

    with pytest.raises(TypeError, match=rf"{function}\(\) takes a templan.TEM, not NoneType"):
        getattr(active, function)(None)
    with pytest.raises(TypeError, match="not str"):
        getattr(active, function)("<a b>")
