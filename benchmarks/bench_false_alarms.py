"""False alarms of ``learn(demos, outliers=1)`` on clean demos, per model family and sampler.

Run ``python benchmarks/bench_false_alarms.py`` (``--quick`` for 50 sets per
cell instead of 200, a quarter of that for the TESTER families of 125
actions; ``--seed S`` for fresh draws, 0 the published ones; ``--families
a,b`` for some families only; ``--dump PATH`` to write every set that had a
demo set aside, one JSON line each).  Writes
``benchmarks/results/robust_false_alarms.csv`` and prints, per family and
sampler, how many clean sets of K = 2..10 demos had a demo set aside
(``diagnose_demos(demos, max_outliers=1)``, what ``learn(demos, outliers=1)``
calls).  The target (issue 19) is at most 1% in every cell.

Families (10 to 40 actions unless said):

* ``tem2-6``, ``tem3-8``, ``strategies``: the three generators of
  ``bench_robust.py`` (``random_models.random_tem`` with fan-out 2-6 and 3-8,
  the test suite's ``strategies.random_model``);
* ``flat-u``: one u-group of 6 to 12 children, each a single action or an s-
  or r-group of 2 or 3;
* ``chain``: a deep chain of groups of alternating kinds (s, r, u in a random
  order, never the same kind twice in a row), each with one or two single
  actions and the rest of the chain as its last child;
* ``r-heavy``: only r-groups (fan-out 2 to 5), so every group varies by
  orientation alone;
* ``binary``: s- and r-groups of exactly two children;
* ``tester``: TESTER's three demos (which teach it) plus K - 3 plans drawn from
  its model (K = 2: two of the three); ``tester-plans``: K plans drawn from
  TESTER's model.

Samplers: ``uniform`` (``model.sample``) and ``lazy`` (uniform among the valid
next actions at every step, ``bench_robust.lazy``), every cell drawn both ways.
"""

from __future__ import annotations

import argparse
import json
import random
import sys
import time
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from bench_robust import lazy, tester_demos

from templan import TEM, learn, parse
from templan._reference import ref_text
from templan.robust import diagnose_demos

from harness import machine, write_csv
from random_models import random_tem

KS = range(2, 11)
SAMPLERS = ("uniform", "lazy")


def _names(n: int, rng: random.Random) -> list[str]:
    names = [f"a{i}" for i in range(n)]
    rng.shuffle(names)
    return names


def flat_u(rng: random.Random) -> TEM:
    """One u-group of 6..12 children: single actions, s- or r-groups of 2 or 3."""
    m = rng.randint(6, 12)
    sizes = [rng.choice((1, 1, 2, 3)) for _ in range(m)]
    it = iter(_names(sum(sizes), rng))
    parts = []
    for size in sizes:
        leaves = " ".join(next(it) for _ in range(size))
        parts.append(leaves if size == 1 else ("<%s>" if rng.random() < 0.5 else "{%s}") % leaves)
    return parse("[" + " ".join(parts) + "]")


def chain(rng: random.Random) -> TEM:
    """A chain of groups of alternating kinds, one or two actions each, the rest last."""
    n = rng.randint(10, 40)
    names = _names(n, rng)
    opens = {"s": "<", "r": "{", "u": "["}
    closes = {"s": ">", "r": "}", "u": "]"}
    text_open: list[str] = []
    kinds: list[str] = []
    prev = ""
    i = 0
    while n - i > 3:
        kind = rng.choice([k for k in "sru" if k != prev])
        take = 2 if kind == "u" else rng.randint(1, 2)
        if n - i - take < 2:
            break
        text_open.append(opens[kind] + " ".join(names[i : i + take]))
        kinds.append(kind)
        i += take
        prev = kind
    last = "s" if prev != "s" else "r"
    text = " ".join(text_open) + f" {opens[last]}" + " ".join(names[i:]) + closes[last]
    text += "".join(closes[k] for k in reversed(kinds))
    return parse(text)


def _bench(fanout: tuple[int, int], kinds: str = "sru") -> Callable[[random.Random], TEM]:
    def draw(rng: random.Random) -> TEM:
        return random_tem(rng.randint(10, 40), fanout=fanout, rng=rng, kinds=kinds)

    return draw


def _strategies(rng: random.Random) -> TEM:
    from strategies import random_model

    return parse(ref_text(random_model(rng, rng.randint(10, 40))))


FAMILIES: dict[str, Callable[[random.Random], TEM]] = {
    "tem2-6": _bench((2, 6)),
    "tem3-8": _bench((3, 8)),
    "strategies": _strategies,
    "flat-u": flat_u,
    "chain": chain,
    "r-heavy": _bench((2, 5), "r"),
    "binary": _bench((2, 2), "sr"),
    "tester": lambda rng: TESTER,
    "tester-plans": lambda rng: TESTER,
}

TESTER = learn(tester_demos())


def draw_plans(model: TEM, k: int, sampler: str, rng: random.Random) -> list[tuple[str, ...]]:
    if sampler == "uniform":
        return [tuple(model.sample(rng)) for _ in range(k)]
    return [lazy(model, rng) for _ in range(k)]


def clean_set(family: str, sampler: str, k: int, rng: random.Random) -> list[tuple[str, ...]]:
    model = FAMILIES[family](rng)
    if family == "tester":
        base = [tuple(d) for d in tester_demos()]
        if k <= 3:
            return rng.sample(base, k)
        return base + draw_plans(model, k - 3, sampler, rng)
    return draw_plans(model, k, sampler, rng)


def run(
    families: list[str], trials: int, seed: int, dump: Path | None = None
) -> list[tuple[str, str, int, int, int]]:
    """Rows (family, sampler, K, sets, sets with a demo set aside)."""
    rows = []
    out = dump.open("w") if dump is not None else None
    try:
        for family in families:
            fi = list(FAMILIES).index(family)  # the same draws as in a run of every family
            for si, sampler in enumerate(SAMPLERS):
                sets = max(10, trials // 4) if family.startswith("tester") else trials
                for k in KS:
                    aside = 0
                    for t in range(sets):
                        rng = random.Random(
                            ((seed * 101 + fi) * 7 + si) * 1_000_003 + 10_007 * k + t
                        )
                        demos = clean_set(family, sampler, k, rng)
                        suspects = diagnose_demos(demos, max_outliers=1).suspects
                        if suspects:
                            aside += 1
                            if out is not None:
                                record = {
                                    "family": family,
                                    "sampler": sampler,
                                    "k": k,
                                    "trial": t,
                                    "demo": suspects[0].demo,
                                    "bits": suspects[0].bits,
                                    "chance": suspects[0].chance,
                                    "fix": suspects[0].fix,
                                    "demos": [list(d) for d in demos],
                                }
                                out.write(json.dumps(record) + "\n")
                                out.flush()
                    rows.append((family, sampler, k, sets, aside))
                    print(".", end="", flush=True)
            print(f" {family}", flush=True)
    finally:
        if out is not None:
            out.close()
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="50 sets per cell, not 200")
    parser.add_argument("--seed", type=int, default=0, help="0: the published draws")
    parser.add_argument("--families", help="comma-separated subset of " + ", ".join(FAMILIES))
    parser.add_argument("--trials", type=int, help="sets per cell (overrides --quick)")
    parser.add_argument("--dump", type=Path, help="write the sets with a demo set aside (JSONL)")
    args = parser.parse_args()
    families = args.families.split(",") if args.families else list(FAMILIES)
    for f in families:
        if f not in FAMILIES:
            parser.error(f"unknown family {f!r}: one of {', '.join(FAMILIES)}")
    trials = args.trials or (50 if args.quick else 200)
    t0 = time.time()
    print(machine())
    print(
        f"clean demos set aside by diagnose_demos(max_outliers=1); {trials} sets per cell"
        f" ({max(10, trials // 4)} for TESTER)"
    )
    rows = run(families, trials, args.seed, args.dump)
    print(f"\n{'family':<13} {'sampler':<8} " + " ".join(f"{'K=' + str(k):>6}" for k in KS))
    worst = 0.0
    for family in families:
        for sampler in SAMPLERS:
            cells = [r for r in rows if r[0] == family and r[1] == sampler]
            print(f"{family:<13} {sampler:<8} " + " ".join(f"{r[4]:>6}" for r in cells))
            worst = max(worst, *(r[4] / r[3] for r in cells))
    total = sum(r[4] for r in rows)
    sets = sum(r[3] for r in rows)
    print(f"\n{total} of {sets} sets had a demo set aside; worst cell {100 * worst:.1f}%")
    header = ["family", "sampler", "clean_demos", "sets", "set_aside"]
    write_csv("robust_false_alarms", header, rows)
    print(f"{time.time() - t0:.0f} s in all")


if __name__ == "__main__":
    main()
