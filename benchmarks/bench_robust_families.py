"""Clean-data false alarms of ``floating="auto"`` across model families and demo samplers.

Run ``python benchmarks/bench_robust_families.py`` (``--trials N`` sets per
cell, ``--seed S`` for fresh draws, 0 the published ones; ``--families`` and
``--samplers`` to run a subset).  For every family of random models, every
demo sampler and every number of clean demos K = 2..10, it counts the sets
in which ``learn(demos, floating="auto")`` names a floating action (a false
alarm: nothing was injected).  Writes ``benchmarks/results/robust_families.csv``
and prints one table per sampler.

Families (10 to 40 actions unless said):

* ``tem2-6``, ``tem3-8``: ``random_models.random_tem`` with fan-out 2-6 and
  3-8 (the first two generators of ``bench_robust.py``);
* ``strategies``: the test suite's ``strategies.random_model`` (the third);
* ``flat-u``: one u-group of 6 to 12 single actions;
* ``wide-u``: a root u-group of 6 to 12 children, each a random model of
  its own (``strategies.random_model``), 10 to 40 actions in all;
* ``chain``: ``random_tem(split="chain", fanout=(2, 4))``, deep caterpillars;
* ``r-heavy``: ``random_tem(kinds="ru")``, no s-group;
* ``two-child``: ``random_tem(fanout=(2, 3))``, most groups of two children.

Samplers: ``uniform`` (``model.sample``, every plan equally likely) and
``lazy`` (uniform among the valid next actions at every step; it runs the
children of a u-group in a non-uniform order, the ones with more possible
first actions early).
"""

from __future__ import annotations

import argparse
import json
import random
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from templan import TEM, learn, parse
from templan._reference import ref_text

from harness import machine, write_csv
from random_models import random_tem

KS = tuple(range(2, 11))
SAMPLERS = ("uniform", "lazy")


def _flat_u(rng: random.Random) -> TEM:
    k = rng.randint(6, 12)
    names = [f"a{i}" for i in range(k)]
    rng.shuffle(names)
    return parse("[" + " ".join(names) + "]")


def _wide_u(rng: random.Random) -> TEM:
    from strategies import random_model

    k = rng.randint(6, 12)
    n = rng.randint(max(10, k), 40)
    cuts = sorted(rng.sample(range(1, n), k - 1))
    sizes = [b - a for a, b in zip([0, *cuts], [*cuts, n])]
    names = [f"a{i}" for i in range(n)]
    rng.shuffle(names)
    parts = []
    at = 0
    for s in sizes:
        parts.append(ref_text(random_model(rng, s, names[at : at + s])))
        at += s
    return parse("[" + " ".join(parts) + "]")


def _strategies(rng: random.Random) -> TEM:
    from strategies import random_model

    return parse(ref_text(random_model(rng, rng.randint(10, 40))))


FAMILIES = {
    "tem2-6": lambda rng: random_tem(rng.randint(10, 40), rng=rng),
    "tem3-8": lambda rng: random_tem(rng.randint(10, 40), fanout=(3, 8), rng=rng),
    "strategies": _strategies,
    "flat-u": _flat_u,
    "wide-u": _wide_u,
    "chain": lambda rng: random_tem(rng.randint(10, 40), split="chain", fanout=(2, 4), rng=rng),
    "r-heavy": lambda rng: random_tem(rng.randint(10, 40), kinds="ru", rng=rng),
    "two-child": lambda rng: random_tem(rng.randint(10, 40), fanout=(2, 3), rng=rng),
}


def lazy(model: TEM, rng: random.Random) -> tuple[str, ...]:
    """A plan by lazy traversal: uniform among the valid next actions at every step."""
    ex = model.executor()
    while not ex.done:
        ex.step(rng.choice(ex.valid_next()))
    return ex.prefix


def demos_of(model: TEM, k: int, sampler: str, rng: random.Random) -> list[tuple[str, ...]]:
    if sampler == "uniform":
        return [tuple(model.sample(rng)) for _ in range(k)]
    return [lazy(model, rng) for _ in range(k)]


def cell(family: str, sampler: str, k: int, trials: int, seed: int) -> tuple[int, list[object]]:
    """False alarms among `trials` clean sets, and the sets that raised one."""
    alarms = 0
    cases: list[object] = []
    make = FAMILIES[family]
    for t in range(trials):
        rng = random.Random(f"{seed}/{family}/{sampler}/{k}/{t}")
        model = make(rng)
        demos = demos_of(model, k, sampler, rng)
        named = learn(demos, floating="auto").floating
        if named:
            alarms += 1
            cases.append(
                {
                    "model": str(model),
                    "demos": [" ".join(d) for d in demos],
                    "named": list(named),
                    "k": k,
                    "t": t,
                }
            )
    return alarms, cases


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=300, help="sets per cell (300)")
    parser.add_argument("--seed", type=int, default=0, help="0: the published figures")
    parser.add_argument("--families", default=",".join(FAMILIES), help="comma-separated")
    parser.add_argument("--samplers", default=",".join(SAMPLERS), help="comma-separated")
    parser.add_argument("--ks", default=",".join(map(str, KS)), help="numbers of demos")
    parser.add_argument("--cases", type=Path, help="write the sets that raised an alarm (JSON)")
    args = parser.parse_args()
    families = args.families.split(",")
    samplers = args.samplers.split(",")
    ks = [int(x) for x in args.ks.split(",")]
    t0 = time.time()
    print(machine())
    print(f"clean demos, floating='auto': sets naming a floater, of {args.trials} per cell")
    rows = []
    cases: list[object] = []
    for sampler in samplers:
        print(f"\n{sampler:<10} " + " ".join(f"{'K=' + str(k):>5}" for k in ks) + "   worst")
        for family in families:
            counts = []
            for k in ks:
                alarms, bad = cell(family, sampler, k, args.trials, args.seed)
                counts.append(alarms)
                rows.append((family, sampler, k, args.trials, alarms))
                for b in bad:
                    b["family"], b["sampler"] = family, sampler  # type: ignore[index]
                cases.extend(bad)
            worst = 100 * max(counts) / args.trials
            print(
                f"{family:<10} " + " ".join(f"{c:>5}" for c in counts) + f"  {worst:5.1f}%",
                flush=True,
            )
    total = sum(r[4] for r in rows)
    print(f"\n{total} alarms in {len(rows) * args.trials} clean sets")
    write_csv("robust_families", ["family", "sampler", "clean_demos", "sets", "floating"], rows)
    if args.cases is not None:
        args.cases.write_text(json.dumps(cases, indent=1))
    print(f"{time.time() - t0:.0f} s in all")


if __name__ == "__main__":
    main()
