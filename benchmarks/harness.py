"""Tiny benchmark harness: warm up, repeat, report min/median/max, write CSV.

Every benchmark script prints a table and writes ``benchmarks/results/<name>.csv``
with the machine and date, so figures quoted in the docs can be traced to a run.
"""

from __future__ import annotations

import csv
import datetime as _dt
import math
import os
import platform
import statistics
import time
from collections.abc import Callable, Sequence
from pathlib import Path

__all__ = ["time_call", "fit_exponent", "write_csv", "machine", "RESULTS"]

RESULTS = Path(__file__).resolve().parent / "results"


def time_call(
    fn: Callable[[], object],
    *,
    repeat: int = 5,
    warmup: int = 1,
    setup: Callable[[], object] | None = None,
    clock: Callable[[], float] = time.perf_counter,
) -> tuple[float, float, float]:
    """(min, median, max) seconds of `repeat` calls of `fn`, after `warmup` calls.

    `setup`, if given, runs before each call and is not timed; its result is
    passed to `fn`.  `clock` is wall time by default; ``time.process_time``
    gives CPU time, which other jobs on a shared machine disturb less.
    """
    for _ in range(warmup):
        arg = setup() if setup else None
        fn(arg) if setup else fn()  # type: ignore[call-arg]
    times = []
    for _ in range(repeat):
        arg = setup() if setup else None
        t0 = clock()
        fn(arg) if setup else fn()  # type: ignore[call-arg]
        times.append(clock() - t0)
    return min(times), statistics.median(times), max(times)


def fit_exponent(ns: Sequence[float], ts: Sequence[float]) -> float:
    """Least-squares slope of log t against log n."""
    xs = [math.log(n) for n in ns]
    ys = [math.log(t) for t in ts]
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)


def machine() -> str:
    """One line describing this machine."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}"


def write_csv(name: str, header: Sequence[str], rows: Sequence[Sequence[object]]) -> Path:
    """Write `rows` to benchmarks/results/<name>.csv with a comment line of context."""
    RESULTS.mkdir(exist_ok=True)
    path = RESULTS / f"{name}.csv"
    with open(path, "w", newline="") as f:
        f.write(f"# {machine()}; {_dt.date.today().isoformat()}\n")
        writer = csv.writer(f)
        writer.writerow(header)
        writer.writerows(rows)
    return path
