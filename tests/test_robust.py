"""templan.robust: floating and optional actions, mistaken demos, variants, partial demos."""

from __future__ import annotations

import copy
import itertools
import json
import math
import pickle
import random
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import templan
from templan import (
    DemoError,
    ModelFormatError,
    PlanError,
    TemplanError,
    UnknownActionError,
    learn,
    parse,
)
from templan._reference import ref_text
from templan._tree import U
from templan.orders import count_tree
from templan.robust import (
    RobustTEM,
    check_prefix,
    diagnose_demos,
    learn_partial,
    learn_robust,
    learn_variants,
    report_dict,
    report_text,
)
from templan.robust._detect import chance_bound, p_value, restored_bits

from strategies import all_models, models, models_with_demos, random_model

# -- helpers ----------------------------------------------------------------------------


def group_sets(core: templan.TEM) -> list[tuple[str, ...]]:
    """Every group of `core`: nodes and runs of 2..k-1 children of linear nodes."""
    t = core._tree
    out = []
    for v in t.preorder:
        kids = t.children[v]
        out.append(t.names[t.start[v] : t.end[v] + 1])
        if t.kind[v] != U:
            for i in range(len(kids)):
                for j in range(i + 1, len(kids)):
                    if j - i + 1 < len(kids):
                        out.append(t.names[t.start[kids[i]] : t.end[kids[j]] + 1])
    return out


def brute_accepts(m: RobustTEM, plan: tuple[str, ...]) -> bool:
    """The definition of a valid plan, directly."""
    core = set(m.core.actions)
    if len(set(plan)) != len(plan) or not set(plan) <= set(m.actions):
        return False
    cp = [a for a in plan if a in core]
    if len(cp) != len(core) or not m.core.accepts(cp):
        return False
    for f in m.floating:
        if f not in plan:
            return False
    for f in m.floating + m.optional:
        if f in plan and m.scope(f) is not None:
            slot = sum(1 for a in plan[: plan.index(f)] if a in core)
            ps = [cp.index(a) for a in m.scope(f)]
            if not min(ps) < slot <= max(ps):
                return False
    return True


def brute_plans(m: RobustTEM) -> set[tuple[str, ...]]:
    base = list(m.core.actions) + list(m.floating)
    out = set()
    for r in range(len(m.optional) + 1):
        for sub in itertools.combinations(m.optional, r):
            for p in itertools.permutations(base + list(sub)):
                if brute_accepts(m, p):
                    out.add(p)
    return out


@st.composite
def robust_models(draw: st.DrawFn, max_core: int = 4, max_free: int = 3) -> RobustTEM:
    """A small core with floating/optional actions in random scopes."""
    core = parse(ref_text(draw(models(max_actions=max_core))))
    groups = group_sets(core)
    floating: dict[str, object] = {}
    optional: dict[str, object] = {}
    for i in range(draw(st.integers(0, max_free))):
        scope = None
        if groups and draw(st.booleans()):
            scope = list(draw(st.sampled_from(groups)))
        (floating if draw(st.booleans()) else optional)[f"x{i}"] = scope
    try:
        return RobustTEM(core, floating=floating, optional=optional)  # type: ignore[arg-type]
    except ModelFormatError as err:
        assert "overlap" in str(err)
        assume(False)
        raise


def inject(demos: list[list[str]], rng: random.Random, name: str = "X") -> list[list[str]]:
    out = []
    for d in demos:
        d = list(d)
        d.insert(rng.randint(0, len(d)), name)
        out.append(d)
    return out


def swap_mistake(demo: list[str], model: templan.TEM, rng: random.Random) -> list[str]:
    while True:
        d = list(demo)
        i, j = rng.sample(range(len(d)), 2)
        d[i], d[j] = d[j], d[i]
        if not model.accepts(d):
            return d


# -- RobustTEM: the model with free actions, against brute force ---------------------------


@settings(max_examples=150)
@given(robust_models())
def test_count_plans_accepts_equal_brute_force(m: RobustTEM) -> None:
    expected = brute_plans(m)
    plans = list(m.plans())
    assert len(plans) == len(set(plans))
    assert set(plans) == expected
    assert m.count() == len(expected)
    for p in expected:
        assert m.accepts(p) and m.check(p).ok
    actions = list(m.actions)
    for p in itertools.islice(itertools.permutations(actions), 200):
        assert m.accepts(p) == (p in expected)


@settings(max_examples=80)
@given(robust_models(max_core=4, max_free=2))
def test_executor_valid_next_is_exactly_what_can_be_completed(m: RobustTEM) -> None:
    plans = brute_plans(m)
    prefixes = {p[:k] for p in plans for k in range(len(p) + 1)}
    for prefix in prefixes:
        ex = m.executor()
        for a in prefix:
            ex.step(a)
        expected = {
            p[len(prefix)] for p in plans if p[: len(prefix)] == prefix and len(p) > len(prefix)
        }
        assert set(ex.valid_next()) == expected, (str(m), prefix)
        assert ex.done == (prefix in plans)
        for a in m.actions:
            assert ex.is_valid(a) == (a in expected)
        result = check_prefix(m, list(prefix))
        assert result.ok
        assert result.completions == sum(1 for p in plans if p[: len(prefix)] == prefix)


@settings(max_examples=60)
@given(robust_models(max_core=4, max_free=2), st.integers(0, 2**32 - 1))
def test_check_reports_the_first_position_without_completion(m: RobustTEM, seed: int) -> None:
    plans = brute_plans(m)
    rng = random.Random(seed)
    actions = list(m.core.actions) + list(m.floating)
    for _ in range(10):
        p = tuple(rng.sample(actions, len(actions)))
        result = m.check(p)
        assert result.ok == (p in plans)
        if not result.ok:
            first_bad = next(
                k for k in range(len(p) + 1) if not any(q[: k + 1] == p[: k + 1] for q in plans)
            )
            assert result.problems[0].position == first_bad
            assert str(result.problems[0]).startswith(f"position {first_bad}:")


def test_sample_is_uniform_with_optional_and_nested_scopes() -> None:
    core = parse("<a [b c d] e>")
    m = RobustTEM(core, floating={"x": ["b", "c", "d"]}, optional={"y": None, "z": ["b", "c", "d"]})
    plans = brute_plans(m)
    assert m.count() == len(plans)
    rng = random.Random(1)
    draws = 40 * len(plans)
    seen = Counter(m.sample(rng) for _ in range(draws))
    assert set(seen) <= plans
    assert len(seen) == len(plans)  # every plan turns up
    assert max(seen.values()) < 3 * draws / len(plans)


def test_count_is_the_product_of_places() -> None:
    # a floater anywhere in n core actions has n + 1 places; the next one n + 2
    assert RobustTEM(parse("<a b c>"), floating=["x"]).count() == 4
    assert RobustTEM(parse("<a b c>"), floating=["x", "y"]).count() == 4 * 5
    # strictly inside a group of m actions: m - 1 places, times the core's count
    assert RobustTEM(parse("[a b c]"), floating={"x": ["a", "b", "c"]}).count() == 6 * 2
    # nested scopes: the inner one is placed first and widens the outer one
    m = RobustTEM(parse("<a {b c} d>"), floating={"x": ["b", "c"], "y": ["a", "b", "c", "d"]})
    assert m.count() == 2 * 1 * (4 + 1 - 1)
    # optional: absent, or one of its places
    assert RobustTEM(parse("<a b>"), optional=["x"]).count() == 1 + 3


def test_str_repr_equality_and_serialisation() -> None:
    m = RobustTEM(parse("<a {b c} d>"), floating={"x": ["b", "c"]}, optional={"y": None})
    assert str(m) == "<a {b c} d> + floating x inside {b c} + optional y anywhere"
    again = eval(repr(m), {"templan": templan})
    assert again == m and hash(again) == hash(m)
    assert RobustTEM.from_dict(json.loads(json.dumps(m.to_dict()))) == m
    plain = RobustTEM(parse("<a b>"))
    assert plain == parse("<a b>") and parse("<a b>") == plain
    assert hash(plain) == hash(parse("<a b>"))
    assert m != RobustTEM(parse("<a {b c} d>"), floating={"x": None}, optional={"y": None})
    assert m.scope("x") == ("b", "c") and m.scope("y") is None
    assert m.copy() == m
    assert RobustTEM.from_json(m.to_json()) == m
    assert pickle.loads(pickle.dumps(m)) == m and copy.deepcopy(m) == m
    assert m.notation(compact=True) == "<a{bc}d> + floating x inside {b c} + optional y anywhere"
    with pytest.raises(ModelFormatError, match="not JSON"):
        RobustTEM.from_json("{")
    with pytest.raises(ModelFormatError, match="format"):
        RobustTEM.from_dict({"format": "templan"})


def test_scope_may_be_a_run_of_children_of_a_linear_group() -> None:
    m = RobustTEM(parse("<a b c d>"), optional={"x": ["b", "c"]})
    assert str(m) == "<a b c d> + optional x inside <b c>"
    assert m.accepts("a b x c d".split()) and not m.accepts("a x b c d".split())


@pytest.mark.parametrize(
    ("floating", "error", "match"),
    [
        ({"a": None}, ModelFormatError, "is a core action"),
        ({"x": ["a", "d"]}, ModelFormatError, "not a group"),
        ({"x": ["a"]}, ModelFormatError, "two or more"),
        ({"x": ["a", "q"]}, UnknownActionError, "unknown action 'q'"),
        ({"x": "ab"}, ModelFormatError, "bare string"),
        ("x", ModelFormatError, "bare string"),
        ({"": None}, ModelFormatError, "non-empty"),
    ],
)
def test_constructor_errors(floating: object, error: type[Exception], match: str) -> None:
    with pytest.raises(error, match=match):
        RobustTEM(parse("<a {b c} d>"), floating=floating)  # type: ignore[arg-type]


def test_constructor_rejects_overlapping_and_repeated_scopes() -> None:
    core = parse("<a b c d>")
    with pytest.raises(ModelFormatError, match="overlap"):
        RobustTEM(core, floating={"x": ["a", "b", "c"]}, optional={"y": ["b", "c", "d"]})
    with pytest.raises(ModelFormatError, match="listed twice"):
        RobustTEM(core, floating=["x"], optional=["x"])
    with pytest.raises(TemplanError, match="empty"):
        RobustTEM(templan.TEM())


def test_executor_errors_undo_and_copy() -> None:
    m = RobustTEM(parse("<a [b c d] e>"), floating={"x": ["b", "c", "d"]})
    ex = m.executor()
    with pytest.raises(PlanError, match=r"position 0: 'x' is not valid here: outside its scope"):
        ex.step("x")
    with pytest.raises(UnknownActionError, match="did you mean"):
        ex.step("bb")
    ex.step("a").step("b").step("c")
    with pytest.raises(PlanError, match="closes a scope early"):
        ex.step("d")
    other = ex.copy()
    ex.step("x")
    assert other.valid_next() == ("x",) and ex.valid_next() == ("d",)
    assert ex.undo() == "x" and ex.undo() == "c"
    assert ex.prefix == ("a", "b")
    with pytest.raises(PlanError, match="nothing to undo"):
        m.executor().undo()
    assert not m.accepts("a b c d e".split())  # x is missing
    assert str(m.check("a b c d e".split())) == "missing action 'x'"
    assert "unknown action 'q'" in str(m.check("a b c d e x q".split()))
    with pytest.raises(DemoError, match="bare string"):
        m.accepts("a b c")


# -- check_prefix --------------------------------------------------------------------------


@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_check_prefix_against_every_prefix_of_every_model(n: int) -> None:
    for nested in all_models(n):
        m = parse(ref_text(nested))
        plans = set(m.plans())
        for r in range(n + 1):
            for prefix in itertools.permutations(m.actions, r):
                result = m.check_prefix(list(prefix))
                ext = [p for p in plans if p[:r] == prefix]
                assert result.ok == bool(ext)
                assert result.completions == len(ext)
                if ext:
                    assert set(result.valid_next) == {p[r] for p in ext if len(p) > r}
                    assert result.complete == (r == n)
                    assert len(result.remaining) == n - r
                else:
                    assert result.problems and result.valid_length < r


def test_check_prefix_says_where_it_leaves_the_model() -> None:
    m = parse("<[a b c] {d e}>")
    r = m.check_prefix(["b", "a"])
    assert r.open_groups == ("<[a b c] {d e}>", "[a b c]")
    assert r.remaining == ("c", "d", "e") and r.completions == 2
    r = m.check_prefix(["a", "d"])
    assert not r and r.valid_length == 1
    assert str(r) == "position 1: 'd' splits apart [a b c] (expected 'b', 'c')"
    r = m.check_prefix(["a", "q", "a"])
    assert [p.reason for p in r.problems] == ["unknown action", "repeated"]
    assert [p.position for p in r.problems] == [1, 2]
    assert str(m.check_prefix(list("bacde"))) == "complete plan"
    assert m.check_prefix([]).completions == m.count()
    with pytest.raises(DemoError, match="bare string"):
        m.check_prefix("ab")
    with pytest.raises(TemplanError, match="empty"):
        templan.TEM().check_prefix([])
    assert json.dumps(r.to_dict())


# -- floating actions: no floaters on clean data -------------------------------------------

SERIES_1 = ["abcdefghijkl", "bdacefgkljih", "kljihabdcefg"]
SERIES_2 = ["abcdefghjkl", "hjkldefgbac", "ljkhdefgbca"]


def thesis_examples() -> dict[str, list[str]]:
    ch3 = ["".join(p) for p in parse("{{ab}<cd>}", compact=True).plans()]
    t_i = parse("<{abcde}[fgh]{<ijkl>mno}>", compact=True)
    ch4 = ["".join(d) for d in t_i.teaching_set()]
    return {
        "series 1": SERIES_1,
        "series 2": SERIES_2,
        "chapter 3": ch3,
        "chapter 4": [*ch4, "onklmjifhagebcd"],
        "chapter 4 as printed": [*ch4, "onklmjifhagbcde"],
        "[abcd]": ["abcd", "bdac"],
        "{a{bc}}": ["abc", "cba", "acb"],
        "[abc]": ["abc", "acb", "bac"],
    }


@pytest.mark.parametrize("name", [x for x in thesis_examples() if x != "chapter 4 as printed"])
def test_auto_finds_no_floater_in_the_thesis_examples(name: str) -> None:
    demos = [list(d) for d in thesis_examples()[name]]
    model = learn(demos, floating="auto")
    assert model.floating == ()
    assert model == learn(demos)
    assert model.core == learn(demos)


def test_auto_finds_no_floater_in_tester(tester_demos: list[list[str]]) -> None:
    model = learn(tester_demos, floating="auto")
    assert model.floating == () and model == learn(tester_demos)


@given(models_with_demos(max_actions=9, max_demos=6))
def test_auto_finds_no_floater_in_demos_of_random_models(
    case: tuple[object, list[tuple[str, ...]]],
) -> None:
    _, demos = case
    model = learn(demos, floating="auto")
    assert model.floating == ()
    assert model == learn(demos)  # exactly the plain model


@settings(max_examples=60)
@given(models(min_actions=3, max_actions=14))
def test_auto_finds_no_floater_in_teaching_sets(nested: object) -> None:
    demos = parse(ref_text(nested)).teaching_set()
    assert learn(demos, floating="auto").floating == ()


@pytest.mark.parametrize("n", [3, 4, 5])
def test_no_floater_in_the_teaching_set_of_any_small_model(n: int) -> None:
    for nested in all_models(n):
        m = parse(ref_text(nested))
        assert learn_robust(m.teaching_set()).floating == ()


# -- floating actions: injected floaters are recovered ---------------------------------------


def test_tester_with_an_injected_floater_gives_back_tester(tester_demos: list[list[str]]) -> None:
    """A cheap slice of benchmarks/bench_robust.py (100 trials there: 96 with 3 demos)."""
    target = learn(tester_demos)
    rng = random.Random(2024)
    recovered = 0
    for _ in range(12):
        demos = inject(tester_demos, rng)
        model = learn(demos, floating="auto")
        assert all(model.accepts(d) for d in demos)
        recovered += model.floating == ("X",) and model.core == target
    assert recovered >= 11
    # one more demo of TESTER makes the evidence overwhelming
    rng = random.Random(7)
    extra = [list(target.sample(rng))]
    for _ in range(5):
        model = learn(inject(tester_demos + extra, rng), floating="auto")
        assert model.floating == ("X",) and model.core == target


@settings(max_examples=40)
@given(st.integers(0, 2**32 - 1))
def test_injected_floater_is_recovered_on_random_models(seed: int) -> None:
    """Random models of 15 to 26 actions, 8 demos, one action inserted at random."""
    rng = random.Random(seed)
    nested = random_model(rng, rng.randint(15, 26))
    m = parse(ref_text(nested))
    clean = [list(m.sample(rng)) for _ in range(8)]
    demos = inject(clean, rng)
    model = learn(demos, floating="auto")
    assert all(model.accepts(d) for d in demos)
    assert model.floating == ("X",)
    assert model.core == learn(clean)


@given(models_with_demos(max_actions=9, max_demos=6), st.integers(0, 2**32 - 1))
def test_robust_model_always_accepts_its_demos(
    case: tuple[object, list[tuple[str, ...]]], seed: int
) -> None:
    _, demos = case
    rng = random.Random(seed)
    noisy = inject([list(d) for d in demos], rng)
    model = learn_robust(noisy)
    model.core._check()
    assert all(model.accepts(d) for d in noisy)
    if model.floating == ("X",):
        assert model.core == learn(demos)


def test_two_floaters_are_recovered(tester_demos: list[list[str]]) -> None:
    target = learn(tester_demos)
    rng = random.Random(3)
    base = tester_demos + [list(target.sample(rng)) for _ in range(3)]
    demos = inject(inject(base, rng, "phone"), rng, "wash")
    model = learn(demos, floating="auto")
    assert sorted(model.floating) == ["phone", "wash"]
    assert model.core == target
    assert all(model.accepts(d) for d in demos)


def test_placement_chance_against_counting_every_placement() -> None:
    """The chance that an action placed uniformly in its scope of every demo keeps
    to one side of some action as the demos show, counted over every placement."""
    from templan.robust._learn import placement_chance, scope_and_breaks

    rng = random.Random(5)
    checked = 0
    for _ in range(200):
        m = parse(ref_text(random_model(rng, rng.randint(3, 5))))
        demos = [list(m.sample(rng)) for _ in range(rng.randint(2, 4))]
        for d in demos:
            d.insert(rng.randint(0, len(d)), "X")
        demos = [list(d) for d in dict.fromkeys(tuple(d) for d in demos)]
        core_demos = [[a for a in d if a != "X"] for d in demos]
        core = learn(core_demos)
        interval, _ = scope_and_breaks(core._require(), demos, "X")
        names = (
            core.actions
            if interval is None
            else core._require().names[interval[0] : interval[1] + 1]
        )
        if interval is None:
            slots = [range(len(c) + 1) for c in core_demos]
        else:
            slots = []
            for c in core_demos:
                at = [i for i, a in enumerate(c) if a in names]
                slots.append(range(at[0] + 1, at[-1] + 1))  # strictly inside the scope
        observed = [[d.index("X") < d.index(a) for a in names] for d in demos]
        total = math.prod(len(s) for s in slots)
        smallest = 1.0
        for j, a in enumerate(names):
            for side in (True, False):
                if all(o[j] == side for o in observed):
                    same = 0
                    for places in itertools.product(*slots):
                        same += all((p <= c.index(a)) == side for p, c in zip(places, core_demos))
                    smallest = min(smallest, same / total)
        expected = min(1.0, 2 * len(names) * smallest)
        assert placement_chance(demos, "X") == pytest.approx(expected)
        checked += expected < 1
    assert checked >= 10


def test_an_action_bound_to_one_part_of_the_task_is_not_floating(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """'X' may come at any time before 'j' (as a step that must precede a later
    step), and once first: removing it restores structure ('a' first), but a
    floating action would not keep before 'j' in every demo."""
    from templan.robust._learn import placement_chance

    rng = random.Random(3)
    demos = []
    for i in range(20):
        rest = list("bcdefghij")
        rng.shuffle(rest)
        d = ["a", *rest]
        d.insert(0 if i == 0 else rng.randint(0, d.index("j")), "X")
        demos.append(d)
    named = learn_robust(demos, floating=["X"])
    assert named.core.count() * 8 < learn(demos).count()  # restores over 3 bits
    assert placement_chance(demos, "X") < 0.01
    assert learn(demos, floating="auto").floating == ()
    with monkeypatch.context() as patch:  # without the placement test it would be
        patch.setattr("templan.robust._learn.placement_chance", lambda demos, action: 1.0)
        assert learn(demos, floating="auto").floating == ("X",)
    # the same action landing anywhere is floating
    spread = [[a for a in d if a != "X"] for d in demos]
    for d in spread:
        d.insert(rng.randint(0, len(d)), "X")
    spread[0].remove("X")
    spread[0].insert(0, "X")
    assert learn(spread, floating="auto").floating == ("X",)


def test_a_floater_that_breaks_groups_of_the_parent_is_found() -> None:
    """Removing F restores next to nothing inside its u-group (0.6 bits) and 4.6
    bits in the whole model: the whole-model measure finds it."""
    demos = [
        d.split()
        for d in [
            "f e i h j c g b a d F",
            "e f i h j g c b F a d",
            "F j c g b a d h i f e",
            "d a F b c g j h i e f",
            "j g c b a d F h i e f",
            "e f F i h d a b c g j",
        ]
    ]
    assert str(learn(demos)) == "{{f e} [{i h} {j {c g} b} {a d} F]}"
    model = learn(demos, floating="auto")
    assert model.floating == ("F",)
    assert model.core == learn([[a for a in d if a != "F"] for d in demos])
    assert str(model.core) == "{{f e} i h {j {c g} b a d}}"


def test_evidence_is_the_whole_model_likelihood_ratio() -> None:
    """The likelihood ratio computed from a candidate's u-group and parent
    equals the one of the whole models, learned with and without it."""
    from templan.robust._detect import candidates
    from templan.robust._learn import _evidence, _orders

    rng = random.Random(11)
    checked = 0
    for _ in range(150):
        m = parse(ref_text(random_model(rng, rng.randint(4, 12))))
        demos = [list(m.sample(rng)) for _ in range(rng.randint(2, 5))]
        if rng.random() < 0.7:
            demos = inject(demos, rng)
        demos = [list(d) for d in dict.fromkeys(tuple(d) for d in demos)]
        plain = learn(demos)
        tree = plain._require()
        for c in candidates(tree, _orders(tree, demos)):
            core = learn([[a for a in d if a != c.action] for d in demos])
            whole = len(demos) * (
                math.log2(plain.count()) - math.log2(core.count()) - math.log2(tree.n)
            )
            assert _evidence(c.bits, c.k, len(demos), tree.n) == pytest.approx(whole)
            checked += 1
    assert checked >= 100


def test_a_floater_in_three_demos_is_found_by_its_likelihood() -> None:
    """Three demos of a random model of 11 actions (bench_robust.py, seed 1),
    'a' moved at random: it restores 7.3 bits in a u-group of 8, which an
    ordinary member does by chance in 2% of arrangements, and the demos are
    2^20 times likelier with it floating.  The former level ``2.5 * alpha``
    found it; ``alpha / 3``, which holds false alarms down where the u-group
    is the whole model and the likelihood cannot help, misses it (the price
    in recall with three demos)."""
    from templan.robust._detect import candidates
    from templan.robust._learn import _evidence, _orders

    demos = [
        d.split()
        for d in ["a c i k g b d f e h j", "j b f h a e d i c k g", "d f h e a b j c i k g"]
    ]
    assert str(learn(demos)) == "[a <{c i} k g> b d f e h j]"
    assert learn(demos, floating="auto").floating == ()
    plain = learn(demos)._require()
    (c,) = [c for c in candidates(plain, _orders(plain, demos)) if c.action == "a"]
    core = learn([[x for x in d if x != "a"] for d in demos])
    assert c.bits == pytest.approx(math.log2(learn(demos).count() / core.count() / 8))
    assert _evidence(c.bits, c.k, c.k_demos, plain.n) == pytest.approx(
        3 * (c.bits + 3 - math.log2(11))
    )
    assert _evidence(c.bits, c.k, c.k_demos, plain.n) > math.log2(4 / 0.01)
    args = (c.bits, c.k, c.k_demos)
    assert 0.01 < p_value(*args, 0.025, c.parent, c.k_local, c.leaves, 200) < 0.025
    assert p_value(*args, 0.01 / 3, c.parent, c.k_local, c.leaves, 300, c.weights) > 0.01 / 3


def test_a_floater_just_below_the_chance_level_is_found() -> None:
    """Three demos of <{j {<l d> f} a {m b} <g i>} {<e k> c} {h n} o>
    (bench_robust.py, seed 0), 'h' moved at random: it restores 8.5 bits in
    a u-group of 7, which 1 of the first 300 simulated arrangements also does
    (and 1 of 3,000).  The two-stage test at the same level alpha / 3 (none
    of 600 draws, or at most 8 of 3,000) passes it; with 300 draws and none
    allowed it was missed."""
    from templan.robust import _learn

    demos = [
        d.split()
        for d in [
            "g h i b m a f l d j c e k n o",
            "j f l d a h m b g i e k c n o",
            "j l d h f a b m g i e k c n o",
        ]
    ]
    model = learn(demos, floating="auto")
    assert model.floating == ("h",)
    assert str(model.core) == "<{<g i> {b m} a {f <l d>} j} {c <e k>} n o>"
    assert math.ceil(_learn.DRAWS_PER_LEVEL / (0.01 / 3)) == 300 * _learn.DRAWS_PER_LEVEL
    (found,) = model.report.floating
    assert found.p_value is not None and 1 / 300 > found.p_value > 1 / 3001


def test_structure_without_likelihood_is_not_floating(monkeypatch: pytest.MonkeyPatch) -> None:
    """Three clean demos of {a5 [[a7 a6 a4] <a2 a0> {a3 a1} a9] a8}
    (bench_robust.py, seed 1): removing a9 restores 3.6 bits by chance,
    p < 0.01, which templan once called floating; but the demos are only
    2^6.8 times likelier with it floating, short of 4 / alpha."""
    demos = [
        d.split()
        for d in [
            "a8 a1 a3 a2 a0 a9 a6 a4 a7 a5",
            "a5 a9 a4 a7 a6 a1 a3 a2 a0 a8",
            "a5 a4 a7 a6 a3 a1 a9 a2 a0 a8",
        ]
    ]
    assert learn(demos, floating="auto").floating == ()
    with monkeypatch.context() as patch:
        patch.setattr("templan.robust._learn._evidence", lambda *args: 99.0)
        assert learn(demos, floating="auto").floating == ("a9",)


def test_demos_alike_in_the_group_add_no_likelihood() -> None:
    """The teaching set of a model: two of its three demos read the same in
    the u-group's parent of 'c', so they count once; counted as three, the
    demos would be 2^9.3 times likelier with 'c' floating, past 4 / alpha."""
    from templan.robust._detect import candidates
    from templan.robust._learn import _evidence, _orders

    model = parse("[{n m} <d k> c <i l> {{e j a} <h f> g b}]")
    demos = model.teaching_set()
    assert len(set(demos)) == 3
    plain = learn(demos)._require()
    (c,) = [c for c in candidates(plain, _orders(plain, demos)) if c.action == "c"]
    assert c.k_demos == 2
    assert _evidence(c.bits, c.k, 3, plain.n) > math.log2(4 / 0.01)
    assert _evidence(c.bits, c.k, c.k_demos, plain.n) < math.log2(4 / 0.01)
    assert learn(demos, floating="auto").floating == ()


@pytest.mark.parametrize("k", [3, 4, 5, 6, 10])
def test_no_floater_in_clean_demos_of_fixed_random_models(k: int) -> None:
    """Clean demos of random models of 10 to 40 actions with fan-out 3 to 8,
    half of the sets drawn by lazy traversal (as in bench_robust.py, other
    seeds): nothing is named floating, though some u-group leaves restore
    2 bits or more."""
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
    from random_models import random_tem

    rng = random.Random(7000 + k)
    for i in range(12):
        m = random_tem(rng.randint(10, 40), fanout=(3, 8), rng=rng)
        demos = []
        for _ in range(k):
            if i % 2:
                ex = m.executor()
                while not ex.done:
                    ex.step(rng.choice(ex.valid_next()))
                demos.append(list(ex.prefix))
            else:
                demos.append(list(m.sample(rng)))
        assert learn(demos, floating="auto").floating == ()


def test_scope_is_the_smallest_group_that_always_contains_the_floater() -> None:
    demos = ["a x b c d e f".split(), "b x a c d f e".split(), "a x b c d e f".split()]
    model = learn_robust(demos, floating=["x"])
    assert model.scope("x") == ("a", "b")  # strictly inside {a b} every time
    assert str(model) == "<{a b} c d {e f}> + floating x inside {a b}"
    demos = ["x a b c".split(), "a b x c".split()]
    assert learn_robust(demos, floating=["x"]).scope("x") is None  # it came first once
    demos = ["a x b c d".split(), "a b c x d".split()]
    model = learn_robust(demos, floating=["x"])
    assert model.scope("x") == ("a", "b", "c", "d")
    assert learn_robust(demos, floating=["x"], scope="anywhere").scope("x") is None


def test_report_says_what_was_set_aside(tester_demos: list[list[str]]) -> None:
    demos = inject(tester_demos, random.Random(1))
    model = learn(demos, floating="auto")
    text = report_text(model)
    assert text.startswith("floating actions (1):\n  'X' ")
    assert "restores" in text and text.endswith("learned from 3 of 3 demos")
    data = report_dict(model)
    assert data["floating"][0]["action"] == "X" and not data["floating"][0]["given"]
    assert json.dumps(data)
    named = learn(demos, floating=["X"])
    assert "named by the caller" in report_text(named)
    assert named.core == learn(tester_demos)


def test_chance_level_machinery() -> None:
    # R counts bits: a 4-block group whose other 3 blocks always run in order
    seqs = [[0, 1, 2, 3], [1, 2, 0, 3], [1, 2, 3, 0]]
    assert restored_bits(seqs, 0) == pytest.approx(2.5849625, abs=1e-6)  # 3! -> 1
    assert p_value(0.0, 6, 3, 0.001) == 1.0
    assert chance_bound(40, 10) < 1e-9  # many blocks and demos: chance is negligible
    assert chance_bound(5, 2) == 1.0  # two demos of five blocks: anything goes
    big = p_value(100.0, 40, 10, 0.001)
    assert big == pytest.approx(40 * chance_bound(40, 10)) and big < 1e-7  # 40 leaves
    assert p_value(100.0, 40, 10, 0.001, leaves=1) == chance_bound(40, 10)
    # simulated levels are reproducible, and judge the most restoring leaf
    assert p_value(3.0, 6, 3, 0.001) == p_value(3.0, 6, 3, 0.001)
    assert p_value(3.0, 6, 3, 0.01, leaves=1) <= p_value(3.0, 6, 3, 0.01, leaves=6)


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"floating": "phone"}, ValueError, r"did you mean \['phone'\]"),
        ({"floating": ["phon"]}, UnknownActionError, "did you mean 'phone'"),
        ({"floating": ["a", "b", "phone"]}, DemoError, "at least two core actions"),
        ({"outliers": -1}, ValueError, "outliers"),
        ({"outliers": 1.5}, ValueError, "outliers"),
        ({"floating": 1}, ValueError, "floating must be 'auto', None or a list"),
    ],
)
def test_learn_robust_option_errors(kwargs: dict[str, object], error: type, match: str) -> None:
    demos = ["a phone b c".split(), "b a c phone".split()]
    with pytest.raises(error, match=match):
        learn(demos, **kwargs)  # type: ignore[call-overload]


def test_learn_robust_more_option_errors() -> None:
    demos = ["a b c".split()]
    with pytest.raises(ValueError, match="alpha"):
        learn_robust(demos, alpha=0)
    with pytest.raises(ValueError, match="alpha"):
        learn_robust(demos, alpha="0.01")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="optional must be 'auto', None or a list"):
        learn_variants(demos, optional=1)  # type: ignore[arg-type]
    assert len(learn_variants(demos * 2, optional=iter(["c"]))) == 1  # any iterable, read once
    with pytest.raises(UnknownActionError, match="unknown action 'cc' \\(did you mean 'c'\\?\\)"):
        learn_variants([*demos, ["a", "b"]], optional=["cc"])  # a typo kept the variants apart
    with pytest.raises(ValueError, match="scope"):
        learn_robust(demos, scope="everywhere")
    with pytest.raises(ValueError, match="max_floating"):
        learn_robust(demos, max_floating=-1)
    with pytest.raises(ValueError, match="min_bits"):
        learn_robust(demos, min_bits=-1)


@pytest.mark.parametrize(
    ("demos", "match"),
    [
        ([], "no demos"),
        ("a b c", "bare string"),
        (["a b c".split(), "a b".split()], r"demo 2: missing action 'c'"),
        (["a b c".split(), "a b b".split()], r"demo 2, position 2: repeated action"),
        (["a b c".split(), "a b q".split()], r"demo 2, position 2: unknown action 'q'"),
        (["a b c".split(), "a b"], r"demo 2: a demo must be a sequence"),
    ],
)
def test_demo_errors_name_demo_and_position(demos: object, match: str) -> None:
    for call in (
        lambda: learn(demos, floating="auto"),  # type: ignore[arg-type]
        lambda: learn(demos, outliers=1),  # type: ignore[arg-type]
        lambda: diagnose_demos(demos),  # type: ignore[arg-type]
    ):
        with pytest.raises(DemoError, match=match):
            call()


def test_learn_plain_path_unchanged_and_robust_import_is_lazy() -> None:
    code = (
        "import sys, templan; m = templan.learn([['a', 'b'], ['b', 'a']]);"
        " print(type(m).__name__, 'templan.robust' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["TEM", "False"]
    assert isinstance(learn([["a", "b"]], floating=None, outliers=0), templan.TEM)
    assert isinstance(learn([["a", "b"]], floating=[]), RobustTEM)


# -- mistaken demos ------------------------------------------------------------------------


def test_diagnose_names_the_swapped_demo_in_ten(tester_demos: list[list[str]]) -> None:
    target = learn(tester_demos)
    rng = random.Random(11)
    named = 0
    for _ in range(10):
        demos = [list(target.sample(rng)) for _ in range(10)]
        bad = rng.randrange(10)
        demos[bad] = swap_mistake(demos[bad], target, rng)
        result = diagnose_demos(demos, max_outliers=1)
        named += [s.demo for s in result.suspects] == [bad]
        assert all(s.demo == bad for s in result.suspects)  # never a wrong one
    assert named >= 9


def test_diagnose_gives_groups_fix_and_model() -> None:
    good = [
        list("abcdefgh"),
        list("badcfehg"),
        list("cdabghef"),
        list("abcdghef"),
        list("dcbahgfe"),
    ]
    result = diagnose_demos([*good, list("abfdecgh")])
    (s,) = result.suspects
    assert s.demo == 5 and s.suspect and s.fix == "swap 'f' (position 2) and 'c' (position 5)"
    assert s.bits > 5 and s.bits_after == 0 and s.chance is not None and s.chance < 0.01
    assert result.model == learn(good) and result.kept == (0, 1, 2, 3, 4)
    assert result.full_model == learn([*good, list("abfdecgh")])
    assert [v.suspect for v in result.verdicts] == [False] * 5 + [True]
    assert "fix: swap" in str(result) and json.dumps(result.to_dict())


def test_a_neighbour_trade_among_few_demos_is_not_a_slip() -> None:
    """Two neighbours traded in one of four demos: too little evidence; in one of
    five, where it widens the others' model 45-fold, it is a slip."""
    good = [list("abcdefgh"), list("badcfehg"), list("cdabghef"), list("abcdghef")]
    bad = list("abcedfgh")
    assert diagnose_demos([*good[:3], bad]).suspects == ()
    (s,) = diagnose_demos([*good, bad]).suspects
    assert s.demo == 4 and s.fix == "swap 'e' (position 3) and 'd' (position 4)"
    assert s.chance is not None and 0.01 < s.chance < 0.05  # made up for by the evidence


def test_a_neighbour_slip_among_ten_is_set_aside() -> None:
    """A demo that trades two neighbours across a group boundary, among ten clean
    demos: the evidence grows with K (each demo pays for the wider model), so it
    is set aside with the fix; among four it is not; clean sets of the same
    model with many neighbour pairs never lose a demo."""
    m = parse("<{a b} {c d} {e f} {g h} {i j} {k l}>")
    rng = random.Random(3)
    found = {}
    for k in (4, 10):
        demos = [list(m.sample(rng)) for _ in range(k)]
        bad = list(m.sample(rng))
        i = min(bad.index("c"), bad.index("d"))
        bad[i - 1], bad[i] = bad[i], bad[i - 1]  # b (or a) and c (or d) trade places
        assert not m.accepts(bad)
        result = diagnose_demos([*demos[:2], bad, *demos[2:]], max_outliers=1)
        found[k] = [(s.demo, s.bits_after) for s in result.suspects]
        if found[k]:
            assert result.model == learn(demos)
            assert abs(int(result.suspects[0].fix.split("position ")[1][0]) - i) <= 1
    assert found == {4: [], 10: [(2, 0.0)]}
    for _ in range(30):
        clean = [list(m.sample(rng)) for _ in range(rng.randint(3, 11))]
        assert diagnose_demos(clean, max_outliers=1).suspects == ()


# Demos with habits: three people's orders of [a b c], two of [d e f g] (eight
# demos), each r-group's orientation at random; their model is
# <x [a b c] [d e f g] {p q} {s r} {u t} {v w} z>.
_HABIT_U1 = ["a b c", "a c b", "b a c", "a b c", "a c b", "a b c", "b a c", "a b c"]
_HABIT_U2 = ["d e f g", "e g d f", "d e f g", "d e f g", "e g d f", "d e f g", "e g d f", "d e f g"]
_HABIT_TAIL = [
    "p q s r u t v w",
    "p q r s u t w v",
    "p q r s u t v w",
    "q p r s t u w v",
    "p q s r u t v w",
    "p q s r u t v w",
    "p q r s t u v w",
    "p q r s t u v w",
]
HABITS = [f"x {a} {b} {c} z".split() for a, b, c in zip(_HABIT_U1, _HABIT_U2, _HABIT_TAIL)]


def test_habit_draws_counts_habits_not_uniform_draws() -> None:
    """Demos drawn uniformly or by lazy traversal are worth as many independent
    draws as there are (but in about 1 set in 100, the level at which a habit is
    seen); the habitual demos above, whose u-groups keep 4 of their 9 pairs of
    children in one order in all 8 demos (uniform draws: 0.07 such pairs
    expected), are worth 3."""
    import sys

    from templan.learn import positions
    from templan.robust._diagnose import _pair_draws, habit_draws

    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
    from bench_robust import lazy

    def draws(demos: list) -> int:
        tree = learn(demos)._require()
        return habit_draws(tree, [positions(d, tree.index, tree.names, None) for d in demos])

    assert draws(HABITS) == 3
    m = parse("<[a b c d e] [f <g h> {i j} k] <l [m n o p]>>")
    rng = random.Random(0)
    for sampler in (m.sample, lambda r: lazy(m, r)):
        fewer = 0
        for _ in range(100):
            k = rng.randint(4, 10)
            fewer += draws([list(sampler(rng)) for _ in range(k)]) < k
        assert fewer <= 3
    # unanimous pairs: none of 36 leaves all 10 draws, 24 of 36 allow 2, 33 only 1
    assert _pair_draws(0, [0.5] * 36, 10, 0.05) == 10
    assert _pair_draws(24, [0.5] * 36, 10, 0.05) == 2
    assert _pair_draws(33, [0.5] * 36, 10, 0.05) == 1
    # lazy traversal: a pair whose first child has 9 first actions to the other's 1
    # keeps its order in all of 10 draws with chance 0.35, so it proves no habit
    assert _pair_draws(3, [0.9] * 3, 10, 0.05) == 10
    # seen at 1%, then worth what shows it at 5%: one of three pairs in 7 draws
    assert _pair_draws(1, [0.5] * 3, 7, 0.05) == 7
    assert _pair_draws(1, [0.5] * 3, 7, 0.05, seen=0.05) == 6


def test_a_valid_order_among_habits_is_kept_and_a_mistake_set_aside() -> None:
    """Regression (CaptainCook4D, 2026-12-18): among habitual demos, a valid demo
    that does c after d (one move from the others' model, 5.1 bits wider, a gap
    chance of 0.0025) was set aside, since the slip evidence counted the other
    eight demos as independent uniform draws; they are worth 3 (see above), and
    the evidence of 3 draws does not make a slip of it.  A swap that widens the
    model 6.7 bits, and a random order, are still set aside."""
    valid = "x a b d c e f g p q r s t u v w z".split()
    assert learn([*HABITS, valid]).accepts(valid)
    assert diagnose_demos([*HABITS, valid], max_outliers=1).suspects == ()
    swapped = "x a b c r e f g p q s d u t v w z".split()  # d and r swapped
    (s,) = diagnose_demos([*HABITS, swapped], max_outliers=1).suspects
    assert s.demo == 8 and "'d'" in s.fix and "'r'" in s.fix
    shuffled = list(valid)
    random.Random(3).shuffle(shuffled)
    (s,) = diagnose_demos([*HABITS[:4], shuffled, *HABITS[4:]], max_outliers=1).suspects
    assert s.demo == 4


def test_captaincook_egg_sandwich_recordings_are_kept() -> None:
    """Regression: the seven CaptainCook4D recordings of Microwave Egg Sandwich
    whose steps follow its task graph (github.com/CaptainCook4D/annotations, step
    ids), all valid; the fifth does s12 after s11 s8 and was set aside as a slip
    (the other six keep s3 s1 s4 s12 first, and s11 s8 before s6 before s5 s10:
    habits, worth 3 independent draws, not 6)."""
    recordings = [
        "s3 s1 s4 s12 s11 s8 s6 s5 s10 s9 s2 s7",
        "s12 s3 s1 s4 s11 s8 s6 s9 s5 s10 s2 s7",
        "s3 s1 s4 s12 s9 s11 s8 s6 s5 s10 s2 s7",
        "s12 s3 s1 s4 s9 s11 s8 s6 s5 s10 s2 s7",
        "s3 s1 s4 s11 s8 s12 s9 s6 s5 s10 s2 s7",
        "s3 s1 s12 s4 s11 s8 s6 s5 s10 s9 s2 s7",
        "s3 s1 s12 s4 s11 s8 s9 s6 s5 s10 s2 s7",
    ]
    demos = [r.split() for r in recordings]
    assert diagnose_demos(demos, max_outliers=1).suspects == ()
    model = learn(demos, outliers=1)
    assert not model.report.outliers and model == learn(demos)


def test_slip_evidence_grows_with_the_demos() -> None:
    """(K - 1) (bits - after) - log2(number of edits), the edits of a plan of 6
    actions counted by brute force."""
    from itertools import combinations

    from templan.robust._diagnose import slip_evidence

    plan = list("abcdef")
    seen = set()
    for i, j in combinations(range(6), 2):
        d = plan[:]
        d[i], d[j] = d[j], d[i]
        seen.add(tuple(d))
    for i in range(6):
        for j in range(6):
            d = plan[:]
            d.insert(j, d.pop(i))
            seen.add(tuple(d))
    seen.discard(tuple(plan))
    assert slip_evidence(3, 6, 0.0, 0.0) == pytest.approx(-math.log2(len(seen)))
    assert slip_evidence(3, 6, 2.0, 0.5) == pytest.approx(3.0 - math.log2(len(seen)))
    assert slip_evidence(10, 6, 1.0, 0.0) - slip_evidence(5, 6, 1.0, 0.0) == pytest.approx(5.0)


def test_gap_chance_equals_drawing_demos_from_the_model() -> None:
    """The per-group sum of chance terms against plain simulation: draw K plans of M,
    learn, take the widening gap (written another way: learning from scratch)."""
    from templan.robust._diagnose import gap_chance, leave_one_out

    model = parse("<{a b} [c d e f] {g h i} [j k l]>")
    rng = random.Random(4)
    k = 5
    gaps = []
    for _ in range(2000):
        demos = [model.sample(rng) for _ in range(k)]
        full = math.log2(learn(demos).count())
        b = sorted((full - math.log2(count_tree(t)) for t, _ in leave_one_out(demos)), reverse=True)
        gaps.append(b[0] - b[1])
    for gap in (1.0, 2.0, 3.0):
        simulated = sum(g >= gap - 1e-9 for g in gaps) / len(gaps)
        ours = gap_chance(model._require(), k, gap, 0.999)
        assert ours == pytest.approx(simulated, abs=0.06), gap


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_a_random_order_among_clean_demos_is_set_aside(seed: int) -> None:
    rng = random.Random(seed)
    m = parse(ref_text(random_model(rng, rng.randint(10, 30))))
    demos = [list(m.sample(rng)) for _ in range(rng.randint(5, 8))]
    bad = list(m.actions)
    rng.shuffle(bad)
    assume(not m.accepts(bad))
    at = rng.randrange(len(demos) + 1)
    demos.insert(at, bad)
    result = diagnose_demos(demos, max_outliers=1)
    assert [s.demo for s in result.suspects] == [at]


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(2, 10))
def test_clean_demos_of_random_models_are_not_set_aside(seed: int, k: int) -> None:
    rng = random.Random(seed)
    m = parse(ref_text(random_model(rng, rng.randint(8, 30))))
    demos = [list(m.sample(rng)) for _ in range(k)]
    assert diagnose_demos(demos, max_outliers=1).suspects == ()


def lazy_plan(model: templan.TEM, rng: random.Random) -> list[str]:
    """A plan by lazy traversal: uniform among the valid next actions at every step."""
    ex = model.executor()
    while not ex.done:
        ex.step(rng.choice(ex.valid_next()))
    return list(ex.prefix)


def flat_u_model(rng: random.Random) -> templan.TEM:
    """One u-group of 6..12 children: single actions, s- or r-groups of 2 or 3."""
    sizes = [rng.choice((1, 1, 2, 3)) for _ in range(rng.randint(6, 12))]
    names = [f"a{i}" for i in range(sum(sizes))]
    rng.shuffle(names)
    parts, i = [], 0
    for size in sizes:
        leaves = " ".join(names[i : i + size])
        i += size
        parts.append(leaves if size == 1 else ("<%s>" if rng.random() < 0.5 else "{%s}") % leaves)
    return parse("[" + " ".join(parts) + "]")


def test_gap_chance_resolves_its_level_and_not_beyond_its_simulations() -> None:
    """Enough draws to resolve the level asked for (a gap no clean set shows gets
    1 / (draws + 1)); a gap that one simulated u-group shows half of is not given
    a chance below 1 / (its simulations + 1), since its tail was not simulated."""
    from templan.robust._diagnose import _pool_gap, _u_pool, gap_chance

    pairs = parse("<{a b} {c d} {e f} {g h}>")._require()  # at most 4 bits between demos
    assert gap_chance(pairs, 6, 5.0, 0.01) == pytest.approx(1 / 1001)
    assert gap_chance(pairs, 6, 5.0, 0.0025) == pytest.approx(1 / 4001)
    flat = parse("[a b c d e f g h i j]")._require()
    top = _pool_gap(10, 6)
    size = len(_u_pool(10, 6))
    assert top > 0 and size >= 64
    assert gap_chance(flat, 6, top, 0.0025) >= 1 / (size + 1)
    assert gap_chance(flat, 6, 2 * top + 1, 0.0025) == pytest.approx(1 / 4001)


def test_clean_demos_of_flat_u_groups_are_not_set_aside() -> None:
    """Models that are one u-group of 6 to 12 children, 3 to 8 demos drawn
    uniformly or by lazy traversal: clean demos there look like random orders, or
    one edit away from the others' model.  The rule before the strict chance
    level set aside a demo in 8 of the first 1,500 of these sets (the ones listed
    first, 0.5%; 1-1.5% of the flat u-groups of bench_false_alarms.py at K = 3,
    4, 6 and 8); one of them is set aside now (1310: five demos, a gap chance
    of 1.5% made up for by the slip evidence), no other."""
    before = [162, 226, 425, 953, 1198, 1247, 1310, 1448]
    aside = []
    for t in [*before, *range(60)]:
        rng = random.Random(8000 + t)
        m = flat_u_model(rng)
        k = 3 + t % 6
        draw = m.sample if t % 2 else lambda r: lazy_plan(m, r)  # noqa: B023
        demos = [list(draw(rng)) for _ in range(k)]
        if diagnose_demos(demos, max_outliers=1).suspects:
            aside.append(t)
    assert aside == [1310]


def test_diagnose_clean_demos_have_no_suspect(tester_demos: list[list[str]]) -> None:
    assert diagnose_demos(tester_demos).suspects == ()
    for name, demos in thesis_examples().items():
        assert diagnose_demos([list(d) for d in demos]).suspects == (), name
    assert diagnose_demos([list("ab"), list("ba")]).suspects == ()
    assert diagnose_demos([list("abc")]).suspects == ()


def test_a_swap_that_widens_the_model_is_named() -> None:
    """Random models, 10 demos, one with two actions swapped: never a clean demo
    named, the mistake named in every set where it widens the model of the
    other demos 16-fold or more, and in 80% of all (docs/robust.md has the
    measured rates)."""
    named = big = found = 0
    for seed in range(40):
        rng = random.Random(seed)
        m = parse(ref_text(random_model(rng, rng.randint(12, 24))))
        demos = [list(m.sample(rng)) for _ in range(10)]
        bad = rng.randrange(10)
        demos[bad] = swap_mistake(demos[bad], m, rng)
        others = demos[:bad] + demos[bad + 1 :]
        widening = learn(demos).count() / learn(others).count()
        result = diagnose_demos(demos, max_outliers=1)
        assert all(s.demo == bad for s in result.suspects)
        found += [s.demo for s in result.suspects] == [bad]
        if widening >= 16:
            big += 1
            named += [s.demo for s in result.suspects] == [bad]
    assert big >= 25 and named == big and found >= 32


@given(models_with_demos(max_actions=9, max_demos=6))
def test_diagnose_is_consistent_with_leave_one_out(
    case: tuple[object, list[tuple[str, ...]]],
) -> None:
    _, demos = case
    result = diagnose_demos(demos)
    for v in result.verdicts:
        others = demos[: v.demo] + demos[v.demo + 1 :]
        if others:
            widening = learn(demos).count() / learn(others).count()
            assert v.bits == pytest.approx(__import__("math").log2(widening))
            assert (v.n_broken == 0) == learn(others).accepts(demos[v.demo])


def test_learn_with_outliers_sets_the_mistake_aside(tester_demos: list[list[str]]) -> None:
    target = learn(tester_demos)
    rng = random.Random(5)
    demos = [list(target.sample(rng)) for _ in range(10)]
    demos[3] = swap_mistake(demos[3], target, rng)
    model = learn(demos, outliers=1)
    assert model.floating == () and model.report.kept == (0, 1, 2, 4, 5, 6, 7, 8, 9)
    assert model.core == learn(demos[:3] + demos[4:])
    assert [v.demo for v in model.report.outliers] == [3]
    assert "demos set aside (1):\n  demo 4: breaks" in report_text(model)
    # clean demos: nothing is set aside, the model is the plain one
    clean = learn(tester_demos, outliers=2)
    assert clean == target and clean.report.outliers == ()


def test_floaters_and_outliers_together(tester_demos: list[list[str]]) -> None:
    target = learn(tester_demos)
    rng = random.Random(8)
    demos = [list(target.sample(rng)) for _ in range(9)]
    demos[2] = swap_mistake(demos[2], target, rng)
    demos = inject(demos, rng, "phone")
    model = learn(demos, floating="auto", outliers=1)
    assert model.floating == ("phone",)
    assert [v.demo for v in model.report.outliers] == [2]
    assert model.core == learn(
        [[a for a in d if a != "phone"] for k, d in enumerate(demos) if k != 2]
    )


def test_diagnose_option_errors() -> None:
    with pytest.raises(ValueError, match="max_outliers"):
        diagnose_demos([list("ab")], max_outliers=-1)
    with pytest.warns(DeprecationWarning, match="share"):
        diagnose_demos([list("ab")], share=0.5)
    with pytest.raises(ValueError, match="alpha"):
        diagnose_demos([list("ab")], alpha=0)
    with pytest.raises(ValueError, match="min_bits"):
        diagnose_demos([list("ab")], min_bits=-1)


# -- variants --------------------------------------------------------------------------------


def test_variants_by_action_set_and_the_combined_check() -> None:
    demos = ["a b c d".split(), "b a c d".split(), "a b x d".split(), "a x b d".split()]
    v = learn_variants(demos)
    assert len(v) == 2 and [x.demos for x in v] == [(0, 1), (2, 3)]
    assert [str(x.model) for x in v] == ["<{a b} c d>", "<a {b x} d>"]
    assert v.check("b a c d".split()).variant == 0
    assert v.check("a x b d".split()).fits == (1,)
    result = v.check("a c b d".split())
    assert not result and result.variant is None
    assert str(result) == (
        "fits no variant:\n"
        "  variant 0: position 1: 'c' splits apart {a b} (expected 'b')\n"
        "  variant 1: lacks 'x'; has 'c', which it does not use"
    )
    assert not v.accepts("a b d".split()) and json.dumps(v.to_dict())
    assert str(v[0]) == "variant 0 (2 demos): <{a b} c d>"


def test_variants_with_optional_actions() -> None:
    tea = [
        "boil pour steep drink".split(),
        "boil pour sugar steep drink".split(),
        "boil pour steep sugar drink".split(),
        "boil pour steep milk drink".split(),
    ]
    assert len(learn_variants(tea)) == 3
    (named,) = learn_variants(tea, optional=["sugar", "milk"])
    (auto,) = learn_variants(tea, optional="auto")
    for v in (named, auto):
        assert v.optional == ("sugar", "milk") and v.required == tuple(
            "boil pour steep drink".split()
        )
        assert all(v.model.accepts(d) for d in tea)
        assert v.model.accepts("boil pour sugar steep milk drink".split())
        assert not v.model.accepts("sugar boil pour steep drink".split())
    assert named.model.count() == len(brute_plans(named.model))  # type: ignore[arg-type]


def test_auto_variants_of_demos_with_the_same_actions_is_the_plain_model() -> None:
    demos = [list("abcde"), list("bacde")]
    (v,) = learn_variants(demos, optional="auto")
    assert v.model == learn(demos) and v.optional == () and v.demos == (0, 1)
    rng = random.Random(2)
    for _ in range(30):
        m = parse(ref_text(random_model(rng, rng.randint(3, 12))))
        plans = [m.sample(rng) for _ in range(rng.randint(1, 6))]
        (v,) = learn_variants(plans, optional="auto")
        assert v.model == learn(plans)


def test_variants_errors() -> None:
    with pytest.raises(DemoError, match="no demos"):
        learn_variants([])
    with pytest.raises(
        DemoError, match=r"demo 2, position 1: repeated action 'a' \(first at position 0\)"
    ):
        learn_variants([list("ab"), list("aa")])
    with pytest.raises(DemoError, match="demo 1: empty demo"):
        learn_variants([[]])
    with pytest.raises(DemoError, match="bare string"):
        learn_variants(["ab"])
    with pytest.raises(ValueError, match="did you mean"):
        learn_variants([list("ab")], optional="a")
    with pytest.raises(DemoError, match="bare string"):
        learn_variants([list("ab")]).check("ab")


# -- learning from unfinished demos -------------------------------------------------------------


def _minimal_models(demos: list[list[str]], prefixes: list[list[str]]) -> list[frozenset]:
    actions = list(demos[0])
    options = []
    for p in prefixes:
        rest = [a for a in actions if a not in p]
        options.append([p + list(c) for c in itertools.permutations(rest)])
    plan_sets = {
        frozenset(learn(demos + list(combo)).plans()) for combo in itertools.product(*options)
    }
    return [s for s in plan_sets if all(s <= o for o in plan_sets)]


@settings(max_examples=60)
@given(models(max_actions=5), st.integers(0, 2**32 - 1), st.integers(1, 2))
def test_learn_partial_is_the_unique_most_specific_model(nested: object, seed: int, k: int) -> None:
    rng = random.Random(seed)
    m = parse(ref_text(nested))
    demos = [list(m.sample(rng)) for _ in range(rng.randint(1, 2))]
    prefixes = []
    for _ in range(k):
        perm = rng.sample(list(m.actions), len(m.actions))
        prefixes.append(perm[: rng.randint(0, len(perm))])
    minimal = _minimal_models(demos, prefixes)
    try:
        result = learn_partial(demos, prefixes)
    except DemoError as err:
        assert "different directions" in str(err)
        return
    assert [frozenset(result.plans())] == minimal
    for p in prefixes:
        assert result.check_prefix(p)


def test_learn_partial_examples_and_errors() -> None:
    complete = [list("abcde"), list("bacde")]
    assert str(learn_partial(complete, [list("cde")])) == "{{a b} <c d e>}"
    assert learn_partial(complete, [list("ba"), []]) == learn(complete)
    assert learn_partial(complete, [list("bacde")]) == learn(complete)
    with pytest.raises(DemoError, match="demo 3, position 0: the unfinished demos pull"):
        learn_partial(complete, [list("cd")])
    with pytest.raises(DemoError, match=r"demo 3, position 1: unknown action 'q'"):
        learn_partial(complete, [list("aq")])
    with pytest.raises(DemoError, match=r"demo 4, position 2: repeated action"):
        learn_partial(complete, [[], list("aba")])
    with pytest.raises(DemoError, match="bare string"):
        learn_partial(complete, ["ab"])
    with pytest.raises(DemoError, match="no demos"):
        learn_partial([], [list("ab")])


# -- deep models -----------------------------------------------------------------------------


def test_robust_operations_on_a_deep_chain(deep: int) -> None:
    """A deep chain of r-groups (10,000; 100,000 with --runslow), at the default recursion
    limit."""
    from test_deep import chain_text

    DEEP = deep
    assert sys.getrecursionlimit() * 10 <= DEEP
    chain = parse(chain_text(DEEP))
    rng = random.Random(0)
    demos = [list(chain.sample(rng)) for _ in range(3)]
    noisy = inject(demos, rng)
    model = learn_robust(noisy, floating=["X"])
    assert model.core == learn(demos)
    assert all(model.accepts(d) for d in noisy)
    scope = model.scope("X")
    assert model.count() == model.core.count() * (len(scope) - 1 if scope else DEEP + 1)
    assert model.check(noisy[0]).ok
    ex = model.executor()
    for a in noisy[1]:
        ex.step(a)
    assert ex.done
    assert model.check_prefix(noisy[2][: DEEP // 2]).ok
    assert chain.check_prefix(demos[0][: DEEP // 2]).ok
    assert learn_robust(demos).floating == ()
    assert diagnose_demos(demos).suspects == ()
    two = learn(demos[:2])
    half = list(two.sample(rng))[: DEEP // 2]
    assert learn_partial(demos[:2], [half]) == two
    assert len(learn_variants(demos)) == 1


# -- the chance level under lazy traversal --------------------------------------------------


def _lazy_child_orders(model: templan.TEM) -> dict[tuple[int, ...], float]:
    """Exact distribution of the order of the root's children under lazy traversal.

    Brute force over the executor: every valid next action equally likely.
    """
    t = model._tree
    kids = t.children[t.root]
    child_of = {}
    for j, c in enumerate(kids):
        for a in t.names[t.start[c] : t.end[c] + 1]:
            child_of[a] = j
    out: dict[tuple[int, ...], float] = {}
    todo = [(model.executor(), 1.0)]
    while todo:
        ex, p = todo.pop()
        if ex.done:
            order = tuple(dict.fromkeys(child_of[a] for a in ex.prefix))
            out[order] = out.get(order, 0.0) + p
            continue
        nxt = ex.valid_next()
        for a in nxt:
            todo.append((ex.copy().step(a), p / len(nxt)))
    return out


@pytest.mark.parametrize("text", ["[a [b c d] <e f> g]", "[{a b} c <d [e f g]> {h i j}]"])
def test_lazy_weights_are_the_chances_of_lazy_traversal(text: str) -> None:
    """Lazy traversal runs a u-group's children in the order that picking
    each with probability proportional to its number of possible first
    actions gives (the weights of the lazy chance level), checked against
    enumerating every lazy run."""
    from templan.robust._detect import _first_actions, _weighted_order

    model = parse(text)
    t = model._tree
    w = _first_actions(t)
    assert w[t.root] == len(model.executor().valid_next())
    weights = [w[c] for c in t.children[t.root]]
    exact = _lazy_child_orders(model)
    for order, p in exact.items():
        q, left = 1.0, sum(weights)
        for j in order:
            q *= weights[j] / left
            left -= weights[j]
        assert p == pytest.approx(q)
    rng = random.Random(5)
    draws = Counter(tuple(_weighted_order(weights, rng)) for _ in range(20000))
    for order, p in exact.items():
        assert abs(draws[order] / 20000 - p) < 4 * math.sqrt(p / 20000) + 1e-3


FLAT_U_CLEAN = [  # clean demos of one u-group, bench_robust_families.py seed 0
    ["a6 a7 a5 a3 a1 a4 a2 a0", "a6 a5 a3 a2 a7 a0 a1 a4", "a6 a3 a5 a2 a0 a1 a7 a4"],
    [
        "a4 a6 a7 a1 a0 a2 a3 a5",
        "a1 a4 a3 a6 a0 a2 a7 a5",
        "a1 a7 a6 a3 a4 a5 a0 a2",
        "a6 a4 a5 a1 a7 a0 a3 a2",
    ],
    [
        "a0 a3 a4 a2 a1 a5",
        "a0 a4 a5 a3 a2 a1",
        "a4 a2 a1 a0 a5 a3",
        "a2 a1 a0 a4 a5 a3",
        "a2 a1 a5 a0 a3 a4",
        "a4 a5 a0 a2 a3 a1",
    ],
]


@pytest.mark.parametrize("demos", FLAT_U_CLEAN)
def test_no_floater_in_clean_demos_of_one_u_group(
    demos: list[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """A model that is one u-group: the likelihood test cannot help (the
    u-group is the whole model, ``k = n``), so the chance level alone must
    hold false alarms down.  Removing one member restores 3.6 to 8.3 bits
    by chance, p between 0.005 and 0.025; the former level ``2.5 * alpha``
    named it floating (2% of such sets, against 1 in 300 now)."""
    split = [d.split() for d in demos]
    assert "[" in str(learn(split))
    assert learn(split, floating="auto").floating == ()
    with monkeypatch.context() as patch:
        patch.setattr("templan.robust._learn.CHANCE_FACTOR", 2.5)
        assert len(learn(split, floating="auto").floating) == 1


def test_the_chance_level_holds_for_lazy_traversal(monkeypatch: pytest.MonkeyPatch) -> None:
    """Five demos of [a7 a8 <[a5 {a0 a4 a6} {a1 a12}] [a3 a9 a13]> {{a11 a14}
    <a2 a10>} a15] by lazy traversal (bench_robust_families.py, seed 0), which
    runs the root's children with more possible first actions early: a8's
    removal restores 3.6 bits, p = 0.0025 if the children were arranged
    uniformly, but 0.0095 under lazy traversal, so it is not floating."""
    from templan.robust import _detect

    demos = [
        d.split()
        for d in [
            "a15 a8 a12 a1 a0 a4 a6 a5 a13 a9 a3 a11 a14 a2 a10 a7",
            "a15 a0 a4 a6 a12 a1 a5 a9 a3 a13 a11 a14 a2 a10 a8 a7",
            "a15 a5 a1 a12 a6 a4 a0 a3 a9 a13 a8 a11 a14 a2 a10 a7",
            "a7 a2 a10 a11 a14 a5 a6 a4 a0 a12 a1 a13 a3 a9 a15 a8",
            "a0 a4 a6 a1 a12 a5 a9 a13 a3 a14 a11 a2 a10 a8 a7 a15",
        ]
    ]
    assert learn(demos, floating="auto").floating == ()
    with monkeypatch.context() as patch:
        patch.setattr(_detect, "_lazy_weights", lambda shape, weights: ((), ()))
        assert learn(demos, floating="auto").floating == ("a8",)


@pytest.mark.parametrize(("m", "k"), [(20, 10), (30, 9), (40, 9), (60, 8)])
def test_u_pool_skips_only_draws_that_widen_nothing(monkeypatch, m: int, k: int) -> None:
    # Uniform arrangements of many blocks keep no run together: the pool is all
    # zeros, and is not simulated (a 20,000-action demo set took minutes).
    from templan.robust import _diagnose

    assert (m - 1) * (2 / m) ** (k - 2) * 256 < _diagnose._NO_RUN  # the pool is skipped
    skipped = _diagnose._u_pool(m, k)
    monkeypatch.setattr(_diagnose, "_NO_RUN", -1.0)
    monkeypatch.setattr(_diagnose, "_U_POOL", {})
    assert _diagnose._u_pool(m, k) == skipped
    assert all(x == 0.0 for vec in skipped for x in vec)


PANCAKES = [
    "s5 s9 s1 s12 s7 s3 s11 s6 s13 s8 s10 s14 s2 s4",
    "s9 s5 s12 s1 s7 s3 s11 s6 s8 s13 s10 s14 s2 s4",
    "s1 s9 s5 s12 s7 s13 s3 s11 s6 s8 s10 s14 s2 s4",
    "s12 s5 s13 s9 s1 s7 s3 s11 s6 s8 s10 s14 s2 s4",
    "s12 s9 s5 s1 s13 s7 s3 s11 s6 s8 s10 s14 s2 s4",
    "s5 s9 s1 s12 s7 s13 s3 s11 s6 s8 s10 s14 s2 s4",
    "s12 s1 s13 s5 s9 s7 s3 s11 s6 s8 s10 s14 s2 s4",
    "s12 s5 s13 s9 s1 s7 s3 s11 s6 s8 s10 s14 s2 s4",
    "s12 s5 s1 s13 s9 s7 s3 s11 s6 s8 s10 s14 s2 s4",
    "s1 s9 s12 s5 s7 s3 s11 s6 s8 s10 s13 s14 s2 s4",
    "s5 s12 s9 s1 s7 s3 s11 s6 s13 s8 s10 s14 s2 s4",
    "s5 s9 s1 s12 s7 s3 s11 s6 s13 s8 s10 s14 s2 s4",
]


def test_captaincook_pancakes_floater_keeps_the_places_the_plain_model_gives_it() -> None:
    """Regression (CaptainCook4D, Blender Banana Pancakes, 2026-12-18): step s13
    (chop a strawberry) may come any time before s2; it is named floating, and
    its scope was the smallest group it always landed strictly inside, which
    left out coming first: the plain model, where s13 is a child of the first
    u-group, accepts that, so robust learning rejected valid orders the plain
    model accepts (0.81 of the task graph's orders against 0.95)."""
    demos = [r.split() for r in PANCAKES]
    plain = learn(demos)
    model = learn(demos, floating="auto")
    assert model.floating == ("s13",)
    first = "s13 s5 s9 s1 s12 s7 s3 s11 s6 s8 s10 s14 s2 s4".split()
    assert plain.accepts(first) and model.accepts(first)
    last = "s5 s9 s1 s12 s7 s3 s11 s6 s8 s10 s13 s14 s2 s4".split()
    assert model.accepts(last)
    # the demos alone would give the narrower scope
    from templan.robust._learn import scope_and_breaks

    interval, _ = scope_and_breaks(model.core._require(), demos, "s13")
    assert interval is not None and model.scope("s13") is None


def test_a_floaters_scope_never_rejects_a_place_the_plain_model_allows() -> None:
    """Every plan of the plain model whose other actions form a plan of the
    core is accepted by the robust model (brute force over small random sets
    with one injected action, named or found)."""
    rng = random.Random(11)
    checked = 0
    for _ in range(150):
        m = parse(ref_text(random_model(rng, rng.randint(3, 6))))
        demos = [list(m.sample(rng)) for _ in range(rng.randint(3, 5))]
        for d in demos:
            d.insert(rng.randint(0, len(d)), "X")
        plain = learn(demos)
        for model in (learn_robust(demos, floating=["X"]), learn(demos, floating="auto")):
            if not model.floating:
                continue
            (f,) = model.floating
            tree = plain._require()
            if tree.kind[tree.parent[tree.index[f]]] != U:
                continue
            checked += 1
            for plan in plain.plans():
                core_plan = [a for a in plan if a != f]
                if model.core.accepts(core_plan):
                    assert model.accepts(plan), (demos, plan)
    assert checked >= 50


#: Nine recordings of a task graph of 12 steps by people with habits
#: (``benchmarks/bench_habits.py``, task 1 of seed 0): s3 has no predecessor
#: and need only come before s5 and s7, and the persons move it about while
#: keeping their own order of most of the rest.
FREE_STEP = [
    "s1 s11 s0 s4 s2 s3 s6 s10 s5 s7 s8 s9",
    "s11 s1 s0 s4 s2 s3 s10 s6 s5 s7 s8 s9",
    "s4 s11 s1 s0 s2 s3 s6 s10 s5 s7 s8 s9",
    "s11 s1 s0 s4 s2 s10 s3 s6 s5 s7 s8 s9",
    "s1 s3 s11 s4 s2 s0 s10 s6 s5 s7 s8 s9",
    "s3 s1 s11 s4 s2 s0 s10 s6 s5 s7 s8 s9",
    "s3 s1 s11 s4 s2 s0 s10 s6 s5 s7 s8 s9",
    "s11 s1 s0 s4 s2 s3 s6 s10 s5 s7 s8 s9",
    "s11 s1 s4 s0 s3 s2 s6 s10 s5 s7 s8 s9",
]


def test_a_free_step_among_habits_is_not_floating(monkeypatch: pytest.MonkeyPatch) -> None:
    """Regression (2026-12-18): the recordings above counted as 9 independent
    draws for the floater tests (8 distinct in s3's u-group), and s3 was named
    floating (5.7 bits restored, chance 0.0017); without it the others are in
    6 distinct orders whose u-groups keep more pairs of children in one order
    than independent draws would (habits, worth 4 draws), and with 4 draws as
    much structure has a chance of 0.0037, above the level.  With the habit
    test switched off it is named again."""
    import templan.robust._learn as robust_learn

    demos = [r.split() for r in FREE_STEP]
    assert robust_learn.core_draws(demos, "s3") == 4
    model = learn(demos, floating="auto")
    assert model.floating == () and model == learn(demos)
    monkeypatch.setattr(robust_learn, "core_draws", lambda demos, action: 10**9)
    assert learn(demos, floating="auto").floating == ("s3",)


def test_habit_draws_counts_pairs_of_any_u_group_as_one_by_one() -> None:
    """The unanimous pairs counted on bit sets, and the pairs' chances grouped by
    weight, give the number of draws that comparing every pair one by one gives
    (random sets of random models, demos drawn uniformly or habitually); and a
    u-group of more than 64 children, left out of the habit test before
    2026-12-18, is counted: demos that keep its children in one of two orders
    with a few moves are worth fewer draws than there are demos."""
    from templan.learn import positions
    from templan.robust._detect import _first_actions
    from templan.robust._diagnose import _child_orders, _pair_draws, habit_draws

    def one_by_one(tree, pos_list) -> int:  # the code before 2026-12-18, for m <= 64
        agree, shares = 0, []
        starts = _first_actions(tree)
        for v, orders in _child_orders(tree, pos_list):
            m = len(orders[0])
            kids = tree.children[v]
            weight = [starts[c] for c in kids]
            ranks = [{c: i for i, c in enumerate(order)} for order in orders]
            for a in range(m):
                for b in range(a + 1, m):
                    shares.append(weight[a] / (weight[a] + weight[b]))
                    forward = ranks[0][a] < ranks[0][b]
                    agree += all((r[a] < r[b]) == forward for r in ranks[1:])
        return _pair_draws(agree, shares, len(pos_list), 0.05) if shares else len(pos_list)

    rng = random.Random(21)
    fewer = 0
    for trial in range(120):
        m = parse(ref_text(random_model(rng, rng.randint(4, 14))))
        k = rng.randint(3, 9)
        if trial % 2:
            demos = [list(m.sample(rng)) for _ in range(k)]
        else:  # habits: two orders, each repeated with one neighbour swap at most
            habits = [list(m.sample(rng)) for _ in range(2)]
            demos = []
            for _ in range(k):
                d = list(rng.choice(habits))
                i = rng.randrange(len(d) - 1)
                d[i], d[i + 1] = d[i + 1], d[i]
                demos.append(d)
        demos = [list(d) for d in dict.fromkeys(tuple(d) for d in demos)]
        if len(demos) < 3:
            continue
        tree = learn(demos)._require()
        pos = [positions(d, tree.index, tree.names, None) for d in demos]
        assert habit_draws(tree, pos) == one_by_one(tree, pos)
        fewer += habit_draws(tree, pos) < len(demos)
    assert fewer >= 10
    names = [f"a{i}" for i in range(100)]
    orders = [rng.sample(names, 100) for _ in range(2)]  # two persons' orders
    demos = []
    for j in range(8):
        d = list(orders[j % 2])
        d.insert(rng.randrange(100), d.pop(rng.randrange(100)))  # one step moved
        demos.append(d)
    tree = learn(demos)._require()
    assert tree.kind[tree.root] == U and len(tree.children[tree.root]) > 64
    pos = [positions(d, tree.index, tree.names, None) for d in demos]
    assert habit_draws(tree, pos) < 8
    assert one_by_one(tree, pos) == habit_draws(tree, pos)
