"""Reading demonstrations and models from files.

Demonstrations come in three formats:

text
    One demo per line, action names separated by whitespace or commas,
    ``#`` starts a comment, blank lines are skipped; lines end with LF,
    CR LF or a lone CR.  With ``compact=True``
    every character other than whitespace and commas is an action (the
    thesis style, ``abcdefg``).
CSV event log
    One event per row with a case id, an activity and optionally a
    timestamp column; the column names default to pm4py's
    ``case:concept:name``, ``concept:name`` and ``time:timestamp``.  Each
    case is one demo, its events ordered by timestamp, then by file order;
    cases come in the order of their first event.
XES event log
    The IEEE 1849 standard of process mining, read with the standard
    library's XML parser one line at a time (no pm4py needed).  Each
    ``<trace>`` is one demo, its events ordered like a CSV case.

Every reader returns a :class:`DemoSource`: the demos plus where each one
(and each event) came from, so that an error found later by
:func:`templan.learn` can be reported as ``file:line``.  The streaming
readers (:func:`iter_demos`, :func:`iter_text`, :func:`iter_csv`,
:func:`iter_xes`) yield the same demos one :class:`DemoRecord` at a time
without holding the file in memory; ``templan learn`` uses them.  Files
ending in ``.gz`` are decompressed on the fly, ``"-"`` reads standard
input, and the name of a shipped demo example (``"series1"``, ``"tester"``;
see :mod:`templan.examples`) that is no file here reads its installed file,
as the command line does.

Models are read by :func:`read_model` from TEM JSON (``templan learn -o``),
a notation file, a notation string or a domain YAML file.

Lines of demo files and CSV logs are at most :data:`MAX_LINE` (16 MiB) long,
and model and domain files at most :data:`MAX_MODEL_FILE` (64 MiB), so that a
wrong file (``/dev/zero``, a binary) is an error naming the file and line
instead of filling memory; XES logs may be written on one line.
"""

from __future__ import annotations

import csv
import errno
import gzip
import io
import math
import os
import re
import stat
import sys
import zlib
from bisect import bisect_right
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from datetime import datetime, timedelta, timezone
from itertools import accumulate, chain, compress, islice
from operator import gt as _gt
from operator import itemgetter, methodcaller
from operator import ne as _ne
from typing import IO, TYPE_CHECKING, Any, NamedTuple

from ._intervals import gc_paused
from ._names import replace_invisible
from .errors import DemoError, ModelFormatError, NotationError, short_repr, shorten

if TYPE_CHECKING:  # pragma: no cover
    from .model import TEM

__all__ = [
    "CASE",
    "ACTIVITY",
    "TIMESTAMP",
    "LIFECYCLE",
    "DemoSource",
    "DemoRecord",
    "ModelSource",
    "read_demos",
    "iter_demos",
    "read_text",
    "read_csv",
    "read_xes",
    "iter_text",
    "iter_csv",
    "iter_xes",
    "is_regular_file",
    "read_model",
    "parse_timestamp",
    "guess_format",
    "read_demo_lines",
    "read_demo_file",
    "MAX_LINE",
    "MAX_MODEL_FILE",
]

#: pm4py's default column (CSV) for the case id.
CASE = "case:concept:name"
#: pm4py's default column (CSV) or event attribute (XES) for the activity.
ACTIVITY = "concept:name"
#: pm4py's default column (CSV) or event attribute (XES) for the timestamp.
TIMESTAMP = "time:timestamp"
#: Column (CSV) or event attribute (XES) of the XES lifecycle extension.
LIFECYCLE = "lifecycle:transition"

_SPLIT = re.compile(r"[\s,]+")
_UNSAFE = re.compile(r"[\s<>{}\[\],]+")
_FIRST_AT = re.compile(r"first at position (\d+)")
_CHUNK = 1 << 16  # bytes between two progress reports

Progress = Callable[[int], None]


# -- results ------------------------------------------------------------------
@dataclass
class DemoSource:
    """Demonstrations read from a file, with the line each came from.

    Iterating gives the demos; ``len()`` is their number.

    Attributes
    ----------
    path : str
        The file name as given (``"<stdin>"`` for standard input).
    demos : list of list of str
        The demos, in file order (a log: in order of each case's first event).
    lines : list of int
        1-based line where each demo starts.
    event_lines : list of list of int or None
        For event logs, the line of every action of every demo.
    cases : list of str or None
        For event logs, the case id (CSV) or trace name (XES) of each demo.

    Examples
    --------
    >>> source = DemoSource("demos.txt", [["a", "b"], ["b", "a"]], [1, 3])
    >>> len(source), source.where(1)
    (2, 'demos.txt:3')
    """

    path: str
    demos: list[list[str]]
    lines: list[int]
    event_lines: list[list[int]] | None = None
    cases: list[str] | None = field(default=None)

    def __len__(self) -> int:
        return len(self.demos)

    def __iter__(self) -> Iterator[list[str]]:
        return iter(self.demos)

    def where(self, demo: int, position: int | None = None) -> str:
        """``file:line`` of demo number `demo` (0-based), or of one of its actions."""
        line = self.lines[demo]
        if self.event_lines is not None and position is not None:
            events = self.event_lines[demo]
            if 0 <= position < len(events):
                line = events[position]
        return f"{self.path}:{line}"

    def describe(self, err: DemoError) -> str:
        """The message of `err` (raised while learning these demos) located in the file.

        Examples
        --------
        >>> from templan import learn
        >>> source = DemoSource("demos.txt", [["a", "b"], ["b", "b"]], [1, 2])
        >>> try:
        ...     learn(source)
        ... except DemoError as err:
        ...     print(source.describe(err))
        demos.txt:2: position 1: repeated action 'b' (first at position 0)
        """
        k = err.demo
        if k is None or not 0 <= k < len(self.demos):
            return f"{self.path}: {err}"
        position = err.position
        where = self.where(k, position) + ": "
        reason = err.reason
        if self.cases is not None:
            where += f"case {short_repr(self.cases[k])}: "
            events = self.event_lines[k] if self.event_lines is not None else []
            reason = _FIRST_AT.sub(
                lambda m: (
                    f"first at line {events[int(m.group(1))]}"
                    if int(m.group(1)) < len(events)
                    else m.group(0)
                ),
                reason,
            )
        elif position is not None:
            where += f"position {position}: "
        what = reason
        if err.action is not None:
            # "repeated action (first at ...)" reads better with the action first.
            head, paren, tail = reason.partition(" (")
            what = f"{head} {short_repr(err.action)}" + (paren + tail if paren else "")
        if err.hint:
            what = what[:-1] + f"; {err.hint})" if what.endswith(")") else what + f" ({err.hint})"
        return where + what


class DemoRecord(NamedTuple):
    """One demonstration as a streaming reader yields it.

    Attributes
    ----------
    demo : list of str
        The actions, in order.
    line : int
        1-based line where the demo starts (a log: its first event).
    event_lines : list of int or None
        For event logs, the line of every action.
    case : str or None
        For event logs, the case id (CSV) or trace name (XES).
    """

    demo: list[str]
    line: int
    event_lines: list[int] | None = None
    case: str | None = None

    def source(self, path: str) -> DemoSource:
        """A one-demo :class:`DemoSource` of this record (to locate an error in it)."""
        return DemoSource(
            path,
            [self.demo],
            [self.line],
            None if self.event_lines is None else [self.event_lines],
            None if self.case is None else [self.case],
        )


def _collect(label: str, records: Iterable[DemoRecord], log: bool) -> DemoSource:
    """Every record of `records` in one :class:`DemoSource`."""
    source = DemoSource(label, [], [], [] if log else None, [] if log else None)
    for record in records:
        source.demos.append(record.demo)
        source.lines.append(record.line)
        if log:
            source.event_lines.append(record.event_lines or [])  # type: ignore[union-attr]
            source.cases.append(record.case or "")  # type: ignore[union-attr]
    return source


# -- opening files ---------------------------------------------------------------
def _label(path: str) -> str:
    return "<stdin>" if path == "-" else str(path)


def _find(path: str) -> str:
    """The file to open for `path`: itself, or the shipped example it names.

    A name such as ``"series1"`` that is no file here is the installed file
    of that shipped demo example, as on the command line (and as
    :func:`templan.load_domain` takes ``"tea"``); a missing file close to an
    example's name says which one it may mean.

    Raises
    ------
    DemoError
        If `path` names a shipped domain (its demonstrations are in
        ``templan.load_domain(name).demonstrations``).
    FileNotFoundError
        If `path` is missing and close to an example's name.
    """
    spec = os.fspath(path)
    if "\0" in spec:  # os.path.exists says False, open() "embedded null byte"
        raise FileNotFoundError(errno.ENOENT, "a file name cannot hold a NUL character", spec)
    if spec == "-" or os.path.exists(spec):
        return spec
    from .examples import hint, resolve

    found = resolve(spec)
    if found != spec:
        if found.lower().endswith((".yaml", ".yml")):
            raise DemoError(
                f"{spec}: a shipped domain, not a file of demonstrations "
                f"(templan.load_domain({spec!r}).demonstrations holds its demonstrations)"
            )
        return found
    suggestion = hint(spec, "demos")
    if suggestion:
        raise FileNotFoundError(errno.ENOENT, f"no such file ({suggestion})", spec)
    return spec


def _open_binary(path: str) -> IO[bytes]:
    if path == "-":
        stream = getattr(sys.stdin, "buffer", None)
        if stream is None:  # pragma: no cover - a text-only stdin replacement
            import io

            return io.BytesIO(sys.stdin.read().encode("utf-8"))
        return stream  # type: ignore[no-any-return]
    path = _find(path)
    if str(path).endswith(".gz"):
        return gzip.open(path, "rb")  # type: ignore[return-value]
    return open(path, "rb")


#: The longest line of a demo file or event log read, in bytes (text files) or
#: characters (CSV): 16 MiB, a demo of about two million actions.  Longer lines
#: are refused with their file and line, so that memory stays bounded (a line is
#: held whole while it is read; ``/dev/zero`` is one endless line).  Learn
#: longer demos from Python (:func:`templan.learn` takes lists) or from a CSV
#: log, one event a line.
MAX_LINE = 1 << 24
#: The largest model or domain file read (JSON, notation or YAML), in bytes:
#: 64 MiB, a model of about 2.5 million actions.  Such files are read whole.
MAX_MODEL_FILE = 1 << 26


def _too_long(label: str, line: int, limit: int, what: str = "line") -> DemoError:
    return DemoError(
        f"{label}:{line}: {what} longer than {limit >> 20} MiB ({limit:,} "
        f"{'characters' if what == 'CSV line' else 'bytes'}), the most templan reads: "
        "is it a text file? (longer demos: pass lists to templan.learn() from Python, "
        "or give a CSV log, one event a line)"
    )


def _byte_lines(
    path: str, progress: Progress | None, limit: int = MAX_LINE, *, split: bool = False
) -> Iterator[tuple[int, bytes]]:
    """Yield ``(line number, raw line)``, reporting bytes read to `progress`.

    Lines end with LF, CR LF or a lone CR (old Mac files): each is yielded
    with its own number, so that the limit and the numbers in messages
    hold for files with CR line ends too.  A line longer than `limit`
    bytes is a :class:`DemoError` naming it (at most about ``2 * limit``
    bytes of it are read); with `split`, it is yielded in pieces of about
    `limit` bytes instead, each with the line's number (for the XML
    parser, which takes text in any pieces).
    """
    handle = _open_binary(path)
    label = _label(path)
    try:
        pending = 0
        number = 1  # the line being read
        readline = handle.readline
        size = limit if split else limit + 1
        head = b""  # the start of a line not ended yet (or a CR that may come before LF)
        try:
            for raw in iter(lambda: readline(size), b""):
                if progress is not None:
                    pending += len(raw)
                    if pending >= _CHUNK:
                        progress(pending)
                        pending = 0
                if head:
                    raw = head + raw
                    head = b""
                if b"\r" in raw:  # cut at every lone CR (a CR at the end waits for the next byte)
                    start = 0
                    end = len(raw) - 1
                    cr = raw.find(b"\r")
                    while 0 <= cr < end and raw[cr + 1] != 10:
                        if cr + 1 - start > limit and not split:
                            raise _too_long(label, number, limit)
                        yield number, raw[start : cr + 1]
                        number += 1
                        start = cr + 1
                        cr = raw.find(b"\r", start)
                    if start:
                        raw = raw[start:]
                if raw[-1:] == b"\n":
                    if len(raw) > limit and not split:
                        raise _too_long(label, number, limit)
                    yield number, raw
                    number += 1
                    continue
                head = raw  # the line goes on (or the file ends here)
                if len(head) > limit:
                    if not split:
                        raise _too_long(label, number, limit)
                    yield number, head[:limit]
                    head = head[limit:]
            if head:
                yield number, head
        except (OSError, EOFError, zlib.error) as err:  # e.g. a truncated or corrupt .gz file
            raise DemoError(f"{label}:{number}: cannot read the file: {err}") from None
        if progress is not None and pending:
            progress(pending)
    finally:
        if path != "-":
            handle.close()


def _text_lines(path: str, progress: Progress | None) -> Iterator[tuple[int, str]]:
    """Yield ``(line number, decoded line)``; a byte order mark is dropped.

    Lines end with LF, CR LF or a lone CR (old Mac files), as in Python's
    text mode; a line ended by a lone CR is yielded with LF.
    """
    return _decoded_lines(path, _byte_lines(path, progress))


def _decoded_lines(path: str, lines: Iterable[tuple[int, bytes]]) -> Iterator[tuple[int, str]]:
    """:func:`_text_lines` of the raw `lines` of `path`."""
    extra = 0  # lines ended by a lone CR so far
    for number, raw in lines:
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as err:
            raise DemoError(
                f"{_label(path)}:{number + extra}: not UTF-8 text "
                f"(byte {raw[err.start]:#04x} at column {err.start + 1})"
            ) from None
        if number == 1 and text.startswith("\ufeff"):
            text = text[1:]
        if "\r" in text:
            body = text[:-1] if text.endswith("\n") else text
            body = body[:-1] if body.endswith("\r") else body
            parts = body.split("\r")
            for k, part in enumerate(parts):
                yield number + extra + k, part + "\n"
            extra += len(parts) - 1
            continue
        yield number + extra, text


class _Names:
    """Optional sanitising of action names, refusing two names that would merge."""

    __slots__ = ("_seen", "enabled", "path")

    def __init__(self, path: str, enabled: bool):
        self.path = path
        self.enabled = enabled
        self._seen: dict[str, str] = {}

    def __call__(self, name: str, line: int) -> str:
        if not self.enabled:
            return name
        clean = replace_invisible(_UNSAFE.sub("_", name.strip())) or "_"
        if clean[0] == "#":  # '#' starts a comment in text files
            clean = "_" + clean[1:]
        first = self._seen.setdefault(clean, name)
        if first != name:
            raise DemoError(
                f"{self.path}:{line}: actions {short_repr(first)} and {short_repr(name)} would "
                f"both be named {short_repr(clean)} after sanitising"
            )
        return clean


# -- text ------------------------------------------------------------------------
# A comment starts with ``#`` at the start of a line or after whitespace; a
# ``#`` inside a name (``step#1``) is part of the name, as the API allows.


def strip_comment(line: str) -> str:
    """`line` without its ``#`` comment.

    Examples
    --------
    >>> strip_comment("a b  # the first demo")
    'a b  '
    >>> strip_comment("step#1 step#2")
    'step#1 step#2'
    """
    # str.find, not a regular expression with a look-behind: that tried every
    # position of the line (15 MB/s; a 20 MB line took over a second)
    i = line.find("#")
    while i > 0 and not line[i - 1].isspace():
        i = line.find("#", i + 1)
    return line if i < 0 else line[:i]


def read_demo_lines(
    lines: Iterable[str], *, compact: bool = False, path: str = "<text>"
) -> Iterator[tuple[int, list[str]]]:
    """Yield ``(line number, demo)`` for every demo line of `lines`.

    Examples
    --------
    >>> list(read_demo_lines(["a b c  # first", "", "b, a, c"]))
    [(1, ['a', 'b', 'c']), (3, ['b', 'a', 'c'])]
    >>> list(read_demo_lines(["abc"], compact=True))
    [(1, ['a', 'b', 'c'])]
    """
    for number, line in enumerate(lines, start=1):
        text = strip_comment(line).strip()
        if not text:
            continue
        if compact:
            demo = [c for c in text if not c.isspace() and c != ","]
        else:
            demo = [a for a in _SPLIT.split(text) if a]
        yield number, demo


def read_text(
    path: str,
    *,
    compact: bool = False,
    sanitize: bool = False,
    progress: Progress | None = None,
) -> DemoSource:
    """Read a text file of demos, one per line.

    Parameters
    ----------
    path : str
        File name, ``"-"`` for standard input, or a shipped example's name
        (``"series1"``).
    compact : bool
        One character per action (``abcd``) instead of names separated by
        whitespace or commas.
    sanitize : bool
        Replace brackets in names by ``_`` (names cannot hold them).
    progress : callable, optional
        Called now and then with the number of bytes read since the last call.

    Returns
    -------
    DemoSource

    Raises
    ------
    DemoError
        If the file holds no demo, is not UTF-8 text, or is a corrupt
        ``.gz`` file.
    OSError
        If the file cannot be opened.

    Notes
    -----
    O(size of the file).

    Examples
    --------
    >>> import os, tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = os.path.join(tmp, "demos.txt")
    ...     with open(path, "w") as handle:
    ...         _ = handle.write("# two demos\\na b c\\n\\nb, a, c\\n")
    ...     source = read_text(path)
    >>> source.demos, source.lines
    ([['a', 'b', 'c'], ['b', 'a', 'c']], [2, 4])
    """
    return _collect(
        _label(path),
        iter_text(path, compact=compact, sanitize=sanitize, progress=progress),
        log=False,
    )


def iter_text(
    path: str,
    *,
    compact: bool = False,
    sanitize: bool = False,
    progress: Progress | None = None,
) -> Iterator[DemoRecord]:
    """Yield the demos of a text file one at a time (see :func:`read_text`).

    Memory holds one line at a time.

    Raises
    ------
    DemoError
        At the end, if the file held no demo; where a line is not UTF-8.
    OSError
        If the file cannot be opened.
    """
    label = _label(path)
    names = _Names(label, sanitize)
    empty = True
    for number, demo in read_demo_lines(
        (text for _, text in _text_lines(path, progress)), compact=compact, path=label
    ):
        if sanitize:
            demo = [names(a, number) for a in demo]
        empty = False
        yield DemoRecord(demo, number)
    if empty:
        raise DemoError(f"{label}: no demonstrations in the file")


def read_demo_file(path: str, *, compact: bool = False) -> list[list[str]]:
    """Read every demo of a text file (see :func:`read_text`).

    Raises
    ------
    DemoError
        If the file has no demo.
    OSError
        If the file cannot be read.
    """
    return read_text(path, compact=compact).demos


# -- timestamps --------------------------------------------------------------------
_ISO = re.compile(
    r"""^(?P<y>\d{4})-(?P<mo>\d{1,2})-(?P<d>\d{1,2})
    (?:[Tt\ ]+(?P<h>\d{1,2}):(?P<mi>\d{2})(?::(?P<s>\d{2})(?:[.,](?P<f>\d+))?)?)?
    \s*(?P<tz>[Zz]|[+-]\d{2}(?::?\d{2})?)?$""",
    re.VERBOSE,
)
_NUMBER = re.compile(r"^[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?$")
_fromisoformat = datetime.fromisoformat
_isfinite = math.isfinite


def parse_timestamp(text: str) -> datetime | float:
    """Read an ISO 8601 timestamp, or a plain number (seconds, steps, ...).

    Accepts ``2024-03-01``, ``2024-03-01 09:30``, ``2024-03-01T09:30:00.123456789Z``,
    ``2024-03-01T09:30:00+01:00`` (and ``+0100``, ``+01``) on every Python
    version, with any number of fractional digits (beyond microseconds they
    are dropped).

    Returns
    -------
    datetime or float
        A datetime (with a time zone when the text gives one), or a float
        for a number.

    Raises
    ------
    ValueError
        If `text` is neither.

    Examples
    --------
    >>> parse_timestamp("2024-03-01T09:30:00.5Z")
    datetime.datetime(2024, 3, 1, 9, 30, 0, 500000, tzinfo=datetime.timezone.utc)
    >>> parse_timestamp("2024-03-01 09:30")
    datetime.datetime(2024, 3, 1, 9, 30)
    >>> parse_timestamp("17")
    17.0
    """
    text = text.strip()
    match = _ISO.match(text)
    if match is None:
        if _NUMBER.match(text):
            value = float(text)
            if math.isfinite(value):
                return value
        raise ValueError(f"not an ISO 8601 timestamp or a number: {text!r}")
    try:  # the C parser reads the common forms (all that match, on Python >= 3.11) fast
        return _fromisoformat(text)
    except ValueError:
        pass
    g = match.groupdict()
    fraction = (g["f"] or "")[:6].ljust(6, "0")
    tz = g["tz"]
    tzinfo = None
    if tz:
        if tz in "Zz":
            tzinfo = timezone.utc
        else:
            digits = tz[1:].replace(":", "")
            minutes = int(digits[:2]) * 60 + int(digits[2:4] or 0)
            sign = -1 if tz[0] == "-" else 1
            tzinfo = timezone(timedelta(minutes=sign * minutes))
    try:
        return datetime(
            int(g["y"]),
            int(g["mo"]),
            int(g["d"]),
            int(g["h"] or 0),
            int(g["mi"] or 0),
            int(g["s"] or 0),
            int(fraction),
            tzinfo=tzinfo,
        )
    except ValueError as err:
        raise ValueError(f"not a valid timestamp: {text!r} ({err})") from None


_KINDS = ("a number", "a date without time zone", "a date with a time zone")


#: ``text.encode().translate(_DIGIT_SHAPE)`` writes every ASCII digit as ``9``: the
#: *shape* of a timestamp, on which alone ``_ISO`` and ``_NUMBER`` matching depends.
_DIGIT_SHAPE = bytes(57 if 48 <= code <= 57 else code for code in range(256))
_shape_of = methodcaller("translate", _DIGIT_SHAPE)
_encode = methodcaller("encode", "utf-8", "surrogatepass")
#: What a shape is: an ISO 8601 date, a number, or neither.
_ISO_SHAPE, _NUMBER_SHAPE, _OTHER_SHAPE = 0, 1, 2
#: A clock remembers at most this many shapes (a log has a handful).
_MAX_SHAPES = 256


def _classify(text: str) -> tuple[int, int]:
    """What the shape of stripped `text` is, and the kind of value it gives.

    The kind is the index in ``_KINDS`` (0 a number, 1 a date without time
    zone, 2 with one), -1 for neither: :func:`parse_timestamp` gives a
    time zone exactly when the text ends with one.
    """
    match = _ISO.match(text)
    if match is not None:
        return _ISO_SHAPE, 2 if match.group("tz") else 1
    if _NUMBER.match(text) is not None:
        return _NUMBER_SHAPE, 0
    return _OTHER_SHAPE, -1


class _Clock:
    """Parses timestamps and refuses a file that mixes incomparable kinds.

    Gives what :func:`parse_timestamp` gives, faster on a log's many
    timestamps of one shape: whether the regular expressions ``_ISO`` and
    ``_NUMBER`` match depends only on the positions of the digits and on
    the other characters, so the answer is remembered per shape (digits
    written as ``9``) and the C parsers (:meth:`datetime.fromisoformat`,
    ``float``) do the rest.  Anything else takes :func:`parse_timestamp`.
    """

    __slots__ = ("first", "kind", "path", "shapes")

    def __init__(self, path: str):
        self.path = path
        self.kind = -1
        self.first = 0
        self.shapes: dict[bytes, tuple[int, int]] = {}

    def _shape(self, shape: bytes, text: str) -> tuple[int, int]:
        """`_classify` of `text`, remembered for its shape."""
        known = self.shapes.get(shape)
        if known is None:
            known = _classify(text)
            if len(self.shapes) < _MAX_SHAPES:
                self.shapes[shape] = known
        return known

    def parse(self, text: str) -> datetime | float:
        """:func:`parse_timestamp` of `text` (raises ValueError the same way)."""
        text = text.strip()
        known = self._shape(_shape_of(_encode(text)), text)[0]
        if known == _ISO_SHAPE:
            try:
                return _fromisoformat(text)
            except ValueError:
                pass
        elif known == _NUMBER_SHAPE:
            try:
                value = float(text)
            except ValueError:
                pass
            else:
                if _isfinite(value):
                    return value
        return parse_timestamp(text)

    def parse_all(self, texts: list[str], line: int) -> list[Any] | None:
        """Stripped `texts` parsed in C, if they are all of one class and kind; else None.

        None also when their kind is not the one the file had so far, or
        when one of them does not parse that way: the caller then reads
        them one by one, with :meth:`__call__`, which says where and why.
        `line` is the line of the first, should it fix the file's kind.
        """
        shape = _shape_of(_encode(texts[0]))
        joined = _shape_of(_encode("\n".join(texts) + "\n"))
        if b"\n" not in shape and joined == (shape + b"\n") * len(texts):
            # All of one shape: a newline in any text would add a newline byte.
            what = {self._shape(shape, texts[0])}
        else:
            shapes = list(map(_shape_of, map(_encode, texts)))
            what = {self._shape(one, texts[shapes.index(one)]) for one in set(shapes)}
        if len(what) != 1:
            return None
        ((known, kind),) = what
        if known == _OTHER_SHAPE or self.kind not in (-1, kind):
            return None
        try:
            values: list[Any] = list(map(_fromisoformat if known == _ISO_SHAPE else float, texts))
        except ValueError:
            return None
        if known == _NUMBER_SHAPE and not all(map(_isfinite, values)):
            return None
        if self.kind < 0:
            self.kind, self.first = kind, line
        return values

    def __call__(self, text: str, line: int) -> datetime | float:
        try:
            value = self.parse(text)
        except ValueError:
            raise DemoError(
                f"{self.path}:{line}: cannot read the timestamp {text.strip()!r} "
                "(expected ISO 8601 such as 2024-03-01T09:30:00+01:00, or a number)"
            ) from None
        kind = 0 if type(value) is float else 1 if value.tzinfo is None else 2  # type: ignore[union-attr]
        if kind != self.kind:
            if self.kind < 0:
                self.kind, self.first = kind, line
            else:
                raise DemoError(
                    f"{self.path}:{line}: the timestamp {text.strip()!r} is {_KINDS[kind]}, but "
                    f"the one on line {self.first} is {_KINDS[self.kind]}; they cannot be "
                    "ordered together"
                )
        return value


def _lifecycle(transition: str | None) -> str | None:
    """The lifecycle transition to keep, normalised; refuses an empty one."""
    if transition is None:
        return None
    keep = transition.strip().lower()
    if not keep:
        raise ValueError("lifecycle must name a transition, such as 'complete'")
    return keep


def _order_case(
    path: str,
    events: list[tuple[Any, int, str]],
    case: str,
) -> tuple[list[str], list[int]]:
    """Sort one case's ``(time or None, line, action)`` events; return actions and lines.

    The events come in file order, so a stable sort on the time alone keeps
    equal times in file order; a case already in time order is not sorted.
    """
    whens = list(map(_first, events))
    untimed = whens.count(None)
    if untimed and untimed != len(whens):
        missing = next(e for e in events if e[0] is None)
        raise DemoError(
            f"{path}:{missing[1]}: case {short_repr(case)}: this event has no timestamp but "
            "others of the case do"
        )
    if not untimed and any(map(_gt, whens, islice(whens, 1, None))):
        events = sorted(events, key=_first)
    return list(map(_third, events)), list(map(_second, events))


_first, _second, _third = itemgetter(0), itemgetter(1), itemgetter(2)


# -- CSV -------------------------------------------------------------------------------
def _sniff_delimiter(header: str) -> str:
    counts = {d: header.count(d) for d in (",", ";", "\t", "|")}
    best = max(counts, key=lambda d: counts[d])
    return best if counts[best] else ","


def read_csv(
    path: str,
    *,
    case: str = CASE,
    activity: str = ACTIVITY,
    timestamp: str | None = None,
    delimiter: str | None = None,
    sanitize: bool = False,
    lifecycle: str | None = None,
    progress: Progress | None = None,
) -> DemoSource:
    """Read a CSV event log: one demo per case.

    Parameters
    ----------
    path : str
        File name (``.gz`` is decompressed), or ``"-"`` for standard input.
    case, activity : str
        Header names of the case id and activity columns.
    timestamp : str or None
        Header name of the timestamp column.  ``None``: ``time:timestamp``
        if the header has it, else file order; ``""``: ignore timestamps.
        Timestamps are ISO 8601 or plain numbers (see :func:`parse_timestamp`).
    delimiter : str, optional
        Field separator; by default the most frequent of ``, ; tab |`` in
        the header line.
    sanitize : bool
        Replace whitespace, commas and brackets in activity names by ``_``
        (``register request`` becomes ``register_request``); action names
        cannot hold them.
    lifecycle : str, optional
        Keep only the events whose ``lifecycle:transition`` column is this
        transition (``complete``, say, for a log that records both the
        start and the end of every activity), compared without case;
        events with an empty cell are kept, and a case left without events
        is skipped.  ``None``: keep every event.
    progress : callable, optional
        Called now and then with the number of bytes read since the last call.

    Returns
    -------
    DemoSource
        One demo per case, in the order of each case's first event; the
        events of a case ordered by timestamp, equal ones in file order.

    Raises
    ------
    DemoError
        Naming ``file:line`` for a missing column, a short row, an empty
        case id or activity, an unreadable timestamp, timestamps of
        different kinds (with and without time zone), a case where only
        some events have a timestamp, a file with no event, a header that
        names one of the columns used twice, or a corrupt ``.gz`` file.
    OSError
        If the file cannot be opened.

    Notes
    -----
    O(E log E) for E events (the sort within each case), one pass over the
    file; every event is kept in memory until the file is read.

    Examples
    --------
    >>> import os, tempfile
    >>> log = '''case:concept:name,concept:name,time:timestamp
    ... c1,pick,2024-03-01T09:00:00
    ... c2,place,2024-03-01T09:00:00
    ... c1,place,2024-03-01T09:01:00
    ... c2,pick,2024-03-01T09:02:00
    ... '''
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = os.path.join(tmp, "log.csv")
    ...     with open(path, "w") as handle:
    ...         _ = handle.write(log)
    ...     source = read_csv(path)
    >>> source.demos, source.cases, source.event_lines
    ([['pick', 'place'], ['place', 'pick']], ['c1', 'c2'], [[2, 4], [3, 5]])
    """
    label = _label(path)
    options = _CsvOptions(case, activity, timestamp, delimiter, sanitize, lifecycle)
    options.check(label)
    with gc_paused():  # every event stays alive until the end, and none is cyclic
        return _csv_source(label, _csv_file(path, options, progress))


def iter_csv(
    path: str,
    *,
    case: str = CASE,
    activity: str = ACTIVITY,
    timestamp: str | None = None,
    delimiter: str | None = None,
    sanitize: bool = False,
    lifecycle: str | None = None,
    progress: Progress | None = None,
) -> Iterator[DemoRecord]:
    """Yield the cases of a CSV event log one at a time, as :func:`read_csv` orders them.

    The parameters, the demos and their order are those of
    :func:`read_csv`; only memory differs, and, in a file with several
    problems, which one is reported (a case is checked as soon as it is
    complete, before the rest of the file is read).

    Notes
    -----
    A file is read twice: the first pass notes the line of each case's last
    event, the second yields a case as soon as it is complete and every
    case that started before it has been yielded.  Memory holds the case
    ids (O(K) short strings for K cases) and the events of the cases in
    progress: one case for a log grouped by case, the cases that overlap
    in time for a log sorted by timestamp.  Standard input, pipes and
    FIFOs cannot be read twice, so for them (and anything else that is not
    a regular file, see :func:`is_regular_file`) every event is kept until
    the end, as :func:`read_csv` does.  `progress` is told about both
    passes.

    Examples
    --------
    >>> import os, tempfile
    >>> log = "case:concept:name,concept:name\\nc1,pick\\nc2,place\\nc1,place\\nc2,pick\\n"
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = os.path.join(tmp, "log.csv")
    ...     with open(path, "w") as handle:
    ...         _ = handle.write(log)
    ...     for record in iter_csv(path):
    ...         print(record.case, record.demo, record.event_lines)
    c1 ['pick', 'place'] [2, 4]
    c2 ['place', 'pick'] [3, 5]
    """
    label = _label(path)
    options = _CsvOptions(case, activity, timestamp, delimiter, sanitize, lifecycle)
    options.check(label)
    last: dict[str, int] | None = None
    if is_regular_file(path):
        last = {}
        chars = _STREAM_CHARS
        for lines, case_ids, _, _ in _csv_file(path, options, progress, timed=False, chars=chars):
            last.update(zip(case_ids, lines))
    yield from _csv_cases(label, _csv_file(path, options, progress, chars=_STREAM_CHARS), last)


def is_regular_file(path: str) -> bool:
    """Can `path` be read twice: a regular file (not ``"-"``, a pipe or a FIFO)?

    Examples
    --------
    >>> is_regular_file("-"), is_regular_file("/dev/stdin")
    (False, False)
    """
    if path == "-":
        return False
    try:
        return stat.S_ISREG(os.stat(path).st_mode)
    except (OSError, ValueError):
        return False


def _open_text(path: str) -> Any:
    """A text stream for the csv module: UTF-8 (byte order mark dropped), newlines kept."""
    if path == "-":
        import io

        return io.TextIOWrapper(_open_binary("-"), encoding="utf-8-sig", newline="")
    path = _find(path)
    if str(path).endswith(".gz"):
        return gzip.open(path, "rt", encoding="utf-8-sig", newline="")
    return open(path, encoding="utf-8-sig", newline="")


#: A batch of CSV events in file order, as parallel lists: lines, case ids,
#: actions, timestamps (None where the file gives none).
_Batch = tuple[list[int], list[str], list[str], list[Any]]
#: Data rows read at a time: a batch is read and grouped with the garbage
#: collector paused, and progress is reported once per batch.
_BATCH = 1024


@dataclass(frozen=True)
class _CsvOptions:
    """How to read the columns of a CSV event log (see :func:`read_csv`)."""

    case: str
    activity: str
    timestamp: str | None
    delimiter: str | None
    sanitize: bool
    lifecycle: str | None

    def check(self, label: str) -> None:
        """Refuse one column for two roles: ``--case x --activity x`` made every
        event a case of its own, a demo of one action named after its case."""
        roles = [("case id", self.case), ("action", self.activity)]
        if self.timestamp:
            roles.append(("timestamp", self.timestamp))
        for i, (role, column) in enumerate(roles):
            for other, again in roles[i + 1 :]:
                if column == again:
                    raise DemoError(
                        f"{label}: the {role} and the {other} are the same column "
                        f"{shorten(column, 40)!r}: name different columns "
                        "(--case, --activity, --timestamp)"
                    )


def _csv_cases(
    label: str, batches: Iterable[_Batch], last: dict[str, int] | None
) -> Iterator[DemoRecord]:
    """Group the events of `batches` into cases, yielded in the order of their first event.

    With `last` (case id -> line of its last event), a case is yielded as
    soon as it and every case that started before it are complete;
    without, after the last event (:func:`_csv_whole` does that faster).
    A case's last event ends a run of its events, so completeness is
    checked at the end of each run (see :func:`_add_events`).
    """
    if last is None:
        yield from _csv_whole(label, batches)
        return
    cases: dict[str, _Case] = {}
    order: deque[str] = deque()
    complete: set[str] = set()
    names: dict[str, str] = {}
    for batch in batches:
        ready: list[tuple[str, _Case]] = []
        with gc_paused():  # many small objects, none of them cyclic
            for case_id, line in _add_events(cases, batch, order.append, names):
                if last.get(case_id) == line:
                    del last[case_id]
                    complete.add(case_id)
                    while order and order[0] in complete:
                        head = order.popleft()
                        complete.discard(head)
                        ready.append((head, cases.pop(head)))
        for head, case in ready:
            yield _case_record(label, head, case)
    while order:  # only if the file changed between the two passes
        head = order.popleft()
        yield _case_record(label, head, cases.pop(head))


def _csv_whole(label: str, batches: Iterable[_Batch]) -> list[DemoRecord]:
    """Every case of `batches`, in the order of their first event."""
    source = _csv_source(label, batches)
    return [
        DemoRecord(demo, line, where, case)
        for demo, line, where, case in zip(
            source.demos,
            source.lines,
            source.event_lines or [],
            source.cases or [],
        )
    ]


def _csv_source(label: str, batches: Iterable[_Batch]) -> DemoSource:
    """Every case of `batches` in one :class:`DemoSource`, in the order of their first event.

    What :func:`_case_record` does case by case, done for all cases at once
    when every event has a timestamp (or none has): one pass of
    comparisons over all the timestamps, case after case, finds the cases
    whose events are not in time order, and only those are sorted.
    """
    cases: dict[str, _Case] = {}  # in order of first event
    names: dict[str, str] = {}
    for batch in batches:
        with gc_paused():
            for _ in _add_events(cases, batch, None, names):
                pass
    if not cases:
        return DemoSource(label, [], [], [], [])
    ids = list(cases)
    columns = zip(*cases.values())  # one pass: all timestamps, all lines, all actions
    whens, lines, actions = list(next(columns)), list(next(columns)), list(next(columns))
    del cases, columns
    every = list(chain.from_iterable(whens))
    try:
        if every and every[0] is None:
            if every.count(None) != len(every):
                raise TypeError("some events have a timestamp, some not")
            late: list[int] = []  # no timestamps at all: file order
        else:  # comparing None raises TypeError
            late = list(compress(range(1, len(every)), map(_gt, every, islice(every, 1, None))))
    except TypeError:  # case by case, which finds the case at fault
        records = [_case_record(label, *item) for item in zip(ids, zip(whens, lines, actions))]
        return DemoSource(
            label,
            [record.demo for record in records],
            [record.line for record in records],
            [record.event_lines or [] for record in records],
            ids,
        )
    firsts = list(map(_first, lines))
    if late:  # some event is earlier than the one before it: within a case, sort it
        ends = list(accumulate(map(len, whens)))
        starts = set(ends)  # (where the next case starts)
        for c in sorted({bisect_right(ends, p) for p in late if p not in starts}):
            case_whens = whens[c]
            by_time = sorted(range(len(case_whens)), key=case_whens.__getitem__)  # stable
            actions[c] = list(map(actions[c].__getitem__, by_time))
            lines[c] = list(map(lines[c].__getitem__, by_time))
    return DemoSource(label, actions, firsts, lines, ids)


def _add_events(
    cases: dict[str, _Case],
    batch: _Batch,
    new: Callable[[str], object] | None,
    names: dict[str, str],
) -> Iterator[tuple[str, int]]:
    """Add the events of `batch` to `cases`; yield (case id, line) at the end of each run.

    A *run* is a stretch of events of one case in a row; `new` is called
    with each case id not in `cases` before.  Without `new`, nothing is
    yielded.  When the runs are long (a log grouped by case) the batch is
    added a run at a time, all in C when every run is a new case; else
    event by event.
    """
    lines, case_ids, actions, whens = batch
    # One string object per action name: less memory, and a collector that
    # walks the demos later finds them in the cache.
    actions = list(map(names.setdefault, actions, actions))
    size = len(case_ids)
    get = cases.get
    changes = list(map(_ne, case_ids, islice(case_ids, 1, None)))
    if size > 4 * sum(changes):  # runs of 4 events or more on average
        starts = list(compress(range(1, size), changes))
        ends = starts + [size]
        starts.insert(0, 0)
        run_ids = list(map(case_ids.__getitem__, starts))
        if new is None and run_ids[0] in cases:  # the case of the last batch goes on
            going = cases[run_ids[0]]
            end = ends[0]
            going[0].extend(whens[:end])
            going[1].extend(lines[:end])
            going[2].extend(actions[:end])
            del run_ids[0], starts[0], ends[0]
        if new is None and cases.keys().isdisjoint(run_ids) and len(set(run_ids)) == len(run_ids):
            parts = list(map(slice, starts, ends))
            cases.update(
                zip(
                    run_ids,
                    zip(
                        map(whens.__getitem__, parts),
                        map(lines.__getitem__, parts),
                        map(actions.__getitem__, parts),
                    ),
                )
            )
            return
        for case_id, start, end in zip(run_ids, starts, ends):
            case = get(case_id)
            if case is None:
                cases[case_id] = (whens[start:end], lines[start:end], actions[start:end])
                if new is not None:
                    new(case_id)
            else:
                case[0].extend(whens[start:end])
                case[1].extend(lines[start:end])
                case[2].extend(actions[start:end])
            if new is not None:
                yield case_id, lines[end - 1]
        return
    for line, case_id, action, when in zip(lines, case_ids, actions, whens):
        case = get(case_id)
        if case is None:
            cases[case_id] = ([when], [line], [action])
            if new is not None:
                new(case_id)
        else:
            case[0].append(when)
            case[1].append(line)
            case[2].append(action)
        if new is not None:
            yield case_id, line


#: One CSV case: timestamps (or None), lines and actions of its events, in file order.
_Case = tuple[list[Any], list[int], list[str]]


def _case_record(path: str, case_id: str, case: _Case) -> DemoRecord:
    """The demo of one CSV case: its actions in time order, equal times in file order."""
    whens, lines, actions = case
    untimed = whens.count(None)
    if untimed and untimed != len(whens):
        missing = lines[whens.index(None)]
        raise DemoError(
            f"{path}:{missing}: case {short_repr(case_id)}: this event has no timestamp but "
            "others of the case do"
        )
    first = lines[0]
    if not untimed and any(map(_gt, whens, islice(whens, 1, None))):
        by_time = sorted(range(len(whens)), key=whens.__getitem__)  # stable
        actions = list(map(actions.__getitem__, by_time))
        lines = list(map(lines.__getitem__, by_time))
    return DemoRecord(actions, first, lines, case_id)


def _csv_file(
    path: str,
    options: _CsvOptions,
    progress: Progress | None,
    *,
    timed: bool = True,
    chars: int | None = None,
) -> Iterator[_Batch]:
    """The event batches of the CSV file `path`, with read errors as :class:`DemoError`.

    `chars` is the size of the chunks read on the plain-text path
    (``_PLAIN_CHARS`` by default; smaller for streaming, to hold less).
    """
    label = _label(path)
    handle = _open_text(path)
    try:
        yield from _csv_events(handle, label, options, progress, timed, chars or _PLAIN_CHARS)
    except UnicodeDecodeError as err:
        if path != "-":  # find the line, reading again byte by byte
            for _ in _text_lines(path, None):
                pass
        raise DemoError(f"{label}: not UTF-8 text ({err.reason})") from None
    except (OSError, EOFError, zlib.error) as err:  # e.g. a truncated or corrupt .gz file
        raise DemoError(f"{label}: cannot read the file: {err}") from None
    finally:
        if path == "-":
            handle.detach()  # leave standard input open
        else:
            handle.close()


#: Delimiters for which the plain-text path is not tried.
_NOT_PLAIN = frozenset('"\0\r\n')
#: Characters read at a time on the plain-text path (then cut at the last line end).
_PLAIN_CHARS = 1 << 15
#: The same for the streaming readers, which hold one chunk's events at a time.
_STREAM_CHARS = 1 << 12


class _Plain:
    """Splits batches of CSV lines without quotes in C, as csv.reader would.

    Without a quote character, NUL or line break inside a field, a line is
    its fields joined by the delimiter.  A batch's lines are joined with a
    NUL field between two lines and split once at the delimiter: if every
    line has the same number of fields, the NULs fall every that many
    fields, and each column is one slice of the list.  A column is stripped
    only if it holds whitespace (:func:`_stripped`).  :meth:`batch` gives None for a
    batch it cannot take so (quotes, NUL, rows of different lengths or too
    short, an empty case id or activity, timestamps that
    :meth:`_Clock.parse_all` refuses, fields beyond csv's size limit).
    """

    __slots__ = ("act_col", "case_col", "clock", "gap", "sep", "time_col", "width")

    def __init__(
        self, sep: str, width: int, case_col: int, act_col: int, time_col: int, clock: _Clock
    ):
        self.sep = sep
        self.gap = sep + "\0" + sep
        self.width = width
        self.case_col, self.act_col, self.time_col = case_col, act_col, time_col
        self.clock = clock

    def batch(self, text: str, line: int) -> _Batch | None:
        """The events of `text` (whole lines of the file, the first at `line`), or None."""
        if '"' in text or "\0" in text:
            return None
        if "\r" in text:  # every CR ends a line, alone or before LF
            text = text.replace("\r\n", "\n").replace("\r", "\n")
        if text.endswith("\n"):
            text = text[:-1]
        count = text.count("\n") + 1
        joined = text.replace("\n", self.gap)
        if len(joined) > csv.field_size_limit():
            return None  # (a field might be too long for csv.reader)
        fields = joined.split(self.sep)
        step, rest = divmod(len(fields) + 1, count)  # fields per line, plus the NUL
        if rest or step - 1 < self.width:
            return None
        if count > 1 and fields[step - 1 :: step].count("\0") != count - 1:
            return None
        case_ids = fields[self.case_col :: step]
        actions = fields[self.act_col :: step]
        times = fields[self.time_col :: step] if self.time_col >= 0 else None
        sep = self.sep
        empty = sep + sep in joined or joined[:1] == sep or joined[-1:] == sep  # some field is
        if _has_space(joined):  # strip the columns that have whitespace
            case_ids, actions = _stripped(case_ids), _stripped(actions)
            if times is not None:
                times = _stripped(times)
            empty = True  # (a field of whitespace is empty once stripped)
        if empty and ("" in case_ids or "" in actions):
            return None
        lines = list(range(line, line + count))
        if times is None:
            return lines, case_ids, actions, [None] * count
        whens = self.clock.parse_all(times, line)
        if whens is None:
            return None
        return lines, case_ids, actions, whens


def _has_space(text: str) -> bool:
    """Does `text` hold a whitespace character (as ``str.strip`` sees it)?

    >>> _has_space("a,b;c"), _has_space("a,b "), _has_space(""), _has_space(chr(0x2003))
    (False, True, False, True)
    """
    parts = text.split(None, 1)  # [text] itself when there is none
    return len(parts) != 1 or len(parts[0]) != len(text) if text else False


def _stripped(column: list[str]) -> list[str]:
    """`column` with every field stripped; itself if no field holds whitespace."""
    if not _has_space("\0".join(column)):
        return column
    return list(map(str.strip, column))


def _row_lines(rows: list[list[str]], first: int) -> list[int]:
    """The line where each of `rows` starts, the first starting at line `first`.

    A row spans one line more for every line break inside its quoted fields
    (``\\n``, ``\\r\\n`` or a lone ``\\r``: the csv module keeps them in the field).
    """
    lines = []
    line = first
    for row in rows:
        lines.append(line)
        line += 1
        for field_ in row:
            if "\n" in field_ or "\r" in field_:
                line += field_.count("\n") + field_.count("\r") - field_.count("\r\n")
    return lines


class _LongLine(Exception):
    """Raised by :func:`_capped` inside csv.reader, which knows the line number."""


def _capped(handle: Any) -> Iterator[str]:
    """The lines of the text stream `handle`, none longer than :data:`MAX_LINE`.

    A stream's own iterator reads a line whole, however long; this one reads
    at most ``MAX_LINE + 1`` characters of it and raises :class:`_LongLine`.
    """
    readline = handle.readline
    limit = MAX_LINE + 1
    while True:
        text = readline(limit)
        if not text:
            return
        if len(text) > MAX_LINE:
            raise _LongLine
        yield text


def _read_line(handle: Any, label: str, line: int) -> str:
    """One line of the text stream `handle` (line `line` of the file), capped."""
    text = handle.readline(MAX_LINE + 1)
    if len(text) > MAX_LINE:
        raise _too_long(label, line, MAX_LINE, "CSV line")
    return text


def _open_quote(row: list[str], line: int) -> str:
    """A hint for a bad `row` that spans lines: a quote left open swallows the lines after it.

    >>> _open_quote(["1", "b,2020\\n1,c,2020\\n"], 3)
    ' (a quoted field on line 3 runs on to line 4: is a closing quote missing?)'
    >>> _open_quote(["1", "b,2020\\n"], 3)
    ' (a quoted field on line 3 is not closed on it: is a closing quote missing?)'
    >>> _open_quote(["1", "b"], 3)
    ''
    """
    text = "\0".join(row)
    if "\n" not in text and "\r" not in text:
        return ""
    text = text.rstrip("\r\n")  # the line break that ends the last line
    breaks = text.count("\n") + text.count("\r") - text.count("\r\n")
    if not breaks:
        return f" (a quoted field on line {line} is not closed on it: is a closing quote missing?)"
    return (
        f" (a quoted field on line {line} runs on to line {line + breaks}: is a closing "
        "quote missing?)"
    )


def _csv_events(
    handle: Any,
    label: str,
    options: _CsvOptions,
    progress: Progress | None,
    timed: bool,
    chars: int,
) -> Iterator[_Batch]:
    """The events of an open CSV text stream, in file order, in batches.

    With ``timed=False`` timestamps are not read (the first pass of
    :func:`iter_csv`) and action names are not sanitised.

    A batch of up to ``_BATCH`` rows is taken column by column in C
    (``map`` of ``itemgetter`` and ``str.strip``, timestamps through
    :meth:`_Clock.parse_all`) when every row is ordinary: enough fields, a
    case id and an activity, timestamps of one known shape and kind, no
    lifecycle filter or sanitising.  Otherwise the rows are checked one by
    one, which gives every error with its line; the events before a bad
    row are yielded first, as when events came one at a time.
    """

    case, activity, timestamp = options.case, options.activity, options.timestamp
    delimiter = options.delimiter
    names = _Names(label, options.sanitize) if options.sanitize and timed else None
    clock = _Clock(label)
    skipped = 0  # blank lines before the header
    first = _read_line(handle, label, 1)
    while first and not first.strip():
        skipped += 1
        first = _read_line(handle, label, skipped + 1)
    if not first:
        raise DemoError(f"{label}: no events in the file (it is empty)")
    header_line = skipped + 1
    sep = delimiter or _sniff_delimiter(first)
    if len(sep) != 1:
        raise DemoError(f"{label}: the delimiter must be one character, not {sep!r}")
    reader = csv.reader(chain([first], _capped(handle)), delimiter=sep)
    try:
        header = [h.strip() for h in next(reader)]
    except csv.Error as err:
        raise DemoError(f"{label}:{header_line}: cannot read the header: {err}") from None
    except _LongLine:
        raise _too_long(label, reader.line_num + skipped + 1, MAX_LINE, "CSV line") from None

    def column(name: str, what: str) -> int:
        if name in header:
            at = header.index(name)
            if name in header[at + 1 :]:
                again = header.index(name, at + 1)
                raise DemoError(
                    f"{label}:{header_line}: the header names the {what} column "
                    f"{shorten(name, 40)!r} twice (columns {at + 1} and {again + 1}); rename "
                    "one of them"
                )
            return at
        shown = ", ".join(short_repr(h, 40) for h in header[:12])
        if len(header) > 12:
            shown += ", ..."
        raise DemoError(
            f"{label}:{header_line}: no {what} column {short_repr(name)} (the columns are {shown})"
            + _open_quote(header, header_line)
        )

    case_col = column(case, "case id")
    act_col = column(activity, "activity")
    if timestamp is None:
        time_col = column(TIMESTAMP, "timestamp") if TIMESTAMP in header else -1
    elif timestamp == "":
        time_col = -1
    else:
        time_col = column(timestamp, "timestamp")
    life_col = -1
    keep = ""
    if options.lifecycle is not None:
        keep = _lifecycle(options.lifecycle) or ""
        life_col = column(LIFECYCLE, "lifecycle")
    width = max(case_col, act_col, time_col, life_col) + 1
    if not timed:
        time_col = -1
    dropped = 0
    raw = getattr(handle, "buffer", None) if progress is not None else None
    done = 0  # bytes reported so far
    if raw is not None:
        try:
            raw.tell()
        except (OSError, ValueError):  # a pipe: no position to report
            raw = None
    strip = str.strip
    case_of, action_of = itemgetter(case_col), itemgetter(act_col)
    time_of = itemgetter(time_col) if time_col >= 0 else None
    simple = life_col < 0 and names is None  # the fast path applies

    def fast(rows: list[list[str]], lines: list[int]) -> _Batch | None:
        """A batch of ordinary rows, column by column; None if any row is not."""
        if min(map(len, rows)) < width:
            return None
        case_ids = list(map(strip, map(case_of, rows)))
        actions = list(map(strip, map(action_of, rows)))
        if "" in case_ids or "" in actions:
            return None
        if time_of is None:
            return lines, case_ids, actions, [None] * len(rows)
        whens = clock.parse_all(list(map(strip, map(time_of, rows))), lines[0])
        if whens is None:
            return None
        return lines, case_ids, actions, whens

    def slow(rows: list[list[str]], lines: list[int], out: _Batch) -> int:
        """Check and append the rows one by one; the number of rows dropped."""
        out_lines, out_cases, out_actions, out_whens = out
        dropped = 0
        for row, line in zip(rows, lines):
            if len(row) < width:
                if not any(f.strip() for f in row):
                    continue  # a blank line
                raise DemoError(
                    f"{label}:{line}: expected at least {width} fields "
                    f"(up to column {header[width - 1]!r}), found {len(row)}"
                    + _open_quote(row, line)
                )
            case_id = row[case_col].strip()
            action = row[act_col].strip()
            if not case_id or not action:
                if not any(f.strip() for f in row):
                    continue
                if not case_id:
                    raise DemoError(
                        f"{label}:{line}: empty case id (column {case!r})" + _open_quote(row, line)
                    )
                raise DemoError(
                    f"{label}:{line}: empty activity (column {activity!r})" + _open_quote(row, line)
                )
            if life_col >= 0:
                transition = row[life_col].strip()
                if transition and transition.lower() != keep:
                    dropped += 1
                    continue
            if names is not None:
                action = names(action, line)
            when = None
            if time_col >= 0:
                cell = row[time_col]
                if cell and not cell.isspace():
                    try:
                        when = clock(cell, line)
                    except DemoError as err:
                        raise DemoError(f"{err}{_open_quote(row, line)}") from None
            out_lines.append(line)
            out_cases.append(case_id)
            out_actions.append(action)
            out_whens.append(when)
        return dropped

    events = 0
    offset = skipped  # file line = reader.line_num + offset
    if simple and sep not in _NOT_PLAIN:
        # Plain text first: chunks of whole lines without quotes are split in C
        # (see _Plain), until one is not plain; from there on, csv.reader reads.
        plain = _Plain(sep, width, case_col, act_col, time_col, clock)
        line = reader.line_num + skipped + 1  # the line of the next row
        carry = ""  # the start of a line whose end is not read yet
        text = ""
        while True:
            with gc_paused():
                chunk = handle.read(chars)
                text = carry + chunk
                cut = text.rfind("\n") + 1 if chunk else len(text)
                carry, text = text[cut:], text[:cut]
                split = plain.batch(text, line) if text else None
            if split is None:
                if chunk and not text and len(carry) <= 4 * chars:
                    continue  # no line end yet: read on
                break
            line += len(split[0])
            if raw is not None:
                position = raw.tell()
                progress(position - done)  # type: ignore[misc]
                done = position
            events += len(split[0])
            yield split
        if text or carry:  # not plain: csv.reader from the first line of `text` on
            carry += _read_line(handle, label, line + text.count("\n"))  # (ends `carry`'s line)
            if len(carry) > MAX_LINE:
                raise _too_long(label, line + text.count("\n"), MAX_LINE, "CSV line")
            reader = csv.reader(
                chain(io.StringIO(text + carry, newline=""), _capped(handle)), delimiter=sep
            )
            offset = line - 1
        else:
            reader = csv.reader(iter(()), delimiter=sep)
    previous = reader.line_num  # the line before the next row
    while True:
        rows: list[list[str]] = []
        failure: DemoError | None = None
        batch: _Batch | None = None
        with gc_paused():
            try:  # (extend keeps the rows read before a malformed one)
                rows.extend(islice(reader, _BATCH))
            except _LongLine:
                raise _too_long(label, reader.line_num + offset + 1, MAX_LINE, "CSV line") from None
            except csv.Error as err:
                line = reader.line_num + offset
                # The bad row starts after the rows read: a quote left open
                # runs on for many lines (to the field size limit) before csv fails.
                start = _row_lines([*rows, []], previous + 1 + offset)[-1]
                if start < line:
                    failure = DemoError(
                        f"{label}:{start}: malformed CSV: a quoted field that starts on this "
                        f"line is not closed by line {line} ({err}): is a closing quote missing?"
                    )
                else:
                    failure = DemoError(f"{label}:{line}: malformed CSV: {err}")
            if rows:
                first_line = previous + 1 + offset
                if failure is None and reader.line_num - previous == len(rows):
                    lines = list(range(first_line, first_line + len(rows)))
                else:  # some row spans lines (a quoted line break), or a row failed
                    lines = _row_lines(rows, first_line)
                previous = reader.line_num
                if simple:
                    batch = fast(rows, lines)
                if batch is None:
                    batch = ([], [], [], [])
                    try:
                        dropped += slow(rows, lines, batch)
                    except DemoError as err:  # before the malformed row, if any
                        failure = err
        if raw is not None:
            position = raw.tell()
            progress(position - done)  # type: ignore[misc]
            done = position
        if batch is not None and batch[0]:
            events += len(batch[0])
            yield batch
        if failure is not None:
            raise failure
        if not rows:
            break
    if not events:
        if dropped:
            raise DemoError(
                f"{label}: no event has the lifecycle transition {options.lifecycle!r} "
                f"({dropped} events have another one)"
            )
        raise DemoError(f"{label}: no events in the file (only a header)")


# -- XES ------------------------------------------------------------------------------------
_ATTRIBUTE_TAGS = frozenset({"string", "date", "int", "float", "boolean", "id"})


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


#: Elements that XES places at one depth only: traces in the log, events in a trace.
_XES_ITEMS = frozenset({"trace", "event"})
#: Bytes given to the XML parser at a time: a line, or a piece of a longer one
#: (XES written on one line is common; the parser takes text in any pieces).
_XML_PIECE = 1 << 20
_XML_ENCODING = re.compile(rb"""encoding\s*=\s*["']([^"']*)["']""")


def _misplaced(label: str, line: int, tag: str, parent: str | None) -> None:
    """Refuse a ``<trace>`` or ``<event>`` where XES has none (it would be dropped)."""
    home = "the log" if tag == "trace" else "a trace"
    where = "outside any trace"
    if parent is not None:
        where = f"inside {'an' if parent == 'event' else 'a'} <{parent}>"
    if tag == "event" and parent == "log":
        where = "directly under the <log>, outside any trace"
    article = "an" if tag == "event" else "a"
    raise DemoError(f"{label}:{line}: {article} <{tag}> {where}; XES puts every <{tag}> in {home}")


def _bad_encoding(label: str, line: int, raw: bytes, err: Exception) -> DemoError:
    """The XML declaration names an encoding the parser cannot read."""
    match = _XML_ENCODING.search(raw)
    name = match.group(1).decode("ascii", "replace") if match else ""
    if isinstance(err, LookupError) and not isinstance(err, UnicodeError):
        why = "is unknown"
    else:
        why = "is not supported by the XML parser"
    shown = f"the encoding {shorten(name, 40)!r}" if name else "the declared encoding"
    return DemoError(
        f"{label}:{line}: cannot read the log: {shown} {why} (write the log in UTF-8, "
        "UTF-16 or a single-byte encoding such as ISO-8859-1)"
    )


def read_xes(
    path: str,
    *,
    case: str = ACTIVITY,
    activity: str = ACTIVITY,
    timestamp: str | None = None,
    sanitize: bool = False,
    lifecycle: str | None = None,
    progress: Progress | None = None,
) -> DemoSource:
    """Read an XES event log (IEEE 1849): one demo per trace.

    Parameters
    ----------
    path : str
        File name (``.xes.gz`` is decompressed), or ``"-"`` for standard input.
    case : str
        Trace attribute that names the trace (used in messages).
    activity : str
        Event attribute that names the action.
    timestamp : str or None
        Event attribute to order events by.  ``None``: ``time:timestamp``
        when the events have it; ``""``: file order.
    sanitize : bool
        Replace whitespace, commas and brackets in activity names by ``_``.
    lifecycle : str, optional
        Keep only the events whose ``lifecycle:transition`` attribute is
        this transition (``complete``, say), compared without case; events
        without the attribute are kept, and a trace left without events is
        skipped.  ``None``: keep every event.
    progress : callable, optional
        Called now and then with the number of bytes read since the last call.

    Returns
    -------
    DemoSource
        One demo per trace in file order; events ordered as by :func:`read_csv`.

    Raises
    ------
    DemoError
        Naming ``file:line`` for malformed XML, a root that is not ``<log>``,
        an event without the activity attribute, a trace without events, an
        unreadable timestamp, a log without traces, a ``<trace>`` inside a
        trace or an ``<event>`` outside one, an encoding the XML parser
        cannot read (``utf-7``, ``big5``, an unknown name), or a corrupt
        ``.gz`` file.
    OSError
        If the file cannot be opened.

    Notes
    -----
    Streams the file through :class:`xml.etree.ElementTree.XMLPullParser`
    (the incremental parser behind ``iterparse``), fed one line at a time
    so that events know their line; every trace is dropped from the tree
    once read, so memory holds only the demos.  Attributes nested inside
    attributes, and ``<global>`` defaults, are ignored.  External entities
    are not fetched by the standard-library parser.

    Examples
    --------
    >>> import os, tempfile
    >>> xes = '''<log xes.version="1.0" xmlns="http://www.xes-standard.org/">
    ...   <trace><string key="concept:name" value="t1"/>
    ...     <event><string key="concept:name" value="pick"/></event>
    ...     <event><string key="concept:name" value="place"/></event>
    ...   </trace>
    ... </log>
    ... '''
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = os.path.join(tmp, "log.xes")
    ...     with open(path, "w") as handle:
    ...         _ = handle.write(xes)
    ...     source = read_xes(path)
    >>> source.demos, source.cases, source.event_lines
    ([['pick', 'place']], ['t1'], [[3, 4]])
    """
    return _collect(
        _label(path),
        iter_xes(
            path,
            case=case,
            activity=activity,
            timestamp=timestamp,
            sanitize=sanitize,
            lifecycle=lifecycle,
            progress=progress,
        ),
        log=True,
    )


def _twice(label: str, line: int, key: str, first: str, second: str | None) -> None:
    """Refuse an event that gives attribute `key` twice, rather than keep either."""
    raise DemoError(
        f"{label}:{line}: an event with two {shorten(key)!r} attributes "
        f"({short_repr(first)} and {short_repr(second)}): which one is meant?"
    )


def iter_xes(
    path: str,
    *,
    case: str = ACTIVITY,
    activity: str = ACTIVITY,
    timestamp: str | None = None,
    sanitize: bool = False,
    lifecycle: str | None = None,
    progress: Progress | None = None,
) -> Iterator[DemoRecord]:
    """Yield the traces of an XES event log one at a time (see :func:`read_xes`).

    Memory holds one trace at a time.  The errors are those of
    :func:`read_xes`, raised when the reader reaches them (a log without
    traces, or `timestamp` never seen: at the end).
    """
    from xml.etree.ElementTree import ParseError, XMLPullParser

    label = _label(path)
    names = _Names(label, sanitize) if sanitize else None
    clock = _Clock(label)
    time_key = timestamp or TIMESTAMP
    use_time = timestamp != ""
    keep = _lifecycle(lifecycle)
    event_life: str | None = None
    dropped = skipped = 0
    attribute_tags = _ATTRIBUTE_TAGS
    parser: XMLPullParser[Any] = XMLPullParser(events=("start", "end"))
    feed = parser.feed
    read_events: Callable[[], Iterator[tuple[str, Any]]] = parser.read_events  # type: ignore[assignment]
    local_names: dict[str, str] = {}
    root: Any = None
    traces = 0
    trace_name: str | None = None
    trace_line = 0
    trace_events: list[tuple[Any, int, str]] = []
    event_line = 0
    event_action: str | None = None
    event_time: str | None = None
    time_seen = False
    in_trace = in_event = False
    depth = 0
    number = 0
    blank: bool | str = ""  # nothing read yet ("") or only white space (True)
    # One pass over the parser's events, tracking the depth: <log> 1, <trace> 2,
    # <event> and trace attributes 3, event attributes 4 (deeper ones are ignored).
    try:
        for number, raw in _byte_lines(path, progress, _XML_PIECE, split=True):
            if blank is not False:
                blank = not raw.strip()
            try:
                feed(raw)
            except ParseError:
                raise
            except (LookupError, ValueError) as err:  # also UnicodeError
                raise _bad_encoding(label, number, raw, err) from None
            for kind, elem in read_events():
                tag = local_names.get(elem.tag)
                if tag is None:
                    tag = local_names[elem.tag] = _local(elem.tag)
                if kind == "start":
                    depth += 1
                    if depth == 3:
                        if in_trace and tag == "event":
                            in_event = True
                            event_line, event_action, event_time = number, None, None
                            event_life = None
                        elif tag in _XES_ITEMS:
                            _misplaced(label, number, tag, "trace" if in_trace else None)
                    elif depth == 2:
                        if tag == "trace":
                            in_trace = True
                            trace_name, trace_line, trace_events = None, number, []
                            dropped = 0
                        elif tag == "event":
                            _misplaced(label, number, tag, "log")
                    elif depth > 3:
                        if tag in _XES_ITEMS:
                            _misplaced(label, number, tag, "event" if in_event else None)
                    elif depth == 1:
                        root = elem
                        if tag != "log":
                            raise DemoError(
                                f"{label}:{number}: not an XES log (the root element is "
                                f"<{tag}>, expected <log>)"
                            )
                    continue
                if depth == 4:
                    if in_event and tag in attribute_tags:
                        key = elem.get("key")
                        if key == activity:
                            if event_action is not None:  # as a CSV header naming it twice
                                _twice(label, number, activity, event_action, elem.get("value"))
                            event_action = elem.get("value")
                        if use_time and key == time_key:
                            if event_time is not None:
                                _twice(label, number, time_key, event_time, elem.get("value"))
                            event_time = elem.get("value")
                        if key == LIFECYCLE:
                            event_life = elem.get("value")
                elif depth == 3:
                    if in_event:
                        in_event = False
                        if not event_action or not event_action.strip():
                            raise DemoError(
                                f"{label}:{event_line}: event without a {activity!r} attribute"
                            )
                        elem.clear()
                        if keep is not None and event_life and event_life.strip():
                            if event_life.strip().lower() != keep:
                                dropped += 1
                                depth -= 1
                                continue
                        action = event_action.strip()
                        if names is not None:
                            action = names(action, event_line)
                        when = None
                        if event_time is not None:
                            time_seen = True
                            when = clock(event_time, event_line)
                        trace_events.append((when, event_line, action))
                    elif in_trace and tag in attribute_tags and elem.get("key") == case:
                        trace_name = elem.get("value")
                elif depth == 2 and in_trace:
                    in_trace = False
                    name = trace_name if trace_name is not None else f"trace {traces + 1}"
                    if not trace_events and dropped:  # only other transitions: skipped
                        skipped += 1
                        root.remove(elem)
                        depth -= 1
                        continue
                    if not trace_events:
                        raise DemoError(
                            f"{label}:{trace_line}: trace {short_repr(name)} has no events"
                        )
                    actions, where = _order_case(label, trace_events, name)
                    traces += 1
                    trace_events = []
                    root.remove(elem)
                    depth -= 1
                    yield DemoRecord(actions, trace_line, where, name)
                    continue
                depth -= 1
        parser.close()
    except ParseError as err:
        if blank is not False:  # the parser's "no element found"
            what = "it is empty" if blank == "" else "only white space"
            raise DemoError(f"{label}: no events in the file ({what})") from None
        line, column = err.position
        message = str(err).split(":", 1)[0]
        raise DemoError(
            f"{label}:{line}: not well-formed XML ({message}, column {column + 1})"
        ) from None
    if not traces:
        if skipped:
            raise DemoError(
                f"{label}: no event has the lifecycle transition {lifecycle!r} "
                f"({skipped} traces have only other ones)"
            )
        raise DemoError(f"{label}: no traces in the log")
    if timestamp and not time_seen:
        raise DemoError(f"{label}: no event has a {timestamp!r} attribute")


# -- dispatch -----------------------------------------------------------------------------------
def guess_format(path: str) -> str:
    """``"csv"``, ``"xes"`` or ``"text"`` from a file name (``.gz`` ignored).

    Examples
    --------
    >>> guess_format("log.xes.gz"), guess_format("log.tsv"), guess_format("-")
    ('xes', 'csv', 'text')
    """
    name = str(path).lower()
    if name.endswith(".gz"):
        name = name[:-3]
    if name.endswith((".csv", ".tsv")):
        return "csv"
    if name.endswith(".xes"):
        return "xes"
    return "text"


def read_demos(path: str, *, format: str | None = None, **options: Any) -> DemoSource:
    """Read demos in any supported format.

    Parameters
    ----------
    path : str
        File name, ``"-"``, or the name of a shipped demo example
        (``"series1"``, ``"tester"``), as ``templan learn series1`` takes it.
    format : {"text", "csv", "xes"}, optional
        Defaults to :func:`guess_format` of `path`.
    **options
        Passed to :func:`read_text`, :func:`read_csv` or :func:`read_xes`
        (``compact`` only to text; ``case``, ``activity``,
        ``timestamp`` and ``lifecycle`` only to logs; ``delimiter`` only
        to CSV).  An option
        that is ``None`` is left at its default.

    Raises
    ------
    DemoError, OSError
        As the reader does; a ``ValueError`` for an unknown `format` or an
        option the format does not take.  A missing file close to an
        example's name is a ``FileNotFoundError`` saying which one it may
        mean; a shipped domain's name (``"tea"``) is a ``DemoError`` pointing
        to ``templan.load_domain("tea").demonstrations``.

    See Also
    --------
    iter_demos : the same demos one at a time, without holding the file in memory.
    """
    readers: dict[str, Callable[..., Any]] = {"text": read_text, "csv": read_csv, "xes": read_xes}
    reader, given = _dispatch(path, format, options, readers)
    return reader(path, **given)  # type: ignore[no-any-return]


def iter_demos(path: str, *, format: str | None = None, **options: Any) -> Iterator[DemoRecord]:
    """Yield the demos of a file one at a time, as :func:`read_demos` reads them.

    Takes the arguments of :func:`read_demos` and yields the same demos in
    the same order, as :class:`DemoRecord` (the demo and where it came
    from), reading the file as it goes: give it to :func:`templan.learn`
    to learn from a log larger than memory.  See :func:`iter_text`,
    :func:`iter_csv` and :func:`iter_xes` for what each keeps in memory.

    Raises
    ------
    DemoError, OSError, ValueError
        As :func:`read_demos` (a bad `format` or option at once, problems in
        the file when the reader reaches them).

    Examples
    --------
    >>> import os, tempfile
    >>> from templan import learn
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = os.path.join(tmp, "demos.txt")
    ...     with open(path, "w") as handle:
    ...         _ = handle.write("a b c\\nb a c\\n")
    ...     model = learn(record.demo for record in iter_demos(path))
    >>> print(model)
    <{a b} c>
    """
    readers: dict[str, Callable[..., Any]] = {"text": iter_text, "csv": iter_csv, "xes": iter_xes}
    reader, given = _dispatch(path, format, options, readers)
    return reader(path, **given)  # type: ignore[no-any-return]


_OPTIONS = {
    "text": {"compact", "sanitize", "progress"},
    "csv": {"case", "activity", "timestamp", "delimiter", "sanitize", "lifecycle", "progress"},
    "xes": {"case", "activity", "timestamp", "sanitize", "lifecycle", "progress"},
}


def _dispatch(
    path: str, format: str | None, options: dict[str, Any], readers: dict[str, Callable[..., Any]]
) -> tuple[Callable[..., Any], dict[str, Any]]:
    """The reader for `format` (or `path`) and the options it takes."""
    fmt = format or guess_format(path)
    given = {k: v for k, v in options.items() if v is not None}
    if fmt == "csv" and str(path).lower().removesuffix(".gz").endswith(".tsv"):
        given.setdefault("delimiter", "\t")
    if fmt not in readers:
        raise ValueError(f"unknown demo format {fmt!r} (expected text, csv or xes)")
    allowed = _OPTIONS[fmt]
    extra = sorted(k for k, v in given.items() if k not in allowed and v is not False)
    if extra:
        verb = "does" if len(extra) == 1 else "do"
        raise ValueError(f"{', '.join(extra)} {verb} not apply to {fmt} files")
    return readers[fmt], {k: v for k, v in given.items() if k in allowed}


# -- models -------------------------------------------------------------------------------------
@dataclass
class ModelSource:
    """A model read by :func:`read_model`, with the domain it came from, if any.

    Attributes
    ----------
    model : TEM
    label : str
        Where it came from: a file name, ``"<stdin>"`` or ``"<notation>"``.
    kind : str
        ``"json"``, ``"notation"`` or ``"domain"``.
    domain : object or None
        The :class:`templan.domain.Domain` for a domain file.
    """

    model: TEM
    label: str
    kind: str
    domain: Any = None


_JSON_START = re.compile(r"\A\s*\{\s*(\"|\})")
_YAML_DOMAIN = re.compile(r"^actions\s*:", re.MULTILINE)
_BRACKETS = frozenset("<{[")
_OPENED_AT = re.compile(r"(opened|first) at position (\d+)")


def _line_col(text: str, position: int) -> tuple[int, int]:
    line = text.count("\n", 0, position) + 1
    column = position - (text.rfind("\n", 0, position) + 1) + 1
    return line, column


def _strip_comments(text: str) -> str:
    """Blank out ``#`` comments, keeping every other character's position."""
    if "#" not in text:
        return text
    out = []
    for line in text.split("\n"):
        kept = strip_comment(line)
        out.append(kept + " " * (len(line) - len(kept)))
    return "\n".join(out)


def _parse_notation(text: str, label: str, compact: bool, from_file: bool) -> TEM:
    from .notation import parse

    try:
        return parse(_strip_comments(text) if from_file else text, compact=compact)
    except NotationError as err:
        hint = ""
        if from_file and not _BRACKETS & set(_strip_comments(text)):
            hint = " (no group in the file: is it demonstrations? `templan learn` reads those)"
        if err.position is None:
            raise NotationError(f"{label}: {err.reason}{hint}") from None
        if from_file:
            line, column = _line_col(text, err.position)
            reason = _OPENED_AT.sub(
                lambda m: "{} at {}:{}".format(m.group(1), *_line_col(text, int(m.group(2)))),
                err.reason,
            )
            raise NotationError(f"{label}:{line}:{column}: {reason}{hint}") from None
        shown = text if len(text) <= 40 else text[:37] + "..."
        raise NotationError(
            f"model {shown!r}, position {err.position}: {err.reason}{hint}"
        ) from None


def _is_json(text: str) -> bool:
    """Does `text` parse as JSON (at any nesting depth, any integer size)?"""
    import json

    try:
        json.loads(text, parse_int=lambda digits: 0)
    except (ValueError, RecursionError):
        return False
    return True


def _read_all(path: str) -> str:
    """The whole text of a file (or stdin), newlines normalised to ``\\n``.

    At most :data:`MAX_MODEL_FILE` bytes are read: a longer file is a
    :class:`ModelFormatError` (``/dev/zero`` would never end).
    """
    handle = _open_binary(path)
    try:
        try:
            data = handle.read(MAX_MODEL_FILE + 1)
        except (OSError, EOFError, zlib.error) as err:  # e.g. a truncated or corrupt .gz file
            raise DemoError(f"{_label(path)}: cannot read the file: {err}") from None
    finally:
        if path != "-":
            handle.close()
    if len(data) > MAX_MODEL_FILE:
        raise ModelFormatError(
            f"{_label(path)}: longer than {MAX_MODEL_FILE >> 20} MiB ({MAX_MODEL_FILE:,} bytes), "
            "the most templan reads as a model or domain file"
        )
    lines = enumerate(io.BytesIO(data), start=1)
    return "".join(text for _, text in _decoded_lines(path, lines)).replace("\r\n", "\n")


def read_model(spec: str, *, compact: bool = False) -> ModelSource:
    """Read a model from a file, standard input or a notation string.

    Parameters
    ----------
    spec : str
        One of: a TEM JSON file (``templan learn -o``; recognised by a
        ``.json`` name or by its content), a domain YAML file (``.yaml`` or
        ``.yml``, or content with a top-level ``actions:`` key), a text file
        holding bracket notation (``#`` comments allowed), ``"-"`` for any
        of these on standard input, the notation itself
        (``"<{a b} c>"``: anything that is not a file and holds a bracket),
        a folder holding ``domain.yaml``, or the name of a shipped example
        domain (``"tea"``, see :mod:`templan.examples`).
    compact : bool
        Read notation with one character per action.

    Returns
    -------
    ModelSource

    Raises
    ------
    NotationError
        With ``file:line:column`` (or the position in the string) for bad notation.
    ModelFormatError
        Naming the file and the key, for bad JSON.
    DomainError
        From :func:`templan.domain.load_domain` for a bad domain file.
    FileNotFoundError
        If `spec` is neither a file nor notation.

    Examples
    --------
    >>> print(read_model("<{a b} c>").model)
    <{a b} c>
    >>> print(read_model("<{ab}c>", compact=True).model)
    <{a b} c>
    """
    import os

    from .model import TEM

    if isinstance(spec, os.PathLike):
        spec = os.fspath(spec)
    if not isinstance(spec, str):
        raise TypeError(
            f"read_model() takes a file name, '-' or bracket notation (str), not "
            f"{type(spec).__name__}"
        )
    if "\0" in spec and not _BRACKETS & set(spec):
        raise FileNotFoundError(errno.ENOENT, "a file name cannot hold a NUL character", spec)
    # A file, or a pipe such as /dev/stdin or a shell's <(...): anything but a folder.
    is_file = spec == "-" or (os.path.exists(spec) and not os.path.isdir(spec))
    if not is_file:
        if _BRACKETS & set(spec):
            return ModelSource(
                _parse_notation(spec, "<notation>", compact, False), "<notation>", "notation"
            )
        from .examples import hint, resolve

        found = resolve(spec)
        if found != spec and found.endswith((".yaml", ".yml")):
            return _read_domain(found, spec, None)  # a shipped example or DIR/domain.yaml
        if found != spec:
            raise ModelFormatError(
                f"{spec}: a shipped demo file, not a model (templan learn {spec} -o model.json "
                "learns one)"
            )
        if os.path.isdir(spec):
            raise IsADirectoryError(21, "is a directory, not a model file", spec)
        suggestion = hint(spec, "domain")
        raise FileNotFoundError(
            2,
            "no such file (and not a model in bracket notation"
            + (f"; {suggestion})" if suggestion else ")"),
            spec,
        )
    label = _label(spec)
    name = spec.lower()
    if name.endswith((".yaml", ".yml")):
        return _read_domain(spec, label, None)
    text = _read_all(spec)
    if not name.endswith(".json") and _JSON_START.match(text) and not _is_json(text):
        # Not JSON after all: notation whose first action starts with a quote
        # ({"a b}); if it is not notation either, report it as the JSON it looks like.
        try:
            return ModelSource(_parse_notation(text, label, compact, True), label, "notation")
        except NotationError:
            pass
    if name.endswith(".json") or _JSON_START.match(text):
        if '"templan-robust"' in text[:200]:
            raise ModelFormatError(
                f"{label}: a robust model (with floating or optional actions); the command "
                "line reads plain models only: load it in Python with "
                "templan.RobustTEM.from_json(), or learn without --floating/--outliers"
            )
        try:
            model = TEM.from_json(text)
        except ModelFormatError as err:
            first_line = str(err).split("\n", 1)[0]  # drop a notation error's caret lines
            raise ModelFormatError(f"{label}: {first_line}") from None
        if model.actions == ():
            raise ModelFormatError(f"{label}: the model is empty")
        return ModelSource(model, label, "json")
    if _YAML_DOMAIN.search(text):
        return _read_domain(spec, label, text)
    if not _strip_comments(text).strip():
        raise NotationError(f"{label}: the file is empty (expected a model)")
    return ModelSource(_parse_notation(text, label, compact, True), label, "notation")


def _read_domain(spec: str, label: str, text: str | None) -> ModelSource:
    from .domain import load_domain

    if spec == "-" or (text is not None and not is_regular_file(spec)):
        import io  # a pipe cannot be read twice: load the text already read

        stream = io.StringIO(text if text is not None else _read_all(spec))
        stream.name = "<stdin>" if spec == "-" else spec
        domain = load_domain(stream)
    else:
        domain = load_domain(spec)
    return ModelSource(domain.model, label, "domain", domain)
