"""How many questions the final checks of a teaching session add on top of the bound.

    python benchmarks/bench_active_checks.py [--sessions 200] [--seed 0]

Tasks come from the model generator of ``tests/test_claims.py`` (written apart
from the project's own generators), 2 to 10 actions; each session starts from a
uniform plan of the task (an independent uniform choice at every group), the
answers are truthful, and the final checks are on (``verify=True``, the
default).  ``question_bound(learn([first]))`` (docs/active.md, Theorem 3)
bounds the search; the checks (``confirm`` and ``recheck`` questions) come on
top.  Prints a summary line: sessions, how many asked more than the bound, and
the checks added (most, median, median in the sessions above the bound), with
the confirming plans and rechecks apart.
"""

from __future__ import annotations

import argparse
import json
import random
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from test_claims import accepts, random_tree, text, uniform_plan

from templan import learn, parse
from templan.active import TeachingSession, question_bound


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sessions", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rng = random.Random(args.seed)
    above = 0
    checks, confirms, rechecks, ended, over = [], [], [], 0, []
    for _ in range(args.sessions):
        tree = random_tree(rng, rng.randint(2, 10))
        first = uniform_plan(tree, rng)
        session = TeachingSession(first)
        while (q := session.propose()) is not None:
            session.answer(accepts(tree, list(q.plan)))
        ended += session.model == parse(text(tree))
        kinds = [q.kind for q, _ in session.history]
        confirms.append(kinds.count("confirm"))
        rechecks.append(kinds.count("recheck"))
        checks.append(confirms[-1] + rechecks[-1])
        if session.questions_asked > question_bound(learn([first])):
            above += 1
            over.append(checks[-1])
    print(
        json.dumps(
            {
                "sessions": args.sessions,
                "ended_at_the_task": ended,
                "above_the_bound": above,
                "checks_max": max(checks),
                "checks_median": statistics.median(checks),
                "checks_median_above": statistics.median(over) if over else 0,
                "confirm_max": max(confirms),
                "recheck_max": max(rechecks),
            }
        )
    )


if __name__ == "__main__":
    main()
