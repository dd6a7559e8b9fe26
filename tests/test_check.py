"""accepts() and check() against the brute-force definitions."""

from __future__ import annotations

import itertools

import pytest
from hypothesis import given
from hypothesis import strategies as st

from templan import DemoError, PlanCheck, learn, parse
from templan._reference import ref_accepts, ref_actions, ref_text

from strategies import all_models, models


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5])
def test_accepts_equals_reference_on_every_permutation(n: int) -> None:
    for nested in all_models(n):
        model = parse(ref_text(nested))
        for plan in itertools.permutations(ref_actions(nested)):
            expected = ref_accepts(nested, plan)
            assert model.accepts(plan) == expected, (ref_text(nested), plan)
            assert bool(model.check(plan)) == expected, (ref_text(nested), plan)


@given(models(max_actions=9), st.randoms(use_true_random=False))
def test_accepts_equals_reference_on_random_plans(nested: object, rnd: object) -> None:
    model = parse(ref_text(nested))
    actions = ref_actions(nested)
    for _ in range(20):
        plan = actions[:]
        rnd.shuffle(plan)  # type: ignore[attr-defined]
        assert model.accepts(plan) == ref_accepts(nested, plan)
        result = model.check(plan)
        assert bool(result) == result.ok == ref_accepts(nested, plan)
        if not result:
            assert len(result.problems) == 1
            p = result.problems[0]
            # the first position where the plan leaves the model
            assert model.executor().is_valid(plan[0]) or p.position == 0
            ex = model.executor()
            for a in plan[: p.position]:
                ex.step(a)
            assert not ex.is_valid(plan[p.position])
            assert p.expected == ex.valid_next()


def test_series_1_check_reasons() -> None:
    m = parse("{<[a b c d] e f g> {h i j <k l>}}")
    ok = m.check(["d", "c", "b", "a", "e", "f", "g", "h", "i", "j", "k", "l"])
    assert ok and ok.ok and ok.problems == () and str(ok) == "OK"

    r = m.check(["a", "b", "c", "e", "d", "f", "g", "h", "i", "j", "k", "l"])
    (p,) = r.problems
    assert (p.position, p.action, p.reason, p.group) == (3, "e", "split apart", "[a b c d]")
    assert p.expected == ("d",)
    assert str(p) == "position 3: 'e' splits apart [a b c d] (expected 'd')"

    r = m.check(["a", "b", "c", "d", "f", "e", "g", "h", "i", "j", "k", "l"])
    (p,) = r.problems
    assert (p.position, p.action, p.reason) == (4, "f", "out of order")
    assert p.group == "<[a b c d] e f g>"

    r = m.check(["a", "b", "c", "d", "e", "f", "g", "h", "i", "j", "l", "k"])
    (p,) = r.problems
    assert (p.position, p.action, p.reason, p.group) == (10, "l", "not reversible", "<k l>")
    assert "which is not reversible" in str(p)

    r = m.check(["a", "b", "c", "d", "e", "f", "g", "i", "h", "j", "k", "l"])
    (p,) = r.problems
    assert (p.position, p.action, p.reason, p.group) == (7, "i", "out of order", "{h i j <k l>}")


def test_check_reports_every_unknown_repeated_and_missing_action() -> None:
    m = parse("<a b c d>")
    r = m.check(["a", "x", "b", "a", "y"])
    reasons = [(p.position, p.action, p.reason) for p in r.problems]
    assert reasons == [
        (1, "x", "unknown action"),
        (3, "a", "repeated"),
        (4, "y", "unknown action"),
        (None, "c", "missing"),
        (None, "d", "missing"),
    ]
    assert "first at position 0" in str(r.problems[1])
    assert str(r.problems[3]) == "missing action 'c'"
    assert not m.accepts(["a", "x", "b", "a", "y"])


def test_check_non_string_actions() -> None:
    m = parse("<a b>")
    r = m.check(["a", 5])  # type: ignore[list-item]
    assert r.problems[0].reason == "unknown action" and r.problems[0].action == "5"
    assert not m.accepts(["a", 5])  # type: ignore[list-item]
    assert not m.accepts([["a"], "b"])  # type: ignore[list-item]


def test_bare_string_plan_is_refused() -> None:
    m = parse("<a b>")
    with pytest.raises(DemoError, match=r"bare string.*split"):
        m.accepts("ab")
    with pytest.raises(DemoError, match="bare string"):
        m.check("ab")


def test_long_groups_are_abbreviated() -> None:
    names = [f"x{i}" for i in range(30)]
    m = parse("<[" + " ".join(names[:20]) + "] " + " ".join(names[20:]) + ">")
    plan = names[:5] + [names[20]] + names[5:20] + names[21:]
    (p,) = m.check(plan).problems
    assert p.reason == "split apart"
    assert p.group == "[x0 x1 x2 ... x18 x19] (20 actions)"


def test_plan_check_to_dict() -> None:
    r = parse("<a b>").check(["b", "a"])
    d = r.to_dict()
    assert d["ok"] is False and d["problems"][0]["reason"] == "not reversible"
    assert isinstance(r, PlanCheck)


def test_one_action_model() -> None:
    m = learn([["solo"]])
    assert m.accepts(["solo"]) and not m.accepts([]) and not m.accepts(["solo", "solo"])
    assert m.check(["solo"]).ok


def test_one_typo_is_one_message() -> None:
    m = parse("<get_knife [cut_bread spread_butter] serve>")
    typo = ["get_knfe", "cut_bread", "spread_butter", "serve"]
    assert str(m.check(typo)) == "position 0: unknown action 'get_knfe' (did you mean 'get_knife'?)"
    unknown, missing = m.check(typo).problems  # the API still lists both facts
    assert (unknown.position, unknown.action, unknown.reason) == (0, "get_knfe", "unknown action")
    assert unknown.expected == ("get_knife",)
    assert (missing.position, missing.action, missing.reason) == (None, "get_knife", "missing")
    # two typos, each with its own suggestion; one stand-in that is not close but the only one
    two = m.check(["get_knfe", "cut_bred", "x", "serve"])
    assert [p.detail for p in two.problems if p.reason == "unknown action"] == [
        "did you mean 'get_knife'?",
        "did you mean 'cut_bread'?",
        "did you mean 'spread_butter'?",
    ]
    assert str(two).count("\n") == 2
    # a plan written without spaces: one message, not thirteen
    series = parse("{<[a b c d] e f g> {h i j <k l>}}")
    together = series.check(["abcdefghijkl"])
    assert str(together) == (
        "position 0: unknown action 'abcdefghijkl' "
        "(12 actions written together? separate them with spaces)"
    )
    assert together.problems[0].expected == tuple("abcdefghijkl")
    # missing actions no unknown one accounts for: one line
    assert str(series.check(list("abcdefgh"))) == "missing 4 actions: 'i', 'j', 'k', 'l'"
    many = str(series.check(["a", "b"]))
    assert many == "missing 10 actions: 'c', 'd', 'e', 'f', 'g', 'h', 'i', 'j', ..."
    assert len(series.check(["a", "b"]).problems) == 10  # the API still lists each


def test_suggestions_against_brute_force() -> None:
    """Each unknown name stands for at most one missing action; str() lists the rest once."""
    import random

    rng = random.Random(7)
    m = parse("[alpha beta gamma delta]")
    for _ in range(200):
        plan = rng.sample(list(m.actions), 4)
        for i in rng.sample(range(4), rng.randint(1, 2)):
            plan[i] = plan[i][:-1] + rng.choice("xyz") if rng.random() < 0.7 else "zzz" + str(i)
        result = m.check(plan)
        absent = sorted(set(m.actions) - set(plan))
        assert sorted(p.action for p in result.problems if p.reason == "missing") == absent
        meant = [a for p in result.problems if p.reason == "unknown action" for a in p.expected]
        assert len(set(meant)) == len(meant) and set(meant) <= set(absent)
        for p in result.problems:
            if p.expected:
                assert p.detail == f"did you mean {p.expected[0]!r}?"
        text = str(result)
        for a in absent:  # each absent action is named exactly once in the text
            assert text.count(repr(a)) == 1, text
