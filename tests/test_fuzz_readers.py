"""Fuzzing every reader (issue 16): only TemplanError escapes, and nothing changes.

Each test draws inputs built from the pieces that broke the readers before
(brackets and commas, ``#``, lone surrogates, YAML anchors, tags and deep
nesting, CR line ends, bad UTF-8, duplicate CSV columns, misplaced XES
elements, odd encodings, corrupt gzip, huge integers) mixed with plain
noise, feeds them to the public reader, and checks that

- the reader answers or raises a :class:`~templan.TemplanError` subclass,
  nothing else (no ``ValueError``, ``KeyError``, ``RecursionError``,
  ``zlib.error``, ``UnicodeError``, ``LookupError`` ...);
- nothing changed: the input file, the files beside it, the interpreter's
  process-wide settings (the int-to-str digit limit, the recursion limit,
  the garbage collector, the decimal context, signal handlers, the
  working directory), and a model that a rejected demo was added to.

The example counts are bounded so that the whole file runs in well under
30 s on the CI machine; ``pytest tests/test_fuzz_readers.py
--hypothesis-show-statistics`` reports how many inputs each test tried.
"""

from __future__ import annotations

import decimal
import gc
import gzip
import json
import os
import signal
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from templan import TEM, TemplanError, learn, parse
from templan.domain import Domain, load_domain
from templan.readers import iter_demos, read_csv, read_model, read_text, read_xes

FUZZ = settings(
    max_examples=150,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)


def process_state() -> tuple[Any, ...]:
    """What a reader must leave as it found it (process-wide settings)."""
    handlers = tuple(
        signal.getsignal(getattr(signal, name))
        for name in ("SIGINT", "SIGTERM", "SIGHUP")
        if hasattr(signal, name)
    )
    return (
        sys.get_int_max_str_digits(),
        sys.getrecursionlimit(),
        gc.isenabled(),
        repr(decimal.getcontext()),
        handlers,
        os.getcwd(),
    )


@pytest.fixture(scope="module")
def workdir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("fuzz")


def judge(call: Callable[[], Any]) -> Any:
    """Run `call`; a TemplanError is fine, any other exception fails the test.

    Returns the result, or None when the input was rejected.
    """
    before = process_state()
    try:
        result = call()
    except TemplanError:
        result = None
    assert process_state() == before
    return result


def feed(workdir: Path, name: str, data: bytes, call: Callable[[str], Any]) -> Any:
    """Write `data` to `name` in `workdir`, run the reader on it, check nothing changed."""
    path = workdir / name
    path.write_bytes(data)
    listing = sorted(os.listdir(workdir))
    result = judge(lambda: call(str(path)))
    assert path.read_bytes() == data
    assert sorted(os.listdir(workdir)) == listing
    return result


def pieces(*parts: str | bytes) -> st.SearchStrategy[Any]:
    """Concatenations of `parts` and a little noise."""
    if isinstance(parts[0], bytes):
        noise: st.SearchStrategy[Any] = st.binary(max_size=3)
        join: Callable[[list[Any]], Any] = b"".join
    else:
        noise = st.text(max_size=3)
        join = "".join
    return st.lists(st.sampled_from(parts) | noise, max_size=25).map(join)


# -- notation -------------------------------------------------------------------------------------
NOTATION = pieces(
    "<", ">", "{", "}", "[", "]", ",", " ", "  ", "\n", "a", "b", "c", "ab", "#", "#a",
    "\ud800", '"', '{"', "é", "\t", "<a <b <c d>>>",
)  # fmt: skip


@FUZZ
@given(NOTATION, st.booleans())
def test_parse(text: str, compact: bool) -> None:
    model = judge(lambda: parse(text, compact=compact))
    if model is not None:
        model._check()
        assert parse(str(model)) == model  # what it prints, it reads


@FUZZ
@given(NOTATION)
def test_read_model_notation_file(workdir: Path, text: str) -> None:
    data = text.encode("utf-8", "surrogatepass")
    source = feed(workdir, "model.tem", data, read_model)
    if source is not None:
        source.model._check()


# -- JSON -----------------------------------------------------------------------------------------
def huge(digits: int) -> int:
    """An integer too long for ``str()`` (|digits| > 4300) or 2**63."""
    if digits == 63:
        return 2**63
    return 10 ** abs(digits) * (1 if digits > 0 else -1)


JSON_VALUES = st.recursive(
    st.none()
    | st.booleans()
    | st.integers()
    | st.sampled_from([5000, -5000, 63]).map(huge)
    | st.text(max_size=8)
    | st.sampled_from(["<a b>", "{a b}", "<a,,b>", "templan.tem", "#a", "\ud800"]),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=4), inner),
    max_leaves=6,
)
MODEL_DICTS = st.dictionaries(
    st.sampled_from(["format", "version", "actions", "model", "n_demos", "x"]), JSON_VALUES
)


def json_text(data: object) -> str:
    old = sys.get_int_max_str_digits()
    sys.set_int_max_str_digits(0)  # the reference writer; restored at once
    try:
        return json.dumps(data)
    finally:
        sys.set_int_max_str_digits(old)


@FUZZ
@given(MODEL_DICTS)
def test_model_from_dict_and_json(data: dict[str, Any]) -> None:
    for model in (
        judge(lambda: TEM.from_dict(data)),
        judge(lambda: TEM.from_json(json_text(data))),
    ):
        if model is not None and model.actions:
            model._check()


@FUZZ
@given(
    MODEL_DICTS.map(json_text)
    | pieces('{"', '"model"', ":", '"<a b>"', ",", "}", "[", "]", "1" * 30, "0" * 5000, "{" * 50)
)
def test_read_model_json_file(workdir: Path, text: str) -> None:
    feed(workdir, "model.json", text.encode("utf-8", "surrogatepass"), read_model)
    feed(workdir, "model.txt", text.encode("utf-8", "surrogatepass"), read_model)


# -- YAML domains ----------------------------------------------------------------------------------
YAML = pieces(
    "actions:", "actions: {a: {}, b: {after: [a]}}\n", " {", "}", "[", "]", "a:", "b:",
    "after:", "requires:", "adds:", "initial:", "goal:", "model:", " <a b>", "demonstrations:",
    "- ", "\n", "  ", "&x ", "*x", "<<: *x", "!!int ", "!!bool ", "!!timestamp ", "!!float ",
    "!!str ", "!!map ", "!!python/object:os.system ", "!foo ", "2024-13-45", "'q'",
    '"\\ud800"', "---\n", "? ", ": ", ",", "\t", "\x07", "~", "null", "1e999", "0x1F",
    "1" * 5000, "[" * 120, "]" * 120, "#", "#a", "%YAML 1.1\n",
)  # fmt: skip


@FUZZ
@given(YAML)
def test_load_domain(workdir: Path, text: str) -> None:
    domain = judge(lambda: load_domain(text + "\n"))
    if domain is not None:
        domain.model._check()
    feed(workdir, "domain.yaml", text.encode("utf-8", "surrogatepass"), read_model)


DOMAIN_DICTS = st.dictionaries(
    st.sampled_from(["actions", "initial", "goal", "model", "demonstrations", "name", "x"]),
    JSON_VALUES
    | st.dictionaries(
        st.sampled_from(["a", "b", "#c", "d e"]),
        st.none()
        | st.dictionaries(
            st.sampled_from(["after", "requires", "adds", "deletes", "description", "y"]),
            JSON_VALUES,
        ),
    ),
)


@FUZZ
@given(DOMAIN_DICTS)
def test_domain_from_dict(data: dict[str, Any]) -> None:
    domain = judge(lambda: Domain.from_dict(data))
    if domain is not None:
        domain.model._check()


# -- demonstrations: text, CSV, XES, gzip ------------------------------------------------------
TEXT = pieces(
    b"a", b"b", b"c", b" ", b",", b"\r", b"\n", b"\r\n", b"#", b"# c\n", b"\xff", b"\xef\xbb\xbf",
    b"a b c\n", b"c b a\n", b"\x00", b"\xed\xa0\x80",
)  # fmt: skip
CSV = pieces(
    b"case:concept:name", b"concept:name", b"time:timestamp", b"lifecycle:transition", b",",
    b";", b"\t", b"\n", b"\r", b"\r\n", b'"', b"c1", b"c2", b"a", b"b", b"2024-01-01",
    b"2024-13-45", b"1.5", b"complete", b"start", b"\xff", b"\x00",
    b"case:concept:name,concept:name\n", b"c1,a\n", b"c1,b\n", b"c2,b\n",
)  # fmt: skip
XES = pieces(
    b"<log>", b"</log>", b"<trace>", b"</trace>", b"<event>", b"</event>", b"\n",
    b'<string key="concept:name" value="a"/>', b'<string key="concept:name" value="b"/>',
    b'<date key="time:timestamp" value="2024-01-01"/>', b'<date key="time:timestamp" value="x"/>',
    b'<string key="lifecycle:transition" value="start"/>',
    b'<?xml version="1.0" encoding="bogus"?>', b'<?xml version="1.0" encoding="utf-7"?>',
    b'<?xml version="1.0" encoding="big5"?>', b'<?xml version="1.0" encoding="idna"?>',
    b'<?xml version="1.0" encoding="latin-1"?>', b"<global scope='event'>", b"</global>",
    b"&", b"<!DOCTYPE log [<!ENTITY e 'lol'>]>", b"&e;", b"\xff",
)  # fmt: skip


def add_each(demos: list[list[str]]) -> None:
    """Add every demo to a model; a rejected one leaves the model exactly as it was."""
    model = learn([["a", "b", "c"]])
    for demo in demos:
        text, n = str(model), model.n_demos
        try:
            model.add(demo)
        except TemplanError:
            assert (str(model), model.n_demos) == (text, n)
        model._check()


@FUZZ
@given(TEXT, st.booleans())
def test_read_text(workdir: Path, data: bytes, compact: bool) -> None:
    source = feed(workdir, "demos.txt", data, lambda p: read_text(p, compact=compact))
    if source is not None:
        add_each(source.demos)
        streamed = feed(workdir, "demos.txt", data, lambda p: list(iter_demos(p, compact=compact)))
        assert [r.demo for r in streamed] == source.demos


@FUZZ
@given(CSV, st.booleans())
def test_read_csv(workdir: Path, data: bytes, sanitize: bool) -> None:
    source = feed(workdir, "log.csv", data, lambda p: read_csv(p, sanitize=sanitize))
    streamed = feed(workdir, "log.csv", data, lambda p: list(iter_demos(p, sanitize=sanitize)))
    if source is not None:
        add_each(source.demos)
        if streamed is not None:
            assert sorted(r.demo for r in streamed) == sorted(source.demos)


@FUZZ
@given(XES, st.sampled_from([None, "complete"]))
def test_read_xes(workdir: Path, data: bytes, lifecycle: str | None) -> None:
    source = feed(workdir, "log.xes", data, lambda p: read_xes(p, lifecycle=lifecycle))
    if source is not None:
        add_each(source.demos)


@FUZZ
@given(
    st.sampled_from(["demos.txt.gz", "log.csv.gz", "log.xes.gz", "model.tem.gz"]),
    TEXT | CSV | XES,
    st.integers(min_value=0, max_value=200),
    st.integers(min_value=0, max_value=255),
    st.integers(min_value=0, max_value=300),
)
def test_read_gzip(workdir: Path, name: str, data: bytes, at: int, flip: int, cut: int) -> None:
    packed = bytearray(gzip.compress(data, mtime=0))
    if packed:
        packed[at % len(packed)] ^= flip  # corrupt one byte (or none, flip 0)
    packed = packed[: max(cut, 10)] if cut < len(packed) else packed  # maybe truncate
    reader: Callable[[str], Any] = read_model if name == "model.tem.gz" else read_demo_list
    feed(workdir, name, bytes(packed), reader)


def read_demo_list(path: str) -> list[Any]:
    return list(iter_demos(path))
