"""Teaching under a domain: counting every model alone vs sharing subtree transfers.

    python benchmarks/bench_active_counts.py [--sizes 20,30,40] [--seeds 0,1,2] [--shipped]

A :class:`templan.active.TeachingSession` with ``domain=`` counts the valid
plans of many models: above all in its last step, where every
generalisation the preconditions hide is tried for a valid plan of its own
(``_next_unseen``), one count per generalisation of the model.  Those
models differ from the model in a group or two, so the transfers of their
other subtrees are the same (:class:`templan.domain.counting._SharedCounts`).

Each task is taught twice in one run, by the same simulated person (the
task's model and the preconditions decide each answer; the first demo is
the domain's first demonstration, or a uniform valid plan): with
``active._SHARE_COUNTS = False`` (every model counted from scratch, the
way before) and ``True``.  The two sessions must ask the same questions,
get the same answers and end at the same model, which has exactly the
task's valid plans (checked).  Reported per session: CPU seconds
(``time.process_time``, which the other jobs of a shared machine disturb
less than wall time), the slowest single ``propose()`` + ``answer()``, and
the CPU seconds of the final step (``_next_unseen``) and of the counts.
``--cap S`` stops a session after S CPU seconds (its figures are then
lower bounds, marked ``>``, and only the answers both sessions gave are
compared).

Tasks: the shipped domains (``--shipped``) and random state domains of
``benchmarks/random_domains.py`` (``random_state_domain(n, Random(seed))``)
for every size and seed.

Writes ``benchmarks/results/active_counts.csv``.
"""

from __future__ import annotations

import argparse
import random
import sys
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent))

from random_domains import random_state_domain

from templan import active, load_domain, parse
from templan.active import DemoRequest, TeachingSession, _with_model

from harness import machine, write_csv

DOMAINS = HERE.parent / "domains"


def session(
    domain: Any, first: tuple[str, ...], seed: int, *, share: bool, cap: float | None = None
) -> dict[str, Any]:
    """One session, answered from the domain's model and its preconditions.

    Stopped (``capped``) once it has spent `cap` CPU seconds.
    """
    clock = time.process_time
    target = domain.model
    free = _with_model(domain, parse("[" + " ".join(domain.actions) + "]"))
    rng = random.Random(seed)
    spent = {"final": 0.0, "count": 0.0}
    original_unseen, original_count = TeachingSession._next_unseen, TeachingSession._count

    def timed(method: Any, slot: str) -> Any:
        """`method`, adding its CPU time to ``spent[slot]``."""

        def wrapper(self: TeachingSession, arg: Any) -> Any:
            t = clock()
            try:
                return method(self, arg)
            finally:
                spent[slot] += clock() - t

        return wrapper

    unseen = timed(original_unseen, "final")
    count = timed(original_count, "count")
    active._SHARE_COUNTS = share
    TeachingSession._next_unseen = unseen  # type: ignore[method-assign]
    TeachingSession._count = count  # type: ignore[method-assign]
    answers = []
    slowest = 0.0
    capped = False
    try:
        t0 = clock()
        s = TeachingSession(first, domain=domain, ask_for_demos=True)
        while True:
            if cap is not None and clock() - t0 > cap:
                capped = True
                break
            t = clock()
            item = s.propose()
            if item is None:
                slowest = max(slowest, clock() - t)
                break
            if isinstance(item, DemoRequest):
                plan = tuple(domain.sample(rng))
                s.add_demo(plan)
                answers.append(("demo", plan))
            else:
                valid = target.accepts(item.plan) and free.accepts(item.plan)
                s.answer(valid)
                answers.append((item.plan, valid))
            slowest = max(slowest, clock() - t)
        seconds = clock() - t0
    finally:
        active._SHARE_COUNTS = True
        TeachingSession._next_unseen = original_unseen  # type: ignore[method-assign]
        TeachingSession._count = original_count  # type: ignore[method-assign]
    final = s.model
    right = _with_model(domain, final).count() == domain.count() and all(
        target.accepts(p) for p in final.teaching_set()
    )
    return {
        "answers": answers,
        "capped": capped,
        "model": final,
        "done": not capped and s.done,
        "right": right,
        "seconds": seconds,
        "slowest": slowest,
        **spent,
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="20,30,40", help="random domains' sizes")
    parser.add_argument("--seeds", default="0,1,2", help="random domains' seeds")
    parser.add_argument("--shipped", action="store_true", help="also the shipped domains")
    parser.add_argument(
        "--cap", type=float, default=None, help="stop a session after this many CPU seconds"
    )
    args = parser.parse_args(argv)
    cases: list[tuple[str, Any, tuple[str, ...]]] = []
    if args.shipped:
        for path in sorted(DOMAINS.glob("*/domain.yaml")):
            domain = load_domain(path)
            cases.append((path.parent.name, domain, tuple(domain.demonstrations[0])))
    for size in [int(x) for x in args.sizes.split(",") if x]:
        for seed in [int(x) for x in args.seeds.split(",") if x]:
            rng = random.Random(seed)
            domain = random_state_domain(size, rng)
            cases.append((f"random_{size}_s{seed}", domain, tuple(domain.sample(rng))))
    print(f"machine: {machine()}")
    print(
        f"  {'task':20} {'n':>3} {'questions':>9} |"
        f" {'alone s':>8} {'shared s':>8} {'ratio':>5} |"
        f" {'slowest':>7} {'->':>7} | {'final':>7} {'->':>7} | {'counts':>7} {'->':>7} | same"
    )
    rows = []
    for name, domain, first in cases:
        old = session(domain, first, 0, share=False, cap=args.cap)
        new = session(domain, first, 0, share=True, cap=args.cap)
        if old["capped"] or new["capped"]:  # the answers both gave, and the rest unknown
            k = min(len(old["answers"]), len(new["answers"]))
            same = old["answers"][:k] == new["answers"][:k]
            ok: bool | str = "capped" if same else False
        else:
            same = (
                old["answers"] == new["answers"]
                and old["model"] == new["model"]
                and old["done"] == new["done"]
            )
            ok = same and new["right"] and new["done"]
        ratio = old["seconds"] / max(new["seconds"], 1e-9)
        more = ">" if old["capped"] else " "
        print(
            f"  {name:20} {len(domain.actions):3d}"
            f" {len(old['answers']):4d}/{len(new['answers']):<4d} |"
            f" {more}{old['seconds']:7.2f} {'>' if new['capped'] else ' '}{new['seconds']:7.2f}"
            f" {more}{ratio:4.1f} |"
            f" {old['slowest']:7.2f} {new['slowest']:7.2f} |"
            f" {old['final']:7.2f} {new['final']:7.2f} |"
            f" {old['count']:7.2f} {new['count']:7.2f} | {ok}",
            flush=True,
        )
        rows.append(
            [
                name,
                len(domain.actions),
                len(old["answers"]),
                len(new["answers"]),
                (">" if old["capped"] else "") + str(round(old["seconds"], 3)),
                (">" if new["capped"] else "") + str(round(new["seconds"], 3)),
                round(old["slowest"], 3),
                round(new["slowest"], 3),
                round(old["final"], 3),
                round(new["final"], 3),
                round(old["count"], 3),
                round(new["count"], 3),
                ok,
            ]
        )
    write_csv(
        "active_counts",
        [
            "task",
            "n",
            "questions_alone",
            "questions_shared",
            "cpu_alone",
            "cpu_shared",
            "slowest_alone",
            "slowest_shared",
            "final_alone",
            "final_shared",
            "counts_alone",
            "counts_shared",
            "same_and_right",
        ],
        rows,
    )


if __name__ == "__main__":
    main()
