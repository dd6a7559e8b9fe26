"""Domain.teaching_set() on deep chains of nested r-groups: CPU time and counts.

    python benchmarks/bench_teach_deep.py [--depths 150] [--repeat 3]

The domain is ``deep_r_chain(n)`` of ``tests/test_domain_planner.py`` (built
again here): the model ``{a0 {a1 {a2 ... }}}`` of depth ``n``, ``a1`` after
``a3``, the middle action adding a fact that the last one requires.  For each
depth, a fresh domain is taught ``--repeat`` times; printed: the median CPU
seconds of ``teaching_set()`` (``time.process_time``), the number of counts
of completions it made (calls of the engine's ``completions_after``, the walk
to a witness of docs/teaching.md), the number of demos, whether the size is
proven minimal, and whether every demo is valid.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

from templan.domain import Domain


def deep_r_chain(n: int) -> Domain:
    """{a0 {a1 {a2 ... }}}: depth n, with one precedence and one fact (so with state)."""
    names = [f"a{i}" for i in range(n)]
    text = names[-1]
    for name in reversed(names[:-1]):
        text = f"{{{name} {text}}}"
    actions: dict[str, dict[str, list[str]]] = {a: {} for a in names}
    actions["a1"] = {"after": ["a3"]}
    actions[names[n // 2]] = {"adds": ["f"]}
    actions[names[-1]] = {"requires": ["f"]}
    return Domain.from_dict({"actions": actions, "model": text})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--depths", default="150", help="chain depths, comma separated")
    parser.add_argument("--repeat", type=int, default=3, help="fresh runs per depth")
    args = parser.parse_args()
    for n in [int(x) for x in args.depths.split(",") if x]:
        times, counts = [], []
        for _ in range(args.repeat):
            domain = deep_r_chain(n)
            engine = domain._engine()
            counted = engine.completions_after
            calls = [0]

            def counting(*a: object, _counted=counted, _calls=calls) -> int:
                _calls[0] += 1
                return _counted(*a)  # type: ignore[arg-type]

            engine.completions_after = counting  # type: ignore[method-assign]
            t0 = time.process_time()
            demos = domain.teaching_set()
            times.append(time.process_time() - t0)
            counts.append(calls[0])
        row = {
            "depth": n,
            "cpu_median": round(statistics.median(times), 3),
            "completion_counts": counts[0],
            "demos": len(demos),
            "minimal": demos.minimal,
            "all_valid": all(domain.accepts(d) for d in demos),
        }
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
