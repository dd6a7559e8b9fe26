"""Drawing speed: `templan.draw.to_svg()` on big models, before and after wrapping.

Times the SVG picture of random models (depth about log n) and of chains
(nested r-groups, depth n) for n = 10^2 .. 10^5, three ways side by side
in one run, each case timed in turn by both versions (so a change in the
machine's load hits both alike):

* ``before``: the code of a git revision (``--baseline``, by default the
  last commit before the wrapping layout), exported to a temporary folder
  and timed in a subprocess with the same script;
* ``one row``: this tree with ``width=None`` (every action in one row);
* ``wrapped``: this tree with the default width (960 px).

Small cases (n <= 1000) repeat four times as often (their times are a few
milliseconds, easily disturbed); n = 10^5 repeats 3 times, without warm-up.
Also times the shipped robot kitting domain and TESTER, and PNG output
(CairoSVG) of those two.  Prints a table with the ratios to ``before``
(of the minimum times, the least disturbed by other work on the machine)
and writes benchmarks/results/draw.csv.

    python benchmarks/bench_draw.py                 # n up to 10^5
    python benchmarks/bench_draw.py --max-n 10000   # quicker
"""

from __future__ import annotations

import argparse
import json
import os
import random
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

from harness import time_call, write_csv

#: The last commit of main before the wrapping layout.
BASELINE = "96547b1"


def chain_text(n: int) -> str:
    return "".join(f"{{a{i} " for i in range(n - 1)) + f"a{n - 1}" + "}" * (n - 1)


def cases(max_n: int) -> list[tuple[str, int]]:
    out = []
    n = 100
    while n <= max_n:
        out += [("random", n), ("chain", n)]
        n *= 10
    return out


def worker(todo: list[tuple[str, int]], variants: list[str], repeat: int) -> None:
    """Time the cases and variants in this process; print JSON rows."""
    import templan
    from templan.draw import to_svg

    from random_models import random_tem

    def model_for(shape: str, n: int) -> object:
        if shape == "random":
            return random_tem(n, rng=random.Random(n))
        if shape == "chain":
            return templan.parse(chain_text(n))
        if shape == "robot_kitting":
            return templan.load_domain(str(ROOT / "domains" / "robot_kitting" / "domain.yaml"))
        demos = (ROOT / "templan" / "data" / "tester_demos.txt").read_text().splitlines()
        return templan.learn([d.split() for d in demos if d.strip() and not d.startswith("#")])

    for shape, n in todo:
        subject = model_for(shape, n)
        big = n >= 100_000
        for variant in variants:
            if variant == "before":
                call = lambda: to_svg(subject)  # noqa: E731
            elif variant == "one row":
                call = lambda: to_svg(subject, width=None)  # noqa: E731
            elif variant == "wrapped":
                call = lambda: to_svg(subject)  # noqa: E731
            else:  # PNG of the wrapped picture
                if shape not in ("robot_kitting", "tester"):
                    continue
                from templan.draw import to_png

                call = lambda: to_png(subject)  # noqa: E731
            times = 3 if big else repeat if n > 1000 or variant == "png" else 4 * repeat
            lo, med, hi = time_call(call, repeat=times, warmup=0 if big else 1)
            print(json.dumps([shape, n, variant, lo, med, hi]), flush=True)


def run_worker(path: str, case: tuple[str, int], variants: str, repeat: int) -> list[list[object]]:
    """Time one case with the templan found at `path`, in a subprocess."""
    env = {**os.environ, "PYTHONPATH": path + os.pathsep + str(HERE)}
    result = subprocess.run(
        [sys.executable, __file__, "--worker", variants, "--case", f"{case[0]}:{case[1]}",
         "--repeat", str(repeat)],
        capture_output=True, text=True, env=env, cwd=path, check=True,
    )  # fmt: skip
    return [json.loads(line) for line in result.stdout.splitlines() if line.startswith("[")]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--max-n", type=int, default=100_000)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--baseline", default=BASELINE, help="git revision timed as 'before'")
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    parser.add_argument("--case", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        shape, n = args.case.split(":")
        worker([(shape, int(n))], args.worker.split(","), args.repeat)
        return
    rows: list[list[object]] = []
    with tempfile.TemporaryDirectory(prefix="templan-bench-") as folder:
        archive = subprocess.run(
            ["git", "-C", str(ROOT), "archive", args.baseline, "templan"],
            capture_output=True,
            check=True,
        )
        subprocess.run(["tar", "-x", "-C", folder], input=archive.stdout, check=True)
        for case in [("robot_kitting", 31), ("tester", 125), *cases(args.max_n)]:
            rows += run_worker(folder, case, "before", args.repeat)
            rows += run_worker(str(ROOT), case, "one row,wrapped,png", args.repeat)
            print(f"  {case[0]} {case[1]} done", file=sys.stderr, flush=True)
    before = {(r[0], r[1]): r[3] for r in rows if r[2] == "before"}
    table = []
    for shape, n, variant, lo, med, hi in rows:
        ratio = f"{lo / before[(shape, n)]:.2f}" if variant != "png" else ""
        table.append([shape, n, variant, f"{lo:.4f}", f"{med:.4f}", f"{hi:.4f}", ratio])
    table.sort(key=lambda r: (r[0], r[1], ["before", "one row", "wrapped", "png"].index(r[2])))
    print(f"to_svg() seconds (min / median / max), baseline {args.baseline}")
    head = ("model", "n", "variant", "min", "median", "max", "min/before")
    print(" ".join(f"{h:>{w}}" for h, w in zip(head, (14, 7, 8, 8, 8, 8, 8))))
    for row in table:
        print(f"{row[0]:>14} {row[1]:>7} {row[2]:>8} " + " ".join(f"{v:>8}" for v in row[3:]))
    path = write_csv(
        "draw",
        ["model", "n", "variant", "min_s", "median_s", "max_s", "min_ratio_to_before"],
        table,
    )
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
