"""Teaching sets relearn the model, at the size semantics.md predicts; no smaller set does."""

from __future__ import annotations

import pytest
from hypothesis import given

from templan import learn, parse
from templan._reference import ref_learn, ref_text
from templan.teach import simple_permutation, teaching_set_size

from strategies import all_models, models


def predicted_size(nested: object) -> int:
    """The rule of semantics.md, on the nested model."""
    if isinstance(nested, str):
        return 1
    kinds = []
    stack = [(nested, None)]
    three = False
    while stack:
        node, parent = stack.pop()
        if isinstance(node, str):
            continue
        kind, kids = node  # type: ignore[misc]
        kinds.append(kind)
        if kind == "u" and len(kids) == 3:
            three = True
        if kind == "r" and parent == "r":
            three = True
        stack.extend((k, kind) for k in kids)
    if set(kinds) <= {"s"}:
        return 1
    return 3 if three else 2


@given(models(max_actions=14))
def test_teaching_set_relearns_the_model(nested: object) -> None:
    model = parse(ref_text(nested))
    demos = model.teaching_set()
    assert learn(demos) == model
    assert len(demos) == predicted_size(nested) == teaching_set_size(model)
    assert all(model.accepts(d) for d in demos)


def _group_count(model: object) -> int:
    """Number of groups (common intervals of size >= 2) the model's demos share."""
    total = 0
    for g in model.groups():  # type: ignore[attr-defined]
        k = len(g.children)
        total += 1 if g.kind == "u" else k * (k - 1) // 2
    return total


def _brute_force_size(model: object) -> int:
    """Size of a smallest set of plans that learns `model`: 1, 2, or 3 for "more than two".

    Uses only the reference learner and direct interval counting.
    """
    plans = list(model.plans())  # type: ignore[attr-defined]
    if len(plans) == 1:
        return 1  # one plan: one demo (a single demo learns a model with one plan)
    # No single plan learns a model with several plans: a demo's model is one
    # s-group (test_one_demo_learns_one_plan).
    # Two plans learn the model iff they share no common interval beyond its
    # groups (both keep those) and get the kinds right: count the shared
    # intervals by brute force, and run the reference learner on the pairs
    # that pass.
    wanted = _group_count(model)
    n = len(plans[0])
    for a, p in enumerate(plans):
        reference = None
        for q in plans[a + 1 :]:
            pos = {x: i for i, x in enumerate(q)}
            shared = 0
            for i in range(n - 1):
                lo = hi = pos[p[i]]
                for j in range(i + 1, n):
                    v = pos[p[j]]
                    if v < lo:
                        lo = v
                    elif v > hi:
                        hi = v
                    if hi - lo == j - i:
                        shared += 1
            if shared == wanted:
                if reference is None:
                    reference = ref_text(ref_learn([p, *plans]))
                if ref_text(ref_learn([p, q])) == reference:
                    return 2
    return 3


def test_one_demo_learns_one_plan() -> None:
    from templan._reference import ref_plans

    for plan in [("a",), ("b", "a"), ("c", "a", "d", "b")]:
        assert ref_plans(ref_learn([plan])) == [plan]


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 6])
def test_teaching_sets_are_minimal_for_every_small_model(n: int, runslow: bool) -> None:
    """Brute force: for every model of up to 5 actions and every 10th of the 2,446 of 6
    (all of them with --runslow), the teaching set is as small as the smallest set of
    plans that learns the model."""
    every = 10 if n == 6 and not runslow else 1
    for i, nested in enumerate(all_models(n)):
        if i % every:
            continue
        model = parse(ref_text(nested))
        demos = model.teaching_set()
        assert learn(demos) == model, ref_text(nested)
        assert len(demos) == predicted_size(nested) == _brute_force_size(model), ref_text(nested)


def test_series_2_and_tester(tester_demos: list[list[str]]) -> None:
    m = parse("{[abc]<defg>{h<jk>l}}", compact=True)
    assert len(m.teaching_set()) == 3
    tester = learn(tester_demos)
    demos = tester.teaching_set()
    assert len(demos) == 3 and learn(demos) == tester


@pytest.mark.parametrize(
    ("text", "size"),
    [
        ("<a b c>", 1),
        ("x", 1),
        ("{a b}", 2),
        ("[a b c d]", 2),
        ("[a b c]", 3),
        ("{a {b c}}", 3),
        ("{a <b c>}", 2),
        ("<{a b} {c d}>", 2),
        ("[a b c d e f g]", 2),
    ],
)
def test_sizes(text: str, size: int) -> None:
    model = parse(text)
    assert len(model.teaching_set()) == size
    assert learn(model.teaching_set()) == model


def test_simple_permutations_have_no_inner_interval() -> None:
    for k in range(4, 80):
        p = simple_permutation(k)
        assert sorted(p) == list(range(k))
        for i in range(k):
            lo = hi = p[i]
            for j in range(i + 1, k):
                lo, hi = min(lo, p[j]), max(hi, p[j])
                if j - i < k - 1:
                    assert hi - lo != j - i, (k, p, i, j)
    with pytest.raises(ValueError):
        simple_permutation(3)
