"""Teaching sessions under a domain, asking for demos: cost, demos, questions, CPU.

    python benchmarks/bench_active_sessions.py [--sizes 30] [--seeds 0] [--cap 60]
        [--shipped tea,pcr_setup] [--draw counts|domain]

Each task is taught once by a simulated person: a
:class:`templan.active.TeachingSession` with ``domain=`` and
``ask_for_demos=True``, started from one uniform valid plan; a question is
answered by the task's model and the preconditions, a requested demo is a
uniform valid plan drawn with ``Random(0)``.  A session is stopped after
``--cap`` CPU seconds (checked between questions).  Tasks: the shipped
domains named by ``--shipped`` (first demo: the domain's first
demonstration) and ``random_state_domain(n, rng)`` of
``benchmarks/random_domains.py`` for every size and seed, with
``rng = Random(seed)`` (``--draw counts``, as ``bench_active_counts.py``)
or ``Random(1000 * n + seed)`` (``--draw domain``, as
``bench_active_domain.py``).

Prints one JSON line per session: whether it ended, whether its model has
exactly the task's valid plans ("right"), questions, demos, cost (``n`` per
demo, the first included, plus one per answer), CPU seconds
(``time.process_time``), the slowest and the median ``propose()``, and how
many asked plans broke the preconditions (always 0).  Run it in two trees
(``PYTHONPATH=<tree> python <tree>/benchmarks/bench_active_sessions.py``)
to compare code side by side.
"""

from __future__ import annotations

import argparse
import json
import random
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from random_domains import random_state_domain

from templan import load_domain, parse
from templan.active import DemoRequest, TeachingSession, _with_model


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="30", help="random domains' sizes")
    parser.add_argument("--seeds", default="0", help="random domains' seeds")
    parser.add_argument("--cap", type=float, default=60, help="CPU seconds per session")
    parser.add_argument("--draw", choices=["counts", "domain"], default="counts")
    parser.add_argument("--shipped", default="", help="shipped domains, comma separated")
    args = parser.parse_args()
    cases = []
    for name in [x for x in args.shipped.split(",") if x]:
        d = load_domain(name)
        cases.append((name, d, tuple(d.demonstrations[0])))
    for n in [int(x) for x in args.sizes.split(",") if x]:
        for s in [int(x) for x in args.seeds.split(",") if x]:
            rng = random.Random(s if args.draw == "counts" else 1000 * n + s)
            d = random_state_domain(n, rng)
            cases.append((f"random_{n}_s{s}", d, tuple(d.sample(rng))))
    clock = time.process_time
    for name, domain, first in cases:
        target = domain.model
        free = _with_model(domain, parse("[" + " ".join(domain.actions) + "]"))
        rng = random.Random(0)
        t0 = clock()
        session = TeachingSession(first, domain=domain, ask_for_demos=True)
        times = []
        capped = False
        bad = 0
        while True:
            if clock() - t0 > args.cap:
                capped = True
                break
            t = clock()
            item = session.propose()
            times.append(clock() - t)
            if item is None:
                break
            if isinstance(item, DemoRequest):
                session.add_demo(tuple(domain.sample(rng)))
            else:
                ok = free.accepts(item.plan)
                bad += not ok
                session.answer(ok and target.accepts(item.plan))
        sec = clock() - t0
        final = session.model
        right = _with_model(domain, final).count() == domain.count() and all(
            target.accepts(q) for q in final.teaching_set()
        )
        row = {
            "case": name,
            "n": len(domain.actions),
            "ended": not capped,
            "right": right,
            "questions": session.questions_asked,
            "demos": session.demos_shown,
            "cost": session.cost,
            "cpu": round(sec, 2),
            "max_propose": round(max(times), 3),
            "median_propose": round(statistics.median(times), 5),
            "invalid_asked": bad,
        }
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
