"""Learning straight from files: read the whole log first, or stream it.

    python benchmarks/bench_readers.py                 # 10^4 demos of 100 actions
    python benchmarks/bench_readers.py --demos 2000    # a quick run
    python benchmarks/bench_readers.py --pandas        # read_csv beside pandas + pm4py

Writes K demos of n actions drawn from ``random_tem(n)`` as a text file (one
demo a line), a CSV event log grouped by case, a CSV event log sorted by
time in which about 20 cases overlap at any moment, and an XES log; then
learns each file with ``templan.learn(templan.readers.read_demos(path))``
(every demo in memory first) and with ``templan.learn(r.demo for r in
iter_demos(path))`` (what ``templan learn`` does), checking that both give
the same model.  Prints time and the peak of memory traced by tracemalloc
(timed and traced runs are separate: tracemalloc slows Python down), and
writes ``benchmarks/results/readers.csv``.

With ``--pandas``: a CSV event log of 10^5 cases (``--traces``) of 10
actions (``--trace-length``) with ISO 8601 timestamps, grouped by case, is
read by ``templan.readers.read_csv``, by ``iter_csv`` (streamed) and by
``pandas.read_csv`` followed by ``pm4py.format_dataframe`` (which parses
the timestamps and sorts the events by case and time), each three times
in turn.  Prints the CPU time (``time.process_time``, the minimum of the
three: the machine is shared, and CPU time is what a busy machine
disturbs least), the wall time, and the ratio to pandas + pm4py, and
writes ``benchmarks/results/readers_pandas.csv``.  Without pandas or
pm4py (the ``interop`` extra) their column is left out.
"""

from __future__ import annotations

import argparse
import gc
import random
import sys
import tempfile
import time
import tracemalloc
from collections.abc import Callable
from datetime import date, datetime, timedelta
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

import templan
import templan.readers
from templan.readers import iter_demos, read_demos

from harness import machine, write_csv
from random_models import random_tem


def write_logs(folder: Path, demos: list[tuple[str, ...]], overlap: int) -> dict[str, Path]:
    text = folder / "demos.txt"
    text.write_text("".join(" ".join(d) + "\n" for d in demos))
    grouped = folder / "grouped.csv"
    with grouped.open("w") as out:
        out.write("case:concept:name,concept:name,time:timestamp\n")
        for k, demo in enumerate(demos):
            out.writelines(f"c{k},{a},{t}\n" for t, a in enumerate(demo))
    # Sorted by time: case k starts at step k * n / overlap, one event per step.
    n = len(demos[0])
    events = sorted(
        (k * n // overlap + t, k, a) for k, demo in enumerate(demos) for t, a in enumerate(demo)
    )
    interleaved = folder / "by_time.csv"
    with interleaved.open("w") as out:
        out.write("case:concept:name,concept:name,time:timestamp\n")
        out.writelines(f"c{k},{a},{t}\n" for t, k, a in events)
    xes = folder / "log.xes"
    with xes.open("w") as out:
        out.write('<log xes.version="1.0" xmlns="http://www.xes-standard.org/">\n')
        for k, demo in enumerate(demos):
            out.write(f'<trace><string key="concept:name" value="c{k}"/>\n')
            out.writelines(
                f'<event><string key="concept:name" value="{a}"/></event>\n' for a in demo
            )
            out.write("</trace>\n")
        out.write("</log>\n")
    return {
        "text": text,
        "CSV grouped by case": grouped,
        f"CSV by time (~{overlap} open cases)": interleaved,
        "XES": xes,
    }


def whole(path: Path) -> Any:
    return templan.learn(read_demos(str(path)))


def streamed(path: Path) -> Any:
    return templan.learn(record.demo for record in iter_demos(str(path)))


def measure(fn: Callable[[Path], Any], path: Path) -> tuple[Any, float, float]:
    start = time.perf_counter()
    model = fn(path)
    seconds = time.perf_counter() - start
    tracemalloc.start()
    try:
        fn(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    return model, seconds, peak / 2**20


def write_timed_log(path: Path, traces: int, length: int) -> None:
    """A CSV log of `traces` cases of `length` actions, ISO timestamps, grouped by case."""
    rng = random.Random(0)
    target = random_tem(length, rng=rng)
    start = datetime(2024, 3, 1, 9, 0, 0)
    second = timedelta(seconds=1)
    with path.open("w") as out:
        out.write("case:concept:name,concept:name,time:timestamp\n")
        for k in range(traces):
            base = start + k * 37 * second
            out.writelines(
                f"c{k},{a},{(base + i * second).isoformat()}\n"
                for i, a in enumerate(target.sample(rng))
            )


def versus_pandas(traces: int, length: int, repeat: int = 3) -> None:
    """read_csv and iter_csv beside pandas.read_csv + pm4py.format_dataframe."""
    readers: dict[str, Callable[[str], Any]] = {
        "templan read_csv": lambda path: templan.readers.read_csv(path),
        "templan iter_csv (streamed)": lambda path: list(templan.readers.iter_csv(path)),
    }
    try:
        import warnings

        import pandas as pd

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            import pm4py
        readers["pandas.read_csv + pm4py.format_dataframe"] = lambda path: pm4py.format_dataframe(
            pd.read_csv(path)
        )
    except ImportError:
        print("# pandas or pm4py missing (pip install 'templan[interop]'): no comparison column")
    print(f"# {machine()}; {date.today().isoformat()}")
    print(f"# {traces} cases of {length} actions ({traces * length} events), ISO timestamps")
    cpu: dict[str, list[float]] = {name: [] for name in readers}
    wall: dict[str, list[float]] = {name: [] for name in readers}
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "log.csv"
        write_timed_log(path, traces, length)
        size = path.stat().st_size / 2**20
        print(f"# {size:.1f} MiB")
        source = templan.readers.read_csv(str(path))
        assert (
            len(source) == traces
            and [r.demo for r in readers["templan iter_csv (streamed)"](str(path))] == source.demos
        )
        del source
        for _ in range(repeat):
            for name, read in readers.items():
                gc.collect()
                t0, c0 = time.perf_counter(), time.process_time()
                result = read(str(path))
                c1, t1 = time.process_time(), time.perf_counter()
                del result
                cpu[name].append(c1 - c0)
                wall[name].append(t1 - t0)
    base = "pandas.read_csv + pm4py.format_dataframe"
    print(f"{'reader':44}{'CPU s':>9}{'wall s':>9}{'ratio (CPU)':>13}")
    rows = []
    for name in readers:
        c, w = min(cpu[name]), min(wall[name])
        ratio = f"{c / min(cpu[base]):.2f}x" if base in cpu else "-"
        print(f"{name:44}{c:>9.3f}{w:>9.3f}{ratio:>13}")
        rows.append([name, traces, length, f"{c:.4g}", f"{w:.4g}", ratio])
    out = write_csv(
        "readers_pandas", ["reader", "cases", "actions", "cpu_s", "wall_s", "ratio_cpu"], rows
    )
    print(f"wrote {out}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--demos", type=int, default=10_000)
    parser.add_argument("--actions", type=int, default=100)
    parser.add_argument("--overlap", type=int, default=20)
    parser.add_argument("--pandas", action="store_true", help="read_csv beside pandas + pm4py")
    parser.add_argument("--traces", type=int, default=100_000)
    parser.add_argument("--trace-length", type=int, default=10)
    args = parser.parse_args()
    if args.pandas:
        versus_pandas(args.traces, args.trace_length)
        return
    rng = random.Random(0)
    target = random_tem(args.actions, rng=rng)
    demos = [target.sample(rng) for _ in range(args.demos)]
    print(f"# {machine()}")
    print(f"# {args.demos} demos of {args.actions} actions ({args.demos * args.actions} events)")
    print(f"{'file':34}{'read whole':>12}{'peak':>11}{'streamed':>12}{'peak':>11}{'ratio':>8}")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, path in write_logs(Path(tmp), demos, args.overlap).items():
            model_a, t_a, m_a = measure(whole, path)
            model_b, t_b, m_b = measure(streamed, path)
            assert model_a == model_b and str(model_a) == str(model_b)
            assert model_a.n_demos == model_b.n_demos == args.demos
            print(
                f"{label:34}{t_a:>11.2f}s{m_a:>8.1f}MiB{t_b:>11.2f}s{m_b:>8.1f}MiB"
                f"{m_a / m_b:>7.0f}x"
            )
            rows.append(
                [
                    label,
                    args.demos,
                    args.actions,
                    f"{t_a:.4g}",
                    f"{m_a:.4g}",
                    f"{t_b:.4g}",
                    f"{m_b:.4g}",
                ]
            )
    path = write_csv(
        "readers",
        [
            "file",
            "demos",
            "actions",
            "whole_s",
            "whole_peak_MiB",
            "streamed_s",
            "streamed_peak_MiB",
        ],
        rows,
    )
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
