"""How complete a teaching session's last step is on small domains (exact check).

    python benchmarks/bench_active_complete.py [--size 7] [--seeds 0:60]

For each seed, ``random_state_domain(size, Random(seed))`` of
``benchmarks/random_domains.py``; the first demo is a uniform valid plan drawn
with that generator; a :class:`templan.active.TeachingSession` with
``domain=`` (questions only, the final checks on) runs to its end, each
question answered by the domain's model and its preconditions.  Then every
order of the actions that keeps the preconditions and that the final model
rejects is tried: if the final model plus that order learns a model that
accepts no plan answered invalid, that model is a task on which every answer
would have been the same, so the session would have ended at the same,
wrong model: a *miss* of the last step (``docs/active.md``, "How complete
the last step is").

Prints one JSON line per seed (whether the session ended at the task's valid
plans, its questions, how many orders keep the preconditions, how many of
them are misses) and a summary line.  Small sizes only: it lists every order
of the actions that keeps the preconditions.
"""

from __future__ import annotations

import argparse
import json
import random
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from random_domains import random_state_domain

from templan import parse
from templan.active import TeachingSession, _with_model


def seeds_of(text: str) -> list[int]:
    """``"0:60"`` (a range) or ``"1,4,7"``."""
    if ":" in text:
        lo, hi = text.split(":")
        return list(range(int(lo), int(hi)))
    return [int(x) for x in text.split(",") if x]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=7, help="actions per domain")
    parser.add_argument("--seeds", default="0:60", help="seeds, 'lo:hi' or comma separated")
    args = parser.parse_args()
    clock = time.process_time
    t0 = clock()
    ended_right = sessions = misses_total = missed_sessions = 0
    for seed in seeds_of(args.seeds):
        rng = random.Random(seed)
        domain = random_state_domain(args.size, rng)
        first = tuple(domain.sample(rng))
        target = domain.model
        free = _with_model(domain, parse("[" + " ".join(domain.actions) + "]"))
        session = TeachingSession(first, domain=domain)
        invalid: list[tuple[str, ...]] = []
        while (q := session.propose()) is not None:
            ok = free.accepts(q.plan) and target.accepts(q.plan)
            if not ok:
                invalid.append(q.plan)
            session.answer(ok)
        final = session.model
        right = sorted(_with_model(domain, final).plans()) == sorted(domain.plans())
        orders = list(free.plans())
        misses = 0
        for order in orders:
            if final.accepts(order):
                continue
            grown = final.copy()
            grown.add(order)
            if not any(grown.accepts(p) for p in invalid):
                misses += 1
        sessions += 1
        ended_right += right
        misses_total += misses
        missed_sessions += misses > 0
        row = {
            "seed": seed,
            "n": args.size,
            "right": right,
            "questions": session.questions_asked,
            "valid_orders": len(orders),
            "misses": misses,
        }
        print(json.dumps(row), flush=True)
    print(
        json.dumps(
            {
                "sessions": sessions,
                "ended_right": ended_right,
                "sessions_with_a_miss": missed_sessions,
                "misses": misses_total,
                "cpu": round(clock() - t0, 1),
            }
        ),
        flush=True,
    )


if __name__ == "__main__":
    main()
