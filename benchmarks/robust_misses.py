"""The floaters that TESTER's three demos cannot reveal, and why.

    python benchmarks/robust_misses.py

Repeats the floating trials of ``bench_robust.py`` (one action ``X``
inserted at a random position of each of TESTER's 3 demos, 100 seeded
trials) at ``alpha = 0.001`` and ``0.01``; for every trial missed at either
level it prints the bits that removing ``X`` restores, the size of the
u-group it sits in, and its chance level (p-value), the numbers quoted in
docs/robust.md.
"""

from __future__ import annotations

import random
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_robust import inject, tester_demos

from templan import learn
from templan.robust import learn_robust
from templan.robust._detect import candidates, p_value
from templan.robust._learn import _orders

from harness import machine


def main() -> None:
    base = tester_demos()
    target = learn(base)
    print(f"# {machine()}")
    print(f"{'trial':>5} {'alpha=0.001':>12} {'alpha=0.01':>11} {'bits':>6} {'k':>3} {'p':>8}")
    found = {0.001: 0, 0.01: 0}
    for t in range(100):
        rng = random.Random(1 * 100_003 + t)  # the seeds of bench_robust.floating
        demos = inject([list(d) for d in base], ["X"], rng)
        ok = {}
        for alpha in found:
            model = learn_robust(demos, alpha=alpha)
            ok[alpha] = model.floating == ("X",) and model.core == target
            found[alpha] += ok[alpha]
        if all(ok.values()):
            continue
        tree = learn(demos)._require()
        (c,) = [c for c in candidates(tree, _orders(tree, demos)) if c.action == "X"]
        p = p_value(c.bits, c.k, c.k_demos, 0.001)
        print(f"{t:>5} {ok[0.001]!s:>12} {ok[0.01]!s:>11} {c.bits:>6.2f} {c.k:>3} {p:>8.4f}")
    print(f"recovered: {found[0.001]}/100 at alpha=0.001, {found[0.01]}/100 at alpha=0.01")


if __name__ == "__main__":
    main()
