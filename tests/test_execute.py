"""The Executor: valid next actions for every prefix, step, undo, copy."""

from __future__ import annotations

import random

import pytest
from hypothesis import given
from hypothesis import strategies as st

from templan import PlanError, UnknownActionError, learn, parse
from templan._reference import ref_next, ref_plans, ref_text

from strategies import all_models, models


def _walk_all_prefixes(nested: object) -> None:
    """DFS over every valid prefix: valid_next equals the brute-force set."""
    model = parse(ref_text(nested))
    plans = ref_plans(nested)
    ex = model.executor()
    stack: list[int] = [0]  # depth-first with undo
    # iterative DFS: at each node try every action
    order = model.actions

    def check_here() -> tuple[str, ...]:
        expected = ref_next(plans, ex.prefix)
        got = ex.valid_next()
        assert set(got) == expected, (ref_text(nested), ex.prefix)
        assert list(got) == sorted(got, key=order.index)
        for a in order:
            assert ex.is_valid(a) == (a in expected)
        return got

    frames = [list(check_here())]
    while frames:
        if not frames[-1]:
            frames.pop()
            if ex.prefix:
                ex.undo()
            continue
        a = frames[-1].pop()
        ex.step(a)
        if ex.done:
            assert model.accepts(ex.prefix)
            assert ex.valid_next() == ()
            frames.append([])
        else:
            frames.append(list(check_here()))
    assert ex.prefix == ()
    del stack


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5])
def test_valid_next_equals_reference_for_every_prefix(n: int) -> None:
    for nested in all_models(n):
        _walk_all_prefixes(nested)


@given(models(max_actions=7))
def test_valid_next_equals_reference_random(nested: object) -> None:
    _walk_all_prefixes(nested)


@given(models(max_actions=10), st.integers(0, 2**32 - 1))
def test_each_valid_next_completes_and_no_other_does(nested: object, seed: int) -> None:
    """Random walk: a random valid choice always leads to an accepted plan."""
    model = parse(ref_text(nested))
    rng = random.Random(seed)
    ex = model.executor()
    while not ex.done:
        options = ex.valid_next()
        assert options
        for a in model.actions:
            if a not in options and a not in ex.prefix:
                with pytest.raises(PlanError):
                    ex.step(a)
        ex.step(rng.choice(options))
    assert model.accepts(ex.prefix)


def test_step_error_leaves_state_unchanged_and_explains() -> None:
    m = parse("{<[a b c d] e f g> {h i j <k l>}}")
    ex = m.executor().step("a").step("b")
    snapshot = (ex.prefix, ex.valid_next())
    with pytest.raises(
        PlanError,
        match=r"position 2: 'e' is not valid here: "
        r"it would split apart \[a b c d\]; valid next: c, d",
    ) as info:
        ex.step("e")
    assert info.value.valid == ("c", "d")
    assert info.value.position == 2
    assert (ex.prefix, ex.valid_next()) == snapshot
    with pytest.raises(PlanError, match="already executed"):
        ex.step("a")
    with pytest.raises(UnknownActionError, match="unknown action 'z'"):
        ex.step("z")
    with pytest.raises(UnknownActionError, match="did you mean"):
        learn([["grasp", "lift"]]).executor().step("grsp")


def test_undo_and_copy() -> None:
    m = parse("<[a b c] {d e}>")
    ex = m.executor()
    ex.step("c")
    other = ex.copy()
    other.step("a")
    assert ex.prefix == ("c",) and other.prefix == ("c", "a")
    assert ex.valid_next() == ("a", "b")
    assert other.undo() == "a"
    assert other.valid_next() == ex.valid_next()
    for a in ("a", "b", "e", "d"):
        ex.step(a)
    assert ex.done and len(ex) == 5
    with pytest.raises(PlanError, match="the plan is complete"):
        ex.step("d")
    while ex.prefix:
        ex.undo()
    assert ex.valid_next() == ("a", "b", "c")
    with pytest.raises(PlanError, match="nothing to undo"):
        ex.undo()


def test_r_group_direction_is_fixed_by_the_first_child() -> None:
    m = parse("{a b c}")
    ex = m.executor()
    assert ex.valid_next() == ("a", "c")
    ex.step("c")
    assert ex.valid_next() == ("b",)
    ex.undo()
    ex.step("a")
    assert ex.valid_next() == ("b",)


def test_executor_with_prefix_and_repr() -> None:
    m = parse("<a b c>")
    ex = m.executor()
    ex.step("a")
    assert "1/3" in repr(ex)
    from templan import Executor

    assert Executor(m, ["a", "b"]).valid_next() == ("c",)


def test_one_action_model() -> None:
    ex = learn([["x"]]).executor()
    assert ex.valid_next() == ("x",)
    ex.step("x")
    assert ex.done and ex.valid_next() == ()


def test_empty_model_has_no_executor() -> None:
    from templan import TEM, TemplanError

    with pytest.raises(TemplanError, match="empty"):
        TEM().executor()


def test_a_bare_string_prefix_is_refused_not_split_into_characters() -> None:
    # Executor(m, "ab") ran the actions a and b, and a domain's planner("get_cup") said
    # "unknown action 'g'": the string was read one character per action (k20aud audit).
    from templan import DemoError, Executor, load_domain

    model = parse("<{a b} c>")
    with pytest.raises(DemoError, match=r"a prefix must be .* not a bare string.*\.split\(\)"):
        Executor(model, "ab")
    with pytest.raises(DemoError, match="not a bare string"):
        load_domain("tea").planner("get_cup")
    assert Executor(model, ["a", "b"]).valid_next() == ("c",)
    assert load_domain("tea").planner(("get_cup",)).prefix == ("get_cup",)
