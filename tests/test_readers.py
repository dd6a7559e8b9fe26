"""templan.readers: demo text, CSV and XES event logs, model inputs."""

from __future__ import annotations

import csv
import gzip
import io
import random
import sys
from datetime import datetime, timedelta, timezone
from pathlib import Path
from xml.sax.saxutils import quoteattr

import pytest
from hypothesis import given
from hypothesis import strategies as st

import templan
from templan.errors import DemoError, ModelFormatError, NotationError
from templan.readers import (
    DemoRecord,
    DemoSource,
    guess_format,
    iter_csv,
    iter_demos,
    iter_text,
    iter_xes,
    parse_timestamp,
    read_csv,
    read_demo_file,
    read_demo_lines,
    read_demos,
    read_model,
    read_text,
    read_xes,
)

from strategies import models_with_demos

DATA = Path(__file__).parent / "data" / "cli"
KITTING = [
    ["fetch_tray", "pick_bolt", "pick_nut", "pick_washer", "scan", "seal", "ship"],
    ["fetch_tray", "pick_washer", "pick_bolt", "pick_nut", "seal", "scan", "ship"],
    ["fetch_tray", "pick_nut", "pick_washer", "pick_bolt", "scan", "seal", "ship"],
]
KITTING_MODEL = "<fetch_tray [pick_bolt pick_nut pick_washer] {scan seal} ship>"


def write(tmp_path: Path, name: str, text: str | bytes) -> str:
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return str(path)


# -- text -----------------------------------------------------------------------------------------
def test_text_fixture_comments_commas_blank_lines() -> None:
    source = read_text(str(DATA / "kitting.txt"))
    assert source.demos == KITTING
    assert source.lines == [2, 3, 5]
    assert source.cases is None and source.event_lines is None
    assert len(source) == 3 and list(source) == KITTING
    assert str(templan.learn(source)) == KITTING_MODEL


def test_text_compact() -> None:
    source = read_text(str(DATA / "series1_compact.txt"), compact=True)
    assert source.demos[0] == list("abcdefghijkl")
    assert templan.learn(source).notation(compact=True) == "{<[abcd]efg>{hij<kl>}}"


def test_read_demo_lines_and_read_demo_file_keep_working(tmp_path: Path) -> None:
    assert list(read_demo_lines(["x y # c", "  ", "y,x"])) == [(1, ["x", "y"]), (3, ["y", "x"])]
    path = write(tmp_path, "d.txt", "a b\nb a\n")
    assert read_demo_file(path) == [["a", "b"], ["b", "a"]]


def test_text_errors(tmp_path: Path) -> None:
    with pytest.raises(DemoError, match=r"empty\.txt: no demonstrations in the file"):
        read_text(write(tmp_path, "empty.txt", "# only a comment\n\n"))
    with pytest.raises(DemoError, match=r"bin\.txt:2: not UTF-8 text \(byte 0xff at column 3\)"):
        read_text(write(tmp_path, "bin.txt", b"a b\nc \xff\n"))
    with pytest.raises(FileNotFoundError):
        read_text(str(tmp_path / "missing.txt"))


def test_text_bom_crlf_and_gzip(tmp_path: Path) -> None:
    path = write(tmp_path, "bom.txt", "\ufeffa b\r\nb a\r\n".encode())
    assert read_text(path).demos == [["a", "b"], ["b", "a"]]
    gz = tmp_path / "d.txt.gz"
    gz.write_bytes(gzip.compress(b"a b\nb a\n"))
    assert read_text(str(gz)).demos == [["a", "b"], ["b", "a"]]
    bad = write(tmp_path, "bad.txt.gz", b"\x1f\x8b\x08\x00garbage")
    with pytest.raises(DemoError, match=r"bad\.txt\.gz:1: cannot read the file"):
        read_text(bad)


def test_text_sanitize(tmp_path: Path) -> None:
    path = write(tmp_path, "d.txt", "a[1] b\nb a[1]\n")
    assert read_text(path, sanitize=True).demos == [["a_1_", "b"], ["b", "a_1_"]]
    clash = write(tmp_path, "clash.txt", "a[1] a_1_\n")
    with pytest.raises(DemoError, match=r"clash\.txt:1: actions 'a\[1\]' and 'a_1_' would both"):
        read_text(clash, sanitize=True)


def test_stdin(monkeypatch: pytest.MonkeyPatch) -> None:
    fake = io.TextIOWrapper(io.BytesIO(b"a b\nb a\n"), encoding="utf-8")
    monkeypatch.setattr(sys, "stdin", fake)
    source = read_text("-")
    assert source.path == "<stdin>" and source.demos == [["a", "b"], ["b", "a"]]


def test_progress_reports_every_byte(tmp_path: Path) -> None:
    text = "".join(f"a{i} b{i}\n" for i in range(1)) + "".join("a0 b0\n" for _ in range(20000))
    path = write(tmp_path, "big.txt", text)
    seen: list[int] = []
    read_text(path, progress=seen.append)
    assert sum(seen) == len(text.encode()) and len(seen) > 1


# -- describe -------------------------------------------------------------------------------------
def test_describe_locates_learning_errors() -> None:
    text = DemoSource("d.txt", [["a", "b", "c"], ["c", "x", "a"]], [1, 4])
    with pytest.raises(DemoError) as info:
        templan.learn(text)
    assert text.describe(info.value) == "d.txt:4: position 1: unknown action 'x'"
    log = DemoSource("log.csv", [["a", "b"], ["b", "b"]], [2, 3], [[2, 5], [3, 7]], ["c1", "c2"])
    with pytest.raises(DemoError) as info:
        templan.learn(log)
    assert log.describe(info.value) == "log.csv:7: case 'c2': repeated action 'b' (first at line 3)"
    missing = DemoSource("log.csv", [["a", "b"], ["b"]], [2, 3], [[2, 4], [3]], ["c1", "c2"])
    with pytest.raises(DemoError) as info:
        templan.learn(missing)
    assert missing.describe(info.value).startswith("log.csv:3: case 'c2': missing action 'a'")
    assert text.describe(DemoError("no demos")) == "d.txt: no demos"


# -- timestamps -----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("2024-03-01", datetime(2024, 3, 1)),
        ("2024-3-1 9:05", datetime(2024, 3, 1, 9, 5)),
        ("2024-03-01T09:30:15", datetime(2024, 3, 1, 9, 30, 15)),
        ("2024-03-01T09:30:15.123456789", datetime(2024, 3, 1, 9, 30, 15, 123456)),
        ("2024-03-01T09:30:15,5", datetime(2024, 3, 1, 9, 30, 15, 500000)),
        ("2024-03-01T09:30:15Z", datetime(2024, 3, 1, 9, 30, 15, tzinfo=timezone.utc)),
        (
            "2024-03-01 09:30:15+01:00",
            datetime(2024, 3, 1, 9, 30, 15, tzinfo=timezone(timedelta(hours=1))),
        ),
        (
            "2024-03-01T09:30-0530",
            datetime(2024, 3, 1, 9, 30, tzinfo=timezone(-timedelta(hours=5, minutes=30))),
        ),
        ("2024-03-01T09:30+02", datetime(2024, 3, 1, 9, 30, tzinfo=timezone(timedelta(hours=2)))),
        (" 17 ", 17.0),
        ("-2.5e3", -2500.0),
    ],
)
def test_parse_timestamp(text: str, expected: object) -> None:
    assert parse_timestamp(text) == expected
    assert type(parse_timestamp(text)) is type(expected)


@pytest.mark.parametrize(
    "text", ["", "yesterday", "01/02/2024", "2024-13-01", "2024-02-30T10:00", "nan", "inf", "1e999"]
)
def test_parse_timestamp_rejects(text: str) -> None:
    with pytest.raises(ValueError):
        parse_timestamp(text)


@given(
    st.datetimes(
        min_value=datetime(1000, 1, 1), timezones=st.one_of(st.none(), st.just(timezone.utc))
    ),
    st.sampled_from(["T", " "]),
)
def test_parse_timestamp_reads_isoformat(moment: datetime, sep: str) -> None:
    assert parse_timestamp(moment.isoformat(sep)) == moment


# -- CSV ------------------------------------------------------------------------------------------
def test_csv_fixture_orders_by_timestamp_then_file_order() -> None:
    source = read_csv(str(DATA / "kitting.csv"))
    assert source.demos == KITTING
    assert source.cases == ["k1", "k2", "k3"]
    assert source.lines == [2, 3, 16]
    # k1: pick_washer (line 5) is later than pick_nut (line 6); k3's scan and seal tie.
    assert source.event_lines[0] == [2, 4, 6, 5, 8, 11, 12]
    assert source.event_lines[2] == [16, 17, 18, 19, 20, 21, 22]


def test_csv_custom_columns_semicolons_numbers(tmp_path: Path) -> None:
    source = read_csv(
        str(DATA / "orders.csv"), case="Order", activity="Step", timestamp="Seq", sanitize=True
    )
    assert source.demos == [
        ["check_stock", "pack_box", "print_label", "hand_over"],
        ["check_stock", "print_label", "pack_box", "hand_over"],
    ]
    assert source.cases == ["o-1", "o-2"]


def test_csv_ignore_or_missing_timestamps(tmp_path: Path) -> None:
    log = "case:concept:name,concept:name,time:timestamp\nc,b,2\nc,a,1\n"
    path = write(tmp_path, "t.csv", log)
    assert read_csv(path).demos == [["a", "b"]]
    assert read_csv(path, timestamp="").demos == [["b", "a"]]
    untimed = write(tmp_path, "u.csv", "case:concept:name,concept:name\nc,b\nc,a\n")
    assert read_csv(untimed).demos == [["b", "a"]]
    with pytest.raises(DemoError, match=r"u\.csv:1: no timestamp column 'when'"):
        read_csv(untimed, timestamp="when")
    blank = write(tmp_path, "b.csv", "case:concept:name,concept:name,time:timestamp\nc,b,\nc,a,\n")
    assert read_csv(blank).demos == [["b", "a"]]


def test_csv_quoting_bom_blank_lines_and_line_numbers(tmp_path: Path) -> None:
    log = '\ufeff\ncase:concept:name,concept:name,note\n1,a,"two\nlines"\n\n1,"b",x\n1,b,y\n'
    path = write(tmp_path, "q.csv", log)
    with pytest.raises(DemoError) as info:
        templan.learn(source := read_csv(path))
    assert source.event_lines == [[3, 6, 7]]
    assert source.describe(info.value).endswith(
        "q.csv:7: case '1': repeated action 'b' (first at line 6)"
    )


def test_csv_round_trips_through_tsv_and_gzip(tmp_path: Path) -> None:
    rows = [["case:concept:name", "concept:name"], ["x", "a"], ["x", "b"]]
    tsv = tmp_path / "log.tsv"
    tsv.write_text("\n".join("\t".join(r) for r in rows) + "\n")
    assert read_demos(str(tsv)).demos == [["a", "b"]]
    gz = tmp_path / "log.csv.gz"
    gz.write_bytes(gzip.compress(b"case:concept:name,concept:name\nx,b\nx,a\n"))
    assert read_demos(str(gz)).demos == [["b", "a"]]
    pipes = write(tmp_path, "p.csv", "case:concept:name|concept:name\nx|a\n")
    assert read_csv(pipes).demos == [["a"]]
    assert read_csv(pipes, delimiter="|").demos == [["a"]]


@pytest.mark.parametrize(
    ("text", "options", "message"),
    [
        ("", {}, r"e\.csv: no events in the file \(it is empty\)"),
        (
            "case:concept:name,concept:name\n",
            {},
            r"e\.csv: no events in the file \(only a header\)",
        ),
        (
            "id,act\n1,a\n",
            {},
            r"e\.csv:1: no case id column 'case:concept:name' \(the columns are 'id', 'act'\)",
        ),
        ("id,act\n1,a\n", {"case": "id"}, r"e\.csv:1: no activity column 'concept:name'"),
        ("case:concept:name,concept:name\n1,a\n2\n", {}, r"e\.csv:3: expected at least 2 fields"),
        ("case:concept:name,concept:name\n1,a\n ,b\n", {}, r"e\.csv:3: empty case id"),
        ("case:concept:name,concept:name\n1,a\n1, \n", {}, r"e\.csv:3: empty activity"),
        (
            "case:concept:name,concept:name,time:timestamp\n1,a,2024-01-01\n1,b,soon\n",
            {},
            r"e\.csv:3: cannot read the timestamp 'soon' \(expected ISO 8601",
        ),
        (
            "case:concept:name,concept:name,time:timestamp\n1,a,2024-01-01\n2,b,2024-01-01Z\n",
            {},
            r"e\.csv:3: the timestamp '2024-01-01Z' is a date with a time zone, but the one on "
            r"line 2 is a date without time zone",
        ),
        (
            "case:concept:name,concept:name,time:timestamp\n1,a,5\n1,b,2024-01-01\n",
            {},
            r"e\.csv:3: .* is a date without time zone, but the one on line 2 is a number",
        ),
        (
            "case:concept:name,concept:name,time:timestamp\n1,a,1\n1,b,\n",
            {},
            r"e\.csv:3: case '1': this event has no timestamp but others of the case do",
        ),
        ("case:concept:name,concept:name\n1,a\n", {"delimiter": ";;"}, r"one character"),
        (
            "case:concept:name,concept:name\n1,a\n1," + "x" * 140_000 + "\n",
            {},
            r"e\.csv:3: malformed CSV: field larger than field limit",
        ),
    ],
)
def test_csv_errors(tmp_path: Path, text: str, options: dict[str, str], message: str) -> None:
    path = write(tmp_path, "e.csv", text)
    with pytest.raises(DemoError, match=message):
        read_csv(path, **options)
    with pytest.raises(DemoError, match=message):
        list(iter_csv(path, **options))


def _log_rows(demos: list[tuple[str, ...]], rng: random.Random) -> list[tuple[str, str, int]]:
    """Events (case, action, time) of `demos`, shuffled across and within cases."""
    rows = [(f"case{k}", a, t) for k, demo in enumerate(demos) for t, a in enumerate(demo)]
    rng.shuffle(rows)
    return rows


@given(models_with_demos(max_actions=7, max_demos=4), st.integers(0, 2**32 - 1))
def test_csv_and_xes_read_back_any_shuffled_log(data: tuple[object, list], seed: int) -> None:
    """Whatever the row order, each case comes back as its demo, cases by first event."""
    _, demos = data
    rng = random.Random(seed)
    rows = _log_rows(demos, rng)
    first_seen = list(dict.fromkeys(case for case, _, _ in rows))
    expected = [list(demos[int(case[4:])]) for case in first_seen]
    base = datetime(2024, 1, 1, tzinfo=timezone.utc)
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    writer.writerow(["case:concept:name", "concept:name", "time:timestamp"])
    for case, action, t in rows:
        writer.writerow([case, action, (base + timedelta(seconds=t)).isoformat()])
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "log.csv"
        path.write_text(buffer.getvalue())
        source = read_csv(str(path))
        assert source.demos == expected
        assert source.cases == first_seen
        # The same log as XES, one trace per case, events in shuffled order.
        traces: dict[str, list[tuple[str, int]]] = {}
        for case, action, t in rows:
            traces.setdefault(case, []).append((action, t))
        parts = ['<log xmlns="http://www.xes-standard.org/">']
        for case, events in traces.items():
            parts.append(f'<trace><string key="concept:name" value={quoteattr(case)}/>')
            for action, t in events:
                stamp = (base + timedelta(seconds=t)).isoformat()
                parts.append(
                    f'<event><string key="concept:name" value={quoteattr(action)}/>'
                    f'<date key="time:timestamp" value="{stamp}"/></event>'
                )
            parts.append("</trace>")
        parts.append("</log>")
        xes = Path(tmp) / "log.xes"
        xes.write_text("\n".join(parts))
        assert read_xes(str(xes)).demos == expected
        # Streaming readers: the same demos, lines and cases, in the same order.
        for reader, streamer, name in ((read_csv, iter_csv, path), (read_xes, iter_xes, xes)):
            whole = reader(str(name))
            records = list(streamer(str(name)))
            assert [r.demo for r in records] == whole.demos
            assert [r.line for r in records] == whole.lines
            assert [r.event_lines for r in records] == whole.event_lines
            assert [r.case for r in records] == whole.cases
    assert templan.learn(source) == templan.learn(demos)


# -- XES ------------------------------------------------------------------------------------------
def test_xes_fixture() -> None:
    source = read_xes(str(DATA / "kitting.xes"))
    assert source.demos == KITTING
    assert source.cases == ["k1", "k2", "k3"]
    assert source.lines == [10, 41, 52]
    # k2's washer (line 45) is earlier than its bolt (line 44).
    assert source.event_lines[1][:3] == [43, 45, 44]
    assert read_xes(str(DATA / "kitting.xes"), timestamp="").demos[1][1] == "pick_bolt"


def test_xes_without_namespace_gzip_and_custom_keys(tmp_path: Path) -> None:
    xes = (
        "<log>\n<trace>\n"
        '<event><string key="activity" value="b b"/><int key="step" value="2"/></event>\n'
        '<event><string key="activity" value="a"/><int key="step" value="1"/></event>\n'
        "</trace>\n</log>\n"
    )
    gz = tmp_path / "log.xes.gz"
    gz.write_bytes(gzip.compress(xes.encode()))
    source = read_demos(str(gz), activity="activity", timestamp="step", sanitize=True)
    assert source.demos == [["a", "b_b"]]
    assert source.cases == ["trace 1"]


@pytest.mark.parametrize(
    ("text", "options", "message"),
    [
        (
            "<log>\n<trace>\n<event></trace>\n</log>\n",
            {},
            r"e\.xes:3: not well-formed XML \(mismatched tag, column 10\)",
        ),
        ("", {}, r"e\.xes: no events in the file \(it is empty\)"),
        ("<foo/>\n", {}, r"e\.xes:1: not an XES log \(the root element is <foo>"),
        ("<log>\n</log>\n", {}, r"e\.xes: no traces in the log"),
        (
            '<log><trace>\n<string key="concept:name" value="t"/>\n</trace></log>',
            {},
            r"e\.xes:1: trace 't' has no events",
        ),
        (
            '<log><trace>\n<event><string key="org:resource" value="x"/></event>\n</trace></log>',
            {},
            r"e\.xes:2: event without a 'concept:name' attribute",
        ),
        (
            '<log><trace>\n<event><string key="concept:name" value="a"/></event>\n</trace></log>',
            {"timestamp": "when"},
            r"e\.xes: no event has a 'when' attribute",
        ),
        (
            '<log><trace>\n<event><string key="concept:name" value="a"/>'
            '<date key="time:timestamp" value="noon"/></event>\n</trace></log>',
            {},
            r"e\.xes:2: cannot read the timestamp 'noon'",
        ),
        (
            '<log><trace>\n<event><string key="concept:name" value="a"/>'
            '<date key="time:timestamp" value="2024-01-01"/></event>\n'
            '<event><string key="concept:name" value="b"/></event>\n</trace></log>',
            {},
            r"e\.xes:3: case 'trace 1': this event has no timestamp",
        ),
    ],
)
def test_xes_errors(tmp_path: Path, text: str, options: dict[str, str], message: str) -> None:
    with pytest.raises(DemoError, match=message):
        read_xes(write(tmp_path, "e.xes", text), **options)
    with pytest.raises(DemoError, match=message):
        list(iter_xes(write(tmp_path, "e.xes", text), **options))


def test_xes_ignores_nested_and_log_level_attributes(tmp_path: Path) -> None:
    xes = (
        '<log><string key="concept:name" value="the log"/><trace>'
        '<event><string key="concept:name" value="a"/>'
        '<list key="parts"><values><string key="concept:name" value="not me"/></values></list>'
        "</event></trace></log>"
    )
    assert read_xes(write(tmp_path, "n.xes", xes)).demos == [["a"]]


# -- dispatch -------------------------------------------------------------------------------------
def test_guess_format_and_read_demos_dispatch(tmp_path: Path) -> None:
    assert guess_format("a.CSV") == "csv" and guess_format("a.xes") == "xes"
    assert guess_format("a.txt.gz") == "text" and guess_format("a") == "text"
    assert read_demos(str(DATA / "kitting.xes")).demos == KITTING
    assert read_demos(str(DATA / "kitting.csv"), format="csv", compact=False).demos == KITTING
    with pytest.raises(ValueError, match="unknown demo format 'json'"):
        read_demos("x", format="json")
    with pytest.raises(ValueError, match="compact does not apply to csv files"):
        read_demos(str(DATA / "kitting.csv"), compact=True)
    with pytest.raises(ValueError, match="case, delimiter do not apply to text files"):
        read_demos(str(DATA / "kitting.txt"), case="x", delimiter=";")


# -- models ---------------------------------------------------------------------------------------
def test_read_model_from_every_kind_of_input(tmp_path: Path) -> None:
    expected = templan.parse(KITTING_MODEL)
    source = read_model(KITTING_MODEL)
    assert (source.model, source.kind, source.label) == (expected, "notation", "<notation>")
    tem = read_model(str(DATA / "kitting.tem"))
    assert (tem.model, tem.kind, tem.label) == (expected, "notation", str(DATA / "kitting.tem"))
    js = read_model(str(DATA / "kitting.json"))
    assert (js.model, js.kind) == (expected, "json") and js.model.n_demos == 3
    renamed = write(tmp_path, "model.data", (DATA / "kitting.json").read_text())
    assert read_model(renamed).kind == "json"
    assert str(read_model("{<[abcd]efg>{hij<kl>}}", compact=True).model) == (
        "{<[a b c d] e f g> {h i j <k l>}}"
    )
    assert read_model("<a>").model.actions == ("a",)


def test_read_model_errors(tmp_path: Path) -> None:
    with pytest.raises(NotationError, match=r"^model '<\{a b\} c', position 0: unbalanced '<'"):
        read_model("<{a b} c")
    bad = write(tmp_path, "bad.tem", "# comment\n<a\n {b c]\n")
    with pytest.raises(NotationError, match=r"bad\.tem:3:6: '\]' closes the '\{' opened at 3:2$"):
        read_model(bad)
    demos = write(tmp_path, "demos.txt", "a b c\nb a c\n")
    with pytest.raises(NotationError, match=r"demos\.txt:2:1: .*is it demonstrations\?"):
        read_model(demos)
    with pytest.raises(NotationError, match=r"empty\.tem: the file is empty"):
        read_model(write(tmp_path, "empty.tem", "\n"))
    with pytest.raises(NotationError, match=r"comments\.tem: the file is empty"):
        read_model(write(tmp_path, "comments.tem", "# nothing\n"))
    js = write(tmp_path, "m.json", '{"format": "templan.tem", "model": "<a b"}')
    with pytest.raises(
        ModelFormatError, match=r"/m\.json: model: unbalanced '<': never closed at position 0$"
    ):
        read_model(js)
    with pytest.raises(ModelFormatError, match=r"m2\.json: not valid JSON"):
        read_model(write(tmp_path, "m2.json", "{nope"))
    with pytest.raises(ModelFormatError, match=r"m3\.json: the model is empty"):
        read_model(write(tmp_path, "m3.json", '{"format": "templan.tem", "model": ""}'))
    with pytest.raises(FileNotFoundError, match="no such file"):
        read_model(str(tmp_path / "missing.json"))
    with pytest.raises(IsADirectoryError):
        read_model(str(tmp_path))


def test_csv_bad_bytes_truncated_gzip_stdin_and_progress(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    bad = write(tmp_path, "bad.csv", b"case:concept:name,concept:name\n1,a\n1,\xe9\n")
    with pytest.raises(DemoError, match=r"bad\.csv:3: not UTF-8 text \(byte 0xe9 at column 3\)"):
        read_csv(bad)
    whole = gzip.compress(b"case:concept:name,concept:name\n" + b"1,a\n" * 5000)
    cut = tmp_path / "cut.csv.gz"
    cut.write_bytes(whole[: len(whole) // 2])
    with pytest.raises(DemoError, match=r"cut\.csv\.gz: cannot read the file"):
        read_csv(str(cut))
    fake = io.TextIOWrapper(io.BytesIO(b"case:concept:name;concept:name\nx;b\nx;a\n"))
    monkeypatch.setattr(sys, "stdin", fake)
    source = read_csv("-")
    assert (source.path, source.demos) == ("<stdin>", [["b", "a"]])
    assert not fake.closed  # standard input stays open
    log = "case:concept:name,concept:name\n" + "".join(f"c{i},a\n" for i in range(20000))
    path = write(tmp_path, "big.csv", log)
    seen: list[int] = []
    read_csv(path, progress=seen.append)
    assert sum(seen) == len(log) and len(seen) > 1
    xes = write(
        tmp_path,
        "big.xes",
        "<log>\n" + "<trace><event><string key='concept:name' "
        "value='a'/></event></trace>\n" * 20000 + "</log>\n",
    )
    seen.clear()
    assert len(read_xes(xes, progress=seen.append)) == 20000
    assert sum(seen) == Path(xes).stat().st_size


# -- streaming ----------------------------------------------------------------------------------
def _records_of(source: DemoSource) -> list[DemoRecord]:
    logs = source.event_lines is not None
    return [
        DemoRecord(
            demo,
            line,
            source.event_lines[k] if logs else None,  # type: ignore[index]
            source.cases[k] if logs else None,  # type: ignore[index]
        )
        for k, (demo, line) in enumerate(zip(source.demos, source.lines))
    ]


@pytest.mark.parametrize("name", ["kitting.txt", "kitting.csv", "kitting.xes"])
def test_iter_demos_yields_what_read_demos_reads(name: str) -> None:
    path = str(DATA / name)
    records = list(iter_demos(path))
    assert records == _records_of(read_demos(path))
    assert records[0].source(path).describe(DemoError("x", demo=0)).startswith(path)


def test_iter_text_and_dispatch_errors(tmp_path: Path) -> None:
    assert list(iter_text(write(tmp_path, "c.txt", "ab\n"), compact=True)) == [
        DemoRecord(["a", "b"], 1)
    ]
    with pytest.raises(DemoError, match=r"e\.txt: no demonstrations"):
        list(iter_text(write(tmp_path, "e.txt", "# nothing\n")))
    with pytest.raises(ValueError, match="compact does not apply to csv files"):
        iter_demos("log.csv", compact=True)
    with pytest.raises(ValueError, match="unknown demo format"):
        iter_demos("log.csv", format="json")


def test_iter_csv_interleaved_cases_come_in_first_event_order(tmp_path: Path) -> None:
    # c1 is open from line 2 to 7, c2 (lines 3-4) completes first but waits for c1.
    rows = ["case:concept:name,concept:name", "c1,a", "c2,x", "c2,y", "c3,p", "c3,q", "c1,b"]
    path = write(tmp_path, "log.csv", "\n".join(rows) + "\n")
    records = list(iter_csv(path))
    assert [(r.case, r.demo, r.event_lines) for r in records] == [
        ("c1", ["a", "b"], [2, 7]),
        ("c2", ["x", "y"], [3, 4]),
        ("c3", ["p", "q"], [5, 6]),
    ]
    gz = tmp_path / "log.csv.gz"
    gz.write_bytes(gzip.compress(Path(path).read_bytes()))
    assert list(iter_csv(str(gz))) == records


def test_iter_csv_from_stdin_reads_once(monkeypatch: pytest.MonkeyPatch) -> None:
    text = b"case:concept:name,concept:name\nc1,a\nc2,b\nc1,b\nc2,a\n"
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(text)))
    assert [r.demo for r in iter_csv("-")] == [["a", "b"], ["b", "a"]]


def test_iter_csv_keeps_only_open_cases_in_memory(tmp_path: Path) -> None:
    """A log grouped by case streams: peak memory far below reading it whole."""
    import tracemalloc

    rng = random.Random(7)
    actions = [f"step{i}" for i in range(30)]
    lines = ["case:concept:name,concept:name"]
    for case in range(800):
        order = actions[:]
        rng.shuffle(order)
        lines.extend(f"c{case},{a}" for a in order)
    path = write(tmp_path, "big.csv", "\n".join(lines) + "\n")

    def peak(run: object) -> int:
        tracemalloc.start()
        try:
            run()  # type: ignore[operator]
            return tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()

    streamed = peak(lambda: templan.learn(r.demo for r in iter_csv(path)))
    whole = peak(lambda: templan.learn(read_csv(path)))
    assert streamed * 4 < whole, (streamed, whole)


# -- lifecycle ------------------------------------------------------------------------------------
LIFECYCLE_CSV = """case:concept:name,concept:name,lifecycle:transition
c1,pick,start
c1,pick,complete
c1,place,START
c1,place,Complete
c2,place,start
c2,pick,
c2,place,complete
"""


@pytest.mark.parametrize("reader", [read_csv, lambda p, **o: _collect_records(iter_csv(p, **o))])
def test_csv_lifecycle_keeps_one_transition(tmp_path: Path, reader: object) -> None:
    path = write(tmp_path, "life.csv", LIFECYCLE_CSV)
    with pytest.raises(DemoError, match=r"repeated action .*'pick'"):
        templan.learn(reader(path))  # type: ignore[operator]
    source = reader(path, lifecycle="complete")  # type: ignore[operator]
    assert source.demos == [["pick", "place"], ["pick", "place"]]  # c2's 'pick' has no transition
    assert source.event_lines == [[3, 5], [7, 8]]
    assert reader(path, lifecycle="resume").demos == [["pick"]]  # type: ignore[operator]
    started = write(tmp_path, "s.csv", LIFECYCLE_CSV.replace("c2,pick,\n", ""))
    with pytest.raises(DemoError, match=r"no event has the lifecycle transition 'resume' \(6 "):
        reader(started, lifecycle="resume")  # type: ignore[operator]
    with pytest.raises(DemoError, match=r"x\.csv:1: no lifecycle column 'lifecycle:transition'"):
        reader(
            write(tmp_path, "x.csv", "case:concept:name,concept:name\n1,a\n"), lifecycle="complete"
        )  # type: ignore[operator]


def _collect_records(records: object) -> DemoSource:
    records = list(records)  # type: ignore[call-overload]
    return DemoSource(
        "x",
        [r.demo for r in records],
        [r.line for r in records],
        [r.event_lines for r in records],
        [r.case for r in records],
    )


def test_xes_lifecycle_keeps_one_transition(tmp_path: Path) -> None:
    def event(name: str, life: str | None) -> str:
        attr = "" if life is None else f'<string key="lifecycle:transition" value="{life}"/>'
        return f'<event><string key="concept:name" value="{name}"/>{attr}</event>\n'

    text = (
        '<log xmlns="http://www.xes-standard.org/">\n<trace>\n'
        + event("a", "start")
        + event("a", "complete")
        + event("b", "start")
        + event("b", "COMPLETE")
        + event("c", None)
        + "</trace>\n<trace>\n"
        + event("a", "start")
        + "</trace>\n</log>\n"
    )
    path = write(tmp_path, "life.xes", text)
    assert read_xes(path, lifecycle="complete").demos == [["a", "b", "c"]]  # trace 2 skipped
    only_start = write(
        tmp_path,
        "start.xes",
        "<log>\n<trace>\n"
        + event("a", "start")
        + "</trace>\n<trace>\n"
        + event("b", "start")
        + "</trace>\n</log>\n",
    )
    with pytest.raises(
        DemoError, match=r"no event has the lifecycle transition 'complete' \(2 trace"
    ):
        read_xes(only_start, lifecycle="complete")
    with pytest.raises(ValueError, match="lifecycle must name a transition"):
        read_xes(path, lifecycle=" ")
    one = text[: text.index("</trace>") + len("</trace>\n")] + "</log>\n"
    path = write(tmp_path, "one.xes", one)
    assert read_xes(path, lifecycle="complete").demos == [["a", "b", "c"]]
    assert [r.event_lines for r in iter_xes(path, lifecycle="complete")] == [[4, 6, 7]]
    with pytest.raises(DemoError, match=r"repeated action .*'a'"):
        templan.learn(read_xes(path))


def test_iter_csv_reads_a_fifo_once(tmp_path: Path) -> None:
    """A FIFO (or a pipe given as /dev/stdin) cannot be read twice: one pass, all kept."""
    import os
    import threading

    from templan.readers import is_regular_file

    fifo = tmp_path / "log.csv"
    os.mkfifo(fifo)
    text = "case:concept:name,concept:name\nx,a\ny,b\nx,b\ny,a\n"

    def writer() -> None:
        with open(fifo, "w") as out:
            out.write(text)

    thread = threading.Thread(target=writer)
    thread.start()
    try:
        assert not is_regular_file(str(fifo))
        assert [r.demo for r in iter_csv(str(fifo))] == [["a", "b"], ["b", "a"]]
    finally:
        thread.join(timeout=10)
    assert is_regular_file(write(tmp_path, "plain.csv", text))
