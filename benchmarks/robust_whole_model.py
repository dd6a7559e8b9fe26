"""A whole-model size-principle floater detector, calibrated on clean data (a one-off check).

    python benchmarks/robust_whole_model.py [--trials 150] [--fixed 8.6]

Issue 19 quotes "a simple whole-model size-principle detector" that finds
more floaters with three and four clean demos than ``floating="auto"``.
This script builds it and measures what it costs in false alarms.

For demos of ``n`` actions, ``K`` of them distinct, and each action ``a``,
the score is how much likelier the demos are with ``a`` floating anywhere
than under the plain model, by the size principle, in bits::

    E(a) = K * (log2 count(P) - log2 count(C_a) - log2 n)

``P`` the model learned from the demos, ``C_a`` the model learned from the
demos without ``a`` (``n`` places for ``a`` in every demo).  The detector
names the action with the largest score when it reaches a threshold
``T_K`` (and never with fewer than three distinct demos, as ``auto``).

* Calibration: ``T_K`` is the smallest threshold that names no floater in
  any cell (family, sampler, K) of ``bench_robust_families.py``'s clean
  sets on the calibration seeds (``--calibrate``, 0 and 1), demos drawn
  uniformly and by lazy traversal.
* Recall: the floater injections of ``bench_robust.py --only floaters``
  (the same draws, ``--floaters`` seeds 0 and 1).
* False alarms: the clean sets of ``bench_robust_families.py`` on the test
  seeds (``--test``, 2 and 3), per cell, against the limit of 1 in 150.

The same is printed for a fixed threshold (``--fixed``, 8.6 bits:
``log2(4 / alpha)``, the likelihood test of ``auto`` without its chance
level).  Prints its tables; writes nothing.
"""

from __future__ import annotations

import argparse
import math
import random
import sys
import time
from collections import defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

import bench_robust as robust
import bench_robust_families as families

from templan.orders import count_tree
from templan.robust._detect import tree_of

from harness import machine

FLOATER_KS = (3, 4, 5, 6, 8, 10)


def scores(demos: list[list[str]] | list[tuple[str, ...]]) -> tuple[int, dict[str, float]]:
    """``K`` (distinct demos) and ``E(a)`` in bits for every action ``a``."""
    distinct = list(dict.fromkeys(tuple(d) for d in demos))
    names = list(distinct[0])
    n = len(names)
    index = {a: i for i, a in enumerate(names)}
    seqs = [[index[a] for a in d] for d in distinct]
    k = len(seqs)
    plain = math.log2(count_tree(tree_of(seqs)))
    out = {}
    for a in range(n):
        rest = [[x if x < a else x - 1 for x in s if x != a] for s in seqs]
        core = math.log2(count_tree(tree_of(rest))) if n > 2 else 0.0
        out[names[a]] = k * (plain - core - math.log2(n))
    return k, out


def best(demos: list[list[str]] | list[tuple[str, ...]]) -> tuple[float, str]:
    """The largest score and its action (``-inf`` with fewer than three distinct demos)."""
    k, e = scores(demos)
    a = max(e, key=lambda x: (e[x], x))
    return (e[a] if k >= 3 else -math.inf), a


def clean_scores(seed: int, trials: int) -> dict[tuple[str, str, int], list[float]]:
    """Per cell (family, sampler, K): the largest score of every clean set."""
    out: dict[tuple[str, str, int], list[float]] = defaultdict(list)
    for sampler in families.SAMPLERS:
        for family, make in families.FAMILIES.items():
            for k in range(3, 11):
                for t in range(trials):
                    rng = random.Random(f"{seed}/{family}/{sampler}/{k}/{t}")
                    model = make(rng)
                    demos = families.demos_of(model, k, sampler, rng)
                    out[(family, sampler, k)].append(best(demos)[0])
    return out


def floater_scores(seed: int, trials: int) -> dict[int, list[tuple[float, bool]]]:
    """Per K: (largest score, is it the floater's) of every set of ``bench_robust.floaters``."""
    out: dict[int, list[tuple[float, bool]]] = defaultdict(list)
    base = seed * 100 + 2  # as bench_robust.main passes it
    for k in FLOATER_KS:
        for t in range(trials):
            rng = random.Random(base * 1_000_003 + 1000 * k + t)
            target = robust.random_target(rng)
            clean = robust.clean_demos(target, k, rng)
            f = rng.choice(target.actions)
            demos = robust.move_floater(clean, f, rng)
            e, a = best(demos)
            out[k].append((e, a == f))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=150, help="sets per cell (150)")
    parser.add_argument("--calibrate", default="0,1", help="seeds of the calibration sets")
    parser.add_argument("--test", default="2,3", help="seeds of the false-alarm sets")
    parser.add_argument("--floaters", default="0,1", help="seeds of bench_robust's floaters")
    parser.add_argument("--fixed", type=float, default=8.6, help="a fixed threshold (bits)")
    args = parser.parse_args()
    t0 = time.time()
    print(machine())
    seeds = [int(s) for s in args.calibrate.split(",")]
    calib = [clean_scores(s, args.trials) for s in seeds]
    calibrated = {}
    for k in range(3, 11):
        top = max(max(v) for c in calib for key, v in c.items() if key[2] == k)
        calibrated[k] = max(top, 0.0) + 1e-6  # strictly above every calibration set
    tests = {int(s): clean_scores(int(s), args.trials) for s in args.test.split(",")}
    floats = {int(s): floater_scores(int(s), args.trials) for s in args.floaters.split(",")}
    for label, thresholds in (
        (f"calibrated: none named in seeds {args.calibrate}", calibrated),
        (f"fixed: {args.fixed} bits", dict.fromkeys(range(3, 11), args.fixed)),
    ):
        print(f"\n{label}; T_K = " + ", ".join(f"{thresholds[k]:.1f}" for k in range(3, 11)))
        print("  floaters found of " + f"{args.trials}, K = " + ", ".join(map(str, FLOATER_KS)))
        for s, per_k in floats.items():
            found = [sum(e >= thresholds[k] and ok for e, ok in per_k[k]) for k in FLOATER_KS]
            other = [sum(e >= thresholds[k] and not ok for e, ok in per_k[k]) for k in FLOATER_KS]
            print(f"    seed {s}: found {found}, another action named {other}")
        print(f"  clean sets naming a floater (of {args.trials} per cell), K = 3..10")
        for s, cells in tests.items():
            print(f"    seed {s}:")
            total = over = 0
            for sampler in families.SAMPLERS:
                for family in families.FAMILIES:
                    named = [
                        sum(e >= thresholds[k] for e in cells[(family, sampler, k)])
                        for k in range(3, 11)
                    ]
                    total += sum(named)
                    over += sum(x > args.trials / 150 for x in named)
                    if any(named):
                        print(f"      {family:<10} {sampler:<8} {named}")
            print(f"      {total} in all; {over} cells over 1 in 150")
    print(f"\n{time.time() - t0:.0f} s in all")


if __name__ == "__main__":
    main()
