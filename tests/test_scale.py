"""templan.scale: Dask learning and log validation give the local results."""

from __future__ import annotations

import faulthandler
import json
import os
import random
import subprocess
import sys
from pathlib import Path

import dask.bag as db
import dask.dataframe as dd
import pandas as pd
import pytest
from distributed import Client, LocalCluster
from hypothesis import example, given, settings
from hypothesis import strategies as st

from templan import DemoError, learn, parse
from templan._reference import ref_text
from templan.domain import load_domain
from templan.scale import (
    LogReport,
    _learn_partition,
    _LearnPart,
    _merge_learn,
    check_log,
    learn_dask,
    read_log,
    read_log_dask,
)

from strategies import models_with_demos, random_model

SYNC = "synchronous"
COLUMNS = ["case:concept:name", "concept:name", "time:timestamp"]


# -- helpers ------------------------------------------------------------------


def corrupt(traces: list[tuple[str, ...]], rng: random.Random, rate: float = 0.3) -> list[list]:
    """Copies of `traces`, some broken: swaps, drops, repeats, unknown actions."""
    out = []
    for t in traces:
        t = list(t)
        if rng.random() < rate and len(t) > 1:
            what = rng.randrange(5)
            i = rng.randrange(len(t) - 1)
            if what == 0:
                t[i], t[i + 1] = t[i + 1], t[i]
            elif what == 1:
                t.append(t.pop(rng.randrange(len(t))))
            elif what == 2:
                del t[i]
            elif what == 3:
                t[i] = t[i + 1]
            else:
                t[i] = "zz"
        out.append(t)
    return out


def write_log(
    folder: Path, traces: list, rng: random.Random, files: int, suffix: str, timed: bool = True
) -> list[str]:
    """An event log of `traces` in `files` files: rows shuffled, order kept by timestamps.

    Cases span files and their events are interleaved.
    """
    rows = []
    tick = 0
    for number, trace in enumerate(traces):
        for action in trace:
            rows.append((f"c{number:04d}", action, tick))
            tick += 1
    if timed:
        rng.shuffle(rows)
    paths = []
    size = len(rows) // files + 1
    for f in range(files):
        chunk = rows[f * size : (f + 1) * size]
        frame = pd.DataFrame([r[:2] for r in chunk], columns=COLUMNS[:2])
        if timed:
            stamps = pd.to_datetime([r[2] for r in chunk], unit="s", utc=True)
            frame[COLUMNS[2]] = stamps.strftime("%Y-%m-%dT%H:%M:%S")
        path = folder / f"log{f}{suffix}"
        if suffix == ".parquet":
            frame.to_parquet(path)
        else:
            frame.to_csv(path, index=False)
        paths.append(str(path))
    return paths


def sampled(seed: int, n: int, k: int) -> tuple[object, list[tuple[str, ...]]]:
    rng = random.Random(seed)
    model = parse(ref_text(random_model(rng, n)))
    return model, [model.sample(rng) for _ in range(k)]


def same_model(a: object, b: object) -> None:
    assert a == b and str(a) == str(b) and a.n_demos == b.n_demos  # type: ignore[attr-defined]
    a._check()  # type: ignore[attr-defined]


@pytest.fixture(scope="module")
def client() -> Client:
    """An in-process distributed cluster (threads), shared by the module."""
    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=False, dashboard_address=":0"
        ) as cluster,
        Client(cluster) as c,
    ):
        yield c


# -- learning -----------------------------------------------------------------


@given(models_with_demos(max_actions=9, max_demos=12), st.integers(1, 6))
@settings(max_examples=40)
def test_learn_dask_equals_learn(case: tuple[object, list], partitions: int) -> None:
    _, demos = case
    same_model(learn_dask(demos, scheduler=SYNC, partitions=partitions), learn(demos))


@given(models_with_demos(max_actions=9, max_demos=8), st.integers(0, 2**32 - 1))
@settings(max_examples=40)
def test_learn_dask_with_a_reference(case: tuple[object, list], seed: int) -> None:
    _, demos = case
    model = learn(demos)
    ref = model.sample(random.Random(seed))
    got = learn_dask(demos, reference=ref, scheduler=SYNC, partitions=3)
    assert got == model and got.actions == tuple(ref) and got.n_demos == len(demos)
    assert learn_dask(demos, reference=model, scheduler=SYNC) == model


@given(
    models_with_demos(max_actions=9, max_demos=10),
    st.integers(1, 5),
    st.integers(0, 2**32 - 1),
)
@settings(max_examples=60)
def test_merging_is_associative_and_commutative(
    case: tuple[object, list], parts: int, seed: int
) -> None:
    """Any split into partitions, merged in any grouping and order, gives learn(demos).

    Partitions summarise against their own first demo, so merges rebase.
    """
    _, demos = case
    rng = random.Random(seed)
    cuts = sorted(rng.sample(range(1, len(demos)), min(parts, len(demos)) - 1))
    bounds = [0, *cuts, len(demos)]
    summaries = [
        _learn_partition([((p, j), None, d) for j, d in enumerate(demos[a:b])], None)
        for p, (a, b) in enumerate(zip(bounds, bounds[1:]))
    ]
    rng.shuffle(summaries)
    while len(summaries) > 1:
        i = rng.randrange(len(summaries) - 1)
        k = rng.randint(2, min(3, len(summaries) - i))
        group = summaries[i : i + k]
        rng.shuffle(group)
        summaries[i : i + k] = [_merge_learn(group)]
    from templan.scale import _learn_result

    same_model(_learn_result(summaries[0], None, str), learn(demos))


def test_rebasing_through_teaching_sets() -> None:
    """Two halves summarised against different references merge into the model of all."""
    demos = [tuple("abcdefghijkl"), tuple("bdacefgkljih"), tuple("kljihabdcefg")]
    first = _learn_partition([((0, 0), None, demos[0])], None)
    rest = _learn_partition([((1, j), None, d) for j, d in enumerate(demos[1:])], None)
    assert first.names != rest.names
    from templan.scale import _learn_result

    merged = _merge_learn([rest, first])
    same_model(_learn_result(merged, None, str), learn(demos))
    assert isinstance(merged, _LearnPart) and merged.sizes == {0: 1, 1: 2}


@given(st.integers(0, 2**32 - 1), st.integers(1, 5))
@settings(max_examples=40)
@example(seed=3, partitions=4)
def test_learn_dask_raises_the_error_learn_raises(seed: int, partitions: int) -> None:
    """The first bad demo in order is reported, with learn's message."""
    model, demos = sampled(seed, 6, 12)
    rng = random.Random(seed)
    bad = corrupt(demos, rng, rate=0.25)
    if rng.random() < 0.3:  # a different action set from some point on
        for t in bad[rng.randrange(len(bad)) :]:
            t[-1] = "other"
    try:
        expected = learn(bad)
    except DemoError as err:
        with pytest.raises(DemoError) as got:
            learn_dask(bad, scheduler=SYNC, partitions=partitions)
        assert str(got.value) == str(err)
        assert (got.value.demo, got.value.position) == (err.demo, err.position)
    else:
        same_model(learn_dask(bad, scheduler=SYNC, partitions=partitions), expected)


def test_learn_dask_schedulers(client: Client) -> None:
    model, demos = sampled(7, 25, 400)
    expected = learn(demos)
    same_model(learn_dask(demos, scheduler=client, partitions=7), expected)
    same_model(learn_dask(demos, scheduler="threads", partitions=3), expected)
    address = client.scheduler.address
    same_model(learn_dask(demos, scheduler=address, partitions=5), expected)
    bag = db.from_sequence(demos, npartitions=6)
    same_model(learn_dask(bag, scheduler=client), expected)
    same_model(learn_dask(bag, scheduler=SYNC, partitions=2), expected)


def test_two_worker_processes() -> None:
    """Summaries, models and reports cross process boundaries (pickling)."""
    model, demos = sampled(11, 15, 300)
    bad = corrupt(demos, random.Random(1))
    faulthandler.dump_traceback_later(600, exit=True)  # a lost worker must not hang CI
    try:
        with (
            LocalCluster(
                n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
            ) as cluster,
            Client(cluster) as c,
        ):
            same_model(learn_dask(demos, scheduler=c, partitions=6), learn(demos))
            report = check_log(model, bad, engine="dask", scheduler=c, partitions=5)
            assert report == check_log(model, bad)
            with pytest.raises(DemoError, match=r"demo 1, position 1: repeated action 'a' \(first"):
                learn_dask([list("aa"), list("ab")], scheduler=c)
    finally:
        faulthandler.cancel_dump_traceback_later()


def test_deep_model_on_dask() -> None:
    """A 3000-deep chain of r-groups learns without recursion on the workers."""
    n = 3000
    names = [f"a{i}" for i in range(n)]
    demos = [names, names[::-1]]
    for i in range(n - 2, 0, -1):
        demos.append(names[:i] + names[i:][::-1])
    model = learn_dask(demos[:50], scheduler=SYNC, partitions=4)
    same_model(model, learn(demos[:50]))


# -- validation ---------------------------------------------------------------


@given(st.integers(0, 2**32 - 1), st.integers(1, 7), st.integers(0, 4))
@settings(max_examples=40)
def test_check_log_dask_equals_local(seed: int, partitions: int, examples: int) -> None:
    model, demos = sampled(seed, 7, 40)
    traces = corrupt(demos, random.Random(seed))
    local = check_log(model, traces, examples=examples)
    dask = check_log(
        model, traces, engine="dask", scheduler=SYNC, partitions=partitions, examples=examples
    )
    assert dask == local
    assert json.dumps(dask.to_dict()) == json.dumps(local.to_dict())
    assert local.traces == len(traces)
    assert local.valid == sum(model.accepts(t) for t in traces)
    assert all(0 < n <= local.invalid for n in local.counts.values())
    assert local.invalid <= sum(local.counts.values())
    for kind, shown in local.examples.items():
        assert len(shown) == min(examples, local.counts[kind])
        ids = [v.trace for v in shown]
        assert ids == sorted(ids)  # the first ones, in log order
        for v in shown:
            problems = [p for p in model.check(traces[v.trace]).problems]
            assert any(str(p) == v.message for p in problems)


def test_check_log_report_contents() -> None:
    model = parse("<{a b} c [d e f]>")
    traces = [
        list("abcdef"),
        list("bacfed"),
        list("acbdef"),  # split apart
        list("abcdf"),  # missing e
        list("abcdeff"),  # repeated f
        list("abcdex"),  # unknown x, missing f
        list("cabdef"),  # out of order
    ]
    report = check_log(model, traces, examples=1)
    assert (report.traces, report.valid, report.invalid, bool(report)) == (7, 2, 5, False)
    assert list(report.counts) == ["unknown action", "repeated", "missing", "split apart",
                                   "out of order"]  # fmt: skip
    assert report.counts["missing"] == 2 and report.problems["missing"] == 2
    first = report.examples["missing"][0]
    assert (first.trace, first.position, first.action) == (3, None, "e")
    split = report.examples["split apart"][0]
    assert (split.trace, split.position, split.action, split.group) == (2, 1, "c", "{a b}")
    data = report.to_dict()
    assert json.loads(json.dumps(data)) == data
    assert data["kinds"]["out of order"]["examples"][0]["trace"] == 6
    assert "7 traces: 2 valid, 5 invalid" in str(report)
    assert bool(check_log(model, traces[:2]))
    assert isinstance(report, LogReport)


def test_check_log_on_a_cluster(client: Client) -> None:
    model, demos = sampled(5, 20, 500)
    traces = corrupt(demos, random.Random(2))
    local = check_log(model, traces)
    assert check_log(model, traces, engine="dask", scheduler=client, partitions=9) == local
    bag = db.from_sequence(traces, npartitions=4)
    assert check_log(model, bag, engine="dask", scheduler=client) == local


DOMAIN = """
actions:
  fetch: {adds: [tray]}
  bolt: {requires: [tray]}
  nut: {after: [bolt]}
  washer: {}
  seal: {adds: [sealed]}
model: "<fetch [bolt nut washer] seal>"
goal: [sealed]
"""


def test_check_log_with_a_domain(client: Client) -> None:
    domain = load_domain(DOMAIN)
    rng = random.Random(4)
    traces = [list(domain.model.sample(rng)) for _ in range(60)]
    traces += [["bolt", "fetch", "nut", "washer", "seal"], ["fetch", "washer", "bolt", "nut"]]
    local = check_log(domain, traces)
    assert local.counts["precedence"] > 0 and "requires" in local.counts
    assert "missing" in local.counts
    assert local.valid == sum(bool(domain.validate(t)) for t in traces)
    assert check_log(domain, traces, engine="dask", scheduler=SYNC, partitions=4) == local
    assert check_log(domain, traces, engine="dask", scheduler=client, partitions=3) == local


# -- event logs ---------------------------------------------------------------


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_logs_dask_equals_local(tmp_path: Path, suffix: str) -> None:
    model, demos = sampled(21, 10, 120)
    rng = random.Random(21)
    paths = write_log(tmp_path, demos, rng, 3, suffix)
    local = list(read_log(paths))
    by_case = {f"c{i:04d}": tuple(t) for i, t in enumerate(demos)}
    assert dict(local) == by_case
    assert len(local) == len(demos)
    bag = read_log_dask(paths, partitions=4)
    assert sorted(bag.compute(scheduler=SYNC)) == sorted(local)
    expected = learn(t for _, t in local)
    for partitions in (None, 1, 5):
        same_model(learn_dask(paths, scheduler=SYNC, partitions=partitions), expected)
    pattern = str(tmp_path / f"*{suffix}")
    same_model(learn_dask(pattern, scheduler=SYNC), expected)
    traces = dict(local)
    report = check_log(model, paths)
    assert bool(report) and report.traces == len(demos)
    broken = parse(ref_text(random_model(random.Random(3), 10)))  # same actions a..j
    local_report = check_log(broken, paths, examples=3)
    assert local_report.invalid > 0
    dask_report = check_log(broken, paths, engine="dask", scheduler=SYNC, partitions=4, examples=3)
    assert local_report == dask_report
    for shown in local_report.examples.values():
        for v in shown:
            assert not broken.accepts(traces[v.trace])


def test_log_ordering_rules(tmp_path: Path) -> None:
    """Timestamps first (in UTC), then file order; cases in order of their first row."""
    (tmp_path / "a.csv").write_text(
        "case:concept:name,concept:name,time:timestamp\n"
        "k2,x,2024-01-01T10:00:00+02:00\n"  # 08:00 UTC
        "k1,y,2024-01-01T09:00:00\n"
        "k1,x,2024-01-01T09:00:00\n"  # tie with y: file order
        " k2 , y ,2024-01-01T07:59:59Z\n"  # names are stripped
    )
    (tmp_path / "b.csv").write_text(
        "concept:name,case:concept:name,time:timestamp\nz,k1,2024-01-01T08:00:00\nz,k2,2024-01-02\n"
    )
    paths = [str(tmp_path / "a.csv"), str(tmp_path / "b.csv")]
    expected = [("k2", ("y", "x", "z")), ("k1", ("z", "y", "x"))]
    assert list(read_log(paths)) == expected
    assert sorted(read_log_dask(paths).compute(scheduler=SYNC)) == sorted(expected)
    same_model(learn_dask(paths, scheduler=SYNC), learn(t for _, t in expected))
    assert str(learn_dask(paths, scheduler=SYNC)) == "{<y x> z}"
    # without timestamps: file order
    assert next(iter(read_log(paths, timestamp=None))) == ("k2", ("x", "y", "z"))


def test_log_numeric_timestamps_and_no_timestamps(tmp_path: Path) -> None:
    frame = pd.DataFrame(
        {"case": ["1", "1", "2", "2"], "act": ["a", "b", "b", "a"], "step": [2.5, 1, 0, 3]}
    )
    frame.to_parquet(tmp_path / "log.parquet")
    path = str(tmp_path / "log.parquet")
    got = list(read_log(path, case="case", activity="act", timestamp="step"))
    assert got == [("1", ("b", "a")), ("2", ("b", "a"))]
    model = learn_dask(path, case="case", activity="act", timestamp="step", scheduler=SYNC)
    assert str(model) == "<b a>"
    assert list(read_log(path, case="case", activity="act")) == [
        ("1", ("a", "b")),
        ("2", ("b", "a")),
    ]
    # native types: integer case ids, categorical activities, zoned timestamps
    stamps = pd.to_datetime([5, 4, 1, 2], unit="s", utc=True).tz_convert("Europe/Paris")
    native = pd.DataFrame(
        {COLUMNS[0]: [1, 1, 2, 2], COLUMNS[1]: pd.Categorical(list("abba")), COLUMNS[2]: stamps}
    )
    native.to_parquet(tmp_path / "native.parquet")
    path = str(tmp_path / "native.parquet")
    assert list(read_log(path)) == [("1", ("b", "a")), ("2", ("b", "a"))]
    assert str(learn_dask(path, scheduler=SYNC)) == "<b a>"


def test_log_dataframe_source(client: Client) -> None:
    model, demos = sampled(8, 8, 50)
    rows = [(f"c{i}", a) for i, t in enumerate(demos) for a in t]
    frame = pd.DataFrame(rows, columns=COLUMNS[:2])
    events = dd.from_pandas(frame, npartitions=4)
    expected = learn(demos)
    same_model(learn_dask(events, scheduler=SYNC), expected)
    same_model(learn_dask(events, scheduler=client, partitions=3), expected)
    report = check_log(model, events, engine="dask", scheduler=SYNC)
    assert bool(report) and report.traces == 50


def test_text_demo_files(tmp_path: Path) -> None:
    model, demos = sampled(9, 8, 30)
    one, two = tmp_path / "one.txt", tmp_path / "two.txt"
    one.write_text("# demos\n" + "\n".join(" ".join(d) for d in demos[:10]) + "\n")
    two.write_text("\n".join(",".join(d) for d in demos[10:]) + "\n\n")
    paths = [str(one), str(two)]
    same_model(learn_dask(paths, scheduler=SYNC), learn(demos))
    same_model(learn_dask(paths, scheduler=SYNC, partitions=3), learn(demos))
    assert [t for _, t in read_log(paths)] == [tuple(d) for d in demos]
    two.write_text("\n".join(",".join(d) for d in demos[10:]) + "\n" + " ".join(demos[0][:-1]))
    with pytest.raises(DemoError, match=r"two\.txt:21: missing action"):
        learn_dask(paths, scheduler=SYNC)
    local = check_log(model, paths)
    assert local.invalid == 1 and local.examples["missing"][0].trace == f"{two}:21"
    assert check_log(model, paths, engine="dask", scheduler=SYNC) == local


def test_log_errors(tmp_path: Path) -> None:
    good = tmp_path / "good.csv"
    good.write_text("case:concept:name,concept:name\nc1,a\nc1,b\nc2,b\nc2,a\n")
    with pytest.raises(FileNotFoundError, match="no such log file"):
        learn_dask(str(tmp_path / "missing.csv"), scheduler=SYNC)
    # A folder is not a missing file: say what it is and how to give its files.
    with pytest.raises(IsADirectoryError, match=r"is a folder, not a log file.*\*\.xes"):
        check_log(parse("<a b>"), [str(tmp_path)])
    with pytest.raises(FileNotFoundError, match="no file matches"):
        list(read_log(str(tmp_path / "*.parquet")))
    with pytest.raises(DemoError, match=r"good\.csv: no case id column 'id'.*case=\.\.\."):
        learn_dask(str(good), case="id", scheduler=SYNC)
    with pytest.raises(DemoError, match="no timestamp column 'when'"):
        list(read_log(good, timestamp="when"))
    (tmp_path / "x.parquet").write_bytes(b"")
    with pytest.raises(DemoError, match="mix kinds"):
        list(read_log([good, tmp_path / "x.parquet"]))
    (tmp_path / "x.txt").write_text("a b\n")
    with pytest.raises(DemoError, match="mix kinds"):
        check_log(parse("<a b>"), [str(good), str(tmp_path / "x.txt")])
    bad = tmp_path / "bad.csv"
    bad.write_text("case:concept:name,concept:name,time:timestamp\nc1,a,2024-01-01\nc1,b,soon\n")
    with pytest.raises(DemoError, match=r"bad\.csv:3: cannot read timestamp 'soon'"):
        list(read_log(bad))
    with pytest.raises(DemoError, match=r"bad\.csv:3: cannot read timestamp 'soon'"):
        learn_dask(bad, scheduler=SYNC)
    bad.write_text("case:concept:name,concept:name,time:timestamp\nc1,a,2024-01-01\nc1,b,\n")
    with pytest.raises(DemoError, match=r"bad\.csv:3: missing timestamp"):
        list(read_log(bad))
    bad.write_text("case:concept:name,concept:name\nc1,a\n,b\n")
    with pytest.raises(DemoError, match=r"bad\.csv:3: missing case id"):
        list(read_log(bad))
    bad.write_text("case:concept:name,concept:name\nc1,a\nc1,b\nc2,a\nc2,c\n")
    with pytest.raises(DemoError, match=r"case 'c2', position 1: unknown action 'c'"):
        learn_dask(bad, scheduler=SYNC)
    bad.write_text("case:concept:name,concept:name\nc1,a\nc1,a\nc2,a\n")
    with pytest.raises(DemoError, match=r"case 'c1', position 1: repeated action 'a' \(first"):
        learn_dask(bad, scheduler=SYNC, partitions=2)


def test_argument_errors() -> None:
    model = parse("<a b>")
    with pytest.raises(ValueError, match="engine must be 'local' or 'dask'"):
        check_log(model, [["a", "b"]], engine="spark")
    with pytest.raises(ValueError, match="examples must be"):
        check_log(model, [["a", "b"]], examples=-1)
    with pytest.raises(TypeError, match="needs a TEM or a Domain"):
        check_log("<a b>", [["a", "b"]])
    with pytest.raises(DemoError, match="needs engine='dask'"):
        check_log(model, db.from_sequence([["a", "b"]]))
    with pytest.raises(DemoError, match="bare string"):
        check_log(model, b"ab")
    with pytest.raises(DemoError, match="not int"):
        check_log(model, 5)
    with pytest.raises(DemoError, match="demo 2: a trace must be a sequence"):
        check_log(model, [["a", "b"], "ab", "ba"])
    with pytest.raises(DemoError, match="demo 2: a trace must be a sequence"):
        check_log(model, [["a", "b"], "ab", "ba"], engine="dask", scheduler=SYNC, partitions=3)
    with pytest.raises(DemoError, match="no demos"):
        learn_dask([], scheduler=SYNC)
    with pytest.raises(DemoError, match="no demos"):
        learn_dask(db.from_sequence([], npartitions=1), scheduler=SYNC)
    with pytest.raises(DemoError, match="demo 2: a demo must be a sequence"):
        learn_dask([["a", "b"], "ab"], scheduler=SYNC)
    with pytest.raises(DemoError, match="position 1: unknown action 'x'"):
        learn_dask([["a", "b"], ["a", "x"]], reference=["a", "b"], scheduler=SYNC)
    with pytest.raises(DemoError, match="case= must name a column"):
        learn_dask([["a"]], case="", scheduler=SYNC)
    with pytest.raises(DemoError, match="no log files"):
        read_log([])
    empty = check_log(model, [])
    assert (empty.traces, bool(empty)) == (0, True)
    assert check_log(model, db.from_sequence([], npartitions=1), engine="dask", scheduler=SYNC) == (
        empty
    )
    assert check_log(model, [], engine="dask", scheduler=SYNC) == empty


def test_dask_is_imported_lazily_with_a_clear_error() -> None:
    code = (
        "import sys, templan, templan.scale\n"
        "assert 'dask' not in sys.modules and 'pandas' not in sys.modules\n"
        "sys.modules['dask'] = None\n"
        "try:\n"
        "    templan.scale.learn_dask([['a']])\n"
        "except ImportError as err:\n"
        "    print(err)\n"
    )
    env = dict(os.environ)
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env
    )
    assert 'pip install "templan[dask]"' in out.stdout
