"""Robust and active learning on targets from a second, separately written generator.

Every other benchmark of robust and active learning draws its models with
``random_models.random_tem``.  A figure measured on one generator may hold
only on its shapes, so this script draws targets another way and measures
the same claims on them.  The generator here (``second_tem``) is written
apart from ``random_tem`` and differs from it on purpose:

* a group's kind is drawn first among ``s``, ``r`` and ``u`` (no s-group
  directly under an s-group, no u-group directly under a u-group), then its
  number of children, 2 to 6, so two-child u-groups occur (they read as
  r-groups: ``[a b]`` is ``{a b}``);
* the children's sizes cut the group's actions at uniformly random places
  (``random_tem`` draws a random composition its own way);
* the target is kept when it has at least 50 plans.

People: half the sets are drawn by lazy traversal (the Chapter 5 person,
``templan.experiment.lazy_sample``), half uniformly (``TEM.sample``).

Sections (``--sections robust,active``):

``robust``
    On targets of 10 to 40 actions: with 5 to 10 clean demos, a mistaken
    demo (a random permutation the target rejects; two actions at random
    places swapped; two neighbours swapped), inserted at a random place, is
    *found* when ``learn(demos, outliers=1)`` sets aside exactly it; the
    clean demos alone give a *false alarm* when it sets any aside.
    Floating actions: K = 3 to 6 clean demos, a new action inserted at a
    uniformly random place of every demo, *found* when
    ``learn(demos, floating="auto").floating`` is exactly it; the clean
    demos alone give a false alarm when it names any.
    ``learn_variants(demos, optional="auto")`` is *exact* on clean demos
    when it gives one variant whose model is ``learn(demos)``, and with an
    action left out of some (not all) of the demos when it gives one variant
    with that action, and only it, optional.

``active``
    On targets of 20 to 125 actions: a ``TeachingSession`` from one demo of
    the lazy person, asking for demos itself (``ask_for_demos=True``), the
    person answering by the target; its cost (``n`` per demo, 1 per answer)
    over the passive cost (Chapter 5: lazy demos until the learned model is
    the target, times ``n``, mean of 3 runs); whether it ends at exactly the
    target; and the same session with one wrong answer at a question drawn
    uniformly from the truthful session's, ending at a wrong model or not.

Usage: ``python benchmarks/bench_second_generator.py [--trials N] [--seed S]
[--sections robust,active]``; prints its tables (no CSV).
"""

from __future__ import annotations

import argparse
import random
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from templan import TEM, learn, parse
from templan.active import DemoRequest, TeachingSession
from templan.experiment import lazy_sample
from templan.robust import learn_variants

_BRACKETS = {"s": "<>", "r": "{}", "u": "[]"}


def second_tem(n: int, rng: random.Random) -> TEM:
    """A random model over ``a0 .. a{n-1}``, drawn as the module notes say (no recursion)."""
    names = [f"a{i}" for i in range(n)]
    rng.shuffle(names)
    out: list[str] = []
    todo: list[tuple[str, list[str] | str, str | None]] = [("node", names, None)]
    while todo:
        what, item, parent_kind = todo.pop()
        if what == "text":
            out.append(str(item))
            continue
        assert isinstance(item, list)
        if len(item) == 1:
            out.append(item[0] + " ")
            continue
        kind = rng.choice([k for k in "sru" if not (k == parent_kind and k in "su")])
        m = len(item)
        count = rng.randint(2, min(m, 6))
        cuts = sorted(rng.sample(range(1, m), count - 1))
        parts = [item[i:j] for i, j in zip([0, *cuts], [*cuts, m])]
        opening, closing = _BRACKETS[kind]
        todo.append(("text", closing + " ", None))
        todo.extend(("node", part, kind) for part in reversed(parts))
        todo.append(("text", opening, None))
    return parse("".join(out))


def _target(rng: random.Random, sizes: list[int]) -> TEM:
    while True:
        target = second_tem(rng.choice(sizes), rng)
        if target.count() >= 50:
            return target


def _person(target: TEM, rng: random.Random, lazy: bool) -> Callable[[], tuple[str, ...]]:
    if lazy:
        return lambda: tuple(lazy_sample(target, rng))
    return lambda: tuple(target.sample(rng))


def _mistake(target: TEM, rng: random.Random, draw: Callable[[], tuple[str, ...]], kind: str):
    """A demo the target rejects: a permutation, a swap, or two neighbours swapped."""
    n = len(target.actions)
    while True:
        if kind == "permutation":
            demo = list(target.actions)
            rng.shuffle(demo)
        else:
            demo = list(draw())
            i = rng.randrange(n - 1)
            j = rng.randrange(i + 1, n) if kind == "swap" else i + 1
            demo[i], demo[j] = demo[j], demo[i]
        if not target.accepts(demo):
            return tuple(demo)


def section_robust(trials: int, rng: random.Random) -> None:
    tally: dict[str, list[int]] = {}

    def count(label: str, hit: bool) -> None:
        row = tally.setdefault(label, [0, 0])
        row[0] += hit
        row[1] += 1

    t0 = time.process_time()
    for trial in range(trials):
        target = _target(rng, list(range(10, 41)))
        n = len(target.actions)
        draw = _person(target, rng, lazy=trial % 2 == 0)
        k = rng.randint(5, 10)
        clean = [draw() for _ in range(k)]
        count(
            "outliers: false alarm (clean, 5-10 demos)",
            len(learn(clean, outliers=1).report.kept) < k,
        )
        for kind in ("permutation", "swap", "neighbours"):
            at = rng.randrange(k + 1)
            demos = clean[:at] + [_mistake(target, rng, draw, kind)] + clean[at:]
            kept = learn(demos, outliers=1).report.kept
            count(f"outliers: {kind} found", len(kept) == k and at not in kept)
        variants = learn_variants(clean, optional="auto")
        count(
            "optional='auto' exact: clean", len(variants) == 1 and variants[0].model == learn(clean)
        )
        left_out = rng.choice(target.actions)
        some = [tuple(a for a in d if a != left_out) if i % 2 else d for i, d in enumerate(clean)]
        variants = learn_variants(some, optional="auto")
        count(
            "optional='auto' exact: one action left out",
            len(variants) == 1 and variants[0].model.optional == (left_out,),
        )
        for kd in (3, 4, 5, 6):
            plain = [list(draw()) for _ in range(kd)]
            named = learn([tuple(d) for d in plain], floating="auto").floating
            count(f"floating: false alarm, K={kd}", bool(named))
            for d in plain:
                d.insert(rng.randint(0, n), "F")
            named = learn([tuple(d) for d in plain], floating="auto").floating
            count(f"floating: found, K={kd}", named == ("F",))
    print(
        f"robust learning, {trials} targets of 10-40 actions (CPU {time.process_time() - t0:.0f} s)"
    )
    for label, (hit, total) in tally.items():
        print(f"  {label:44} {hit:4} of {total:<4} {hit / total:6.1%}")


def _passive(target: TEM, rng: random.Random) -> int:
    model = TEM()
    count = 0
    while model != target:
        model.add(lazy_sample(target, rng))
        count += 1
    return count


def _session(target: TEM, rng: random.Random, wrong_at: int | None = None) -> TeachingSession:
    session = TeachingSession(lazy_sample(target, rng), ask_for_demos=True)
    while session.questions_asked < 50_000:
        item = session.propose()
        if item is None:
            break
        if isinstance(item, DemoRequest):
            session.add_demo(lazy_sample(target, rng))
            continue
        session.answer(target.accepts(item.plan) != (item.number == wrong_at))
    return session


def section_active(trials: int, rng: random.Random) -> None:
    ratios: dict[int, list[float]] = {}
    at_target = wrong_end = 0
    t0 = time.process_time()
    for _ in range(trials):
        target = _target(rng, [20, 40, 60, 80, 100, 125])
        n = len(target.actions)
        passive = statistics.mean(_passive(target, rng) for _ in range(3)) * n
        session = _session(target, rng)
        at_target += session.done and session.model == target
        ratios.setdefault(n, []).append(session.cost / passive)
        wrong = _session(target, rng, wrong_at=rng.randint(1, max(1, session.questions_asked)))
        wrong_end += wrong.model != target
    every = [r for rs in ratios.values() for r in rs]
    cpu = time.process_time() - t0
    print(f"active teaching, {trials} targets of 20-125 actions (CPU {cpu:.0f} s)")
    median, mean = statistics.median(every), statistics.mean(every)
    print(f"  median cost / passive {median:.2f} (mean {mean:.2f})")
    for n in sorted(ratios):
        print(
            f"    n = {n:3}: {len(ratios[n]):3} targets, median {statistics.median(ratios[n]):.2f}"
        )
    print(f"  sessions ending at exactly the target: {at_target} of {trials}")
    print(f"  one wrong answer, ending at a wrong model: {wrong_end} of {trials}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--trials", type=int, default=60, help="targets per section")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--sections", default="robust,active")
    args = parser.parse_args()
    sections = {"robust": section_robust, "active": section_active}
    for name in args.sections.split(","):
        sections[name](args.trials, random.Random(f"{args.seed}:{name}"))


if __name__ == "__main__":
    main()
