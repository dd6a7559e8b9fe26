"""templan as a constraint source: what a planner pays per question, and the exports.

    python benchmarks/bench_embedding.py

1. ``model.allows(prefix, action)`` asked by a search that extends its
   prefix one action at a time along a plan and asks about 4 candidates
   at each depth (3 random actions and the right one), against holding an
   ``Executor`` and asking ``is_valid``, and against an unrelated prefix
   each time (the worst case: the cached executor is moved far).
2. ``model.constraints()``: time to list them all, and how many.
3. The exports: ``to_networkx``, ``to_process_tree`` (pm4py),
   ``to_py_trees``, ``to_unified_planning`` of a domain (each needs its
   extra; skipped with a note when it is missing).

On TESTER (125 actions) and random models of 10^3 and 10^4 actions.  Minimum
of 5 runs after a warm-up; writes ``benchmarks/results/embedding.csv``.
"""

from __future__ import annotations

import importlib.util
import random
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import templan
from templan.domain import Domain

from harness import machine, time_call, write_csv
from random_models import random_tem

ROOT = Path(__file__).resolve().parent.parent
TESTER = ROOT / "templan" / "data" / "tester_demos.txt"


def search_pattern(model: templan.TEM, plan: tuple[str, ...], rng: random.Random) -> list:
    """(prefix length, candidate) questions: 3 random actions and the right one per depth."""
    questions = []
    actions = list(model.actions)
    for depth in range(len(plan)):
        for a in rng.sample(actions, min(3, len(actions))):
            questions.append((depth, a))
        questions.append((depth, plan[depth]))
    return questions


def bench_model(label: str, model: templan.TEM, rng: random.Random) -> list[list[str]]:
    n = len(model.actions)
    plan = model.sample(rng)
    questions = search_pattern(model, plan, rng)
    rows = []

    def dfs_allows() -> None:
        prefix: list[str] = []
        for depth, a in questions:
            while len(prefix) > depth:
                prefix.pop()
            while len(prefix) < depth:
                prefix.append(plan[len(prefix)])
            model.allows(prefix, a)

    def dfs_executor() -> None:
        ex = model.executor()
        done = 0
        for depth, a in questions:
            while done < depth:
                ex.step(plan[done])
                done += 1
            ex.is_valid(a)

    prefixes = [list(model.sample(rng))[: rng.randrange(n)] for _ in range(20)]

    def unrelated() -> None:
        for p in prefixes:
            model.allows(p, model.actions[0])

    per = len(questions)
    t = time_call(dfs_allows)[0] / per
    rows.append([label, n, "allows(prefix, a), growing prefix, per question", t])
    t = time_call(dfs_executor)[0] / per
    rows.append([label, n, "Executor.is_valid, growing prefix, per question", t])
    t = time_call(unrelated)[0] / len(prefixes)
    rows.append([label, n, "allows(prefix, a), unrelated prefix each time", t])
    count = sum(1 for _ in model.constraints())
    t = time_call(lambda: sum(1 for _ in model.constraints()))[0]
    rows.append([label, n, f"constraints(): list all {count}", t])
    if importlib.util.find_spec("networkx"):
        from templan.interop.networkx import to_networkx

        rows.append([label, n, "to_networkx", time_call(lambda: to_networkx(model))[0]])
    if importlib.util.find_spec("pm4py") and n <= 1000:
        from templan.interop.pm4py import to_process_tree

        rows.append(
            [label, n, "to_process_tree (pm4py)", time_call(lambda: to_process_tree(model))[0]]
        )
    if importlib.util.find_spec("py_trees"):
        from templan.interop.py_trees import to_py_trees

        rows.append([label, n, "to_py_trees", time_call(lambda: to_py_trees(model), repeat=3)[0]])
    if importlib.util.find_spec("unified_planning") and n <= 1000:
        from templan.interop.unified_planning import to_unified_planning

        domain = Domain.from_dict({"actions": {a: {} for a in model.actions}, "model": str(model)})
        rows.append(
            [
                label,
                n,
                "to_unified_planning (domain)",
                time_call(lambda: to_unified_planning(domain), repeat=3)[0],
            ]
        )
    return rows


def main() -> None:
    rng = random.Random(0)
    tester = templan.learn(line.split() for line in TESTER.read_text().splitlines() if line.strip())
    models = [("TESTER", tester)]
    for n in (1000, 10000):
        target = random_tem(n, rng=random.Random(n))
        models.append((f"random n={n}", templan.learn([target.sample(rng) for _ in range(3)])))
    print(f"# {machine()}")
    rows = []
    for label, model in models:
        for row in bench_model(label, model, rng):
            rows.append(row)
            t = row[3]
            shown = f"{t * 1e6:10.1f} µs" if t < 1e-3 else f"{t * 1e3:10.2f} ms"
            print(f"{row[0]:16}{row[2]:52}{shown}")
    path = write_csv(
        "embedding", ["model", "n", "what", "min_s"], [[*r[:3], f"{r[3]:.6g}"] for r in rows]
    )
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
