"""Learning straight from files: read the whole log first, or stream it.

    python benchmarks/bench_readers.py                 # 10^4 demos of 100 actions
    python benchmarks/bench_readers.py --demos 2000    # a quick run

Writes K demos of n actions drawn from ``random_tem(n)`` as a text file (one
demo a line), a CSV event log grouped by case, a CSV event log sorted by
time in which about 20 cases overlap at any moment, and an XES log; then
learns each file with ``templan.learn(templan.readers.read_demos(path))``
(every demo in memory first) and with ``templan.learn(r.demo for r in
iter_demos(path))`` (what ``templan learn`` does), checking that both give
the same model.  Prints time and the peak of memory traced by tracemalloc
(timed and traced runs are separate: tracemalloc slows Python down), and
writes ``benchmarks/results/readers.csv``.
"""

from __future__ import annotations

import argparse
import random
import sys
import tempfile
import time
import tracemalloc
from collections.abc import Callable
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

import templan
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--demos", type=int, default=10_000)
    parser.add_argument("--actions", type=int, default=100)
    parser.add_argument("--overlap", type=int, default=20)
    args = parser.parse_args()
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
