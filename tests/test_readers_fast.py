"""The fast paths of the CSV reader against a plain row-by-row reader written for the test.

``templan.readers`` reads a CSV log in batches: plain lines are split in C,
ordinary rows are taken column by column, timestamps are parsed by shape,
cases are grouped a run at a time.  Each shortcut must give what reading
the file row by row with ``csv.reader`` and ``parse_timestamp`` gives:
the same demos, lines, event lines and case ids, and, for a bad file, an
error on the same line.  The files are random mixtures of everything the
shortcuts must notice (quotes, line breaks in fields, blank and short
rows, whitespace, CR and CRLF line ends, timestamps of many shapes and
kinds, bad timestamps), read with batches of 1 to 1024 rows.
"""

from __future__ import annotations

import csv
import io
import random
import re
from datetime import datetime
from itertools import chain
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import templan.readers as readers
from templan.errors import DemoError
from templan.readers import ACTIVITY, CASE, TIMESTAMP, iter_csv, parse_timestamp, read_csv


# -- the reference: one row at a time ---------------------------------------------------
def reference(path: str) -> tuple[list[list[str]], list[int], list[list[int]], list[str]]:
    """Read a CSV log row by row, as the documentation of read_csv says (default options)."""
    with open(path, encoding="utf-8-sig", newline="") as handle:
        skipped = 0
        first = handle.readline()
        while first and not first.strip():
            skipped += 1
            first = handle.readline()
        if not first:
            raise DemoError(f"{path}: empty")
        counts = {d: first.count(d) for d in (",", ";", "\t", "|")}
        sep = max(counts, key=lambda d: counts[d])
        sep = sep if counts[sep] else ","
        reader = csv.reader(chain([first], handle), delimiter=sep)
        header = [h.strip() for h in next(reader)]
        case_col, act_col = header.index(CASE), header.index(ACTIVITY)
        time_col = header.index(TIMESTAMP) if TIMESTAMP in header else -1
        width = max(case_col, act_col, time_col) + 1
        events: list[tuple[int, str, str, object]] = []
        kind = -1
        previous = reader.line_num
        try:
            for row in reader:
                line = previous + 1 + skipped
                previous = reader.line_num
                blank = not any(f.strip() for f in row)
                if len(row) < width:
                    if blank:
                        continue
                    raise DemoError(f"{path}:{line}: short row")
                case_id, action = row[case_col].strip(), row[act_col].strip()
                if not case_id or not action:
                    if blank:
                        continue
                    raise DemoError(f"{path}:{line}: empty field")
                when = None
                if time_col >= 0 and row[time_col].strip():
                    try:
                        when = parse_timestamp(row[time_col])
                    except ValueError:
                        raise DemoError(f"{path}:{line}: bad timestamp") from None
                    this = 0 if isinstance(when, float) else 1 if when.tzinfo is None else 2
                    if kind >= 0 and this != kind:
                        raise DemoError(f"{path}:{line}: kinds differ")
                    kind = this
                events.append((line, case_id, action, when))
        except csv.Error:
            raise DemoError(f"{path}:{reader.line_num + skipped}: malformed") from None
    if not events:
        raise DemoError(f"{path}: no events")
    cases: dict[str, list[tuple[int, str, object]]] = {}
    for line, case_id, action, when in events:
        cases.setdefault(case_id, []).append((line, action, when))
    demos, lines, where = [], [], []
    for case_id, evs in cases.items():
        timed = [e for e in evs if e[2] is not None]
        if timed and len(timed) != len(evs):
            missing = next(e for e in evs if e[2] is None)
            raise DemoError(f"{path}:{missing[0]}: untimed event")
        if timed:
            evs = sorted(evs, key=lambda e: (e[2], e[0]))
        demos.append([e[1] for e in evs])
        lines.append(cases[case_id][0][0])
        where.append([e[0] for e in evs])
    return demos, lines, where, list(cases)


def error_line(err: DemoError) -> str:
    """The ``file:line`` (or ``file``) an error names."""
    match = re.match(r"(.*?\.csv(?::\d+)?):", str(err))
    assert match, str(err)
    return match.group(1)


# -- random logs -------------------------------------------------------------------------
STAMPS = [
    "2024-03-01T09:{m:02d}:{s:02d}",
    "2024-03-01 09:{m:02d}:{s:02d}",
    "2024-03-01T09:{m:02d}:{s:02d}.{f}",
    "2024-03-01T09:{m:02d}:{s:02d}Z",
    "2024-03-01T09:{m:02d}:{s:02d}+01:00",
    "2024-03-01T09:{m:02d}",
    "2024-3-1T09:{m:02d}:{s:02d}",
    "{n}",
    "{n}.5",
]
BAD_STAMPS = ["2024-13-01", "yesterday", "nan", "inf", "1e999", "2024-03-01T25:00"]


def random_log(rng: random.Random) -> tuple[str, bool]:
    """A random CSV log (text) and whether it uses CR line ends only."""
    sep = rng.choice([",", ",", ";", "\t", "|"])
    timed = rng.random() < 0.8
    columns = [CASE, ACTIVITY] + ([TIMESTAMP] if timed else []) + ["extra"] * rng.randint(0, 1)
    rng.shuffle(columns)
    shapes = rng.sample(STAMPS, rng.choice([1, 1, 1, 2]))
    weird = rng.random() < 0.3  # quotes, blank lines, padding, bad rows
    rows = [sep.join(columns)]
    for k in range(rng.randint(0, 60)):
        case = f"c{rng.randint(0, 6)}" if rng.random() < 0.5 else f"c{k // 5}"
        cell = {
            CASE: case,
            ACTIVITY: rng.choice(["pick", "place", "a b", "x"]),
            TIMESTAMP: rng.choice(shapes).format(
                m=rng.randint(0, 59),
                s=rng.randint(0, 59),
                f=rng.randint(1, 999),
                n=rng.randint(0, 99),
            ),
            "extra": rng.choice(["", "1", "z"]),
        }
        if weird:
            r = rng.random()
            if r < 0.05:
                rows.append("")
                continue
            if r < 0.08:
                rows.append(sep.join(["q"] * (len(columns) - 1)))
                continue
            if r < 0.12:
                cell[TIMESTAMP] = rng.choice(BAD_STAMPS + [""])
            elif r < 0.16:
                cell[rng.choice(columns)] = " " + cell[columns[0]] + " "
            elif r < 0.22:
                name = rng.choice(columns)
                cell[name] = '"' + cell[name] + rng.choice(["", "\n", sep, '""']) + '"'
            elif r < 0.24:
                cell[CASE] = "  "
        rows.append(sep.join(cell[c] for c in columns))
    end = rng.choice(["\n", "\n", "\r\n", "\r"])
    text = end.join(rows) + (end if rng.random() < 0.8 else "")
    if rng.random() < 0.1:
        text = "\n\n" + text
    return text, end == "\r"


def read_both(path: str) -> tuple[object, object]:
    """(what read_csv gives, what the reference gives): a tuple, or the error's location."""
    try:
        source = read_csv(path)
        ours: object = (source.demos, source.lines, source.event_lines, source.cases)
    except DemoError as err:
        ours = error_line(err)
    try:
        theirs: object = reference(path)
    except DemoError as err:
        theirs = error_line(err)
    return ours, theirs


@pytest.mark.parametrize(("batch", "chars"), [(1, 1), (2, 16), (7, 40), (1024, 1 << 16)])
def test_read_csv_equals_the_row_by_row_reference(
    tmp_path: Path, batch: int, chars: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(readers, "_BATCH", batch)
    monkeypatch.setattr(readers, "_PLAIN_CHARS", chars)
    monkeypatch.setattr(readers, "_STREAM_CHARS", max(1, chars // 3))
    rng = random.Random(batch)
    kinds = set()
    for trial in range(150):
        text, _ = random_log(rng)
        path = tmp_path / f"log{trial}.csv"
        path.write_bytes(text.encode())
        ours, theirs = read_both(str(path))
        assert ours == theirs, text
        kinds.add(type(ours).__name__)
        if isinstance(theirs, tuple):
            streamed = list(iter_csv(str(path)))
            assert [r.demo for r in streamed] == theirs[0], text
            assert [r.event_lines for r in streamed] == theirs[2], text
        else:
            with pytest.raises(DemoError):
                list(iter_csv(str(path)))
    assert kinds == {"tuple", "str"}  # both good and bad logs were tried


def test_plain_and_csv_paths_meet_at_a_batch_boundary(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Plain batches first, then a quoted line break: csv.reader takes over with the right lines."""
    monkeypatch.setattr(readers, "_BATCH", 4)
    monkeypatch.setattr(readers, "_PLAIN_CHARS", 30)
    rows = [f"c{k // 3},a{k},{k}" for k in range(10)]
    rows[6] = 'c2,"a\n6",6'  # a field with a line break: lines shift by one from here
    rows.append("c9,,11")  # an empty activity, on line 13 of the file
    text = "case:concept:name,concept:name,time:timestamp\n" + "\n".join(rows) + "\n"
    path = tmp_path / "mixed.csv"
    path.write_text(text)
    with pytest.raises(DemoError, match=r"mixed\.csv:13: empty activity"):
        read_csv(str(path))
    path.write_text(text.replace("c9,,11", "c9,a11,11"))
    source = read_csv(str(path))
    assert source.event_lines == [[2, 3, 4], [5, 6, 7], [8, 10, 11], [12], [13]]
    assert source.demos[2] == ["a\n6", "a7", "a8"]
    assert (source.demos, source.lines, source.event_lines, source.cases) == reference(str(path))


def test_a_case_out_of_time_order_is_sorted_alone(tmp_path: Path) -> None:
    """The cases in time order are left alone; the one that is not is sorted, stably."""
    text = "case:concept:name,concept:name,time:timestamp\n"
    text += "a,x,1\na,y,2\nb,x,5\nb,y,3\nb,z,3\nc,x,0\nc,y,9\n"
    path = tmp_path / "order.csv"
    path.write_text(text)
    source = read_csv(str(path))
    assert source.demos == [["x", "y"], ["y", "z", "x"], ["x", "y"]]
    assert source.event_lines == [[2, 3], [5, 6, 4], [7, 8]]
    assert source.lines == [2, 4, 7]


# -- timestamps by shape -------------------------------------------------------------------
PIECES = st.lists(
    st.sampled_from(
        list("0123456789")
        + ["-", ":", "T", "t", " ", ".", ",", "Z", "z", "+", "e", "W"]
        + ["2024-03-01", "09:30", ":00", ".5", "+01:00", "+0100", "\u0663", "\u2003"]
    ),
    max_size=12,
).map("".join)


@settings(max_examples=400, deadline=None)
@given(st.lists(PIECES, min_size=1, max_size=4))
def test_clock_gives_what_parse_timestamp_gives(texts: list[str]) -> None:
    """By shape or not, one at a time or all at once: the same values, kinds and errors."""
    clock = readers._Clock("t.csv")
    expected: list[object] = []
    for text in texts:
        try:
            expected.append(parse_timestamp(text))
        except ValueError:
            expected.append(ValueError)
        try:
            got: object = clock.parse(text)
        except ValueError:
            got = ValueError
        assert got == expected[-1] and type(got) is type(expected[-1]), text
        if isinstance(got, datetime):
            assert (got.tzinfo is None) == (expected[-1].tzinfo is None)  # type: ignore[union-attr]
    stripped = [t.strip() for t in texts]
    fresh = readers._Clock("t.csv")
    values = fresh.parse_all(stripped, 1)
    if values is not None:  # taken in bulk only if all parse, and all of one kind
        assert values == expected
        kinds = {0 if isinstance(v, float) else 1 if v.tzinfo is None else 2 for v in values}
        assert kinds == {fresh.kind}
        assert readers._Clock("t.csv").parse_all(stripped, 1) == values


def test_parse_all_refuses_a_second_kind_and_mixed_shapes() -> None:
    clock = readers._Clock("t.csv")
    assert clock.parse_all(["2024-03-01T09:00:00", "2024-03-01T09:00:01"], 2) is not None
    assert (clock.kind, clock.first) == (1, 2)
    assert clock.parse_all(["2024-03-01T09:00:00Z"], 5) is None  # aware after naive
    assert clock.parse_all(["17"], 5) is None  # a number after dates
    assert clock.parse_all(["2024-03-01", "2024-03-01T10:00"], 5) is not None  # one kind
    assert clock.parse_all(["2024-02-30"], 5) is None  # the C parser refuses: row by row
    assert readers._Clock("t.csv").parse_all(["1", "2024-03-01"], 1) is None


def test_has_space_and_stripped() -> None:
    assert not readers._has_space("abc,def\x00ghi")
    for space in (" ", "\t", "\x1c", "\u2003", "\x85"):
        assert readers._has_space("a" + space) and readers._has_space(space + "a")
        assert readers._has_space(space) == bool(space.strip() != space)
    column = ["a", "b"]
    assert readers._stripped(column) is column
    assert readers._stripped(["a ", "\u2003b"]) == ["a", "b"]


def test_row_lines_counts_breaks_inside_fields() -> None:
    data = 'a,"x\r\ny",c\r\nd,"1\r2",f\r\n"\n\n",1\r\ng,h\r\n'
    reader = csv.reader(io.StringIO(data, newline=""))
    rows, starts = [], []
    previous = 0
    for row in reader:
        rows.append(row)
        starts.append(previous + 1)
        previous = reader.line_num
    assert readers._row_lines(rows, 1) == starts == [1, 3, 5, 8]


def test_a_long_row_and_a_short_row_do_not_cancel_out(tmp_path: Path) -> None:
    """Four fields and two make two rows of three: the plain path must still see the short row."""
    path = tmp_path / "ragged.csv"
    path.write_text("case:concept:name,concept:name,time:timestamp\nc1,a,1,x\nc1,b\n")
    with pytest.raises(DemoError, match=r"ragged\.csv:3: expected at least 3 fields"):
        read_csv(str(path))
    path.write_text("case:concept:name,concept:name\nc1,a,x\nc1\nc2,b\n")
    with pytest.raises(DemoError, match=r"ragged\.csv:3: expected at least 2 fields"):
        read_csv(str(path))
