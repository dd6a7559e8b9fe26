"""Counting and sampling domains whose structure keeps the search small, side by side.

    python benchmarks/bench_state_counts.py [--old PATH ...] [--repeat R] [--passes P]
        [--only PREFIX,...]

The domains: the shipped robot_kitting with its demonstrations removed (31
actions, one u-group, a gripper and parts that stack), 15 pick/place pairs
sharing a gripper (30 actions, no model) and random models of 30, 40, 60,
80 and 100 actions with random STRIPS preconditions and n/6 ``after:``
precedences (``random_state_spec(n, random.Random(seed))``, seeds 0-3).
For each: ``Domain.count()`` on a fresh domain and then ``Domain.sample()``
on the counted domain, CPU time (``time.process_time``), the minimum of R
calls, and of P passes over all domains.

Each tree (this one, and every ``--old PATH``: a worktree of an older
commit) counts in a worker process of its own, the workers taking turns on
each domain (the order reversed every other pass), so the columns are
comparable on a loaded machine.  The counts must agree; a row where they
differ says so.  Prints per domain and tree count ms and sample ms, the
totals and their ratios to the first tree; writes
benchmarks/results/state_counts.csv.
"""

from __future__ import annotations

import json
import os
import random
import subprocess
import sys
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

ROOT = Path(__file__).resolve().parent.parent

_WORKER = r"""
import json, random, sys, time
from templan.domain import Domain
for line in sys.stdin:
    spec, repeat = json.loads(line)
    best = float("inf")
    for _ in range(repeat):
        domain = Domain.from_dict(spec)
        t0 = time.process_time()
        count = domain.count()
        best = min(best, time.process_time() - t0)
    draw = float("inf")
    for i in range(repeat):
        t0 = time.process_time()
        domain.sample(random.Random(i))
        draw = min(draw, time.process_time() - t0)
    print(json.dumps([best, draw, str(count)]), flush=True)
"""


def specs() -> list[tuple[str, dict[str, Any]]]:
    """(name, spec) of every domain of the benchmark."""
    from random_domains import kitting_spec, pick_place_spec, random_state_spec

    out = [("robot_kitting", kitting_spec()), ("pick_place_15", pick_place_spec(15))]
    for n in (30, 40, 60, 80, 100):
        for seed in range(4):
            out.append((f"random_{n}_s{seed}", random_state_spec(n, random.Random(seed))))
    return out


def main() -> None:
    args = sys.argv[1:]
    olds = [args[i + 1] for i, a in enumerate(args) if a == "--old"]

    def opt(name: str, default: str) -> str:
        return args[args.index(name) + 1] if name in args else default

    repeat = int(opt("--repeat", "5"))
    passes = int(opt("--passes", "3"))
    only = [p for p in opt("--only", "").split(",") if p]
    from harness import machine, write_csv

    trees = [str(ROOT), *(str(Path(p).resolve()) for p in olds)]
    labels = ["this", *olds]
    print(machine())
    print(f"CPU ms, min of {repeat} calls and {passes} passes; trees: {', '.join(labels)}")
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", _WORKER],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            env=dict(os.environ, PYTHONPATH=tree),
            cwd=tree,  # python -c puts the working directory first on sys.path
        )
        for tree in trees
    ]
    cases = [(name, spec) for name, spec in specs() if not only or name.startswith(tuple(only))]
    best: dict[tuple[str, int], list[Any]] = {}
    for p in range(passes):
        for name, spec in cases:
            order = list(range(len(procs)))
            if p % 2:
                order.reverse()
            for k in order:
                proc = procs[k]
                assert proc.stdin is not None and proc.stdout is not None
                proc.stdin.write(json.dumps([spec, repeat]) + "\n")
                proc.stdin.flush()
                got = json.loads(proc.stdout.readline())
                prev = best.get((name, k))
                if prev is not None:
                    got = [min(prev[0], got[0]), min(prev[1], got[1]), got[2]]
                best[(name, k)] = got
    totals = [[0.0, 0.0] for _ in trees]
    rows = []
    for name, _ in cases:
        outs = [best[(name, k)] for k in range(len(trees))]
        line = f"{name:16s}"
        row: list[object] = [name, outs[0][2]]
        for k, (c, s, _) in enumerate(outs):
            totals[k][0] += c
            totals[k][1] += s
            line += f" | count {c * 1e3:7.2f} sample {s * 1e3:6.3f}"
            row += [f"{c:.6f}", f"{s:.6f}"]
        if len({o[2] for o in outs}) > 1:
            line += "   COUNTS DIFFER"
        print(line)
        rows.append(row)
    line = f"{'total':16s}"
    for c, s in totals:
        line += f" | count {c * 1e3:7.1f} sample {s * 1e3:6.2f}"
    print(line)
    for k in range(1, len(trees)):
        print(
            f"{labels[k]}: count {totals[k][0] / totals[0][0]:.2f}x, "
            f"sample {totals[k][1] / totals[0][1]:.2f}x the time of this tree"
        )
    for proc in procs:
        assert proc.stdin is not None
        proc.stdin.close()
        proc.wait()
    header = ["domain", "count"]
    for label in labels:
        header += [f"{label}_count_s", f"{label}_sample_s"]
    path = write_csv("state_counts", header, rows)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
