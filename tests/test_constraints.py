"""The constraint-source API: constraints() and allows()."""

from __future__ import annotations

import itertools
import random
import sys
import threading
from itertools import islice

import pytest
from hypothesis import given
from hypothesis import strategies as st

from templan import DemoError, TemplanError, UnknownActionError, learn, parse
from templan._reference import ref_accepts, ref_next, ref_plans, ref_text
from templan.constraints import Contiguous, Either, Order, allows, constraints

from strategies import all_models, models


def _all_hold(model_constraints: list[object], plan: tuple[str, ...]) -> bool:
    return all(c.holds(plan) for c in model_constraints)  # type: ignore[attr-defined]


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5])
def test_constraints_hold_exactly_on_accepted_plans(n: int) -> None:
    for nested in all_models(n):
        model = parse(ref_text(nested))
        cs = list(model.constraints())
        for plan in itertools.permutations(model.actions):
            assert _all_hold(cs, plan) == ref_accepts(nested, plan), (ref_text(nested), plan)


@given(models(min_actions=6, max_actions=8), st.integers(0, 2**32 - 1))
def test_constraints_hold_exactly_on_accepted_plans_random(nested: object, seed: int) -> None:
    model = parse(ref_text(nested))
    cs = list(model.constraints())
    rng = random.Random(seed)
    for plan in islice(model.plans(), 50):
        assert _all_hold(cs, plan)
    actions = list(model.actions)
    for _ in range(200):
        rng.shuffle(actions)
        assert _all_hold(cs, tuple(actions)) == model.accepts(actions)


def test_one_constraint_per_group_of_the_right_kind() -> None:
    model = parse("<[a b <c d> {e f}] {g h i} j>")
    cs = list(constraints(model))
    assert cs == [
        Order((("a", "b", "c", "d", "e", "f"), ("g", "h", "i"), ("j",))),
        Contiguous(("c", "d")),
        Contiguous(("e", "f")),
        Order((("c",), ("d",))),
        Either((Order((("e",), ("f",))), Order((("f",), ("e",))))),
        Either((Order((("g",), ("h",), ("i",))), Order((("i",), ("h",), ("g",))))),
    ]
    # frozen, hashable, comparable
    assert len(set(cs)) == len(cs)
    with pytest.raises(AttributeError):
        cs[1].actions = ("x",)  # type: ignore[misc]
    assert list(cs[0].precedences()) == [
        (("a", "b", "c", "d", "e", "f"), ("g", "h", "i")),
        (("g", "h", "i"), ("j",)),
    ]


def test_single_action_model_has_no_constraints() -> None:
    assert list(parse("a").constraints()) == []


def test_holds_is_false_when_an_action_is_missing() -> None:
    assert not Contiguous(("a", "b")).holds(["a", "c"])
    assert not Order((("a",), ("b",))).holds(["a"])
    assert not Either((Order((("a",), ("b",))), Order((("b",), ("a",))))).holds(["c"])


def test_constraints_of_an_empty_model_fail_at_the_call() -> None:
    from templan import TEM

    with pytest.raises(TemplanError, match="empty"):
        constraints(TEM())


# -- allows -------------------------------------------------------------------------------


def _walk(nested: object) -> None:
    """Depth-first over every valid prefix, asking allows() for every action."""
    model = parse(ref_text(nested))
    plans = ref_plans(nested)
    prefix: list[str] = []
    frames: list[list[str]] = []

    def expand() -> list[str]:
        expected = ref_next(plans, prefix)
        got = {a for a in model.actions if model.allows(prefix, a)}
        assert got == expected, (ref_text(nested), prefix)
        return sorted(got)

    frames.append(expand())
    while frames:
        if not frames[-1]:
            frames.pop()
            if prefix:
                prefix.pop()
            continue
        prefix.append(frames[-1].pop())
        frames.append(expand())


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5])
def test_allows_equals_the_reference_on_every_prefix(n: int) -> None:
    for nested in all_models(n):
        _walk(nested)


@given(models(max_actions=7), st.integers(0, 2**32 - 1))
def test_allows_on_unrelated_prefixes(nested: object, seed: int) -> None:
    """Jumping between unrelated (and invalid) prefixes gives the same answers."""
    model = parse(ref_text(nested))
    plans = ref_plans(nested)
    rng = random.Random(seed)
    actions = list(model.actions)
    for _ in range(30):
        if rng.random() < 0.5:
            plan = list(rng.choice(plans))
        else:
            plan = actions[:]
            rng.shuffle(plan)
        prefix = plan[: rng.randint(0, len(plan))]
        for a in actions:
            expected = a in ref_next(plans, prefix)
            assert allows(model, prefix, a) == expected, (ref_text(nested), prefix, a)
            assert allows(model, tuple(prefix), a) == expected


def test_allows_an_invalid_prefix_allows_nothing() -> None:
    m = parse("<{a b} c d>")
    assert not m.allows(["a", "c"], "b")
    assert not m.allows(["a", "a"], "b")  # repeated
    assert not m.allows(["a", "b", "c", "d"], "a")  # complete
    assert m.allows(["a", "b"], "c")


def test_allows_with_an_executor() -> None:
    m = parse("<{a b} c>")
    ex = m.executor().step("b")
    assert allows(m, ex, "a") and not allows(m, ex, "c")
    with pytest.raises(TemplanError, match="another model"):
        allows(parse("<{a b} c>"), ex, "a")


def test_allows_errors() -> None:
    m = parse("<{pick place} pour>")
    with pytest.raises(UnknownActionError, match=r"unknown action 'pur' \(did you mean 'pour'"):
        m.allows([], "pur")
    with pytest.raises(UnknownActionError, match="'plac'"):
        m.allows(["plac"], "pour")
    with pytest.raises(UnknownActionError):
        m.allows(m.executor(), "nope")
    with pytest.raises(DemoError, match="bare string"):
        m.allows("pick", "place")


def test_allows_follows_the_model_after_add() -> None:
    m = learn([["a", "b", "c"]])
    assert not m.allows(["b"], "a")
    m.add(["b", "a", "c"])
    assert m.allows(["b"], "a")


def test_allows_keeps_one_executor_per_thread() -> None:
    m1, m2 = parse("<a b c d>"), parse("{a b c d}")
    errors: list[BaseException] = []

    def work(model: object, expected: bool) -> None:
        try:
            for _ in range(300):
                assert model.allows(["d"], "c") is expected  # type: ignore[attr-defined]
                assert model.allows([], "a")  # type: ignore[attr-defined]
        except BaseException as err:  # pragma: no cover - reported below
            errors.append(err)

    threads = [
        threading.Thread(target=work, args=(m1, False)),
        threading.Thread(target=work, args=(m2, True)),
    ]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors


def test_deep_chain(deep: int) -> None:
    from test_deep import chain_text

    N = deep
    assert sys.getrecursionlimit() * 10 <= N
    chain = parse(chain_text(N))
    first = list(islice(chain.constraints(), 2))
    assert isinstance(first[0], Either) and first[0].options[0].blocks[0] == ("a0",)
    plan = chain.sample(random.Random(3))
    half = list(plan[: N // 2])
    assert chain.allows(half, plan[N // 2])
    wrong = next(a for a in chain.actions if a not in set(plan[: N // 2 + 1]) and a != plan[-1])
    assert chain.allows(half, wrong) == (wrong == plan[N // 2])
    half.append(plan[N // 2])
    assert chain.allows(half, plan[N // 2 + 1])
    half.pop()
    half.pop()
    assert chain.allows(half, plan[N // 2 - 1])
