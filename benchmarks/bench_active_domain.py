"""Active teaching with and without a domain: questions asked, side by side.

    python benchmarks/bench_active_domain.py [--seeds 3] [--sizes 10,20] [--cap S] [--domain-only]

A :class:`templan.active.TeachingSession` starts from one valid demo and
asks until it is done; the person is simulated from a hidden task: a plan
is valid when the task's model accepts it *and* it keeps the domain's
preconditions (a person cannot carry out a plan that breaks them).  Each
task is taught twice from the same first demo:

* without the domain: the session may ask about orders the preconditions
  already rule out (the person says no to each);
* with ``domain=``: it proposes only plans valid under the domain, and never
  asks about a generalisation the preconditions leave no valid plan for.

The session with the domain must end at a model with exactly the task's
valid plans under the preconditions (checked by counting them, and by
listing them up to 5,000), and every plan it proposes must keep the
preconditions (checked).  Without the domain the person must reject every
plan that breaks a precondition, so the session may end at a narrower
model: ``reached_plain`` counts the valid plans that model allows.

Times are CPU seconds (``time.process_time``).  ``--cap S`` stops each
session after S CPU seconds (checked between questions; the row says so and
its model is not compared), and ``--domain-only`` skips the sessions
without the domain, which at 30 actions and more ask for hours.

Each row also gives the time the session with the domain took per question
(from ``propose()`` to the question, or to the end): the median, the
slowest, and the median of each half of the session (it should not grow as
the rejected plans pile up).

Tasks: the shipped domains (the task is the domain's model, the first demo
its first demonstration) and random domains
(``random_domains.random_state_domain``: a random model of n actions with
STRIPS facts and precedences; the first demo a uniform valid plan).

Writes ``benchmarks/results/active_domain.csv``.
"""

from __future__ import annotations

import argparse
import random
import statistics
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent))

from random_domains import random_state_domain

from templan import TEM, load_domain, parse
from templan.active import TeachingSession
from templan.domain import Domain
from templan.domain.teach import _with_model

from harness import machine, write_csv


def teach(
    task: Domain, first: tuple[str, ...], *, use_domain: bool, cap: float | None = None
) -> dict[str, float]:
    """One session against `task`; its questions, wrong proposals and final model.

    Times are CPU seconds (``time.process_time``); with `cap`, the session
    stops once it has spent that many (checked between questions) and
    ``ended`` is False.
    """
    target = task.model
    loose = _with_model(task, parse("[" + " ".join(task.actions) + "]"))  # preconditions only
    session = TeachingSession(list(first), domain=task if use_domain else None)
    proposed_invalid = 0
    per_question = []  # seconds the session took to come up with each question (or to end)
    clock = time.process_time
    t0 = clock()
    ended = True
    while True:
        if cap is not None and clock() - t0 > cap:
            ended = False
            break
        t = clock()
        question = session.propose()
        per_question.append(clock() - t)
        if question is None:
            break
        plan = list(question.plan)
        keeps = loose.validate(plan).ok
        if use_domain and not keeps:
            proposed_invalid += 1
        session.answer(keeps and target.accepts(plan))
    seconds = clock() - t0
    half = len(per_question) // 2
    return {
        "ended": ended,
        "questions": session.questions_asked,
        "proposed_invalid": proposed_invalid,
        "seconds": seconds,
        "median_question": statistics.median(per_question),
        "max_question": max(per_question),
        "median_first_half": statistics.median(per_question[: max(1, half)]),
        "median_second_half": statistics.median(per_question[half:]),
        "model": session.model,  # type: ignore[dict-item]
    }


def same_valid_plans(task: Domain, model: TEM) -> bool:
    """Whether `model` has the same valid plans as the task under its preconditions."""
    mine = _with_model(task, model)
    count = mine.count()
    if count != task.count():
        return False
    return count > 5000 or set(mine.plans()) == set(task.plans())


def run_case(
    kind: str,
    task: Domain,
    first: tuple[str, ...],
    cap: float | None = None,
    plain_too: bool = True,
) -> dict[str, object]:
    plain = teach(task, first, use_domain=False, cap=cap) if plain_too else None
    with_domain = teach(task, first, use_domain=True, cap=cap)
    if plain is None:
        plain = {"questions": "", "seconds": float("nan"), "ended": ""}
        reached: object = ""
    else:
        reached = _with_model(task, plain["model"]).count()  # type: ignore[arg-type]
    return {
        "case": kind,
        "actions": len(task.actions),
        "valid_plans": task.count(),
        "questions_plain": plain["questions"],
        "reached_plain": reached,
        "questions_domain": with_domain["questions"],
        "ended_domain": with_domain["ended"],
        "invalid_proposed": with_domain["proposed_invalid"],
        "same_valid_plans": with_domain["ended"] and same_valid_plans(task, with_domain["model"]),  # type: ignore[arg-type]
        "seconds_plain": round(plain["seconds"], 3),
        "seconds_domain": round(with_domain["seconds"], 3),
        # per question with the domain: median, slowest, median of each half of the session
        "median_question_domain": round(with_domain["median_question"], 4),
        "max_question_domain": round(with_domain["max_question"], 3),
        "median_first_half_domain": round(with_domain["median_first_half"], 4),
        "median_second_half_domain": round(with_domain["median_second_half"], 4),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3, help="random domains per size (10: hours)")
    parser.add_argument(
        "--domains",
        default="bookshelf_assembly,pcr_setup,table_setting,tea,warehouse_picking,robot_kitting",
        help="shipped domains to teach (comma-separated)",
    )
    parser.add_argument("--sizes", default="10,20", help="actions of the random domains")
    parser.add_argument(
        "--cap", type=float, default=None, help="stop a session after this many CPU seconds"
    )
    parser.add_argument(
        "--domain-only",
        action="store_true",
        help="teach only with the domain (without it, 30 actions and more take hours)",
    )
    args = parser.parse_args(argv)
    plain_too = not args.domain_only
    print(machine())
    rows: list[dict[str, object]] = []
    for path in sorted(
        p
        for p in (HERE.parent / "domains").glob("*/domain.yaml")
        if p.parent.name in args.domains.split(",")
    ):
        task = load_domain(path)
        rows.append(run_case(path.parent.name, task, task.demonstrations[0], args.cap, plain_too))
        print(_line(rows[-1]), flush=True)
    for n in (int(s) for s in args.sizes.split(",")):
        group = []
        for seed in range(args.seeds):
            rng = random.Random(1000 * n + seed)
            task = random_state_domain(n, rng)
            first = task.sample(rng)
            group.append(run_case(f"random {n}, seed {seed}", task, first, args.cap, plain_too))
        rows.extend(group)
        plain = [int(r["questions_plain"] or 0) for r in group]  # type: ignore[call-overload]
        dom = [int(r["questions_domain"]) for r in group]  # type: ignore[call-overload]
        ratio = statistics.median([d / p for d, p in zip(dom, plain) if p] or [float("nan")])
        invalid = sum(int(r["invalid_proposed"]) for r in group)  # type: ignore[call-overload]
        exact = sum(bool(r["same_valid_plans"]) for r in group)
        reached = sum(r["reached_plain"] == r["valid_plans"] for r in group)
        for row in group:
            print("  " + _line(row), flush=True)
        print(
            f"random {n:3d} ({args.seeds} domains): questions median {statistics.median(plain):g}"
            f" without the domain, {statistics.median(dom):g} with it (median ratio {ratio:.2f});"
            f" invalid proposals {invalid}; exact with the domain {exact}/{len(group)},"
            f" without it {reached}/{len(group)}",
            flush=True,
        )
    header = list(rows[0])
    write_csv("active_domain", header, [[r[h] for h in header] for r in rows])
    bad = [
        r
        for r in rows
        if (r["ended_domain"] and not r["same_valid_plans"]) or r["invalid_proposed"]
    ]
    if bad:
        print(
            f"FAILED: {len(bad)} sessions with the domain ended elsewhere"
            " or proposed an invalid plan"
        )
        return 1
    return 0


def _line(row: dict[str, object]) -> str:
    return (
        f"{row['case']:20} {row['actions']:3} actions, {row['valid_plans']:>5} valid plans:"
        f" {row['questions_plain']:4} questions without the domain, {row['questions_domain']:4}"
        f" with it{'' if row['ended_domain'] else ' (stopped at the cap)'};"
        f" invalid proposals {row['invalid_proposed']}; task's valid plans reached"
        f" without the domain {row['reached_plain']}, with it {row['same_valid_plans']};"
        f" {row['seconds_plain']} s / {row['seconds_domain']} s; per question with the domain:"
        f" median {row['median_question_domain']} s (halves {row['median_first_half_domain']}"
        f" / {row['median_second_half_domain']}), slowest {row['max_question_domain']} s"
    )


if __name__ == "__main__":
    sys.exit(main())
