"""Active teaching: covers, the session against hidden targets, the bound, demos,
wrong answers, preconditions, dialogue."""

from __future__ import annotations

import io
import itertools
import json
import math
import random
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import templan
from templan import TEM, DemoError, TemplanError, learn, parse
from templan._reference import ref_text
from templan._tree import CLOSE, LEAF, OPEN, R
from templan.active import (
    Conflict,
    DemoRequest,
    Question,
    TeachingSession,
    _cuttings,
    _f,
    _iter_covers,
    _log_z,
    _s_group_candidates,
    confirmation_questions,
    interactive,
    question_bound,
    suggest_demos,
)

from strategies import all_models, models, random_model


def brute_force_covers(model: TEM) -> list[TEM]:
    """The minimal models above `model`, from every plan it rejects."""
    found: dict[int, list[TEM]] = {}
    for plan in itertools.permutations(model.actions):
        if model.accepts(plan):
            continue
        x = model.copy()
        x.add(plan)
        bucket = found.setdefault(hash(x), [])
        if x not in bucket:
            bucket.append(x)
    above = sorted((x for b in found.values() for x in b), key=TEM.count)
    minimal: list[tuple[TEM, list[tuple[str, ...]]]] = []
    for x in above:
        if not any(all(x.accepts(d) for d in demos) for _, demos in minimal):
            minimal.append((x, x.teaching_set()))
    return [x for x, _ in minimal]


def teach(target: TEM, start: TEM | list[str], seed: int = 0, **options: object) -> TeachingSession:
    """Run a session against `target`, checking every question on the way.

    Demos asked for are drawn uniformly from `target`.
    """
    session = TeachingSession(start, **options)  # type: ignore[arg-type]
    rng = random.Random(seed)
    seen = set()
    while True:
        model = session.model
        question = session.propose()
        if question is None:
            break
        assert session.propose() is question  # asking again: the same question
        if isinstance(question, DemoRequest):
            assert question.cost == len(target.actions)
            session.add_demo(target.sample(rng))
            continue
        if question.kind == "confirm":
            assert model.accepts(question.plan), "a confirming question asks a plan of the model"
        else:
            assert not model.accepts(question.plan), "a question is a plan the model rejects"
        if question.kind not in ("confirm", "recheck"):
            assert question.plan not in seen, "no plan is asked twice in the search"
            seen.add(question.plan)
            lo, hi = question.span
            assert question.plan[:lo] == model.actions[:lo]
            assert question.plan[hi + 1 :] == model.actions[hi + 1 :]
        changed = session.answer(target.accepts(question.plan))
        if question.kind not in ("confirm", "recheck"):
            assert changed == target.accepts(question.plan)
        session._model._check()
    assert session.done
    return session


# -- covers ---------------------------------------------------------------------------
@pytest.mark.parametrize("n", [1, 2, 3, 4, 5])
def test_covers_are_exactly_the_minimal_generalisations(n: int) -> None:
    """Brute force over every model of up to 5 actions (the lemma of docs/active.md)."""
    for nested in all_models(n):
        model = parse(ref_text(nested))
        demos = model.teaching_set()
        plans = list(_iter_covers(model))
        assert len(set(plans)) == len(plans)
        assert not any(model.accepts(p) for p in plans)
        mine = [learn([*demos, p]) for p in plans]
        assert len(set(mine)) == len(mine), "distinct questions test distinct covers"
        expected = brute_force_covers(model)
        assert set(mine) == set(expected), ref_text(nested)
        assert len(plans) == confirmation_questions(model)


@settings(max_examples=15)
@given(models(min_actions=6, max_actions=6))
def test_covers_of_random_six_action_models(nested: object) -> None:
    model = parse(ref_text(nested))
    demos = model.teaching_set()
    mine = {learn([*demos, p]) for p in _iter_covers(model)}
    assert mine == set(brute_force_covers(model))


@pytest.mark.parametrize("k", range(2, 9))
def test_every_cutting_of_every_run_comes_once_in_key_order(k: int) -> None:
    got = list(_s_group_candidates(7, k))
    keys = [key for key, _ in got]
    assert keys == sorted(keys)
    items = [(a, b, cuts) for _, (typ, v, a, b, cuts) in got]
    assert all(typ == "A" and v == 7 for _, (typ, v, *_r) in got)
    assert len(set(items)) == len(items) == _f(k)
    for a, b, cuts in items:
        assert 0 <= a < b < k and list(cuts) == sorted(set(cuts)) and cuts
        assert all(0 < c <= b - a for c in cuts)


@pytest.mark.parametrize("run", range(2, 11))
def test_the_cuttings_of_a_run_are_a_probability_distribution(run: int) -> None:
    """exp(-key) over the cuttings of a run sums to 1, each is the product of its
    blocks' chances over Z (checked by brute force over all 2^(L-1) - 1 cuttings)."""
    log_z = _log_z(run)
    got = list(_cuttings(run, log_z[run]))
    assert len(got) == 2 ** (run - 1) - 1 == len({c for _, c in got})
    assert math.fsum(math.exp(-key) for key, _ in got) == pytest.approx(1.0)
    keys = [key for key, _ in got]
    assert keys == sorted(keys)

    def chance(size: int) -> float:
        return 0.6 if size == 1 else 0.4 * 0.5 ** (size - 1)

    z = 0.0
    for mask in range(1, 2 ** (run - 1)):
        cuts = [c for c in range(1, run) if mask >> (c - 1) & 1]
        edges = [0, *cuts, run]
        z += math.prod(chance(b - a) for a, b in zip(edges, edges[1:]))
    assert math.exp(log_z[run]) == pytest.approx(z)


@pytest.mark.parametrize("k", [*range(2, 16), 23, 40, 125])
def test_the_search_profile_by_classes_equals_listing_the_cuttings(k: int) -> None:
    """The demo choice's prefix sums, from classes of cuttings, are those of the list."""
    from templan.active import _PROFILE_CAP, _search_profile, _search_profile_by_listing

    mass, rank = _search_profile(k)
    assert (mass, rank) == _search_profile_by_listing(k)
    assert (
        len(mass)
        == min(_PROFILE_CAP, sum((k - L + 1) * (2 ** (L - 1) - 1) for L in range(2, k + 1))) + 1
    )


def test_a_long_first_demo_starts_in_memory_linear_in_its_length() -> None:
    """A 5,000-action demo: the session starts and asks without listing a cutting per length.

    Listing the first cutting of every run length up front held sum(L) =
    12.5 million cut offsets here (about 14 GB for the studio's 20,000).
    """
    import tracemalloc

    names = [f"a{i}" for i in range(5000)]
    tracemalloc.start()
    try:
        session = TeachingSession(names, ask_for_demos=True)
        first = session.propose()
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert first is not None
    assert peak < 30_000_000


def test_past_the_profile_the_questions_left_grow_with_the_questions_asked() -> None:
    """A search past the profile's cuttings still weighs demos (it counted one question left)."""
    from templan.active import _PROFILE_CAP, _remaining, _search_profile

    profile = _search_profile(25)
    rest, left = _remaining(profile, _PROFILE_CAP - 1)
    assert 0 < rest < 1 and left >= 1
    for taken in (_PROFILE_CAP, 3 * _PROFILE_CAP, 20 * _PROFILE_CAP):
        rest, left = _remaining(profile, taken)
        assert rest == pytest.approx(1 - profile[0][-1]) and left == taken


def test_a_demo_is_asked_for_once_it_saves_half_its_cost() -> None:
    """From one demo of n actions (one s-group), a demo first iff it saves over n / 2.

    The saving the rule expects: the chance that the s-group hides a reversal,
    times the chance 1/3 that the second demo shows it, times the questions its
    search would ask.  At n = 6 it is about 0.78 n: the rule that weighed the
    saving against all of n asked a question first.
    """
    from templan.active import _DEMO_SHARE, _hidden, _remaining, _search_profile

    assert _DEMO_SHARE == 0.5
    between = 0
    for n in range(3, 12):
        saving = _hidden(n, 1) / 3 * _remaining(_search_profile(n), 0)[1]
        between += 0.5 * n < saving <= n
        session = TeachingSession([f"a{i}" for i in range(n)], ask_for_demos=True)
        assert isinstance(session.propose(), DemoRequest) == (saving > 0.5 * n), n
    assert between >= 1


# -- sessions against hidden targets ---------------------------------------------------
@given(models(max_actions=9), st.integers(0, 2**32 - 1))
def test_a_session_ends_at_any_hidden_target(nested: object, seed: int) -> None:
    target = parse(ref_text(nested))
    first = list(target.sample(random.Random(seed)))
    session = teach(target, first, verify=False)
    assert session.model == target
    assert session.questions_asked <= question_bound(learn([first]))
    valid = [q.plan for q, ok in session.history if ok]
    assert learn([first, *valid]) == target
    assert session.demos == (tuple(first), *valid)
    assert set(session.rejected) == {q.plan for q, ok in session.history if not ok}
    assert not any(target.accepts(p) for p in session.rejected)
    checked = teach(target, first)  # and with the model confirmed at the end
    assert checked.model == target and checked.conflicts == ()
    assert checked.questions_asked >= session.questions_asked


@given(models(max_actions=8), st.integers(0, 2**32 - 1), st.integers(1, 3))
def test_a_session_from_several_demos_ends_at_the_target(nested: object, seed: int, k: int) -> None:
    target = parse(ref_text(nested))
    rng = random.Random(seed)
    start = learn([target.sample(rng) for _ in range(k)])
    session = teach(target, start, verify=False)
    assert session.model == target
    assert session.questions_asked <= question_bound(start)


@settings(max_examples=40, deadline=None)
@given(models(min_actions=4, max_actions=12), st.integers(0, 2**32 - 1))
def test_a_session_that_asks_for_demos_ends_at_the_target(nested: object, seed: int) -> None:
    target = parse(ref_text(nested))
    first = list(target.sample(random.Random(seed)))
    session = teach(target, first, seed=seed, ask_for_demos=True)
    assert session.model == target
    assert session.cost == len(first) * session.demos_shown + session.questions_asked


def test_the_bound_holds_and_is_attained_on_every_small_target() -> None:
    """From a single demo of n <= 5 actions, over every target: at most f(n); = f(n) iff the
    target is that one order."""
    for n in range(1, 6):
        first = [chr(97 + i) for i in range(n)]
        worst = 0
        for nested in all_models(n):
            target = parse(ref_text(nested))
            session = teach(target, first, verify=False)
            assert session.model == target
            assert session.questions_asked <= question_bound(learn([first])) == max(_f(n), 0)
            worst = max(worst, session.questions_asked)
        assert worst == (_f(n) if n > 1 else 0)


@pytest.mark.parametrize("n", range(2, 8))
def test_a_chain_that_is_the_task_needs_every_block_reversal(n: int) -> None:
    chain = learn([[f"x{i}" for i in range(n)]])
    session = teach(chain, chain, verify=False)
    assert session.questions_asked == _f(n) == question_bound(chain)
    assert _f(n) == sum((n - L + 1) * (2 ** (L - 1) - 1) for L in range(2, n + 1))


def test_confirming_the_right_model_asks_every_cover_and_nothing_else() -> None:
    rng = random.Random(3)
    for _ in range(60):
        model = parse(ref_text(random_model(rng, rng.randint(1, 9))))
        session = teach(model, model, verify=False)
        assert session.questions_asked == confirmation_questions(model)
        assert all(not ok for _, ok in session.history)
        assert confirmation_questions(model) <= question_bound(model)


def test_tester_from_one_two_and_three_demos(tester_demos: list[list[str]]) -> None:
    tester = learn(tester_demos)
    two = teach(tester, learn(tester_demos[:2]), verify=False)
    assert two.model == tester
    assert two.questions_asked <= question_bound(learn(tester_demos[:2]))
    three = teach(tester, learn(tester_demos), verify=False)
    assert three.questions_asked == confirmation_questions(tester) == 180
    asking = teach(tester, tester_demos[0], seed=1, ask_for_demos=True)
    assert asking.model == tester and asking.demos_shown >= 2
    assert asking.cost < 3774  # the cost of the questions-only session before (issue 19)


# -- a wrong answer -----------------------------------------------------------------------
def run_with_one_wrong_answer(target: TEM, first: list[str], wrong: int) -> TeachingSession:
    session = TeachingSession(first)
    number = 0
    while (question := session.propose()) is not None:
        assert isinstance(question, Question)
        number += 1
        truth = target.accepts(question.plan)
        session.answer(not truth if number == wrong else truth)
    return session


def test_one_wrong_answer_is_caught_and_revised() -> None:
    """One answer flipped at a random question: the session ends at the task (measured
    in bench_active.py: at most 1 session in 20 may not), here in every one of these."""
    rng = random.Random(19)
    for _ in range(25):
        target = parse(ref_text(random_model(rng, rng.randint(5, 12))))
        first = list(target.sample(rng))
        asked = teach(target, first).questions_asked
        wrong = rng.randint(1, asked)
        session = run_with_one_wrong_answer(target, first, wrong)
        assert session.model == target, (str(target), wrong)
        for conflict in session.conflicts:
            assert conflict.resolution in ("revised", "kept")


def test_a_wrong_no_in_a_two_child_chain_is_rechecked() -> None:
    """A wrong "no" leaves a four-child s-group in a chain of two-child groups.

    The generalisation it hides (``<a8 a9 a10 {...}>`` back to ``<a8 {a9 <a10 ...>}>``)
    has a prior too low to be asked again by the prior alone; it fits the sizes of
    the other groups, so the final rechecks ask it and the answer is revised.
    """
    names = [f"a{i}" for i in range(20)]
    text = names[-1]
    for i in range(18, -1, -1):
        text = f"<{names[i]} {text}>" if i % 2 == 0 else f"{{{names[i]} {text}}}"
    target = parse(text)
    session = TeachingSession(list(target.sample(random.Random(0))), ask_for_demos=True)
    rng = random.Random(0)
    while (item := session.propose()) is not None:
        if isinstance(item, DemoRequest):
            session.add_demo(target.sample(rng))
            continue
        truth = target.accepts(item.plan)
        session.answer(not truth if item.number == 98 else truth)
    assert session.model == target
    assert [(c.revisit, c.resolution) for c in session.conflicts] == [(98, "revised")]


def test_a_wrong_yes_is_found_by_confirming_and_named() -> None:
    target = parse("<a b c d>")
    session = run_with_one_wrong_answer(target, list("abcd"), 1)  # "d c b a" said valid
    assert session.model == target
    (conflict,) = session.conflicts
    assert isinstance(conflict, Conflict) and conflict.revisit == 1
    assert conflict.resolution == "revised" and "question" in conflict.explanation
    assert session.history[0][1] is False  # the answer is revised in the history
    assert ("d", "c", "b", "a") in session.rejected


def test_a_wrong_no_is_found_by_rechecking() -> None:
    target = parse("{a b c d}")
    session = run_with_one_wrong_answer(target, list("abcd"), 1)  # "d c b a" said invalid
    assert session.model == target
    assert [c.revisit for c in session.conflicts] == [1]
    assert session.conflicts[0].resolution == "revised"


def test_revise_rebuilds_and_refuses_contradictions() -> None:
    session = TeachingSession(["a", "b", "c"], verify=False)
    q = session.propose()
    assert q is not None and q.plan == ("c", "b", "a")
    session.answer(True)
    assert str(session.model) == "{a b c}"
    session.revise(1, False)
    assert str(session.model) == "<a b c>" and session.rejected == (("c", "b", "a"),)
    assert session.history[0][1] is False
    with pytest.raises(TemplanError, match="no answered question has number 7"):
        session.revise(7, True)
    with pytest.raises(TypeError):
        session.revise(1, "yes")  # type: ignore[arg-type]


def test_a_revise_that_fails_changes_nothing() -> None:
    # Contradictory answers, then a revise the others rule out: the session
    # stays as it was (the model used to be left rebuilt for the revise).
    session = TeachingSession(["a1", "a2", "a0"])
    for answer in (False, True, False, False, False):  # reverse, reorder, confirm, recheck, reorder
        session.propose()
        session.answer(answer)
    session.revise(5, True)
    session.propose()
    session.answer(True)
    session.add_demo(["a1", "a2", "a0"])
    for _ in range(2):
        session.propose()
        session.answer(True)
    before = (str(session.model), session.history, session.rejected, session.demos)
    question = session.propose()
    with pytest.raises(TemplanError, match="contradict each other"):
        session.revise(3, True)
    assert (str(session.model), session.history, session.rejected, session.demos) == before
    assert session.propose() is question


def test_a_domain_that_is_not_a_domain_is_refused() -> None:
    with pytest.raises(TypeError, match=r"domain= takes a templan\.Domain"):
        TeachingSession(["a", "b"], domain="tea")  # type: ignore[arg-type]


# -- demos asked for -------------------------------------------------------------------------
def test_a_long_first_demo_makes_the_session_ask_for_a_demo() -> None:
    names = [f"a{i}" for i in range(30)]
    session = TeachingSession(names, ask_for_demos=True)
    request = session.propose()
    assert isinstance(request, DemoRequest) and request.cost == 30 and request.number == 1
    assert "show the task once more" in str(request) and repr(request).startswith("<DemoRequest")
    with pytest.raises(TemplanError, match="add_demo"):
        session.answer(True)
    assert session.add_demo(names[14::-1] + names[15:])  # the first part the other way
    assert session.demos_shown == 2 and session.cost == 60
    assert TeachingSession(names).propose().kind == "reorder"  # not without asking


def test_a_demo_asked_for_is_trusted_over_an_earlier_answer() -> None:
    session = TeachingSession(["a", "b", "c", "d"], ask_for_demos=True, verify=False)
    session.ask_for_demos = False
    q = session.propose()
    assert isinstance(q, Question) and q.plan == ("d", "c", "b", "a")
    session.answer(False)  # wrong: the task is {a b c d}
    session.ask_for_demos = True
    session._pending = DemoRequest(1, 4, "")  # as if the session had asked
    assert session.add_demo(["d", "c", "b", "a"]) is True
    assert str(session.model) == "{a b c d}"
    assert [(c.revisit, c.against, c.resolution) for c in session.conflicts] == [(1, 0, "revised")]


# -- preconditions -----------------------------------------------------------------------------
def test_with_a_domain_no_question_breaks_the_preconditions_or_asks_what_they_decide() -> None:
    from templan import load_domain
    from templan.active import _with_model

    domain = load_domain(Path(__file__).resolve().parent.parent / "domains/tea/domain.yaml")
    target = domain.model
    free = _with_model(domain, parse("[" + " ".join(target.actions) + "]"))
    first = list(domain.demonstrations[0])
    with_domain = TeachingSession(first, domain=domain)
    while (q := with_domain.propose()) is not None:
        assert isinstance(q, Question)
        assert free.accepts(q.plan), "a plan the preconditions reject"
        assert q.plan.index("fill_kettle") < q.plan.index("boil_water")
        with_domain.answer(target.accepts(q.plan) and free.accepts(q.plan))
    ends = set(_with_model(domain, with_domain.model).plans())
    assert ends == set(domain.plans())  # the valid plans are the task's
    without = TeachingSession(first)
    while (q := without.propose()) is not None:
        without.answer(target.accepts(q.plan) and free.accepts(q.plan))
    assert with_domain.questions_asked * 5 < without.questions_asked
    i, j = first.index("fill_kettle"), first.index("boil_water")
    backwards = list(first)
    backwards[i], backwards[j] = backwards[j], backwards[i]
    with pytest.raises(DemoError, match="preconditions"):
        TeachingSession(backwards, domain=domain)
    with pytest.raises(templan.DomainError, match="actions"):
        TeachingSession(first[:-1], domain=domain)


# -- per-question work ---------------------------------------------------------------------------
def test_a_question_checks_a_few_earlier_answers_not_all(tester_demos: list[list[str]]) -> None:
    """The look-up buckets stay small while the rejected plans pile up."""
    tester = learn(tester_demos)
    session = TeachingSession(tester_demos[0], verify=False)
    sizes = []
    original = session._suspects
    session._suspects = lambda w: (sizes.append(len(out := original(w))), out)[1]  # type: ignore[method-assign]
    for _ in range(1500):
        q = session.propose()
        assert q is not None
        session.answer(tester.accepts(q.plan))
    assert len(session.rejected) > 1000
    assert max(sizes) <= 40 and sum(sizes) / len(sizes) < 2


def test_a_flat_r_group_checks_a_few_earlier_answers_not_all() -> None:
    """Reversing runs of a 30-child r-group: each question looks at a few earlier "no"s.

    Every such plan breaks the same group, so a bucket by broken group alone
    holds every earlier answer (a question then cost O(answers * n)); by the
    run the plan moves, it holds the plans about the same run.
    """
    names = [f"a{i}" for i in range(30)]
    target = parse("{" + " ".join(names) + "}")
    session = TeachingSession(learn([names, names[::-1]]), verify=False)
    sizes = []
    original = session._suspects
    session._suspects = lambda w: (sizes.append(len(out := original(w))), out)[1]  # type: ignore[method-assign]
    while (q := session.propose()) is not None:
        session.answer(target.accepts(q.plan))
    assert session.model == target
    assert len(session.rejected) == confirmation_questions(target) == 434
    assert max(sizes) <= 2


@settings(max_examples=60, deadline=None)
@given(models(min_actions=3, max_actions=9), st.integers(0, 2**32 - 1), st.booleans())
def test_the_look_ups_find_every_earlier_no_in_a_cover(
    nested: object, seed: int, wrong: bool
) -> None:
    """Every plan answered invalid that lies in a question's cover is among its suspects.

    The reference scans every answer.  With one wrong answer the checks also
    file plans that are not block reversals of the first demo.
    """
    target = parse(ref_text(nested))
    rng = random.Random(seed)
    session = TeachingSession(list(target.sample(rng)), ask_for_demos=True)
    original = session._suspects
    looked = []

    def suspects(witness: object) -> list[int]:
        out = original(witness)  # type: ignore[arg-type]
        tree = session._tree
        cover = session._model.copy()
        cover.add(tuple(tree.names[i] for i in witness.order(tree.n)))  # type: ignore[attr-defined]
        lying = {i for i, r in enumerate(session._index.rplans) if cover.accepts(r)}
        assert lying <= set(out), (str(session._model), witness.cand)  # type: ignore[attr-defined]
        looked.append(len(lying))
        return out

    session._suspects = suspects  # type: ignore[method-assign]
    wrong_at = rng.randint(1, 20) if wrong else 0
    while (item := session.propose()) is not None:
        if isinstance(item, DemoRequest):
            session.add_demo(target.sample(rng))
            continue
        session.answer(target.accepts(item.plan) != (item.number == wrong_at))
    assert session.model == target or wrong


# -- questions in words -----------------------------------------------------------------
@pytest.mark.parametrize(
    ("start", "kind", "plan", "explanation"),
    [
        ("<a b>", "reverse", "b a", "Can <a b> also be done backwards (b a)?"),
        (
            "<{a b} c d>",
            "reverse",
            "d c a b",
            "Can <{a b} c d> also be done backwards (d c a b)?",
        ),
        (
            "{a b c}",
            "reorder",
            "b a c",
            "In {a b c}, can 'b' come before 'a'? (The rest of the group stays as it is.)",
        ),
        (
            "[{a b} c d]",
            "split",
            "a c b d",
            "Must {a b} be done in one go? The plan does 'c' in the middle of it "
            "(before 'b'), mixing it with the rest of [{a b} c d].",
        ),
        (
            "{[a b c] {d e}}",
            "split",
            "a b d e c",
            "Must [a b c] be done in one go? The plan does '{d e}' in the middle of it "
            "(before 'c'), mixing it with the rest of {[a b c] {d e}}.",
        ),
    ],
)
def test_first_question_in_words(start: str, kind: str, plan: str, explanation: str) -> None:
    question = TeachingSession(parse(start)).propose()
    assert question is not None
    assert (question.kind, " ".join(question.plan), question.explanation) == (
        kind,
        plan,
        explanation,
    )
    assert question.number == 1
    assert str(question).endswith("plan: " + plan)
    assert repr(question).startswith("<Question 1 " + kind)


def test_three_part_question_lists_the_parts_in_plan_order() -> None:
    session = TeachingSession(parse("<a b c d>"), verify=False)
    texts = []
    while (q := session.propose()) is not None:
        texts.append(q)
        session.answer(False)
    three = [q for q in texts if len(q.parts) == 3]
    assert three and all(" ".join(q.plan[q.span[0] : q.span[1] + 1]) for q in three)
    q = next(q for q in three if q.plan == ("a", "d", "c", "b"))
    assert q.parts == ("d", "c", "b")
    assert q.explanation == "In <a b c d>, can the parts run in the opposite order: 'd', 'c', 'b'?"


def test_long_groups_are_shortened_in_explanations() -> None:
    text = "<{" + " ".join(f"a{i}" for i in range(15)) + "} {"
    text += " ".join(f"b{i}" for i in range(15)) + "}>"
    question = TeachingSession(parse(text)).propose()
    assert question is not None and question.kind == "reverse"
    assert question.group == "<a0 a1 a2 ... b13 b14> (30 actions)"
    assert question.explanation == f"Can {question.group} also be done backwards " + (
        "(the whole group reversed)?"
    )
    assert question.parts == (
        "b0 b1 b2 ... b13 b14 (15 actions)",
        "a0 a1 a2 ... a13 a14 (15 actions)",
    )


# -- state and errors ------------------------------------------------------------------------
def test_state_and_repr() -> None:
    session = TeachingSession(["a", "b", "c"])
    assert session.questions_asked == 0 and session.history == () and session.rejected == ()
    assert session.demos == (("a", "b", "c"),)
    model = session.model
    model.add(["c", "b", "a"])  # a copy: the session does not change
    assert str(session.model) == "<a b c>"
    q = session.propose()
    assert q is not None
    assert session.answer(False) is False
    assert session.history == ((q, False),) and session.rejected == (q.plan,)
    assert repr(session) == "<TeachingSession 1 answers (0 valid): <a b c>>"
    assert TeachingSession(parse("{a b}"), verify=False).done
    confirming = TeachingSession(parse("{a b}"))
    assert [q.kind for q in _drain(confirming, True)] == ["confirm", "confirm"]
    assert confirming.done and confirming.conflicts == ()
    single = TeachingSession(["a"])
    assert single.done and single.propose() is None and str(single.model) == "a"


def _drain(session: TeachingSession, valid: bool) -> list[Question]:
    asked = []
    while (q := session.propose()) is not None:
        assert isinstance(q, Question)
        asked.append(q)
        session.answer(valid)
    return asked


def test_answer_errors_leave_the_session_unchanged() -> None:
    session = TeachingSession(["a", "b"], verify=False)
    with pytest.raises(TemplanError, match="call propose"):
        session.answer(True)
    session.propose()
    with pytest.raises(TypeError, match="True or False"):
        session.answer("yes")  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        session.answer(1)  # type: ignore[arg-type]
    assert session.questions_asked == 0
    session.answer(True)
    assert session.done
    with pytest.raises(TemplanError):
        session.answer(False)


def test_bad_first_demos() -> None:
    with pytest.raises(DemoError, match="bare string"):
        TeachingSession("a b c")  # type: ignore[arg-type]
    with pytest.raises(DemoError, match=r"position 1: repeated action 'a' \(first at position 0\)"):
        TeachingSession(["a", "a"])
    with pytest.raises(DemoError, match="empty"):
        TeachingSession([])
    with pytest.raises(TemplanError, match="empty"):
        TeachingSession(TEM())


def test_add_demo_learns_and_refuses_contradictions() -> None:
    session = TeachingSession(["a", "b", "c"], verify=False)
    first = session.propose()
    assert first is not None and first.plan == ("c", "b", "a")
    session.answer(False)  # c b a is not valid
    with pytest.raises(DemoError, match=r"contradicts an earlier answer.*question 1.*revise\(1"):
        session.add_demo(["c", "b", "a"])
    with pytest.raises(DemoError, match="position 2: unknown action 'x'"):
        session.add_demo(["b", "a", "x"])
    assert str(session.model) == "<a b c>" and session.demos == (("a", "b", "c"),)
    assert session.add_demo(["b", "a", "c"]) is True
    assert str(session.model) == "<{a b} c>"
    assert session.add_demo(["a", "b", "c"]) is False
    assert session.demos == (("a", "b", "c"), ("b", "a", "c"), ("a", "b", "c"))
    assert session.done  # {{a b} c} would accept c b a, answered invalid


def test_model_keeps_the_first_demo_order() -> None:
    session = TeachingSession(parse("<c a b>"))
    assert session.model.actions == ("c", "a", "b")
    assert session.demos == ()


# -- demos to perform ---------------------------------------------------------------------
@pytest.mark.filterwarnings("ignore::DeprecationWarning")
def test_suggested_demos_pack_independent_questions() -> None:
    target = parse("<{a b} {c d} {e f}>")
    model = learn([list("abcdef")])
    with pytest.warns(DeprecationWarning, match="ask_for_demos"):
        suggest_demos(model, 1)
    demos = suggest_demos(model, 3)
    assert demos[0] == tuple("badcfe")
    assert len(set(demos)) == 3 and not any(model.accepts(d) for d in demos)
    assert learn([list("abcdef"), demos[0]]) == target


@pytest.mark.filterwarnings("ignore::DeprecationWarning")
def test_suggested_demos_settle_the_most_questions_first() -> None:
    rng = random.Random(7)
    for _ in range(30):
        model = parse(ref_text(random_model(rng, rng.randint(2, 8))))
        covers = list(_iter_covers(model))
        demos = suggest_demos(model, 3)
        assert len(demos) <= 3 and len(set(demos)) == len(demos)
        if not covers:
            assert demos == []
            continue
        settled = []
        for d in demos:
            assert not model.accepts(d)
            grown = learn([*model.teaching_set(), d])
            settled.append(sum(grown.accepts(p) for p in covers))
        assert settled[0] >= 1 and settled[0] == max(settled)


@pytest.mark.filterwarnings("ignore::DeprecationWarning")
def test_suggest_demos_from_a_session_skips_settled_questions() -> None:
    session = TeachingSession(["a", "b", "c"])
    q = session.propose()
    assert q is not None
    session.answer(False)
    demos = suggest_demos(session, 5)
    assert q.plan not in demos
    assert all(not session.model.accepts(d) for d in demos)
    assert suggest_demos(TeachingSession(parse("[a b c]")), 2) == []
    with pytest.raises(ValueError, match="positive"):
        suggest_demos(session, 0)
    with pytest.raises(TypeError):
        suggest_demos(["a", "b"], 1)  # type: ignore[arg-type]


# -- the dialogue ----------------------------------------------------------------------------
def answers_for(target: TEM, start: TEM | list[str]) -> list[str]:
    session = teach(target, start)
    return ["y" if ok else "n" for _, ok in session.history]


def test_interactive_with_piped_answers_saves_the_target(tmp_path: Path) -> None:
    target = parse("<{a b} [c d e]>")
    demo_file = tmp_path / "demo.txt"
    demo_file.write_text("# first demo\na b c d e\n")
    replies = answers_for(target, list("abcde"))
    out = io.StringIO()
    saved = tmp_path / "model.json"
    model = interactive(
        demo_file, input=io.StringIO("\n".join(replies) + "\n"), output=out, save=saved
    )
    assert model == target
    assert TEM.from_json(saved.read_text()) == target
    text = out.getvalue()
    assert text.startswith("Start: <a b c d e>\n")
    assert text.count("Question ") == len(replies)
    assert "  model: " in text and text.rstrip().endswith(str(target))
    assert f"Done after {len(replies)} answers" in text


def test_interactive_accepts_words_retries_and_stops(tmp_path: Path) -> None:
    out = io.StringIO()
    saved = tmp_path / "model.txt"
    model = interactive(
        ["a", "b", "c"], input=io.StringIO("maybe\nNO\nno\nq\n"), output=out, save=saved
    )
    assert str(model) == "<a b c>" == saved.read_text().strip()
    text = out.getvalue()
    assert "please answer y (valid), n (not valid) or q (stop)" in text
    assert "Stopped after 2 answers." in text and "Done" not in text
    # End of input stops like q.
    out = io.StringIO()
    model = interactive(["a", "b", "c"], input=io.StringIO("n\n"), output=out)
    assert str(model) == "<a b c>" and "Stopped after 1 answers." in out.getvalue()
    # A limit stops early.
    out = io.StringIO()
    interactive(["a", "b", "c"], input=io.StringIO("n\n" * 10), output=out, limit=2)
    assert "Stopped after 2 questions (the limit)." in out.getvalue()


def test_interactive_compact_and_models(tmp_path: Path) -> None:
    demo_file = tmp_path / "demos.txt"
    demo_file.write_text("abc\nbac\n")
    out = io.StringIO()
    model = interactive(demo_file, input=io.StringIO("n\n" * 20), output=out, compact=True)
    assert str(model) == "<{a b} c>"
    assert "Start: <{ab}c>" in out.getvalue() and "plan: [cab]" in out.getvalue()
    out = io.StringIO()
    model = interactive(parse("{a b}"), input=io.StringIO("y\ny\n"), output=out)
    assert str(model) == "{a b}" and "Done after 2 answers" in out.getvalue()
    assert out.getvalue().count("To confirm the model") == 2
    empty = tmp_path / "empty.txt"
    empty.write_text("# nothing\n")
    with pytest.raises(DemoError, match="no demonstrations"):
        interactive(empty, input=io.StringIO(""), output=io.StringIO())


def test_interactive_json_save_is_complete(tmp_path: Path) -> None:
    saved = tmp_path / "m.json"
    interactive(["x", "y"], input=io.StringIO("y\n"), output=io.StringIO(), save=saved)
    data = json.loads(saved.read_text())
    assert data["model"] == "{x y}" and data["n_demos"] == 2


# -- deep and long --------------------------------------------------------------------------------
def test_a_long_demo_and_a_deep_chain(deep: int) -> None:
    """10,000 actions (100,000 with --runslow), at the default recursion limit."""
    N = deep
    assert sys.getrecursionlimit() * 10 <= N
    names = [f"a{i}" for i in range(N)]
    session = TeachingSession(names)
    q = session.propose()
    assert q is not None and q.kind == "reorder" and len(q.plan) == N and q.span == (0, 1)
    session.answer(False)
    q = session.propose()
    assert q is not None and q.span == (1, 2)
    session.answer(True)
    assert str(session.model).startswith("<a0 {a1 a2} a3")
    assert question_bound(session.model) > 2 ** (N - 1)
    from test_deep import chain_text

    chain = parse(chain_text(N))
    session = TeachingSession(chain)
    q = session.propose()
    assert q is not None and q.kind == "split"
    session.answer(False)
    assert session.propose() is not None
    assert confirmation_questions(chain) == N - 2
    assert question_bound(chain) == N - 2  # no s-group, no r-group with 3 children


def test_the_studio_asks_nothing_tea_decides_and_records_only_valid_demos() -> None:
    """The studio's learner, on the shipped tea domain, answered by tea's own model."""
    from templan import load_domain
    from templan.active import _with_model
    from templan.studio.state import Studio

    path = Path(__file__).resolve().parent.parent / "domains/tea/domain.yaml"
    tea = load_domain(path)
    free = _with_model(tea, parse("[" + " ".join(tea.model.actions) + "]"))
    studio = Studio(path)
    try:
        asked = 0
        while (question := studio.state()["question"]) is not None:
            plan = question["plan"]
            assert free.accepts(plan), plan  # keeps the preconditions
            assert "<fill_kettle boil_water> also be done backwards" not in question["explanation"]
            assert plan.index("fill_kettle") < plan.index("boil_water")
            studio.answer(question["number"], tea.model.accepts(plan))
            asked += 1
        assert asked > 0
        final = studio.model
        assert final is not None
        assert _with_model(tea, final).count() == tea.count()
        for demo in studio.state()["demos"]:
            assert free.accepts(demo)  # no recorded demo breaks the preconditions
    finally:
        studio.close()


@pytest.mark.parametrize("name", ["tea", "table_setting", "warehouse_picking"])
def test_with_a_domain_and_demos_asked_for_the_session_ends_at_the_valid_plans(
    name: str,
) -> None:
    """A demo between hiding a generalisation and looking above it loses nothing.

    (Before, the generalisations the preconditions hid were forgotten when a
    demo changed the model: tea ended with 6 or 16 of its 24 valid plans.)
    """
    from templan import load_domain
    from templan.active import _with_model

    domain = load_domain(Path(__file__).resolve().parent.parent / f"domains/{name}/domain.yaml")
    target = domain.model
    free = _with_model(domain, parse("[" + " ".join(target.actions) + "]"))
    for seed in range(6):
        rng = random.Random(seed)
        session = TeachingSession(domain.demonstrations[0], domain=domain, ask_for_demos=True)
        while (item := session.propose()) is not None:
            if isinstance(item, DemoRequest):
                session.add_demo(domain.sample(rng))
                continue
            assert free.accepts(item.plan)
            session.answer(target.accepts(item.plan) and free.accepts(item.plan))
        final = session.model
        assert all(target.accepts(p) for p in final.teaching_set())
        assert _with_model(domain, final).count() == domain.count(), (name, seed, str(final))


# -- asking under preconditions, against brute force ---------------------------------------------
def _precondition_case(seed: int) -> tuple[dict, TEM, list[tuple[str, ...]], list[str]]:
    """A random flat domain over 5-7 actions, a random hidden task, its valid plans, a demo."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from test_domain_counting import random_domain, simulate

    rng = random.Random(seed)
    while True:  # until the preconditions and the task share a plan
        n = rng.randint(5, 7)
        spec = random_domain(rng, n, flat=True)
        names = list(spec["actions"])
        target = parse(ref_text(random_model(rng, n, names=list(names))))
        perms = itertools.permutations(names)
        valid = [p for p in perms if simulate(spec, p) and target.accepts(p)]
        if valid:
            return spec, target, valid, list(rng.choice(valid))


@pytest.mark.parametrize("seed", range(40))
def test_with_a_domain_sessions_match_brute_force(seed: int) -> None:
    """Every plan asked keeps the preconditions; the session ends at the task's valid plans."""
    from test_domain_counting import simulate

    from templan.domain import Domain

    spec, target, valid, first = _precondition_case(seed)
    session = TeachingSession(first, domain=Domain.from_dict(spec))
    asked = set()
    while (q := session.propose()) is not None:
        assert isinstance(q, Question)
        assert simulate(spec, q.plan), f"question {q.number} breaks the preconditions"
        if q.kind not in ("confirm", "recheck"):  # (those may ask a plan again, on purpose)
            assert q.plan not in asked
            asked.add(q.plan)
        session.answer(target.accepts(q.plan) and simulate(spec, q.plan))
    model = session.model
    names = list(spec["actions"])
    reached = [p for p in itertools.permutations(names) if simulate(spec, p) and model.accepts(p)]
    assert set(reached) == set(valid)


@pytest.mark.parametrize("seed", range(40))
def test_with_a_domain_the_look_ups_agree_with_a_scan_of_every_answer(seed: int) -> None:
    """The domain path's shortcuts decide as scanning every invalid plan would.

    A cover of the model (or of a generalisation the preconditions hide) is
    ruled out by the index exactly when some plan answered invalid lies in
    it; a generalisation passed over for the forced precedences has no
    valid plan of its own; and those precedences hold in every valid plan.
    """
    from test_domain_counting import simulate

    from templan import active
    from templan.domain import Domain

    spec, target, _, first = _precondition_case(seed)
    session = TeachingSession(first, domain=Domain.from_dict(spec))
    need = session._need()
    index = session._start.index
    every = [p for p in itertools.permutations(spec["actions"]) if simulate(spec, p)]
    for plan in every:
        pos = {a: i for i, a in enumerate(plan)}
        for name in plan:
            y = index[name]
            for x in range(len(plan)):
                if need[y] >> x & 1:
                    assert pos[session._start.names[x]] < pos[name]
    checked = {"cover": 0, "above": 0, "hidden": 0}

    def rejected_in(model: TEM) -> bool:
        return any(model.accepts(r) for r in session.rejected)

    original_open = session._open_domain_plan

    def open_plan(witness: active._Witness, plan: tuple[str, ...]) -> tuple[str, ...] | None:
        cover = session._model.copy()
        cover.add(plan)
        out = original_open(witness, plan)
        if rejected_in(cover):
            assert out is None
        checked["cover"] += 1
        return out

    original_unseen = session._next_unseen

    def next_unseen(entry: TEM | tuple[str, ...] | active._Deeper) -> active.Question | None:
        if isinstance(entry, active._Deeper):  # further up
            cover = entry.cover
        elif isinstance(entry, tuple):  # a cover put aside as its plan
            cover = session._model.copy()
            cover.add(entry)
        else:
            cover = entry
        tree = cover._require()
        view = active._CoverView(tree, session._index, session._order_index(), session._flip)
        for number, cand in enumerate(active._candidates(tree)):
            if number >= active._UNSEEN_LOOK:
                break
            witness = active._witness(tree, session._start, cand)
            above = cover.copy()
            above.add(tuple(tree.names[i] for i in witness.order(tree.n)))
            dead = rejected_in(above)
            killers = view.killers(witness)
            if killers is None:
                lying = {i for i, r in enumerate(session._index.rplans) if above.accepts(r)}
                assert lying <= set(view.suspects(witness))
            else:
                assert bool(killers) == dead, (str(cover), cand)
            checked["above"] += 1
            if active._hidden_cover(tree, cand, need):
                new = [p for p in above.plans() if not cover.accepts(p)]
                assert not any(simulate(spec, p) for p in new), (str(cover), cand)
                checked["hidden"] += 1
        return original_unseen(entry)

    session._open_domain_plan = open_plan  # type: ignore[method-assign]
    session._next_unseen = next_unseen  # type: ignore[method-assign]
    while (q := session.propose()) is not None:
        session.answer(target.accepts(q.plan) and simulate(spec, q.plan))
    assert checked["cover"] > 0


def test_the_first_candidates_of_a_hidden_cover_come_in_the_order_of_all_candidates() -> None:
    """The per-shape prefixes merged (as a hidden cover's generalisations use) = the stream."""
    from templan.active import _candidates, _first_candidates

    rng = random.Random(5)
    prefixes: dict = {}
    for _ in range(400):
        tree = parse(ref_text(random_model(rng, rng.randint(2, 25))))._require()
        limit = rng.choice([1, 5, 30])
        want = list(itertools.islice(_candidates(tree), limit))
        assert list(_first_candidates(tree, limit, prefixes)) == want


def _run_with_domain(
    domain: templan.Domain, target: TEM, first: Sequence[str], free: templan.Domain
) -> tuple[list[tuple[tuple[str, ...], bool]], TEM, bool]:
    """A whole session under `domain`, answered from `target`: its answers, model and done."""
    session = TeachingSession(list(first), domain=domain)
    answers = []
    while (q := session.propose()) is not None:
        assert isinstance(q, Question)
        valid = target.accepts(q.plan) and free.accepts(q.plan)
        answers.append((q.plan, valid))
        session.answer(valid)
    return answers, session.model, session.done


@pytest.mark.parametrize("seed", range(16))
def test_with_a_domain_shared_counts_ask_and_end_as_counting_each_model_alone(
    seed: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Counting the session's models with shared subtree transfers changes nothing.

    The same questions, answers, final model and ``done`` as counting every
    model from scratch, on random state domains (their model the task) and
    on flat domains with a random task; and the session ends at the task's
    valid plans.
    """
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
    from random_domains import random_state_domain

    from templan import active
    from templan.active import _with_model
    from templan.domain import Domain

    rng = random.Random(9100 + seed)
    cases = []
    for _ in range(2):
        domain = random_state_domain(rng.randint(8, 14), rng)
        cases.append((domain, domain.model, domain.sample(rng)))
    spec, target, _, first = _precondition_case(9100 + seed)
    cases.append((Domain.from_dict(spec), target, first))
    for domain, target, first in cases:
        free = _with_model(domain, parse("[" + " ".join(domain.actions) + "]"))
        monkeypatch.setattr(active, "_SHARE_COUNTS", False)
        alone = _run_with_domain(domain, target, first, free)
        monkeypatch.setattr(active, "_SHARE_COUNTS", True)
        shared = _run_with_domain(domain, target, first, free)
        assert shared[0] == alone[0]
        assert shared[1] == alone[1] and shared[2] == alone[2] is True
        want = _with_model(domain, target).count()
        assert _with_model(domain, shared[1]).count() == want
        assert all(target.accepts(p) for p in shared[1].teaching_set())


# -- surely hidden cuttings ------------------------------------------------------------------------
def _random_need(rng: random.Random, n: int) -> list[int]:
    """Random forced precedences over reference positions, each forward (x < y)."""
    need = [0] * n
    for _ in range(rng.randint(1, n)):
        x, y = sorted(rng.sample(range(n), 2))
        need[y] |= 1 << x
    return need


def test_forced_pairs_decide_cuttings_as_the_order_check_does() -> None:
    """``_ForcedPairs.separates`` = ``_hidden_cover`` on every cutting of random models."""
    from templan.active import _candidates, _ForcedPairs, _hidden_cover

    rng = random.Random(31)
    seen = {True: 0, False: 0}
    for _ in range(300):
        n = rng.randint(3, 12)
        tree = parse(ref_text(random_model(rng, n)))._require()
        need = _random_need(rng, n)
        if rng.random() < 0.2:  # a pair against the reference order: not forward
            x, y = sorted(rng.sample(range(n), 2))
            need[x] |= 1 << y
        pairs = {}
        for number, cand in enumerate(_candidates(tree)):
            if number >= 400:
                break
            if cand[0] != "A":
                continue
            v = cand[1]
            if v not in pairs:
                pairs[v] = _ForcedPairs(tree, v, need)
            want = _hidden_cover(tree, cand, need)
            if pairs[v].forward:
                assert pairs[v].separates(cand[2], cand[3], cand[4]) == want, (str(tree), cand)
                seen[want] += 1
    assert seen[True] > 500 and seen[False] > 500


def _covers(model: TEM, tree) -> list[tuple[tuple, TEM]]:
    """Each candidate of `tree` (the tree of `model`) with its cover: `model` grown by the
    candidate's witness plan."""
    from templan.active import _candidates, _witness

    n = tree.n
    covers = []
    for cand in _candidates(tree):
        cover = model.copy()
        cover.add(tuple(tree.names[i] for i in _witness(tree, tree, cand).order(n)))
        covers.append((cand, cover))
    return covers


@pytest.mark.parametrize("seed", range(2))
def test_above_a_surely_hidden_cutting_every_valid_plan_lies_in_a_cover_of_the_model(
    seed: int,
) -> None:
    """Why most surely hidden cuttings need no last step (brute force, up to 7 actions).

    For a cutting of an s-group that the forced precedences hide, and that
    is not a two-block cutting whose new r-group may be dissolved
    (``_cutting_may_open``), every plan of every cover above it that keeps
    the precedences and that the model rejects makes, with the model, a
    cover of the model itself: one the session asks about (or rules out)
    before its last step.  The two-block cuttings that may be dissolved are
    the ones it keeps for the last step, and some do have such plans.
    """
    from templan.active import _candidates, _cutting_may_open, _ForcedPairs, _witness

    rng = random.Random(700 + seed)
    checked = opened = 0
    for _ in range(120):
        n = rng.randint(3, 7)
        model = parse(ref_text(random_model(rng, n)))
        tree = model._require()
        need = _random_need(rng, n)

        pairs = [(x, y) for y in range(n) for x in range(n) if need[y] >> x & 1]

        def keeps(
            plan: tuple[str, ...], index: dict[str, int] = tree.index, pairs: list = pairs
        ) -> bool:
            at = [0] * len(plan)
            for k, a in enumerate(plan):
                at[index[a]] = k
            return all(at[x] < at[y] for x, y in pairs)

        covers = _covers(model, tree)
        known = {cover.notation() for _, cover in covers}
        for cand, cover in covers:
            if cand[0] != "A" or not _ForcedPairs(tree, cand[1], need).separates(*cand[2:]):
                continue
            kept = len(cand[4]) == 1 and _cutting_may_open(tree, cand)[0]
            ctree = cover._require()
            for above_cand in _candidates(ctree):
                above = cover.copy()
                above.add(tuple(ctree.names[i] for i in _witness(ctree, tree, above_cand).order(n)))
                for plan in above.plans():
                    if model.accepts(plan) or not keeps(plan):
                        continue
                    grown = model.copy()
                    grown.add(plan)
                    if kept:
                        opened += grown.notation() not in known
                    else:
                        assert grown.notation() in known, (str(model), cand, str(above), plan)
                        checked += 1
    assert checked > 300 and opened > 0


def _random_fact_domain(rng: random.Random, model: TEM) -> tuple[templan.Domain, list]:
    """Random STRIPS facts (three, some initial, maybe a goal) over `model`'s actions."""
    facts = ["f0", "f1", "f2"]
    actions = {}
    for a in model._require().names:
        entry = {}
        for key, chance in (("requires", 0.4), ("adds", 0.5), ("deletes", 0.4)):
            if rng.random() < chance:
                entry[key] = [rng.choice(facts)]
        actions[a] = entry
    initial = [f for f in facts if rng.random() < 0.5]
    goal = [rng.choice(facts)] if rng.random() < 0.3 else []
    spec = {"actions": actions, "initial": initial, "goal": goal, "model": str(model)}
    sim = [
        (a, set(e.get("requires", ())), set(e.get("adds", ())), set(e.get("deletes", ())))
        for a, e in actions.items()
    ]
    return templan.Domain.from_dict(spec), [{x[0]: x[1:] for x in sim}, set(initial), set(goal)]


def _runs(plan: Sequence[str], sim: list) -> bool:
    """Do the facts of `sim` allow `plan` (requires before, adds win over deletes, goal)?"""
    table, state, goal = sim[0], set(sim[1]), sim[2]
    for a in plan:
        req, add, dele = table[a]
        if not req <= state:
            return False
        state = (state - dele) | add
    return goal <= state


@pytest.mark.parametrize("seed", range(3))
def test_cuttings_the_facts_surely_hide_need_no_last_step(seed: int) -> None:
    """Theorem 5 (relaxed reachability of facts), by brute force up to 7 actions.

    When ``_FactBlocks.hides`` a cutting of an s-group, no order of the
    actions at all that keeps the run together with its blocks in reverse
    order is valid; and (not a two-block cutting that may be dissolved)
    every valid plan of every cover above it that the model rejects makes,
    with the model, a cover of the model.
    """
    from templan.active import (
        _candidates,
        _cutting_may_open,
        _FactBlocks,
        _FactMasks,
        _ForcedPairs,
        _precedences,
        _witness,
    )

    rng = random.Random(900 + seed)
    hidden = new = checked = 0
    for _ in range(150):
        n = rng.randint(3, 7)
        model = parse(ref_text(random_model(rng, n)))
        tree = model._require()
        domain, sim = _random_fact_domain(rng, model)
        need = _precedences(domain, tree)
        masks = _FactMasks(domain, tree, need)
        covers = _covers(model, tree)
        known = {cover.notation() for _, cover in covers}
        every = list(itertools.permutations(tree.names))
        for cand, cover in covers:
            if cand[0] != "A":
                continue
            pairs = _ForcedPairs(tree, cand[1], need)
            if not pairs.forward or not _FactBlocks(tree, cand[1], masks).hides(*cand[2:]):
                continue
            hidden += 1
            new += not pairs.separates(*cand[2:])
            blocks = _witness(tree, tree, cand).blocks
            lo, hi = blocks[0][0], blocks[-1][1]
            names = tree.names
            for plan in every:
                at = [tree.index[a] for a in plan]
                where = [k for k, x in enumerate(at) if lo <= x <= hi]
                if where[-1] - where[0] != hi - lo:
                    continue  # the run is not together
                inner = [x for x in at if lo <= x <= hi]
                block_of = [
                    next(j for j, (x, y) in enumerate(blocks) if x <= z <= y) for z in inner
                ]
                if block_of == sorted(block_of, reverse=True):
                    assert not _runs(plan, sim), (str(model), cand, plan)
            if len(cand[4]) == 1 and _cutting_may_open(tree, cand)[0]:
                continue
            ctree = cover._require()
            for above_cand in _candidates(ctree):
                above = cover.copy()
                above.add(tuple(ctree.names[i] for i in _witness(ctree, tree, above_cand).order(n)))
                for plan in above.plans():
                    if model.accepts(plan) or not _runs(plan, sim):
                        continue
                    grown = model.copy()
                    grown.add(plan)
                    assert grown.notation() in known, (str(model), cand, str(above), plan, names)
                    checked += 1
    assert hidden > 100 and new > 50 and checked > 20, (hidden, new, checked)


def _random_domain_session(
    n: int, seed: int, steps: int | None = None
) -> tuple[TeachingSession, templan.Domain]:
    """``bench_active_counts.py``'s session of random_<n> seed `seed`, for `steps` at most."""
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
    from random_domains import random_state_domain

    from templan.active import DemoRequest, _with_model

    rng = random.Random(seed)
    domain = random_state_domain(n, rng)
    first = tuple(domain.sample(rng))
    free = _with_model(domain, parse("[" + " ".join(domain.actions) + "]"))
    session = TeachingSession(first, domain=domain, ask_for_demos=True)
    person = random.Random(0)
    step = 0
    while (steps is None or step < steps) and (item := session.propose()) is not None:
        if isinstance(item, DemoRequest):
            session.add_demo(domain.sample(person))
        else:
            assert free.accepts(item.plan), f"question {item.number} breaks the preconditions"
            session.answer(domain.model.accepts(item.plan) and free.accepts(item.plan))
        step += 1
    return session, domain


def test_with_a_domain_a_30_action_session_ends_at_the_valid_plans() -> None:
    """random_30 seed 2 of ``bench_active_counts.py``: 16 CPU s before, about 1 s now."""
    from templan.active import _with_model

    session, domain = _random_domain_session(30, 2)
    assert session.done
    final = session.model
    assert _with_model(domain, final).count() == domain.count()
    assert all(domain.model.accepts(p) for p in final.teaching_set())


def test_with_a_domain_few_surely_hidden_cuttings_are_put_aside() -> None:
    """random_30 seed 1: a 20-child s-group whose cuttings are nearly all surely hidden.

    Only the two-block cuttings whose new r-group may be dissolved wait for
    the last step: 1,447 after 520 steps, where every surely hidden cutting
    was put aside before (36,519, and 1.5 million after 1,445 steps).
    """
    session, _ = _random_domain_session(30, 1, steps=520)
    assert not session.done
    assert len(session._unseen) < 3000


def _brute_pairs(before: list[int]) -> tuple[int, int]:
    """(allowed cuttings, free span) of forward forced pairs `before`, by listing."""
    from templan.active import _ForcedPairs

    k = len(before)
    pairs = _ForcedPairs.__new__(_ForcedPairs)
    pairs.before, pairs.forward, pairs.bad, pairs._allowed = before, True, {}, None
    allowed = 0
    for a in range(k):
        for b in range(a + 1, k):
            for mask in range(1, 1 << (b - a)):
                cuts = tuple(o for o in range(1, b - a + 1) if mask >> (o - 1) & 1)
                # a cutting separates a pair j < i of the run when a cut lies in (j, i]
                broken = any(
                    before[i] >> j & 1 and any(j - a < o <= i - a for o in cuts)
                    for i in range(a, b + 1)
                    for j in range(a, i)
                )
                allowed += not broken
    span = best = 1
    for i in range(1, k):
        span = 1 if before[i] >> (i - 1) & 1 else span + 1
        best = max(best, span)
    return allowed, best


@pytest.mark.parametrize("seed", range(40))
def test_forced_pairs_count_the_cuttings_they_allow(seed: int) -> None:
    """``_ForcedPairs.allowed()`` and ``free_span()`` against listing every cutting."""
    from templan.active import _ForcedPairs

    rng = random.Random(seed)
    k = rng.randint(2, 7)
    density = rng.random() * 0.5
    before = [sum(1 << j for j in range(i) if rng.random() < density) for i in range(k)]
    pairs = _ForcedPairs.__new__(_ForcedPairs)
    pairs.before, pairs.forward, pairs.bad, pairs._allowed = before, True, {}, None
    assert (pairs.allowed(), pairs.free_span()) == _brute_pairs(before)


def test_with_a_domain_demos_are_not_asked_for_reversals_the_preconditions_forbid() -> None:
    """random_30 seed 1: its 20-child root s-group has 2,096,920 cuttings, 2,328 allowed.

    The demo rule counted the search of every cutting and asked for 139
    demos in the first 520 steps (1,071 in the whole session); it now counts
    at most the allowed cuttings as questions a demo could save: 36 demos.
    """
    session, _ = _random_domain_session(30, 1, steps=520)
    assert session.demos_shown < 60


def test_with_a_domain_the_demo_rule_counts_questions_not_cuttings_passed_over() -> None:
    """random_30 seed 20: demos stop once they can show little under the preconditions.

    The demo rule counted every cutting listed as a question a demo could
    save, though nearly all are passed over unasked (hidden by the facts,
    or holding a plan answered invalid), and weighed every long s-group as
    likely to hide a reversal whatever the preconditions left to show: 43
    demos in the first 300 steps (153 in the whole session, cost 6,532).
    It now converts cuttings to questions at the group's own rate and
    weighs only the prior the preconditions leave open: 16 (cost 2,422).
    """
    session, _ = _random_domain_session(30, 20, steps=300)
    assert session.demos_shown < 25
    stream = max(session._streams.values(), key=lambda s: s.taken)
    assert 0 < stream.asked < stream.taken


def test_open_share_is_the_prior_the_preconditions_leave() -> None:
    """``_open_share``: 0 when the preconditions order every neighbour, 1 when free."""
    from templan import Domain

    names = [f"x{i}" for i in range(6)]
    chain = Domain.from_dict(
        {
            "actions": {n: ({"after": [names[i - 1]]} if i else {}) for i, n in enumerate(names)},
            "model": "[" + " ".join(names) + "]",
        }
    )
    session = TeachingSession(names, domain=chain, ask_for_demos=True)
    root = session._tree.preorder[0]
    assert session._open_share(root) == 0.0
    assert not session._demo_worth_it()
    spec = {"actions": {n: {} for n in names}, "model": "[" + " ".join(names) + "]"}
    free = Domain.from_dict(spec)
    session = TeachingSession(names, domain=free, ask_for_demos=True)
    assert session._open_share(session._tree.preorder[0]) == 1.0


@pytest.mark.parametrize("seed", range(3))
def test_allowed_candidates_are_the_candidates_that_are_not_passed_over(seed: int) -> None:
    """``_allowed_candidates`` = ``_s_group_candidates`` less the cuttings passed over.

    Those are the cuttings that separate a forward forced pair, except the
    two-block ones a model above may dissolve (``_cutting_may_open``'s
    ``later``): same keys, same order, without listing the others (a 25-child
    root s-group has 67 million cuttings and 434,900 that separate no pair).
    """
    from templan.active import _allowed_candidates, _ForcedPairs, _s_group_candidates

    rng = random.Random(40 + seed)
    for _ in range(120):
        k = rng.randint(2, 10)
        before = [sum(1 << j for j in range(i) if rng.random() < 0.15) for i in range(k)]
        pairs = _ForcedPairs.__new__(_ForcedPairs)
        pairs.before, pairs.forward, pairs.bad, pairs._allowed = before, True, {}, None
        inner = [rng.random() < 0.4 for _ in range(k)]
        whole = rng.random() < 0.5

        def later(
            a: int,
            b: int,
            cuts: tuple[int, ...],
            k: int = k,
            inner: list[bool] = inner,
            whole: bool = whole,
        ) -> bool:
            if len(cuts) != 1:
                return False
            if a == 0 and b == k - 1 and whole:
                return True
            return (cuts[0] == 1 and inner[a]) or (b - a == cuts[0] and inner[b])

        want = [
            (key, c)
            for key, c in _s_group_candidates(0, k)
            if not pairs.separates(*c[2:]) or later(*c[2:])
        ]
        assert list(_allowed_candidates(k, pairs, inner, whole)) == want


def test_with_a_domain_the_allowed_streams_ask_the_same_questions() -> None:
    """Sessions with the allowed cuttings' streams ask what the full streams asked."""
    from templan.active import _Stream

    def plain(self: TeachingSession, v: int) -> _Stream:
        return _Stream(self._tree.kind[v], len(self._tree.children[v]))  # type: ignore[arg-type]

    runs = []
    for new_stream in (plain, TeachingSession._new_stream):
        original = TeachingSession._new_stream
        TeachingSession._new_stream = new_stream  # type: ignore[method-assign]
        try:
            session, _ = _random_domain_session(20, 2)
        finally:
            TeachingSession._new_stream = original  # type: ignore[method-assign]
        runs.append(([(q.plan, ok) for q, ok in session.history], session.demos, session.model))
    assert runs[0] == runs[1] and len(runs[0][0]) > 50


# -- the person's lazy traversal in the order of the cuttings ----------------------------------
def test_first_counts_match_the_plans() -> None:
    """_first_counts: the actions each group may start with, against every plan (brute force)."""
    from templan.active import _first_counts

    rng = random.Random(5)
    for n in range(1, 8):
        for _ in range(12):
            model = parse(ref_text(random_model(rng, n)))
            tree = model._tree
            counts = _first_counts(tree)
            plans = list(model.plans())
            for v in tree.preorder:
                members = set(tree.names[tree.start[v] : tree.end[v] + 1])
                firsts = {next(a for a in plan if a in members) for plan in plans}
                assert counts[v] == len(firsts), (str(model), v)


@given(
    st.lists(st.tuples(st.floats(0, 20), st.floats(0, 6)), max_size=60),
)
@settings(max_examples=200, deadline=None)
def test_reranked_is_the_stream_by_key_plus_penalty(pairs: list[tuple[float, float]]) -> None:
    from templan.active import _reranked

    keys = sorted(k for k, _ in pairs)
    penalties = [p for _, p in pairs]
    items = [(k, i) for i, k in enumerate(keys)]
    out = list(_reranked(iter(items), lambda i: penalties[i]))
    expected = sorted((keys[i] + penalties[i], i) for i in range(len(keys)))
    assert [i for _, i in out] == [i for _, i in expected]
    assert [k for k, _ in out] == [k for k, _ in expected]


def test_lazy_start_chance_is_the_persons() -> None:
    """A person who performs demos by lazy traversal starts {[a b c] d} at [a b c] with chance
    3/4: the chance _lazy_penalty weighs, f(B1) / (f(B1) + f(Bm))."""
    from templan.experiment import lazy_sample

    task = parse("<{[a b c] d} e>")
    rng = random.Random(3)
    draws = 8000
    forward = sum(lazy_sample(task, rng)[0] != "d" for _ in range(draws))
    assert abs(forward / draws - 0.75) < 0.025


def test_lazy_order_asks_fewer_questions(monkeypatch: pytest.MonkeyPatch) -> None:
    """The cuttings that lazy demos most likely left hidden come first among equals:
    <{pick place} [cup saucer spoon]> from one demo asks 18 questions, 19 by the prior alone."""
    import templan.active as active

    task = parse("<{pick place} [cup saucer spoon]>")

    def session_questions() -> int:
        session = TeachingSession(["pick", "place", "cup", "saucer", "spoon"])
        while (q := session.propose()) is not None:
            session.answer(task.accepts(q.plan))
        assert session.model == task
        return session.questions_asked

    assert session_questions() == 18
    monkeypatch.setattr(active, "_LAZY_SHARE", 0.0)
    assert session_questions() == 19


def _forced_by_parsing(cover: TEM, witness: Any) -> list[TEM]:
    """Reference for ``templan.active._forced_of`` (the library once made the forced
    models this way): models whose plans, together, are exactly the plans of `cover` that the model
    before it rejects (disjoint, each a model of its own).

    A cutting of an s-group (``"A"``): `cover` with its new r-group forced to
    run backwards (an s-group, reversed); the s-group it cuts keeps its order
    whichever way the groups above run.  A run of an r-group's children made
    a group (``"B"``): the run reads with the r-group in a model plan, so its
    new plans are the r-group forwards with the run backwards, and the
    r-group backwards with the run forwards: two models, each with both
    fixed (forcing only the run, the r-group backwards would read it
    backwards too, a plan of the model).
    """

    tree = cover._require()
    lo, hi = witness.blocks[0][0], witness.blocks[-1][1]
    target = -1
    for v in tree.preorder:
        if tree.start[v] == lo and tree.end[v] == hi and tree.kind[v] == R:
            target = v
    assert target >= 0
    parent = tree.parent[target] if witness.cand[0] == "B" else -1
    assert parent < 0 or tree.kind[parent] == R
    ways = [(True, -1)] if parent < 0 else [(True, False), (False, True)]
    names, kind, children = tree.names, tree.kind, tree.children
    out_models = []
    for back, parent_back in ways:
        out: list[str] = []
        stack: list[int | str] = [tree.root]
        while stack:
            x = stack.pop()
            if isinstance(x, str):
                out.append(x)
                continue
            if kind[x] == LEAF:
                out.append(names[x])
                continue
            kids = children[x]
            assert kids is not None
            if x == target or x == parent:
                out.append("<")
                stack.append(">")
                # reversed order: the first child comes off the stack last
                backwards = back if x == target else parent_back
                stack.extend(kids if backwards else reversed(kids))
            else:
                out.append(OPEN[kind[x]])
                stack.append(CLOSE[kind[x]])
                stack.extend(reversed(kids))
        text = " ".join(out).replace("< ", "<").replace("{ ", "{").replace("[ ", "[")
        text = text.replace(" >", ">").replace(" }", "}").replace(" ]", "]")
        out_models.append(parse(text))
    return out_models


def test_the_forced_models_made_from_the_models_tree_are_those_of_the_cover() -> None:
    """``_forced_of`` builds, from the model's own tree and without learning the cover,
    the same trees as ``_forced_by_parsing`` makes by printing the cover and parsing it (same
    numbering of actions and groups), for cuttings and r-group runs of random models;
    and their plans are exactly the cover's plans that the model rejects, none twice."""
    from templan.active import _candidates, _forced_of, _witness

    rng = random.Random(23)
    checked = {"A": 0, "B": 0}
    for _ in range(150):
        n = rng.randint(2, 9)
        model = parse(ref_text(random_model(rng, n)))
        tree = model._require()
        for number, cand in enumerate(_candidates(tree)):
            if number >= 60:
                break
            if cand[0] == "C":
                continue
            witness = _witness(tree, tree, cand)
            cover = model.copy()
            cover.add(tuple(tree.names[i] for i in witness.order(n)))
            direct, made = _forced_of(tree, cand), _forced_by_parsing(cover, witness)
            assert len(direct) == len(made) == (2 if cand[0] == "B" else 1)
            for got, want in zip(direct, made):
                g, w = got._require(), want._require()
                for field in ("names", "kind", "children", "start", "end", "root", "preorder"):
                    assert getattr(g, field) == getattr(w, field), (str(cover), cand, field)
            plans = [set(m.plans()) for m in direct]
            assert sum(map(len, plans)) == len(set().union(*plans))
            assert set().union(*plans) == {p for p in cover.plans() if not model.accepts(p)}
            checked[cand[0]] += 1
    assert checked["A"] > 500 and checked["B"] > 100


@pytest.mark.parametrize(("n", "seed"), [(20, 3), (20, 5), (40, 5)])
def test_with_a_domain_no_search_question_asks_a_plan_the_model_accepts(n: int, seed: int) -> None:
    """A "reorder" question about a run of an r-group's children asks a plan the model
    rejects (before 1402523 the r-group around the run was left free, and 10 of
    random_20 seed 3's questions, 13 of random_40 seed 5's, asked a plan of the model)."""
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
    from random_domains import random_state_domain

    from templan.active import _with_model

    rng = random.Random(seed)
    domain = random_state_domain(n, rng)
    free = _with_model(domain, parse("[" + " ".join(domain.actions) + "]"))
    session = TeachingSession(tuple(domain.sample(rng)), domain=domain, ask_for_demos=True)
    draw = random.Random(0)
    asked = 0
    while (item := session.propose()) is not None:
        if isinstance(item, DemoRequest):
            session.add_demo(tuple(domain.sample(draw)))
            continue
        if item.kind in ("reverse", "reorder", "split"):
            assert not session.model.accepts(item.plan), (item.number, item.plan)
            asked += 1
        session.answer(free.accepts(item.plan) and domain.model.accepts(item.plan))
    assert asked > 20
    assert _with_model(domain, session.model).count() == domain.count()
