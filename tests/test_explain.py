"""templan.explain: plain-English constraints and model diffs, on the thesis' examples."""

from __future__ import annotations

import itertools
import math
import re
import sys

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_deep import chain_text
from test_draw import TEA, FakeDomain, example1, series1, series2, tea_domain

import templan
import templan.explain
from templan import TEM, TemplanError, UnknownActionError, learn, parse
from templan._reference import ref_common_intervals, ref_text
from templan.explain import GroupChange, ModelDiff, diff, explain, plan_count_text

from strategies import models, random_model

# -- explain ---------------------------------------------------------------------

SERIES1_TEXT = """\
12 actions in 5 groups (2 in order, 2 reversible, 1 in any order); 96 valid plans.
- (7 actions: a … g) and (5 actions: h … l) happen in this order; the whole task can also run \
backwards
- (4 actions: a … d), e, f and g always happen together, in this order
- a, b, c and d always happen together, in any order
- h, i, j and (k l) always happen together, in this order; this block can also run backwards
- k and l always happen together, in this order
"""

SERIES2_TEXT = """\
11 actions in 5 groups (2 in order, 2 reversible, 1 in any order); 24 valid plans.
- (a b c), (4 actions: d … g) and (4 actions: h … l) happen in this order; the whole task can \
also run backwards
- a, b and c always happen together, in any order
- d, e, f and g always happen together, in this order
- h, (j k) and l always happen together, in this order; this block can also run backwards
- j and k always happen together, in this order
"""

EXAMPLE1_BEFORE_TEXT = """\
15 actions in 5 groups (2 in order, 2 reversible, 1 in any order); 24 valid plans.
- (5 actions: a … e), (f g h) and (7 actions: i … o) happen in this order
- a, b, c, d and e always happen together, in this order; this block can also run backwards
- f, g and h always happen together, in any order
- (4 actions: i … l), m, n and o always happen together, in this order; this block can also run \
backwards
- i, j, k and l always happen together, in this order
"""

EXAMPLE1_AFTER_TEXT = """\
15 actions in 8 groups (1 in order, 5 reversible, 2 in any order); 23,040 valid plans.
- (8 actions: a … h) and (7 actions: i … o) happen in this order; the whole task can also run \
backwards
- these 5 subtasks always happen together and can be done in any order: a, (4 actions: b … e), \
f, g and h
- (b c d) and e always happen together, in this order; this block can also run backwards
- b, c and d always happen together, in this order; this block can also run backwards
- (5 actions: i … m), n and o always happen together, in this order; this block can also run \
backwards
- (i j), (k l) and m always happen together, in any order
- i and j always happen together, in this order; this block can also run backwards
- k and l always happen together, in this order
"""


def test_explain_thesis_examples() -> None:
    before, after = example1()
    assert explain(series1()) == SERIES1_TEXT
    assert explain(series2()) == SERIES2_TEXT
    assert explain(before) == EXAMPLE1_BEFORE_TEXT
    assert explain(after) == EXAMPLE1_AFTER_TEXT
    assert series1().explain() == SERIES1_TEXT


def test_explain_names_groups_by_their_actions() -> None:
    model = parse("<<pickup_cup place_cup> [a b c d e f g] {x y z}>")
    text = model.explain()
    assert "pickup_cup, place_cup, (7 actions: a … g) and (x y z) happen in this order" in text
    assert "these 7 subtasks always happen together and can be done in any order" in text
    assert (
        "x, y and z always happen together, in this order; this block can also run backwards"
        in (text)
    )
    assert "pickup_cup and place_cup always happen together, in this order" in explain(
        parse("[<pickup_cup place_cup> pour wipe]")
    )
    assert explain(parse("[a b c d e f g]")).splitlines()[1] == (
        "- these 7 subtasks can be done in any order: a, b, c, d, … and g"
    )


def test_explain_abbreviates_long_groups() -> None:
    names = [f"step{i}" for i in range(30)]
    text = explain(parse("<" + " ".join(names) + ">"), max_items=5)
    assert text.splitlines()[1] == (
        "- these 30 subtasks happen in this order: step0, step1, step2, … and step29"
    )
    assert explain(parse("<a b c d>"), max_items=3).splitlines()[1] == (
        "- these 4 subtasks happen in this order: a, … and d"
    )
    with pytest.raises(ValueError, match="max_items must be at least 3"):
        explain(series1(), max_items=2)


def test_explain_single_action_and_tester(tester_demos: list[list[str]]) -> None:
    assert explain(parse("solo")) == "1 action in 0 groups; 1 valid plan.\n"
    text = explain(learn(tester_demos))
    lines = text.splitlines()
    assert lines[0] == (
        "125 actions in 67 groups (18 in order, 23 reversible, 26 in any order); "
        "about 4.4 × 10^31 valid plans."  # noqa: RUF001
    )
    assert len(lines) == 1 + 67
    assert lines[1].startswith("- these 6 subtasks can be done in any order: ")


@given(models(max_actions=9))
@settings(max_examples=60)
def test_explain_one_line_per_group_and_the_count(shape: object) -> None:
    model = parse(ref_text(shape))
    lines = explain(model).splitlines()
    groups = list(model.groups())
    assert len(lines) == 1 + len(groups)
    count = model.count()
    assert f"; {count:,} valid plan" in lines[0]
    for line, group in zip(lines[1:], groups):
        kind = group.kind
        assert ("in any order" in line) == (kind == "u")
        assert ("backwards" in line) == (kind == "r")
        for child in group.children:
            if child.is_leaf:
                assert re.search(rf"(^- |[ (]){re.escape(child.name)}\b", line)  # type: ignore[arg-type]


def test_plan_count_text() -> None:
    assert plan_count_text(0) == "0 valid plans"
    assert plan_count_text(1) == "1 valid plan"
    assert plan_count_text(10**30) == f"{10**30:,} valid plans"
    for exponent in (40, 100, 30102):
        text = plan_count_text(7 * 10**exponent)
        assert text == f"about 7.0 × 10^{exponent} valid plans"  # noqa: RUF001
    big = 2**99_999
    expected = math.floor(99_999 * math.log10(2))
    assert plan_count_text(big).endswith(f" × 10^{expected} valid plans")  # noqa: RUF001
    assert plan_count_text(10**50 - 1) == "about 1.0 × 10^50 valid plans"  # noqa: RUF001


def test_explain_errors() -> None:
    with pytest.raises(TemplanError, match="empty"):
        explain(TEM())
    with pytest.raises(TypeError, match=r"explain\(\) needs a templan\.TEM"):
        explain("<a b>")
    with pytest.raises(UnknownActionError, match="'zz'"):
        explain(FakeDomain(series1(), [("a", "zz")]))


def test_module_is_callable() -> None:
    assert templan.explain(series1()) == SERIES1_TEXT
    assert sys.modules["templan.explain"](series2()) == SERIES2_TEXT


# -- explain with a domain -------------------------------------------------------


def test_explain_domain_precedences() -> None:
    text = explain(tea_domain())
    assert text == (
        "4 actions in 2 groups (1 reversible, 1 in any order); 12 valid plans.\n"
        "- boil, cup and (pour milk) can be done in any order\n"
        "- pour and milk always happen together, in this order; this block can also run "
        "backwards\n"
        "Preconditions (3):\n"
        "- pour only after boil: in the whole task, boil must come before (pour milk); on its "
        "own this removes half of the plans (6 of 12)\n"
        "- pour only after cup: in the whole task, cup must come before (pour milk); on its own "
        "this removes half of the plans (6 of 12)\n"
        "- milk only after pour: (pour milk) may only run forwards; on its own this removes half "
        "of the plans (6 of 12)\n"
        "With the preconditions: 2 valid plans (the model alone allows 12).\n"
    )
    assert "milk" in TEA


def test_explain_precedence_cases() -> None:
    model = parse("<a {b c} [d e f]>")
    text = explain(FakeDomain(model, [("a", "b"), ("d", "a"), ("c", "b"), ("e", "f"), ("d", "d")]))
    lines = text.splitlines()
    assert lines[4:] == [
        "Preconditions (5):",
        "- b only after a: always true: the model already orders the whole task this way",
        "- a only after d: contradicts the model, where a comes before (d e f) in the whole "
        "task; it removes all 12 plans",
        "- b only after c: (b c) may only run backwards; on its own this removes half of the "
        "plans (6 of 12)",
        "- f only after e: in (d e f), e must come before f; on its own this removes half of "
        "the plans (6 of 12)",
        "- d only after d: an action cannot come after itself, so no plan is valid",
    ]


def test_explain_state_preconditions() -> None:
    from templan.domain import load_domain

    domain = load_domain(
        """
name: tea
initial: [hand_empty]
actions:
  boil: {}
  take_cup: {requires: [hand_empty], adds: [holding_cup], deletes: [hand_empty]}
  place_cup: {requires: [holding_cup], adds: [hand_empty, cup_placed], deletes: [holding_cup]}
  pour: {after: [boil], requires: [cup_placed, kettle_hot]}
model: "[boil <take_cup place_cup> pour]"
"""
    )
    lines = explain(domain).splitlines()
    start = lines.index("State preconditions (3):")
    assert lines[start + 1 :] == [
        "- take_cup requires hand_empty (made true by the start and place_cup)",
        "- place_cup requires holding_cup (made true by take_cup)",
        "- pour requires cup_placed (made true by place_cup) and kettle_hot (made true by "
        "nothing: it can never run)",
        f"With the preconditions: {domain.count()} valid plans (the model alone allows 6).",
    ]


# -- diff ------------------------------------------------------------------------

EXAMPLE1_DIFF = """\
3 gone, 6 new, 1 changed; 24 valid plans before, 23,040 valid plans after.
- gone: r-group {a b c d e}
- gone: u-group [f g h]
- gone: s-group <i j k l>
+ new u-group [a {{b c d} e} f g h]
+ new r-group {{b c d} e}
+ new r-group {b c d}
+ new u-group [{i j} <k l> m]
+ new r-group {i j}
+ new s-group <k l>
~ {[a {{b c d} e} f g h] {[{i j} <k l> m] n o}} was an s-group, now an r-group: it can now \
also run backwards
"""


def test_diff_thesis_example1() -> None:
    """Chapter 4, Example 1: T_i and T_{i+1} after the demo onklmjifhagebcd."""
    before, after = example1()
    assert after == parse("{{on[<kl>m{ji}]}[fhag{e{bcd}}]}", compact=True)
    change = diff(before, after)
    assert str(change) == EXAMPLE1_DIFF
    assert change.text() == EXAMPLE1_DIFF
    assert before.diff(after).text() == EXAMPLE1_DIFF
    assert repr(change) == "<ModelDiff: 3 removed, 6 added, 1 changed>"
    assert bool(change) and len(change) == 10
    assert [c.change for c in change] == ["removed"] * 3 + ["added"] * 6 + ["kind"]
    kind = change.changed[0]
    assert (kind.kind_before, kind.kind_after, kind.size) == ("s", "r", 15)
    assert change.removed[0].actions == tuple("abcde")
    assert change.added[0].kind_before is None and change.added[0].kind_after == "u"
    assert change.removed[0].after is None and change.removed[0].kind_after is None
    assert repr(change.added[-1]) == "<GroupChange added 'new s-group <k l>'>"
    back = diff(after, before)
    assert [len(back.removed), len(back.added), len(back.changed)] == [6, 3, 1]
    assert str(back.changed[0]).endswith(
        "was an r-group, now an s-group: it now runs in one order only"
    )


def test_diff_series_and_demos() -> None:
    """Learning Series 1 demo by demo: every step's diff."""
    demos = [list(d) for d in ["abcdefghijkl", "bdacefgkljih", "kljihabdcefg"]]
    first = learn(demos[:1])
    second = learn(demos[:2])
    third = learn(demos)
    assert str(diff(first, second)) == (
        "3 new; 1 valid plan before, 48 valid plans after.\n"
        "+ new u-group [a b c d]\n"
        "+ new r-group {h i j <k l>}\n"
        "+ new s-group <k l>\n"
    )
    assert str(diff(second, third)) == (
        "1 new, 1 changed; 48 valid plans before, 96 valid plans after.\n"
        "+ new s-group <[a b c d] e f g>\n"
        "~ {<[a b c d] e f g> {h i j <k l>}} was an s-group, now an r-group: it can now also "
        "run backwards\n"
    )
    same = diff(third, series1())
    assert not same and len(same) == 0
    assert str(same) == "no difference: both models allow 96 valid plans\n"
    assert not diff(series2(), series2().copy())


def test_diff_order_and_kind_changes() -> None:
    change = diff(parse("<a b c>"), parse("<c b a>"))
    assert [c.change for c in change] == ["order"]
    assert str(change.changed[0]) == "~ <c b a> keeps its parts in a new order (was <a b c>)"
    assert [c.change for c in diff(parse("{a b c}"), parse("{a c b}"))] == ["order"]
    assert not diff(parse("{a b c}"), parse("{c b a}"))  # reversed r-group: the same model
    assert not diff(parse("[a b c d]"), parse("[d b a c]"))
    to_u = diff(parse("<a b c d>"), parse("[b d a c]"))
    assert str(to_u.changed[0]) == (
        "~ [b d a c] was an s-group, now a u-group: its parts can now come in any order"
    )


def test_diff_needs_the_same_actions() -> None:
    with pytest.raises(UnknownActionError, match=r"'x'.*only the second model has it"):
        diff(parse("<a b c>"), parse("<a b x>"))
    with pytest.raises(UnknownActionError, match=r"'c'.*only the first model has it"):
        diff(parse("<a b c>"), parse("<a b>"))
    with pytest.raises(TemplanError, match="empty"):
        diff(TEM(), parse("<a b>"))
    with pytest.raises(TypeError, match=r"diff\(\) needs"):
        diff(parse("<a b>"), "<a b>")


def groups_as_sets(model: TEM) -> dict[frozenset[str], str]:
    return {frozenset(g.actions): g.kind for g in model.groups()}


@given(st.integers(1, 7), st.integers(0, 2**32 - 1), st.integers(0, 2**32 - 1))
@settings(max_examples=150)
def test_diff_against_sets_of_groups(n: int, seed1: int, seed2: int) -> None:
    """Added/removed are the set differences of the groups; no change iff equal models."""
    import random

    a = parse(ref_text(random_model(random.Random(seed1), n)))
    b_shape = random_model(random.Random(seed2), n)
    b = parse(ref_text(b_shape))
    change = diff(a, b)
    ga, gb = groups_as_sets(a), groups_as_sets(b)
    assert {frozenset(c.actions) for c in change.added} == set(gb) - set(ga)
    assert {frozenset(c.actions) for c in change.removed} == set(ga) - set(gb)
    kinds = {frozenset(c.actions) for c in change.changed if c.change == "kind"}
    assert kinds == {g for g in set(ga) & set(gb) if ga[g] != gb[g]}
    assert bool(change) == (a != b)
    assert (not diff(b, a)) == (not change)


def test_diff_after_adding_demos_matches_common_intervals() -> None:
    """Before/after a new demo, on every pair of small demo sets: the oracle agrees."""
    actions = "abcd"
    perms = ["".join(p) for p in itertools.permutations(actions)]
    for first, second in itertools.combinations(perms[:12], 2):
        old = learn([list(first)])
        new = learn([list(first), list(second)])
        strong = ref_common_intervals([first, second])
        change = diff(old, new)
        assert {frozenset(c.actions) for c in change.added} <= {frozenset(g) for g in strong}
        assert bool(change) == (old != new)


def test_diff_changes_are_typed() -> None:
    change = diff(*example1())
    assert isinstance(change, ModelDiff)
    assert all(isinstance(c, GroupChange) for c in change)
    assert all(c.node is (c.after or c.before) for c in change)


# -- depth -----------------------------------------------------------------------


def test_deep_chain_explain_and_diff(deep: int) -> None:
    """A deep chain (10,000; 100,000 with --runslow) at the default recursion limit."""
    n = deep
    assert sys.getrecursionlimit() * 10 <= n
    chain = parse(chain_text(n))
    text = explain(chain)
    lines = text.splitlines()
    assert len(lines) == n
    assert lines[0].startswith(f"{n} actions in {n - 1} groups")
    log = (n - 1) * math.log10(2)  # 2^(n-1) valid plans, shown as "about m.m x 10^e"
    exponent = math.floor(log) + (round(10 ** (log - math.floor(log)), 1) >= 10)
    assert f"× 10^{exponent} valid plans" in lines[0]  # noqa: RUF001
    last = f"- a{n - 2} and a{n - 1} always happen together, in this order; "
    assert lines[-1] == last + "this block can also run backwards"
    assert not diff(chain, chain.copy())
    mixed = parse(chain_text(n, kinds="sr"))
    change = diff(chain, mixed)
    assert len(change.changed) == n // 2 and not change.added and not change.removed
    assert str(change).count("\n") == 1 + n // 2
