"""Active teaching against a person simulated from a hidden target (issue 19's targets).

The person knows a hidden target model and nothing else: asked a yes/no
question about a plan, they answer ``target.accepts(plan)`` (with a domain:
and the plan keeps the preconditions); asked for a demonstration, they
perform one drawn by lazy traversal of the target (uniform among the valid
next actions at every step: the thesis' Chapter 5 person; with a domain,
uniform among the valid plans).  A session costs the person 1 per answer
and n per demonstration, the first one included (``session.cost``).

The passive reference is the Chapter 5 protocol with the same person:
demos drawn until the learned model equals the target, times n.

Sections (each prints its figures and writes ``benchmarks/results/active_*.csv``):

(a) ``tester``: TESTER (``templan/data/tester_demos.txt``) from one demo of
    the person, `--tester-runs` sessions: mean cost against the corrected
    passive cost (13.1 demos x 125 = 1,638 actions, measured here again)
    and the floor (one demo + one "no" per minimal generalisation of the
    target = 125 + 180 = 305).
(b) ``random``: random targets (``benchmarks/random_models.py``) of 20 to
    125 actions, from one demo: cost against the passive cost of the same
    target (mean over `--passive-runs` experiments), whether every session
    ends at exactly the target, and the time of every question
    (``propose()`` + ``answer()``), median and max per n and by position in
    the session; a long questions-only session on TESTER shows that the
    time per question does not grow with the number of questions asked.
(c) ``wrong``: one wrong answer, at a question drawn uniformly among the
    questions of the truthful session: how many sessions end at a wrong
    model, and how many found the wrong answer (a :class:`Conflict`).
(d) ``domain``: with a domain (the shipped ones, and random domains of
    ``benchmarks/random_domains.py`` whose model is the target), every
    proposed plan keeps the preconditions and the session ends with the
    target's valid plans; questions with and without the domain.  Also the
    share of ``suggest_demos`` plans that are valid (deprecated).
(ceiling) ``ceiling``: knowing the target, the best fixed number of demos.
(breakdown) ``breakdown``: where the cost goes (first demo, demos asked
    for, the "no" answers every session needs, other "no" answers, "yes"
    answers, final checks), as shares of the passive cost.

Run ``python benchmarks/bench_active.py`` (a few minutes on 2 shared
cores); ``--sections tester,wrong`` runs some of them.  The targets are
drawn from ``--seed`` (independent checks: another seed).
"""

from __future__ import annotations

import argparse
import gc
import random
import statistics
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent))

from random_domains import random_state_domain

from templan import TEM, learn, parse
from templan.active import DemoRequest, TeachingSession, confirmation_questions, suggest_demos
from templan.experiment import lazy_sample
from templan.experiment import run as chapter5

from harness import machine, write_csv
from random_models import chain_tem, random_tem, tree_shape

TESTER = HERE.parent / "templan" / "data" / "tester_demos.txt"
DOMAINS = HERE.parent / "domains"


class Person:
    """The teacher: answers from a hidden target, performs demos of it.

    `wrong_at` (a question number) gets the wrong answer.
    """

    def __init__(
        self,
        target: TEM,
        rng: random.Random,
        *,
        domain: Any = None,
        wrong_at: int | None = None,
        uniform: bool = False,
    ):
        self.target = target
        self.rng = rng
        self.domain = domain
        self.free = None if domain is None else _free(domain)
        self.wrong_at = wrong_at
        self.uniform = uniform

    def demo(self) -> tuple[str, ...]:
        if self.domain is not None:
            return tuple(self.domain.sample(self.rng))
        if self.uniform:
            return self.target.sample(self.rng)
        return lazy_sample(self.target, self.rng)

    def judge(self, number: int, plan: Sequence[str]) -> bool:
        valid = self.target.accepts(plan)
        if self.free is not None:
            valid = valid and self.free.accepts(plan)
        if number == self.wrong_at:
            valid = not valid
        return valid


def _free(domain: Any) -> Any:
    """The domain's preconditions alone (over a model allowing every order)."""
    from templan.active import _with_model

    return _with_model(domain, parse("[" + " ".join(domain.model.actions) + "]"))


def teach(
    session: TeachingSession,
    person: Person,
    *,
    times: list[float] | None = None,
    check: Callable[[Sequence[str]], None] | None = None,
    cap: int = 200_000,
) -> TeachingSession:
    """Run `session` with `person` until it is done (or `cap` questions)."""
    clock = time.perf_counter
    while session.questions_asked < cap:
        t0 = clock()
        item = session.propose()
        if item is None:
            break
        if isinstance(item, DemoRequest):
            session.add_demo(person.demo())
            continue
        if check is not None:
            check(item.plan)
        session.answer(person.judge(item.number, item.plan))
        if times is not None:
            times.append(clock() - t0)
    return session


def passive_demos(
    target: TEM, rng: random.Random, cap: int = 100_000, *, uniform: bool = False
) -> int:
    """Chapter 5: demos drawn until the learned model equals `target`.

    By lazy traversal, or uniformly from the plans with `uniform`.
    """
    model = TEM()
    for count in range(1, cap + 1):
        model.add(target.sample(rng) if uniform else lazy_sample(target, rng))
        if model == target:
            return count
    raise RuntimeError("the protocol did not converge")  # pragma: no cover


def _q(values: Sequence[float], share: float) -> float:
    s = sorted(values)
    return s[min(len(s) - 1, int(share * len(s)))]


# -- (a) TESTER --------------------------------------------------------------------------
def section_tester(args: argparse.Namespace) -> dict[str, float]:
    demos = [line.split() for line in TESTER.read_text().splitlines() if line.strip()]
    tester = learn(demos)
    n = len(tester.actions)
    floor = n + confirmation_questions(tester)
    passive = chapter5(tester, runs=args.passive_tester, seed=args.seed, protocol="lazy")
    passive_cost = passive.mean * n
    print(f"(a) TESTER, n = {n}, from one demo of the person, {args.tester_runs} sessions")
    print(
        f"  passive (Chapter 5, lazy, {args.passive_tester} runs): {passive.mean:.2f} demos"
        f" = {passive_cost:.0f} actions; target 35% = {0.35 * passive_cost:.0f};"
        f" corrected exact 13.10 x 125 = 1638, 35% = 573; floor {floor}"
    )
    rows = []
    costs = []
    print(
        f"  {'run':>4} {'cost':>6} {'demos':>6} {'answers':>8} {'valid':>6} {'exact':>6} {'s':>6}"
    )
    for run in range(args.tester_runs):
        rng = random.Random(args.seed * 1000 + run)
        person = Person(tester, rng)
        t0 = time.perf_counter()
        session = TeachingSession(person.demo(), ask_for_demos=True)
        teach(session, person)
        seconds = time.perf_counter() - t0
        valid = sum(1 for _, ok in session.history if ok)
        exact = session.model == tester
        costs.append(session.cost)
        rows.append(
            [
                run,
                session.cost,
                session.demos_shown,
                session.questions_asked,
                valid,
                exact,
                round(seconds, 3),
            ]
        )
        print(
            f"  {run:4d} {session.cost:6d} {session.demos_shown:6d} {session.questions_asked:8d}"
            f" {valid:6d} {exact!s:>6} {seconds:6.2f}"
        )
    mean = statistics.mean(costs)
    print(
        f"  cost mean {mean:.1f} (min {min(costs)}, median {statistics.median(costs)},"
        f" max {max(costs)}) = {mean / passive_cost:.1%} of passive; target < 573"
        f" {'MET' if mean < 573 else 'MISSED'}"
    )
    write_csv(
        "active_tester",
        ["run", "cost", "demos", "answers", "valid", "exact", "seconds"],
        rows
        + [["passive_demos_mean", round(passive.mean, 3), "", "", "", "", ""]]
        + [["floor", floor, 1, floor - n, "", "", ""]],
    )
    return {"mean": mean, "passive": passive_cost}


# -- (b) random targets --------------------------------------------------------------------
def section_random(args: argparse.Namespace) -> None:
    sizes = [int(x) for x in args.sizes.split(",")]
    print(
        f"(b) random targets, {args.targets} per size, from one demo;"
        f" passive = mean of {args.passive_runs} Chapter 5 runs on the same target, x n"
    )
    print(
        f"  {'n':>4} {'cost med':>8} {'passive med':>11} {'ratio med':>9} {'ratio max':>9}"
        f" {'exact':>6} {'answers':>8} {'ms/q med':>8} {'ms/q max':>8} {'early':>6} {'late':>6}"
    )
    rows = []
    all_ratios = []
    all_exact = 0
    total = 0
    for size in sizes:
        ratios, costs, passives, exact, times, asked = [], [], [], 0, [], []
        early, late = [], []
        for t in range(args.targets):
            rng = random.Random(args.seed * 7919 + size * 101 + t)
            target = random_tem(size, rng=rng)
            passive = statistics.mean(passive_demos(target, rng) for _ in range(args.passive_runs))
            person = Person(target, rng)
            mine: list[float] = []
            session = TeachingSession(person.demo(), ask_for_demos=True)
            teach(session, person, times=mine)
            exact += session.model == target
            asked.append(session.questions_asked)
            costs.append(session.cost)
            passives.append(passive * size)
            ratios.append(session.cost / (passive * size))
            times.extend(mine)
            if len(mine) >= 20:
                k = len(mine) // 10
                early.append(statistics.median(mine[:k]))
                late.append(statistics.median(mine[-k:]))
            depth, _ = tree_shape(target)
            rows.append(
                [
                    size,
                    t,
                    depth,
                    session.cost,
                    session.demos_shown,
                    session.questions_asked,
                    round(passive, 3),
                    round(passive * size, 1),
                    round(ratios[-1], 3),
                    session.model == target,
                    round(1000 * statistics.median(mine), 3) if mine else "",
                    round(1000 * max(mine), 3) if mine else "",
                ]
            )
        all_ratios.extend(ratios)
        all_exact += exact
        total += len(ratios)
        med = statistics.median
        print(
            f"  {size:4d} {med(costs):8.0f} {med(passives):11.0f} {med(ratios):9.2f}"
            f" {max(ratios):9.2f} {exact:3d}/{len(ratios):<2d} {med(asked):8.0f}"
            f" {1000 * med(times):8.2f} {1000 * max(times):8.1f}"
            f" {1000 * med(early) if early else 0:6.2f} {1000 * med(late) if late else 0:6.2f}"
        )
    print(
        f"  all sizes: median cost/passive {statistics.median(all_ratios):.2f}"
        f" (target < 0.5 {'MET' if statistics.median(all_ratios) < 0.5 else 'MISSED'}),"
        f" exact {all_exact}/{total}"
    )
    print("  (early/late: median ms per question over the first and last tenth of each session)")
    write_csv(
        "active_random",
        [
            "n",
            "target",
            "depth",
            "cost",
            "demos",
            "answers",
            "passive_demos",
            "passive_cost",
            "ratio",
            "exact",
            "ms_per_question_median",
            "ms_per_question_max",
        ],
        rows,
    )
    # A long session: questions only, TESTER from one demo.
    demos = [line.split() for line in TESTER.read_text().splitlines() if line.strip()]
    tester = learn(demos)
    person = Person(tester, random.Random(args.seed))
    times: list[float] = []
    session = TeachingSession(demos[0])
    teach(session, person, times=times, cap=args.long)
    window = max(1, len(times) // 8)
    print(
        f"  long session (TESTER from demo 1, questions only): {len(times)} questions,"
        f" exact {session.model == tester}; median ms per question by window of {window}:"
    )
    cells = []
    for i in range(0, len(times) - window + 1, window):
        part = times[i : i + window]
        cells.append((i + 1, 1000 * statistics.median(part), 1000 * max(part)))
    print("   " + "  ".join(f"{a}-: {m:.2f} (max {x:.1f})" for a, m, x in cells))
    write_csv(
        "active_long",
        ["from_question", "ms_median", "ms_max"],
        [[a, round(m, 3), round(x, 3)] for a, m, x in cells],
    )


# -- (c) one wrong answer -------------------------------------------------------------------
def section_wrong(args: argparse.Namespace) -> None:
    print(
        f"(c) one wrong answer at a random question, {args.wrong} sessions (random targets 20-125)"
    )
    rows = []
    wrong_end = detected = 0
    extra = []
    for t in range(args.wrong):
        rng = random.Random(args.seed * 31337 + t)
        size = rng.randint(20, 125)
        target = random_tem(size, rng=rng)
        first = lazy_sample(target, rng)
        state = rng.getstate()
        truthful = teach(TeachingSession(first, ask_for_demos=True), Person(target, rng))
        numbers = [q.number for q, _ in truthful.history]
        at = rng.choice(numbers)
        rng.setstate(state)  # the same demos, up to the wrong answer
        person = Person(target, rng, wrong_at=at)
        session = teach(TeachingSession(first, ask_for_demos=True), person, cap=50_000)
        ok = session.model == target
        wrong_end += not ok
        detected += bool(session.conflicts)
        extra.append(session.cost - truthful.cost)
        rows.append(
            [
                t,
                size,
                at,
                len(numbers),
                truthful.cost,
                session.cost,
                len(session.conflicts),
                session.conflicts[0].resolution if session.conflicts else "",
                ok,
            ]
        )
    print(
        f"  wrong final model: {wrong_end} of {args.wrong} (target <= 1 in 20:"
        f" {'MET' if wrong_end * 20 <= args.wrong else 'MISSED'});"
        f" a Conflict found in {detected}; extra cost median {statistics.median(extra):.0f}"
    )
    write_csv(
        "active_wrong",
        [
            "session",
            "n",
            "wrong_at",
            "questions_truthful",
            "cost_truthful",
            "cost",
            "conflicts",
            "resolution",
            "exact",
        ],
        rows,
    )


# -- (d) domains ------------------------------------------------------------------------------
def section_domain(args: argparse.Namespace) -> None:
    from templan import load_domain
    from templan.active import _with_model

    print("(d) with a domain: every proposed plan keeps the preconditions")
    rows = []
    cases: list[tuple[str, Any]] = []
    for path in sorted(DOMAINS.glob("*/domain.yaml")):
        cases.append((path.parent.name, load_domain(path)))
    for t in range(args.domains):
        rng = random.Random(args.seed * 4242 + t)
        size = rng.choice([8, 12, 16, 20, 30])
        cases.append((f"random_{size}_{t}", random_state_domain(size, rng)))
    print(
        f"  {'domain':22} {'n':>4} {'q with':>7} {'q without':>9} {'bad plans':>9}"
        f" {'ends right':>10} {'s':>6}"
    )
    total_bad = total_wrong = 0
    for name, domain in cases:
        target = domain.model
        rng = random.Random(args.seed)
        person = Person(target, rng, domain=domain)
        free = person.free
        bad = 0

        def check(plan: Sequence[str]) -> None:
            nonlocal bad
            bad += not free.accepts(plan)

        first = domain.demonstrations[0] if domain.demonstrations else person.demo()
        t0 = time.perf_counter()
        session = TeachingSession(first, domain=domain, ask_for_demos=True)
        teach(session, person, check=check, cap=20_000)
        seconds = time.perf_counter() - t0
        final = session.model
        inside = all(target.accepts(p) for p in final.teaching_set())
        right = inside and _with_model(domain, final).count() == domain.count()
        without = teach(
            TeachingSession(first), Person(target, random.Random(args.seed), domain=domain)
        )
        total_bad += bad
        total_wrong += not right
        rows.append(
            [
                name,
                len(target.actions),
                session.questions_asked,
                without.questions_asked,
                bad,
                right,
                round(seconds, 3),
            ]
        )
        print(
            f"  {name:22} {len(target.actions):4d} {session.questions_asked:7d}"
            f" {without.questions_asked:9d} {bad:9d} {right!s:>10} {seconds:6.2f}"
        )
    print(
        f"  plans breaking the preconditions: {total_bad}; sessions not ending right: {total_wrong}"
    )
    # suggest_demos (deprecated): how many of its plans are valid ways to do TESTER?
    demos = [line.split() for line in TESTER.read_text().splitlines() if line.strip()]
    tester = learn(demos)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        plans = suggest_demos(learn([demos[0]]), 20)
    valid = sum(tester.accepts(p) for p in plans)
    print(
        f"  suggest_demos (deprecated) for TESTER from demo 1: {valid} of {len(plans)} plans valid;"
        " demo requests are performed by the person, so valid by construction"
    )
    rows.append(["suggest_demos TESTER", len(tester.actions), len(plans), valid, "", "", ""])
    write_csv(
        "active_person_domain",
        [
            "domain",
            "n",
            "questions_with",
            "questions_without",
            "bad_plans",
            "ends_right",
            "seconds",
        ],
        rows,
    )


# -- a ceiling for the choice between demos and questions ---------------------------------
def section_ceiling(args: argparse.Namespace) -> None:
    """Knowing the target: the best fixed number of demos, then questions only.

    For each target, k = 1..5 demos of the person, then a session that asks
    questions only and no final checks (``verify=False``); the cheapest k
    per target is what a perfect choice between demos and questions could
    reach with these questions (it ignores the final checks, so it is
    optimistic).
    """
    print(
        f"(ceiling) best fixed number of demos per target (k = 1..5, then questions only,"
        f" no final checks), {args.ceiling} random targets of {args.ceiling_size} actions"
        " and TESTER"
    )
    demos = [line.split() for line in TESTER.read_text().splitlines() if line.strip()]
    tester = learn(demos)
    rows = []
    cases: list[tuple[str, TEM, float]] = []
    for t in range(args.ceiling):
        rng = random.Random(args.seed * 2718 + t)
        target = random_tem(args.ceiling_size, rng=rng)
        passive = statistics.mean(passive_demos(target, rng) for _ in range(args.passive_runs))
        cases.append((f"random {t}", target, passive * args.ceiling_size))
    cases.append(("TESTER", tester, 13.10 * len(tester.actions)))
    best_ratios = []
    for name, target, passive_cost in cases:
        costs = []
        for k in range(1, 6):
            rng = random.Random(args.seed * 31 + k)
            person = Person(target, rng)
            session = TeachingSession(person.demo(), verify=False)
            for _ in range(k - 1):
                session.add_demo(person.demo())
            teach(session, person, cap=20_000)
            costs.append(session.cost)
        best = min(costs)
        ratio = best / passive_cost
        if name != "TESTER":
            best_ratios.append(ratio)
        rows.append(
            [name, len(target.actions), *costs, best, round(passive_cost, 1), round(ratio, 3)]
        )
        print(
            f"  {name:10} costs with k = 1..5 demos: {costs}; best {best}"
            f" = {ratio:.2f} of passive {passive_cost:.0f}"
        )
    print(f"  random targets: median best / passive {statistics.median(best_ratios):.2f}")
    write_csv(
        "active_ceiling",
        [
            "target",
            "n",
            "cost_k1",
            "cost_k2",
            "cost_k3",
            "cost_k4",
            "cost_k5",
            "best",
            "passive_cost",
            "best_over_passive",
        ],
        rows,
    )


def section_breakdown(args: argparse.Namespace) -> None:
    """Where the cost goes: each demo and answer of a session, by what it taught.

    Every item of a session (``ask_for_demos=True``, from one demo of the
    person) is put in one class: the first demo; the demos the session asked
    for; a *floor* "no" (its plan lies in a minimal generalisation of the
    target, one of the ``confirmation_questions(target)`` answers no session
    can do without); another "no" (a generalisation of the current model
    that the task does not have, and that is not one of the target's own);
    a "yes"; a final check (``confirm`` / ``recheck``).  Printed as shares
    of the passive cost of the same target, averaged over the targets.
    """
    from templan.active import _iter_covers

    classes = ("first demo", "more demos", "floor no", "other no", "yes", "checks")
    print(
        f"(breakdown) cost by class, as a share of the passive cost; {args.breakdown} random"
        f" targets per size ({args.sizes}) and {min(args.tester_runs, 8)} TESTER sessions"
    )
    cases: list[tuple[str, TEM, float, random.Random]] = []
    for size in [int(x) for x in args.sizes.split(",")]:
        for t in range(args.breakdown):
            rng = random.Random(args.seed * 7919 + size * 101 + t)
            target = random_tem(size, rng=rng)
            passive = statistics.mean(passive_demos(target, rng) for _ in range(args.passive_runs))
            cases.append((f"random {size}", target, passive * size, rng))
    demos = [line.split() for line in TESTER.read_text().splitlines() if line.strip()]
    tester = learn(demos)
    tester_passive = 13.10 * len(tester.actions)
    for run in range(min(args.tester_runs, 8)):
        cases.append(("TESTER", tester, tester_passive, random.Random(args.seed * 1000 + run)))
    rows = []
    shares: dict[str, dict[str, list[float]]] = {}
    for name, target, passive_cost, rng in cases:
        covers = set()
        for plan in _iter_covers(target):
            above = target.copy()
            above.add(list(plan))
            covers.add(str(above))
        person = Person(target, rng)
        n = len(target.actions)
        count = dict.fromkeys(classes, 0)
        session = TeachingSession(person.demo(), ask_for_demos=True)
        count["first demo"] = n
        while (item := session.propose()) is not None:
            if isinstance(item, DemoRequest):
                session.add_demo(person.demo())
                count["more demos"] += n
                continue
            valid = person.judge(item.number, item.plan)
            if item.kind in ("confirm", "recheck"):
                count["checks"] += 1
            elif valid:
                count["yes"] += 1
            else:
                above = target.copy()
                above.add(list(item.plan))
                count["floor no" if str(above) in covers else "other no"] += 1
            session.answer(valid)
        assert sum(count.values()) == session.cost and session.model == target
        group = shares.setdefault(name.split()[0], {c: [] for c in (*classes, "all")})
        for c in classes:
            group[c].append(count[c] / passive_cost)
        group["all"].append(session.cost / passive_cost)
        rows.append([name, n, round(passive_cost, 1), *(count[c] for c in classes), session.cost])
    for group_name, group in shares.items():
        cells = "  ".join(f"{c} {statistics.mean(group[c]):.3f}" for c in (*classes, "all"))
        median = statistics.median(group["all"])
        print(f"  {group_name:7} mean share: {cells}; median all {median:.2f}")
    write_csv(
        "active_breakdown",
        ["target", "n", "passive_cost", *(c.replace(" ", "_") for c in classes), "cost"],
        rows,
    )


# -- (families) other shapes of target ------------------------------------------------------
def _names(n: int) -> list[str]:
    return [f"a{i}" for i in range(n)]


def _alternating(n: int) -> TEM:
    """``<a0 a1 {a2 a3 <a4 a5 ...>}>``: three children per group, kinds alternate, depth ~n/2."""
    names = _names(n)
    head, tail, i, level = [], [], 0, 0
    while n - i > 3:
        opening, closing = ("<", ">") if level % 2 == 0 else ("{", "}")
        head.append(f"{opening}{names[i]} {names[i + 1]}")
        tail.append(closing)
        i += 2
        level += 1
    opening, closing = ("<", ">") if level % 2 == 0 else ("{", "}")
    text = " ".join(head + [opening + " ".join(names[i:]) + closing]) + "".join(reversed(tail))
    return parse(text)


def _family_target(family: str, n: int, rng: random.Random) -> TEM:
    if family == "u-flat":
        return parse("[" + " ".join(_names(n)) + "]")
    if family == "r-flat":
        return parse("{" + " ".join(_names(n)) + "}")
    if family == "s-flat":
        return parse("<" + " ".join(_names(n)) + ">")
    if family == "alternating":
        return _alternating(n)
    if family == "chain2":
        return chain_tem(n, "s")
    if family == "binary":
        return random_tem(n, fanout=(2, 2), rng=rng)
    if family == "generator":
        return random_tem(n, rng=rng)
    raise ValueError(family)  # pragma: no cover


#: The target families of ``--sections families`` (TESTER is added as its own family).
FAMILIES = ("u-flat", "r-flat", "s-flat", "alternating", "chain2", "binary", "generator")


class _Audit:
    """Checks every proposed item of a session (see :func:`section_families`)."""

    def __init__(self, session: TeachingSession, actions: set[str], sample: int):
        self.session = session
        self.actions = actions
        # the "ruled out already" rule: on the first 300 questions, then every sample-th
        self.sample = sample
        self.asked: set[tuple[str, ...]] = set()
        self.bad = 0
        self.checked = 0
        self.reasons: list[str] = []

    def __call__(self, item: Any) -> None:
        session, plan = self.session, tuple(item.plan)
        model = session._model  # the current model, not a copy
        problems = []
        if len(plan) != len(self.actions) or set(plan) != self.actions:
            problems.append("not a plan of every action once")
        elif item.kind in ("reverse", "reorder", "split"):
            if model.accepts(plan):
                problems.append("the model accepts it already")
            if plan in self.asked:
                problems.append("asked before")
            if item.number <= 300 or item.number % self.sample == 0:
                self.checked += 1
                above = model.copy()
                above.add(plan)
                if any(above.accepts(r) for r in session.rejected):
                    problems.append("ruled out by an earlier 'no'")
        elif item.kind == "confirm" and not model.accepts(plan):
            problems.append("a confirming plan the model rejects")
        self.asked.add(plan)
        if problems:
            self.bad += 1
            if len(self.reasons) < 3:
                self.reasons.append(f"question {item.number}: {', '.join(problems)}")


def _family_session(
    target: TEM, person: Person, first: Sequence[str], cap: int, audit_sample: int
) -> tuple[TeachingSession, _Audit, list[float], list[float], float, float]:
    """Run one session: CPU seconds of every question and demo step, and the session's.

    CPU time (``time.process_time``), as the machine is shared: a question
    that waits for the processor is not slower.  The garbage collector's
    pauses (``gc.callbacks``) are left out of each question and reported
    apart (the largest one): a full collection walks every object of the
    process, whatever the question.
    """
    clock = time.process_time
    collected = [0.0]  # CPU seconds in the garbage collector, so far
    began = [0.0]

    def on_gc(phase: str, info: dict[str, int]) -> None:
        if phase == "start":
            began[0] = clock()
        else:
            collected[0] += clock() - began[0]

    gc.callbacks.append(on_gc)
    try:
        return _timed_session(target, person, first, cap, audit_sample, clock, collected)
    finally:
        gc.callbacks.remove(on_gc)


def _timed_session(
    target: TEM,
    person: Person,
    first: Sequence[str],
    cap: int,
    audit_sample: int,
    clock: Callable[[], float],
    collected: list[float],
) -> tuple[TeachingSession, _Audit, list[float], list[float], float, float]:
    t_start = clock()
    session = TeachingSession(first, ask_for_demos=True, verify=True)
    audit = _Audit(session, set(target.actions), audit_sample)
    q_times: list[float] = []
    d_times: list[float] = []
    audited = 0.0
    gc_max = 0.0
    while session.questions_asked < cap:
        t0, g0 = clock(), collected[0]
        item = session.propose()
        if item is None:
            break
        if isinstance(item, DemoRequest):
            session.add_demo(person.demo())
            d_times.append(clock() - t0 - (collected[0] - g0))
            continue
        t1 = clock()
        audit(item)  # not timed
        t2, g2 = clock(), collected[0]
        audited += t2 - t1
        session.answer(person.judge(item.number, item.plan))
        in_gc = (g2 - g0) + (collected[0] - g2)  # the collector's pauses, apart
        gc_max = max(gc_max, in_gc)
        q_times.append((t1 - t0) + (clock() - t2) - in_gc)
    return session, audit, q_times, d_times, clock() - t_start - audited, gc_max


def section_families(args: argparse.Namespace) -> None:
    """The met claims on targets of other shapes, and two kinds of person.

    Families (``--family-sizes`` actions each; TESTER is 125): a flat
    u-group, a flat r-group, a fixed sequence (its floor is f(n) questions:
    run to ``--family-cap`` questions only), three children per group
    alternating s and r (depth ~n/2), the two-child chain alternating s and r
    (``chain_tem``, depth n - 1), random models with two children per group,
    the benchmark's generator, TESTER.  People: demos by lazy traversal, or
    drawn uniformly (``model.sample``).  Per session: ends at exactly the
    target; every proposed plan is a plan of every action once, a search
    question is rejected by the model and not asked before, and (on the
    first 300 questions and every ``--audit-every``-th after) not ruled out
    by an earlier "no"; the slowest question (``propose()`` + ``answer()``)
    and the slowest demo step, the median, the median over the first and
    last tenth, in CPU time; the session's CPU seconds (without these
    checks); cost /
    passive (the Chapter 5 protocol with the same person,
    ``--passive-runs`` runs).  Then ``--family-wrong`` sessions per
    family with one wrong answer at a random question: wrong final models.
    """
    import templan.robust._diagnose  # noqa: F401  (loaded by the first "no": not a question's cost)

    sizes = [int(x) for x in args.family_sizes.split(",")]
    families = args.families.split(",")
    print(
        f"(families) sizes {sizes}, people lazy and uniform; {args.family_wrong} sessions"
        f" with one wrong answer per family; fixed sequences capped at {args.family_cap} questions"
    )
    demos = [line.split() for line in TESTER.read_text().splitlines() if line.strip()]
    tester = learn(demos)
    header = (
        f"  {'family':11} {'n':>4} {'depth':>5} {'person':7} {'exact':>5} {'bad':>4} {'demos':>5}"
        f" {'answers':>7} {'cost':>6} {'passive':>7} {'ratio':>6} {'floor/p':>7} {'ms med':>6}"
        f" {'ms max':>7} {'max@q':>6} {'early':>6} {'late':>6} {'demo ms':>7} {'gc ms':>6}"
        f" {'cpu s':>6}"
    )
    print(header)
    rows = []
    wrong_rows: list[list[Any]] = []
    summary: dict[str, dict[str, Any]] = {}
    for family in families:
        fam_id = (*FAMILIES, "TESTER").index(family)
        cases = []
        if family == "TESTER":
            cases.append((125, tester))
        else:
            for size in sizes:
                rng = random.Random(args.seed * 6007 + size * 13 + fam_id)
                cases.append((size, _family_target(family, size, rng)))
        agg = summary.setdefault(
            family, {"exact": 0, "runs": 0, "bad": 0, "ratios": [], "worst": 0.0, "open": 0}
        )
        for size, target in cases:
            depth, _ = tree_shape(target)
            floor = size + confirmation_questions(target)
            for uniform in (False, True):
                who = "uniform" if uniform else "lazy"
                rng = random.Random(args.seed * 104729 + size * 2 + uniform)
                passive = statistics.mean(
                    passive_demos(target, rng, uniform=uniform) for _ in range(args.passive_runs)
                )
                person = Person(target, rng, uniform=uniform)
                cap = args.family_cap if family == "s-flat" else 200_000
                session, audit, qt, dt, seconds, gc_max = _family_session(
                    target, person, person.demo(), cap, args.audit_every
                )
                finished = session.questions_asked < cap
                exact = finished and session.model == target
                ratio = session.cost / (passive * size)
                k = max(1, len(qt) // 10)
                early = statistics.median(qt[:k]) if qt else 0.0
                late = statistics.median(qt[-k:]) if qt else 0.0
                at = qt.index(max(qt)) + 1 if qt else 0
                agg["runs"] += 1
                agg["exact"] += exact
                agg["open"] += not finished
                agg["bad"] += audit.bad
                agg["ratios"].append(ratio)
                agg["worst"] = max(agg["worst"], max(qt, default=0.0))
                row = [
                    family,
                    size,
                    depth,
                    who,
                    exact if finished else "open",
                    audit.bad,
                    session.demos_shown,
                    session.questions_asked,
                    session.cost,
                    round(passive * size, 1),
                    round(ratio, 3),
                    round(floor / (passive * size), 3),
                    round(1000 * statistics.median(qt), 3) if qt else "",
                    round(1000 * max(qt), 3) if qt else "",
                    at,
                    round(1000 * early, 3),
                    round(1000 * late, 3),
                    round(1000 * max(dt), 3) if dt else "",
                    round(1000 * gc_max, 3),
                    round(seconds, 2),
                ]
                rows.append(row)
                print(
                    f"  {family:11} {size:4d} {depth:5d} {who:7} {row[4]!s:>5} {audit.bad:4d}"
                    f" {session.demos_shown:5d} {session.questions_asked:7d} {session.cost:6d}"
                    f" {passive * size:7.0f} {ratio:6.2f} {floor / (passive * size):7.2f}"
                    f" {row[12]!s:>6} {row[13]!s:>7} {at:6d} {row[15]:6.2f} {row[16]:6.2f}"
                    f" {row[17]!s:>7} {row[18]:6.1f} {seconds:6.1f}",
                    flush=True,
                )
                for reason in audit.reasons:
                    print(f"      {reason}")
        # One wrong answer at a random question.
        if family == "s-flat":
            continue  # the truthful session does not end
        wrong_end = found = 0
        for t in range(args.family_wrong):
            size, target = cases[t % len(cases)]
            rng = random.Random(args.seed * 50021 + t * 7 + fam_id * 1000)
            uniform = bool(t % 2)
            first = target.sample(rng) if uniform else lazy_sample(target, rng)
            state = rng.getstate()
            truthful = teach(
                TeachingSession(first, ask_for_demos=True), Person(target, rng, uniform=uniform)
            )
            at = rng.choice([q.number for q, _ in truthful.history])
            rng.setstate(state)
            person = Person(target, rng, wrong_at=at, uniform=uniform)
            session = teach(TeachingSession(first, ask_for_demos=True), person, cap=200_000)
            wrong_end += session.model != target
            found += bool(session.conflicts)
            wrong_rows.append(
                [
                    family,
                    size,
                    "uniform" if uniform else "lazy",
                    at,
                    session.questions_asked,
                    session.cost,
                    len(session.conflicts),
                    session.model == target,
                ]
            )
        agg["wrong"] = (wrong_end, args.family_wrong, found)
        print(
            f"  {family}: one wrong answer, {args.family_wrong} sessions: {wrong_end} end at a"
            f" wrong model (a Conflict found in {found})",
            flush=True,
        )
    print("  summary per family:")
    for family, agg in summary.items():
        ratios = agg["ratios"]
        wrong = agg.get("wrong")
        wrong_text = (
            f"one wrong answer: {wrong[0]} of {wrong[1]} wrong (Conflict found in {wrong[2]})"
            if wrong
            else "one wrong answer: not run"
        )
        print(
            f"    {family:11} exact {agg['exact']}/{agg['runs']} (open at the cap {agg['open']});"
            f" bad questions {agg['bad']}; slowest question {1000 * agg['worst']:.1f} ms CPU;"
            f" cost/passive median {statistics.median(ratios):.2f}; {wrong_text}"
        )
    write_csv(
        "active_families",
        [
            "family",
            "n",
            "depth",
            "person",
            "exact",
            "bad_questions",
            "demos",
            "answers",
            "cost",
            "passive_cost",
            "ratio",
            "floor_over_passive",
            "ms_median",
            "ms_max",
            "max_at_question",
            "ms_early",
            "ms_late",
            "demo_ms_max",
            "gc_ms_max",
            "cpu_seconds",
        ],
        rows,
    )
    write_csv(
        "active_families_wrong",
        ["family", "n", "person", "wrong_at", "answers", "cost", "conflicts", "exact"],
        wrong_rows,
    )


SECTIONS: dict[str, Callable[[argparse.Namespace], Any]] = {
    "tester": section_tester,
    "random": section_random,
    "wrong": section_wrong,
    "domain": section_domain,
    "ceiling": section_ceiling,
    "breakdown": section_breakdown,
    "families": section_families,
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--sections",
        default="tester,random,wrong,domain",
        help="which sections to run (or ceiling, breakdown, families)",
    )
    parser.add_argument("--seed", type=int, default=19, help="seed of the targets and people")
    parser.add_argument("--tester-runs", type=int, default=20, help="TESTER sessions")
    parser.add_argument("--passive-tester", type=int, default=1000, help="Chapter 5 runs on TESTER")
    parser.add_argument("--sizes", default="20,40,60,80,100,125", help="random target sizes")
    parser.add_argument("--targets", type=int, default=20, help="random targets per size")
    parser.add_argument("--passive-runs", type=int, default=20, help="Chapter 5 runs per target")
    parser.add_argument("--long", type=int, default=8000, help="questions of the long session")
    parser.add_argument("--wrong", type=int, default=40, help="sessions with a wrong answer")
    parser.add_argument("--domains", type=int, default=4, help="random domains")
    parser.add_argument("--ceiling", type=int, default=12, help="random targets of the ceiling")
    parser.add_argument("--ceiling-size", type=int, default=60, help="their size")
    parser.add_argument("--breakdown", type=int, default=10, help="breakdown targets per size")
    parser.add_argument(
        "--families",
        default=",".join((*FAMILIES, "TESTER")),
        help="target families of the families section",
    )
    parser.add_argument("--family-sizes", default="20,40,60,80,100,125", help="their sizes")
    parser.add_argument("--family-cap", type=int, default=3000, help="questions, fixed sequences")
    parser.add_argument("--family-wrong", type=int, default=20, help="wrong-answer sessions")
    parser.add_argument(
        "--audit-every", type=int, default=25, help="ruled-out check after question 300: every k-th"
    )
    parser.add_argument(
        "--lazy-share",
        type=float,
        default=None,
        help="templan.active._LAZY_SHARE for the sessions (0: the order of the cuttings by the"
        " prior alone, as before 2026-12-18)",
    )
    args = parser.parse_args()
    if args.lazy_share is not None:
        import templan.active

        templan.active._LAZY_SHARE = args.lazy_share
    print(machine())
    for name in args.sections.split(","):
        t0 = time.perf_counter()
        SECTIONS[name](args)
        print(f"  [{name}: {time.perf_counter() - t0:.0f} s]")


if __name__ == "__main__":
    main()
