"""Learning and validating at scale: event logs, Dask, validation reports.

Learning is a map-reduce (see :mod:`templan.summary`): every demo
contributes a small table, tables combine associatively and commutatively,
and the model follows from the combined table.  This module runs that
reduction on Dask, and checks every trace of a large log against a model or
a domain, locally or on Dask, with the same report either way.

Sources
-------
Every function here takes the traces from one *source*:

* a sequence or iterable of traces (each a sequence of action names); a
  trace's id is its 0-based index;
* paths (a path, a glob pattern or a list of them) of event logs in CSV
  (``.csv``, ``.csv.gz``) or Parquet (``.parquet``, ``.pq``): one event a
  row, a trace per case id, its events ordered by timestamp then file
  order, traces ordered by their first row in the files (files in the
  order given, patterns expanded in sorted order); a trace's id is its case
  id, a string;
* paths of demo text files (any other suffix): one demo a line, as
  ``templan learn`` reads them; a trace's id is ``"path:line"``;
* for the Dask engine also a :class:`dask.bag.Bag` of traces (ids are
  0-based indexes) or a :class:`dask.dataframe.DataFrame` of events with
  the log columns.

Dask is an optional extra: ``pip install "templan[dask]"`` (Dask, its
distributed scheduler, pandas and pyarrow).  Nothing here imports it
before it is needed.
"""

from __future__ import annotations

import glob
import os
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from ._intervals import combine as _combine_tables
from ._intervals import demo_flips, demo_generator, gc_paused, identity_generator
from .errors import DemoError
from .learn import check_sequence, positions, validate_names

if TYPE_CHECKING:  # pragma: no cover
    import dask.bag
    import pandas

    from .check import Problem
    from .model import TEM

__all__ = [
    "learn_dask",
    "check_log",
    "LogReport",
    "Violation",
    "read_log",
    "read_log_dask",
    "CASE",
    "ACTIVITY",
    "TIMESTAMP",
]

#: Default column names of event logs, as pm4py writes them.
CASE = "case:concept:name"
ACTIVITY = "concept:name"
TIMESTAMP = "time:timestamp"

_INSTALL_HINT = 'pip install "templan[dask]"'
_CSV_SUFFIXES = (".csv", ".csv.gz", ".csv.bz2", ".csv.zip", ".csv.xz")
_PARQUET_SUFFIXES = (".parquet", ".pq")
_ROW_BITS = 40  # a row key is (file number << 40) | row number
_SCHEDULER_NAMES = {
    "sync",
    "synchronous",
    "single-threaded",
    "threads",
    "threading",
    "processes",
    "multiprocessing",
}
#: Problem kinds of a TEM check, in the order reports list them.
_TEM_KINDS = (
    "unknown action",
    "repeated",
    "missing",
    "split apart",
    "out of order",
    "not reversible",
)
#: Kinds of a domain's problems, after the TEM's.
_DOMAIN_KINDS = ("precedence", "requires", "goal", "precondition")

# One element of a trace stream is a triple (key, trace id, trace):
# * key orders the traces of the source (tuples compare lexicographically);
#   positional traces have key (partition, index in partition) and id None
#   (the global index is resolved at the end from the partition sizes);
# * log traces have key (first row key,) and their case id.
_Element = tuple[tuple[int, ...], Any, Sequence[str]]


def _import_dask() -> Any:
    try:
        import dask
        import dask.bag
    except ImportError as err:
        raise ImportError(f"the Dask engine needs Dask: {_INSTALL_HINT}") from err
    return dask


def _import_pandas() -> Any:
    try:
        import pandas
    except ImportError as err:
        raise ImportError(f"reading CSV and Parquet logs needs pandas: {_INSTALL_HINT}") from err
    return pandas


# -- event logs ---------------------------------------------------------------


def _expand_paths(source: str | os.PathLike[str] | Iterable[str | os.PathLike[str]]) -> list[str]:
    """Paths of `source`, glob patterns expanded (sorted), in the order given."""
    items = [source] if isinstance(source, (str, os.PathLike)) else list(source)
    paths: list[str] = []
    for item in items:
        text = os.fspath(item)
        if glob.has_magic(text):
            matches = sorted(glob.glob(text))
            if not matches:
                raise FileNotFoundError(f"no file matches {text!r}")
            paths.extend(matches)
        elif os.path.isdir(text):
            raise IsADirectoryError(
                21,
                f"is a folder, not a log file (give the files, or a pattern such as "
                f"{os.path.join(text, '*.xes')!r})",
                text,
            )
        elif not os.path.isfile(text):
            from .examples import hint, resolve

            found = resolve(text)  # a shipped demo example by name, as the CLI takes it
            if found != text and not found.lower().endswith((".yaml", ".yml")):
                paths.append(found)
                continue
            suggestion = hint(text, "demos")
            raise FileNotFoundError(
                f"no such log file: {text!r}" + (f" ({suggestion})" if suggestion else "")
            )
        else:
            paths.append(text)
    if not paths:
        raise DemoError("no log files given")
    return paths


def _file_kind(path: str) -> str:
    lower = path.lower()
    if lower.endswith(_CSV_SUFFIXES):
        return "csv"
    if lower.endswith(_PARQUET_SUFFIXES):
        return "parquet"
    return "text"


def _paths_kind(paths: Sequence[str]) -> str:
    kinds = {_file_kind(p) for p in paths}
    if len(kinds) > 1:
        raise DemoError(
            "the log files mix kinds (" + ", ".join(sorted(kinds)) + "): give one kind at a time"
        )
    return kinds.pop()


def _is_paths(source: object) -> bool:
    """Paths are a str, a path, or a list or tuple of them (traces are never bare strings)."""
    if isinstance(source, (str, os.PathLike)):
        return True
    return (
        isinstance(source, (list, tuple))
        and bool(source)
        and all(isinstance(p, (str, os.PathLike)) for p in source)
    )


def _columns(path: str, kind: str) -> list[str]:
    if kind == "parquet":
        try:
            import pyarrow.parquet as pq
        except ImportError as err:
            raise ImportError(f"reading Parquet logs needs pyarrow: {_INSTALL_HINT}") from err
        return list(pq.read_schema(path).names)
    pd = _import_pandas()
    return [str(c) for c in pd.read_csv(path, nrows=0).columns]


@dataclass(frozen=True)
class _LogColumns:
    case: str
    activity: str
    timestamp: str | None

    def check(self, path: str, found: Sequence[str]) -> bool:
        """Raise if a needed column is missing; return whether timestamps are there."""
        for what, name in (("case id", self.case), ("activity", self.activity)):
            if name not in found:
                raise DemoError(
                    f"{path}: no {what} column {name!r} (columns: {', '.join(map(repr, found))};"
                    f" choose with {'case' if what == 'case id' else 'activity'}=...)"
                )
        return self.timestamp is not None and self.timestamp in found


def _normalize_events(
    pdf: pandas.DataFrame, number: int, path: str, cols: _LogColumns, timed: bool, line0: int
) -> pandas.DataFrame:
    """The events of one file (or partition) with the internal columns.

    ``_case`` and ``_act`` are strings, ``_ts`` the timestamp in UTC
    nanoseconds (0 without timestamps) and ``_row`` the row key, which
    orders rows as the files do.  `line0` is the file line of row 0 (for
    messages); rows are numbered from 1 for Parquet.
    """
    import numpy as np

    pd = _import_pandas()
    out = pd.DataFrame(index=pd.RangeIndex(len(pdf)))
    for name, column in (("case id", cols.case), ("activity", cols.activity)):
        values = pdf[column].reset_index(drop=True)
        missing = values.isna() | (values.astype("str") == "")
        if missing.any():
            row = int(np.flatnonzero(missing.to_numpy())[0])
            raise DemoError(f"{path}:{row + line0}: missing {name} in column {column!r}")
        out["_case" if name == "case id" else "_act"] = values.astype("str").str.strip()
    if timed:
        raw = pdf[cols.timestamp].reset_index(drop=True)  # type: ignore[index]
        types = pd.api.types
        numbers = None
        if types.is_bool_dtype(raw) or types.is_datetime64_any_dtype(raw):
            pass
        elif types.is_numeric_dtype(raw):
            numbers = raw.astype("float64")
        else:
            numbers = pd.to_numeric(raw, errors="coerce")
            if numbers.isna().any():
                numbers = None
        if numbers is not None:  # plain numbers: seconds, steps, ...
            if numbers.isna().any():
                row = int(np.flatnonzero(numbers.isna().to_numpy())[0])
                raise DemoError(f"{path}:{row + line0}: missing timestamp in {cols.timestamp!r}")
            out["_ts"] = (numbers.to_numpy(dtype="float64") * 1e9).round().astype("int64")
            out["_row"] = _row_keys(number, len(pdf))
            return out
        if types.is_datetime64_any_dtype(raw):
            stamps = pd.to_datetime(raw, utc=True)
        else:
            stamps = pd.to_datetime(raw, utc=True, format="ISO8601", errors="coerce")
        bad = stamps.isna()
        if bad.any():
            row = int(np.flatnonzero(bad.to_numpy())[0])
            value = raw.iloc[row]
            what = (
                "missing timestamp"
                if value is None or str(value) in ("", "nan", "NaT")
                else (f"cannot read timestamp {str(value)!r} (ISO 8601 expected)")
            )
            raise DemoError(f"{path}:{row + line0}: {what} in column {cols.timestamp!r}")
        out["_ts"] = stamps.dt.as_unit("ns").astype("int64").to_numpy()
    else:
        out["_ts"] = np.zeros(len(pdf), dtype="int64")
    out["_row"] = _row_keys(number, len(pdf))
    return out


def _row_keys(number: int, rows: int) -> Any:
    """Row keys of file `number`: ``(number << 40) + row``, in file order."""
    import numpy as np

    return (np.int64(number) << np.int64(_ROW_BITS)) + np.arange(rows, dtype="int64")


def _read_events(number: int, path: str, kind: str, cols: _LogColumns, timed: bool) -> Any:
    """Read one CSV or Parquet file into a normalised event frame."""
    pd = _import_pandas()
    wanted = [cols.case, cols.activity] + ([cols.timestamp] if timed else [])
    if kind == "csv":
        pdf = pd.read_csv(path, dtype=str, usecols=wanted, keep_default_na=False, na_filter=False)
        line0 = 2  # the header is line 1
    else:
        pdf = pd.read_parquet(path, columns=wanted)
        line0 = 1
    return _normalize_events(pdf, number, path, cols, timed, line0)


def _group_traces(events: Any) -> list[_Element]:
    """Traces of a frame of normalised events: ``[(key, case, trace)]`` by key.

    A trace lists its case's activities by timestamp, then row key (file
    order); its key is the smallest row key of the case.  Cases and
    activities are factorised to integer codes first, so grouping is an
    integer sort and the traces share one string object per action name.
    """
    import numpy as np

    pd = _import_pandas()
    if len(events) == 0:
        return []
    cases, case_names = pd.factorize(events["_case"])
    acts, act_names = pd.factorize(events["_act"])
    rows = events["_row"].to_numpy()
    order = np.lexsort((rows, events["_ts"].to_numpy(), cases))  # the last key sorts first
    cases, acts, rows = cases[order], acts[order], rows[order]
    cut = np.flatnonzero(cases[1:] != cases[:-1]) + 1
    starts = np.concatenate(([0], cut)).tolist()
    ends = np.concatenate((cut, [len(cases)])).tolist()
    firsts = np.minimum.reduceat(rows, starts).tolist()
    names = [str(a) for a in act_names]
    ids = [str(case_names[c]) for c in cases[starts].tolist()]
    codes = acts.tolist()
    pick = names.__getitem__
    traces: list[_Element] = [
        ((f,), tid, tuple(map(pick, codes[s:e]))) for f, tid, s, e in zip(firsts, ids, starts, ends)
    ]
    traces.sort(key=lambda t: t[0])
    return traces


def _log_columns(case: str, activity: str, timestamp: str | None) -> _LogColumns:
    for name, value in (("case", case), ("activity", activity)):
        if not isinstance(value, str) or not value:
            raise DemoError(f"{name}= must name a column, not {value!r}")
    if timestamp is not None and (not isinstance(timestamp, str) or not timestamp):
        raise DemoError(f"timestamp= must name a column or be None, not {timestamp!r}")
    return _LogColumns(case, activity, timestamp)


def _log_plan(paths: Sequence[str], cols: _LogColumns) -> tuple[str, list[bool]]:
    """Check every file's header up front; return the kind and which files have timestamps."""
    kind = _paths_kind(paths)
    timed = [cols.check(p, _columns(p, kind)) for p in paths] if kind != "text" else []
    if cols.timestamp is not None and cols.timestamp != TIMESTAMP and not all(timed):
        missing = paths[timed.index(False)]
        raise DemoError(f"{missing}: no timestamp column {cols.timestamp!r}")
    return kind, timed


def _text_elements(number: int, path: str) -> Iterator[_Element]:
    # The demo reader's lines: capped at MAX_LINE, .gz, a byte order mark and
    # lone CRs handled, bad UTF-8 a DemoError with its line (open() read a
    # line whole, however long, and raised UnicodeDecodeError).
    from .readers import _text_lines, read_demo_lines

    lines = (text for _, text in _text_lines(path, None))
    for line, demo in read_demo_lines(lines, path=path):
        yield ((number, line), f"{path}:{line}", demo)


# How a partition function reads its partition of the bag (see _elements_of).
_ELEMENTS, _POSITIONAL, _TEXT = 0, 1, 2


def _elements_of(part: Iterable[Any], numbers: Iterable[int], reader: int) -> Iterable[_Element]:
    """The elements of one partition, read lazily inside the task that uses them.

    `part` holds elements, traces (keyed here by partition number and
    index), or ``(file number, path)`` of demo text files (read here line
    by line), so a partition is never held in memory as a whole.
    """
    if reader == _POSITIONAL:
        (p,) = list(numbers)
        return (((p, j), None, trace) for j, trace in enumerate(part))
    if reader == _TEXT:
        return (e for number, path in part for e in _text_elements(number, path))
    return part


def _text_pairs(part: Iterable[tuple[int, str]]) -> list[tuple[str, tuple[str, ...]]]:
    return [(tid, tuple(d)) for number, path in part for _, tid, d in _text_elements(number, path)]


def read_log(
    paths: str | os.PathLike[str] | Iterable[str | os.PathLike[str]],
    *,
    case: str = CASE,
    activity: str = ACTIVITY,
    timestamp: str | None = TIMESTAMP,
) -> Iterator[tuple[str, tuple[str, ...]]]:
    """Read event logs into traces, one per case, in one process.

    Parameters
    ----------
    paths : path, glob pattern, or list of them
        CSV (``.csv``, ``.csv.gz``) or Parquet (``.parquet``, ``.pq``)
        event logs with one event a row; other files are read as demo text
        (one demo a line, ids ``"path:line"``).
    case, activity : str
        Column names of the case id and of the action (pm4py's defaults).
    timestamp : str or None
        Column of the event time (ISO 8601 text or a timestamp type).  When
        it is absent from a file (or None) events keep file order.

    Yields
    ------
    (str, tuple of str)
        The case id and its trace.  A trace lists its case's activities by
        timestamp, then file order (files in the order given); traces come
        in the order of their first row.

    Raises
    ------
    FileNotFoundError
        If a path does not exist or a pattern matches nothing.
    DemoError
        If a column is missing, or a row has no case id, no activity or an
        unreadable timestamp (the message names the file and line).
    ImportError
        If pandas (or pyarrow, for Parquet) is not installed.

    See Also
    --------
    read_log_dask : the same on Dask.

    Notes
    -----
    Reads every file before yielding (a case may span files): memory grows
    with the number of events.  Timestamps are compared in UTC; text
    without a zone is taken as UTC.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "log.csv"
    >>> _ = path.write_text(
    ...     "case:concept:name,concept:name,time:timestamp\\n"
    ...     "c1,pick,2024-05-01T10:00:02\\n"
    ...     "c2,place,2024-05-01T11:00:00\\n"
    ...     "c1,place,2024-05-01T10:00:01\\n"
    ...     "c2,pick,2024-05-01T11:00:01\\n"
    ... )
    >>> list(read_log(path))
    [('c1', ('place', 'pick')), ('c2', ('place', 'pick'))]
    """
    cols = _log_columns(case, activity, timestamp)
    files = _expand_paths(paths)
    kind, timed = _log_plan(files, cols)
    return _read_log(files, kind, timed, cols)


def _read_log(
    files: list[str], kind: str, timed: list[bool], cols: _LogColumns
) -> Iterator[tuple[str, tuple[str, ...]]]:
    for _, tid, trace in _local_log_elements(files, kind, timed, cols):
        yield tid, tuple(trace)


def _local_log_elements(
    files: list[str], kind: str, timed: list[bool], cols: _LogColumns
) -> Iterator[_Element]:
    if kind == "text":
        for number, path in enumerate(files):
            yield from _text_elements(number, path)
        return
    pd = _import_pandas()
    frames = [_read_events(i, p, kind, cols, timed[i]) for i, p in enumerate(files)]
    yield from _group_traces(pd.concat(frames, ignore_index=True))


def _event_meta() -> Any:
    pd = _import_pandas()
    return _normalize_events(
        pd.DataFrame({"c": pd.Series([], dtype="str"), "a": pd.Series([], dtype="str")}),
        0,
        "",
        _LogColumns("c", "a", None),
        False,
        0,
    )


def _frame_events(frame: Any, cols: _LogColumns) -> Any:
    """Normalise a Dask DataFrame of events, partition by partition."""
    found = [str(c) for c in frame.columns]
    timed = cols.check("<dataframe>", found)
    return frame.map_partitions(
        _normalize_partition, cols, timed, meta=_event_meta(), enforce_metadata=False
    )


def _normalize_partition(
    pdf: Any, cols: _LogColumns, timed: bool, partition_info: dict[str, Any] | None = None
) -> Any:
    number = partition_info["number"] if partition_info else 0
    return _normalize_events(pdf, number, f"<dataframe partition {number}>", cols, timed, 1)


def _log_bag(events: Any, partitions: int | None) -> Any:
    """Shuffle events by case and group each partition into traces.

    The shuffle is task based: it runs on every scheduler (Dask's peer to
    peer shuffle does not survive the conversion of the frame to a bag).
    """
    dask = _import_dask()
    import dask.bag as db

    count = partitions or events.npartitions
    shuffled = events.shuffle(on="_case", npartitions=count, shuffle_method="tasks")
    return db.from_delayed([dask.delayed(_group_traces)(p) for p in shuffled.to_delayed()])


def _file_bag(files: list[str], cols: _LogColumns, partitions: int | None) -> tuple[Any, int]:
    """A bag for log files and how to read its partitions (text: one file a partition)."""
    _import_dask()
    import dask.bag as db
    import dask.dataframe as dd

    kind, timed = _log_plan(files, cols)
    if kind == "text":
        return db.from_sequence(list(enumerate(files)), npartitions=len(files)), _TEXT
    jobs = [(i, p, kind, cols, timed[i]) for i, p in enumerate(files)]
    events = dd.from_map(_read_events_job, jobs, meta=_event_meta(), enforce_metadata=False)
    return _log_bag(events, partitions), _ELEMENTS


def _read_events_job(job: tuple[int, str, str, _LogColumns, bool]) -> Any:
    return _read_events(*job)


def _drop_key(element: _Element) -> tuple[Any, tuple[str, ...]]:
    return element[1], tuple(element[2])


def read_log_dask(
    paths: str | os.PathLike[str] | Iterable[str | os.PathLike[str]],
    *,
    case: str = CASE,
    activity: str = ACTIVITY,
    timestamp: str | None = TIMESTAMP,
    partitions: int | None = None,
) -> dask.bag.Bag:
    """Read event logs into a Dask bag of ``(case id, trace)`` pairs.

    The same traces as :func:`read_log`, grouped in parallel: events are
    read one file per task, shuffled by case id into `partitions`
    partitions (default: one per file) and grouped there.  The bag's order
    is not the log's; each partition lists its traces in log order.

    Parameters
    ----------
    paths, case, activity, timestamp
        As :func:`read_log`.
    partitions : int, optional
        Number of partitions after the shuffle (default: one per file).

    Raises
    ------
    FileNotFoundError, DemoError
        As :func:`read_log`; column names are checked when the bag is
        built, rows when it is computed.
    ImportError
        If Dask is not installed (``pip install "templan[dask]"``).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "log.csv"
    >>> _ = path.write_text("case:concept:name,concept:name\\nc1,a\\nc1,b\\nc2,b\\nc2,a\\n")
    >>> sorted(read_log_dask(path).compute(scheduler="synchronous"))
    [('c1', ('a', 'b')), ('c2', ('b', 'a'))]
    """
    cols = _log_columns(case, activity, timestamp)
    bag, reader = _file_bag(_expand_paths(paths), cols, partitions)
    if reader == _TEXT:
        return bag.map_partitions(_text_pairs)
    return bag.map(_drop_key)


# -- sources ------------------------------------------------------------------


def _bag_elements(
    source: Any, partitions: int | None, cols: _LogColumns
) -> tuple[Any, Any, int, Callable[[Any], str]]:
    """A Dask bag for `source`, its partition numbers (a bag), how to read its
    partitions, and how to name a trace in messages."""
    _import_dask()
    import dask.bag as db
    import dask.dataframe as dd

    label = _index_label
    if isinstance(source, dd.DataFrame):
        bag, reader, label = (
            _log_bag(_frame_events(source, cols), partitions),
            _ELEMENTS,
            _case_label,
        )
    elif _is_paths(source):
        files = _expand_paths(source)
        label = _text_label if _paths_kind(files) == "text" else _case_label
        bag, reader = _file_bag(files, cols, partitions)
    elif isinstance(source, db.Bag):
        bag = source if partitions is None else source.repartition(partitions)
        reader = _POSITIONAL
    else:
        if isinstance(source, (str, bytes)):
            raise DemoError("traces must be an iterable of traces, not a bare string")
        traces = list(source)
        count = partitions or max(1, min(64, len(traces) // 2000))
        bag = db.from_sequence(traces, npartitions=max(1, min(count, len(traces))))
        reader = _POSITIONAL
    numbers = db.range(bag.npartitions, npartitions=bag.npartitions)
    return bag, numbers, reader, label


def _local_elements(
    source: Any, cols: _LogColumns
) -> tuple[Iterable[_Element], Callable[[Any], str]]:
    if _is_paths(source):
        files = _expand_paths(source)
        kind, timed = _log_plan(files, cols)
        label = _text_label if kind == "text" else _case_label
        return _local_log_elements(files, kind, timed, cols), label
    module = type(source).__module__
    if module.startswith("dask"):
        raise DemoError(f"a Dask {type(source).__name__} needs engine='dask'")
    if isinstance(source, (str, bytes)):
        raise DemoError("traces must be an iterable of traces, not a bare string")
    try:
        iterator = iter(source)
    except TypeError:
        raise DemoError(
            f"traces must be an iterable of traces, not {type(source).__name__}"
        ) from None
    return (((0, j), None, t) for j, t in enumerate(iterator)), _index_label


def _index_label(tid: Any) -> str:
    return f"trace {tid + 1 if isinstance(tid, int) else tid}"  # counted from 1, like demos


def _case_label(tid: Any) -> str:
    return f"case {tid!r}"


def _text_label(tid: Any) -> str:
    return str(tid)


def _resolve_id(key: tuple[int, ...], tid: Any, sizes: dict[int, int]) -> Any:
    """The id of a trace: its case id, or its global index from the partition sizes."""
    if tid is not None:
        return tid
    part, j = key
    return sum(n for p, n in sizes.items() if p < part) + j


@contextmanager
def _scheduler(scheduler: Any) -> Iterator[Any]:
    """What to pass to ``dask.compute(scheduler=...)``: an address opens a Client."""
    if isinstance(scheduler, str) and scheduler not in _SCHEDULER_NAMES:
        try:
            from distributed import Client
        except ImportError as err:
            raise ImportError(
                f"connecting to a scheduler needs dask.distributed: {_INSTALL_HINT}"
            ) from err
        with Client(scheduler, set_as_default=False) as client:
            yield client
        return
    yield scheduler


def _compute(obj: Any, scheduler: Any) -> Any:
    dask = _import_dask()
    if scheduler is None:
        return dask.compute(obj)[0]
    return dask.compute(obj, scheduler=scheduler)[0]


# -- learning -----------------------------------------------------------------


class _LearnPart:
    """What part of a log says about the model (a value of the reduction).

    `names` is this part's reference (its first valid trace, or the given
    reference), `right`, `left`, `flips` the combined tables relative to it;
    `error` the first trace, by key, known to be bad: ``(key, id, trace)``.
    """

    __slots__ = (
        "error",
        "first_key",
        "flips",
        "left",
        "n_demos",
        "names",
        "ref_id",
        "ref_key",
        "right",
        "sizes",
    )

    def __init__(self) -> None:
        self.first_key: tuple[int, ...] | None = None
        self.ref_key: tuple[int, ...] | None = None
        self.ref_id: Any = None
        self.names: tuple[str, ...] | None = None
        self.right: list[int] = []
        self.left: list[int] = []
        self.flips: list[bool] = []
        self.n_demos = 0
        self.sizes: dict[int, int] = {}
        self.error: tuple[tuple[int, ...], Any, Any] | None = None

    def __getstate__(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in self.__slots__}

    def __setstate__(self, state: dict[str, Any]) -> None:
        for k in self.__slots__:
            setattr(self, k, state[k])


def _learn_partition(elements: Iterable[_Element], reference: tuple[str, ...] | None) -> _LearnPart:
    """Summarise one partition: O(n) memory, stops at its first bad trace."""
    part = _LearnPart()
    names = reference
    index: dict[str, int] = {}
    tables: tuple[list[int], list[int], list[bool]] | None = None
    if names is not None:
        index = {a: i for i, a in enumerate(names)}
        right, left = identity_generator(len(names))
        tables = (right, left, [False] * max(len(names) - 1, 0))
    count = 0
    positional = False
    for key, tid, trace in elements:
        if part.first_key is None:
            part.first_key = key
            positional = tid is None
        count += 1
        try:
            seq = check_sequence(trace, None)
            if names is None:
                names = validate_names(seq, None)
                index = {a: i for i, a in enumerate(names)}
                right, left = identity_generator(len(names))
                tables = (right, left, [False] * max(len(names) - 1, 0))
                part.ref_key, part.ref_id = key, tid
                part.n_demos = 1
                continue
            with gc_paused():
                pos = positions(seq, index, names, None)
                right, left = demo_generator(pos)
                tables = _combine_tables(tables, (right, left, demo_flips(pos)))  # type: ignore[arg-type]
        except DemoError:
            part.error = (key, tid, trace)
            break
        part.n_demos += 1
    if positional and part.first_key is not None:
        part.sizes = {part.first_key[0]: count}
    if names is not None and tables is not None:
        part.names = names
        part.right, part.left, part.flips = tables
        if reference is not None:
            part.ref_key, part.ref_id = (), None
    return part


def _rebased(part: _LearnPart, names: tuple[str, ...]) -> tuple[list[int], list[int], list[bool]]:
    """`part`'s tables relative to another reference order of the same actions.

    The tables only matter through the model they define, and a teaching
    set of that model (2 or 3 of its plans) defines it too; so summarising
    the teaching set against the new reference gives tables that combine
    as `part`'s would.  O(n).
    """
    from .summary import Summary, to_model

    model = to_model(Summary(part.names, part.right, part.left, part.flips, 1))  # type: ignore[arg-type]
    index = {a: i for i, a in enumerate(names)}
    right, left = identity_generator(len(names))
    tables = (right, left, [False] * max(len(names) - 1, 0))
    for plan in model.teaching_set():
        pos = positions(plan, index, names, None)
        r, left_ = demo_generator(pos)
        tables = _combine_tables(tables, (r, left_, demo_flips(pos)))
    return tables


def _merge_learn(parts: Iterable[_LearnPart]) -> _LearnPart:
    """Merge partition summaries; associative and commutative.

    The merged reference is the one with the smallest key; a part whose
    reference has other actions makes that reference a bad trace.
    """
    items = list(parts)
    out = _LearnPart()
    errors = [p.error for p in items if p.error is not None]
    keys = [p.first_key for p in items if p.first_key is not None]
    out.first_key = min(keys) if keys else None
    for p in items:
        out.sizes.update(p.sizes)
        out.n_demos += p.n_demos
    refs = sorted((p for p in items if p.names is not None), key=lambda p: p.ref_key)  # type: ignore[arg-type, return-value]
    if refs:
        base = refs[0]
        out.names, out.ref_key, out.ref_id = base.names, base.ref_key, base.ref_id
        tables = (base.right, base.left, base.flips)
        actions = frozenset(base.names)  # type: ignore[arg-type]
        for p in refs[1:]:
            if p.names == base.names:
                if not errors:
                    tables = _combine_tables(tables, (p.right, p.left, p.flips))
            elif frozenset(p.names) == actions:  # type: ignore[arg-type]
                if not errors:
                    tables = _combine_tables(tables, _rebased(p, base.names))  # type: ignore[arg-type]
            else:
                errors.append((p.ref_key, p.ref_id, p.names))  # type: ignore[arg-type]
        out.right, out.left, out.flips = (list(t) for t in tables)  # type: ignore[assignment]
    if errors:
        out.error = min(errors, key=lambda e: e[0])
    return out


def _learn_result(
    part: _LearnPart, reference: tuple[str, ...] | None, label: Callable[[Any], str]
) -> TEM:
    """The model of a merged summary, or the error of its first bad trace."""
    from .summary import Summary, to_model

    if part.error is not None:
        _raise_trace_error(part, reference, label)
    if part.names is None or part.first_key is None or part.n_demos == 0:
        raise DemoError("no demos: learning needs at least one demonstration")
    summary = Summary(part.names, part.right, part.left, part.flips, part.n_demos)
    return to_model(summary)


def _raise_trace_error(
    part: _LearnPart, reference: tuple[str, ...] | None, label: Callable[[Any], str]
) -> None:
    """Re-check the first bad trace exactly as :func:`templan.learn` would and raise."""
    key, tid, trace = part.error  # type: ignore[misc]
    number = _resolve_id(key, tid, part.sizes) if tid is None else None
    try:
        seq = check_sequence(trace, number)
        if reference is None and key == part.first_key:
            validate_names(seq, number)
        else:
            names = reference if reference is not None else part.names
            positions(seq, {a: i for i, a in enumerate(names)}, names, number)  # type: ignore[arg-type]
    except DemoError as err:
        if tid is None:
            raise
        raise _renamed(err, label(tid)) from None
    raise DemoError(f"{label(tid)}: bad trace")  # pragma: no cover (merge invariant)


def _renamed(err: DemoError, where: str) -> DemoError:
    """`err` with `where` (a case id or file:line) in place of a demo number."""
    new = DemoError(err.reason, position=err.position, action=err.action, hint=err.hint)
    text = str(new)
    new.args = (f"{where}, {text}" if err.position is not None else f"{where}: {text}",)
    return new


def learn_dask(
    source: Any,
    *,
    reference: Sequence[str] | TEM | None = None,
    scheduler: Any = None,
    partitions: int | None = None,
    case: str = CASE,
    activity: str = ACTIVITY,
    timestamp: str | None = TIMESTAMP,
    split_every: int = 8,
) -> TEM:
    """Learn the model of a large log on Dask; the same model as :func:`templan.learn`.

    Each partition summarises its traces in one streaming pass (O(n)
    memory, see :func:`templan.summarise`); the summaries are merged by a
    tree reduction (:meth:`dask.bag.Bag.reduction`), which is valid because
    merging is associative and commutative; the model is built from the
    last summary.

    Parameters
    ----------
    source : traces, paths, dask.bag.Bag or dask.dataframe.DataFrame
        Where the traces come from (see :mod:`templan.scale`): traces in
        memory, CSV/Parquet event logs or demo text files (paths or glob
        patterns), a bag of traces, or a frame of events.
    reference : sequence of str or TEM, optional
        The order the model's actions are numbered and printed in.  By
        default the first trace's, exactly as :func:`templan.learn` does;
        it must be a plan of the learned model (one of the traces, say),
        otherwise the model is that of the traces plus `reference`.
    scheduler : str or distributed.Client, optional
        ``None`` for Dask's default (a ``distributed.Client`` that is
        already running, else the bag's default); ``"synchronous"``,
        ``"threads"`` or ``"processes"``; a ``Client``; or a scheduler
        address such as ``"tcp://10.0.0.5:8786"``, connected to for this
        call.
    partitions : int, optional
        Number of partitions: of traces in memory (default about one per
        2000 traces, at most 64), or of a bag (repartitioned), or of an
        event log after shuffling by case id (default one per file).  Demo
        text files are read one file per partition, line by line.
    case, activity, timestamp : str
        Column names of event logs (as :func:`read_log`).
    split_every : int
        Fan-in of the tree reduction.

    Returns
    -------
    TEM
        Equal to ``learn(traces)``, with the same text (given the same
        first trace) and ``n_demos``.

    Raises
    ------
    DemoError
        If there is no trace, or a trace is not a permutation of the
        first.  The error is the one :func:`templan.learn` raises for the
        first bad trace in log order, whatever the scheduler: ``demo k``
        for traces in memory or in a bag, the case id or ``file:line`` for
        files.
    FileNotFoundError
        If a path does not exist.
    ImportError
        If Dask is not installed (``pip install "templan[dask]"``).

    See Also
    --------
    templan.learn : the same in one process, streaming.
    check_log : validate a log against a model.

    Notes
    -----
    O(K n) work spread over the workers, O(n) memory per partition task and
    per reduction step, plus the shuffle of events by case id for event
    logs.  Without a `reference`, each partition summarises against its own
    first trace, and a merge whose references differ re-expresses one side
    against the other through a teaching set of its model (O(n)).

    Examples
    --------
    >>> from templan import learn
    >>> demos = [list("abcd"), list("bacd"), list("abdc")]
    >>> model = learn_dask(demos, scheduler="synchronous", partitions=2)
    >>> print(model)
    <{a b} {c d}>
    >>> model == learn(demos), model.n_demos
    (True, 3)
    """
    from .summary import _reference

    cols = _log_columns(case, activity, timestamp)
    names = _reference(reference)[0] if reference is not None else None
    dask = _import_dask()
    with _scheduler(scheduler) as chosen:
        bag, numbers, reader, label = _bag_elements(source, partitions, cols)
        shared = dask.delayed(names, pure=True, traverse=False)
        parts = bag.map_partitions(_learn_partitions, numbers, reader, shared)
        merged = parts.reduction(_single, _merge_learn, split_every=split_every)
        part = _compute(merged, chosen)
    return _learn_result(part, names, label)


def _learn_partitions(
    part: Iterable[Any], numbers: Iterable[int], reader: int, reference: Any
) -> list[_LearnPart]:
    return [_learn_partition(_elements_of(part, numbers, reader), reference)]


def _single(parts: Iterable[Any]) -> Any:
    """The one summary of a partition of summaries."""
    (part,) = list(parts)
    return part


# -- validation ---------------------------------------------------------------


@dataclass(frozen=True)
class Violation:
    """One example of a kind of violation in a log: which trace, where, what.

    Attributes
    ----------
    trace : int or str
        The trace's id: its 0-based index (printed counting from 1, like
        demos), case id, or ``"path:line"``.
    position : int or None
        0-based position of the first problem of this kind in the trace
        (``None`` for a missing action).
    action : str or None
    group : str or None
        The broken group, in notation (abbreviated when long).
    message : str
        The problem in words, as :class:`templan.Problem` prints it.
    """

    trace: Any
    position: int | None
    action: str | None
    group: str | None
    message: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "trace": self.trace,
            "position": self.position,
            "action": self.action,
            "group": self.group,
            "message": self.message,
        }


@dataclass(frozen=True)
class LogReport:
    """What checking every trace of a log found: counts and first examples.

    Truthy when every trace is valid.  The same log gives an equal report
    on every engine and scheduler.

    Attributes
    ----------
    traces : int
        Number of traces checked.
    valid : int
        How many were valid.
    counts : dict of str to int
        For each kind of violation, how many traces have at least one.
        Kinds are the :attr:`templan.Problem.reason` of a TEM check
        (``"unknown action"``, ``"repeated"``, ``"missing"``,
        ``"split apart"``, ``"out of order"``, ``"not reversible"``) and,
        for a domain, ``"precedence"`` (an ``after:`` rule broken),
        ``"requires"`` (a fact false when the action runs), ``"goal"`` (a
        goal fact false at the end) or ``"precondition"`` (any other).
        Listed in that order.
    problems : dict of str to int
        For each kind, the number of problems (a trace may miss several
        actions).
    examples : dict of str to tuple of Violation
        For each kind, its first traces in log order (at most the
        ``examples`` asked for), each with the first problem of that kind.
    """

    traces: int
    valid: int
    counts: dict[str, int] = field(default_factory=dict)
    problems: dict[str, int] = field(default_factory=dict)
    examples: dict[str, tuple[Violation, ...]] = field(default_factory=dict)

    @property
    def invalid(self) -> int:
        """Number of invalid traces."""
        return self.traces - self.valid

    def __bool__(self) -> bool:
        return self.valid == self.traces

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (what ``templan check --report`` writes).

        Examples
        --------
        >>> from templan import parse
        >>> report = check_log(parse("<{a b} c>"), [list("abc"), list("acb")])
        >>> report.to_dict()["kinds"]["split apart"]["traces"]
        1
        """
        return {
            "ok": bool(self),
            "traces": self.traces,
            "valid": self.valid,
            "invalid": self.invalid,
            "kinds": {
                kind: {
                    "traces": self.counts[kind],
                    "problems": self.problems[kind],
                    "examples": [v.to_dict() for v in self.examples.get(kind, ())],
                }
                for kind in self.counts
            },
        }

    def __str__(self) -> str:
        noun = "trace" if self.traces == 1 else "traces"
        lines = [f"{self.traces} {noun}: {self.valid} valid, {self.invalid} invalid"]
        for kind, count in self.counts.items():
            lines.append(f"  {kind}: {count} trace(s), {self.problems[kind]} problem(s)")
            for v in self.examples.get(kind, ()):
                shown = v.trace + 1 if isinstance(v.trace, int) else repr(v.trace)
                lines.append(f"    trace {shown}: {v.message}")
        return "\n".join(lines)


def _kind(problem: Problem) -> str:
    """The kind a report counts `problem` under."""
    reason = problem.reason
    if reason in _TEM_KINDS:
        return reason
    if reason.startswith("must come after"):
        return "precedence"
    if reason.startswith("requires"):
        return "requires"
    if problem.position is None:
        return "goal"
    return "precondition"


def _kind_order(kind: str) -> int:
    return (_TEM_KINDS + _DOMAIN_KINDS).index(kind)


class _CheckPart:
    """Counts and first examples of part of a log (a value of the reduction)."""

    __slots__ = ("counts", "error", "examples", "problems", "sizes", "traces", "valid")

    def __init__(self) -> None:
        self.traces = 0
        self.valid = 0
        self.counts: dict[str, int] = {}
        self.problems: dict[str, int] = {}
        # kind -> [(key, id, position, action, group, message)] in key order
        self.examples: dict[str, list[tuple[Any, ...]]] = {}
        self.sizes: dict[int, int] = {}
        self.error: tuple[tuple[int, ...], Any, Any] | None = None

    def __getstate__(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in self.__slots__}

    def __setstate__(self, state: dict[str, Any]) -> None:
        for k in self.__slots__:
            setattr(self, k, state[k])


class _Checker:
    """Checks one trace against a model (fast accept first) or a domain."""

    __slots__ = ("examples", "target")

    def __init__(self, target: Any, examples: int):
        self.target = target
        self.examples = examples

    def __getstate__(self) -> tuple[Any, int]:
        return self.target, self.examples

    def __setstate__(self, state: tuple[Any, int]) -> None:
        self.target, self.examples = state

    def problems(self, trace: Sequence[str]) -> tuple[Problem, ...]:
        from .check import accepts, check
        from .model import TEM

        target = self.target
        if isinstance(target, TEM):
            if accepts(target, trace):
                return ()
            return check(target, trace).problems
        result = target.validate(trace)
        return () if result else tuple(result.problems)

    def __call__(self, elements: Iterable[_Element]) -> _CheckPart:
        part = _CheckPart()
        limit = self.examples
        counts, problems, examples = part.counts, part.problems, part.examples
        first: tuple[int, ...] | None = None
        count = 0
        for key, tid, trace in elements:
            if first is None:
                first = key
            count += 1
            try:
                check_sequence(trace, None, "trace")
                found = self.problems(trace)
            except DemoError:
                part.error = (key, tid, trace)
                break
            if not found:
                part.valid += 1
                continue
            seen: dict[str, Problem] = {}
            for p in found:
                kind = _kind(p)
                problems[kind] = problems.get(kind, 0) + p.count  # each repeat counts
                if kind not in seen:
                    seen[kind] = p
            for kind, p in seen.items():
                counts[kind] = counts.get(kind, 0) + 1
                shown = examples.setdefault(kind, [])
                if len(shown) < limit:
                    shown.append((key, tid, p.position, p.action, p.group, str(p)))
        part.traces = count if part.error is None else count - 1
        if first is not None and len(first) == 2:
            part.sizes = {first[0]: count}
        return part


def _merge_check(parts: Iterable[_CheckPart], limit: int) -> _CheckPart:
    """Merge check summaries: sums, and the first `limit` examples by key."""
    out = _CheckPart()
    errors = []
    for p in parts:
        out.traces += p.traces
        out.valid += p.valid
        out.sizes.update(p.sizes)
        for kind, n in p.counts.items():
            out.counts[kind] = out.counts.get(kind, 0) + n
        for kind, n in p.problems.items():
            out.problems[kind] = out.problems.get(kind, 0) + n
        for kind, shown in p.examples.items():
            out.examples.setdefault(kind, []).extend(shown)
        if p.error is not None:
            errors.append(p.error)
    for shown in out.examples.values():
        shown.sort(key=lambda e: e[0])
        del shown[limit:]
    if errors:
        out.error = min(errors, key=lambda e: e[0])
    return out


class _Merge:
    """Picklable aggregate of check summaries."""

    __slots__ = ("limit",)

    def __init__(self, limit: int):
        self.limit = limit

    def __getstate__(self) -> int:
        return self.limit

    def __setstate__(self, state: int) -> None:
        self.limit = state

    def __call__(self, parts: Iterable[_CheckPart]) -> _CheckPart:
        return _merge_check(parts, self.limit)


def _report(part: _CheckPart, label: Callable[[Any], str]) -> LogReport:
    if part.error is not None:
        key, tid, trace = part.error
        number = _resolve_id(key, tid, part.sizes)
        try:
            check_sequence(trace, number if tid is None else None, "trace")
        except DemoError as err:
            if tid is None:
                raise
            raise _renamed(err, label(tid)) from None
    kinds = sorted(part.counts, key=_kind_order)
    examples = {
        kind: tuple(
            Violation(_resolve_id(key, tid, part.sizes), pos, action, group, message)
            for key, tid, pos, action, group, message in part.examples[kind]
        )
        for kind in kinds
    }
    return LogReport(
        part.traces,
        part.valid,
        {k: part.counts[k] for k in kinds},
        {k: part.problems[k] for k in kinds},
        examples,
    )


def check_log(
    model_or_domain: Any,
    traces: Any,
    *,
    engine: str = "local",
    scheduler: Any = None,
    partitions: int | None = None,
    examples: int = 5,
    case: str = CASE,
    activity: str = ACTIVITY,
    timestamp: str | None = TIMESTAMP,
    split_every: int = 8,
) -> LogReport:
    """Check every trace of a log against a model or a domain; count what is wrong.

    Parameters
    ----------
    model_or_domain : TEM or Domain
        A model (traces are checked with :meth:`TEM.check`) or a domain
        (with ``domain.validate``, preconditions included).
    traces : traces, paths, dask.bag.Bag or dask.dataframe.DataFrame
        The log (see :mod:`templan.scale`).
    engine : {"local", "dask"}
        ``"local"`` streams the traces in this process; ``"dask"`` checks
        partitions in parallel and merges their counts with a tree
        reduction.  Both give equal reports.
    scheduler, partitions, split_every
        For the Dask engine, as in :func:`learn_dask`.
    examples : int
        How many example traces to keep per kind of violation.
    case, activity, timestamp : str
        Column names of event logs (as :func:`read_log`).

    Returns
    -------
    LogReport
        Totals, counts per kind of violation and the first examples in log
        order, with trace ids and positions; ``to_dict()`` is JSON-ready.

    Raises
    ------
    DemoError
        If a trace is a bare string or not a sequence (the first such trace
        in log order), or the source is empty or of the wrong kind.
    FileNotFoundError
        If a path does not exist.
    ImportError
        If the Dask engine or a CSV/Parquet log is asked for and Dask or
        pandas is missing (``pip install "templan[dask]"``).

    Notes
    -----
    O(n) per valid trace (an accept test) and per invalid one (a check);
    O(n + examples) memory per partition.  An invalid trace counts once
    per kind it shows, however many problems of that kind it has.

    Examples
    --------
    >>> from templan import parse
    >>> model = parse("<{a b} c>")
    >>> report = check_log(model, [list("abc"), list("acb"), list("bac"), list("abd")])
    >>> print(report)
    4 traces: 2 valid, 2 invalid
      unknown action: 1 trace(s), 1 problem(s)
        trace 4: position 2: unknown action 'd' (did you mean 'c'?)
      missing: 1 trace(s), 1 problem(s)
        trace 4: missing action 'c'
      split apart: 1 trace(s), 1 problem(s)
        trace 2: position 1: 'c' splits apart {a b} (expected 'b')
    >>> check_log(model, [list("abc"), list("acb")], engine="dask", scheduler="sync") == (
    ...     check_log(model, [list("abc"), list("acb")]))
    True
    """
    from .model import TEM

    if not isinstance(model_or_domain, TEM) and not callable(
        getattr(model_or_domain, "validate", None)
    ):
        raise TypeError(f"check_log needs a TEM or a Domain, not {type(model_or_domain).__name__}")
    if isinstance(model_or_domain, TEM):
        model_or_domain._require()
    if not isinstance(examples, int) or examples < 0:
        raise ValueError(f"examples must be a non-negative int, not {examples!r}")
    cols = _log_columns(case, activity, timestamp)
    checker = _Checker(model_or_domain, examples)
    merge = _Merge(examples)
    if engine == "local":
        elements, label = _local_elements(traces, cols)
        part = merge([checker(elements)])
    elif engine == "dask":
        dask = _import_dask()
        with _scheduler(scheduler) as chosen:
            bag, numbers, reader, label = _bag_elements(traces, partitions, cols)
            target = dask.delayed(model_or_domain, pure=True, traverse=False)
            parts = bag.map_partitions(_check_partitions, numbers, reader, target, examples)
            merged = parts.reduction(_single, merge, split_every=split_every)
            part = _compute(merged, chosen)
    else:
        raise ValueError(f"engine must be 'local' or 'dask', not {engine!r}")
    return _report(part, label)


def _check_partitions(
    part: Iterable[Any], numbers: Iterable[int], reader: int, target: Any, examples: int
) -> list[_CheckPart]:
    return [_Checker(target, examples)(_elements_of(part, numbers, reader))]
