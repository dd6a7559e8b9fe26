"""learn() and TEM.add(): against the brute-force reference, the thesis, TESTER."""

from __future__ import annotations

import itertools
import random
from collections import Counter

import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from templan import TEM, DemoError, learn, parse
from templan._reference import ref_learn, ref_text

from strategies import all_models, models_with_demos, random_model

# -- the oracle -----------------------------------------------------------------


@given(models_with_demos(max_actions=9, max_demos=5))
@example((("u", ("a", "b", "c")), [("a", "b", "c"), ("c", "b", "a"), ("a", "c", "b")]))
def test_learn_equals_reference(case: tuple[object, list[tuple[str, ...]]]) -> None:
    _, demos = case
    model = learn(demos)
    model._check()
    assert str(model) == ref_text(ref_learn(demos))


@given(st.integers(1, 9), st.integers(1, 5), st.integers(0, 2**32 - 1))
def test_learn_arbitrary_permutations_equals_reference(n: int, k: int, seed: int) -> None:
    """Demos that are arbitrary permutations (not drawn from a model)."""
    rng = random.Random(seed)
    actions = [chr(97 + i) for i in range(n)]
    demos = []
    for _ in range(k):
        d = actions[:]
        rng.shuffle(d)
        demos.append(d)
    model = learn(demos)
    model._check()
    assert str(model) == ref_text(ref_learn(demos))


@pytest.mark.parametrize("n", [2, 3, 4])
def test_learn_all_pairs_of_permutations(n: int) -> None:
    """Exhaustive: every pair of permutations of up to 4 actions."""
    actions = [chr(97 + i) for i in range(n)]
    for second in itertools.permutations(actions):
        demos = [actions, list(second)]
        assert str(learn(demos)) == ref_text(ref_learn(demos))


def test_learn_all_triples_of_permutations_of_four() -> None:
    actions = list("abcd")
    perms = list(itertools.permutations(actions))
    for second, third in itertools.product(perms, repeat=2):
        demos = [actions, list(second), list(third)]
        assert str(learn(demos)) == ref_text(ref_learn(demos))


@given(models_with_demos(max_actions=9, max_demos=6), st.integers(0, 2**32 - 1))
def test_incremental_add_in_any_order_equals_batch(
    case: tuple[object, list[tuple[str, ...]]], seed: int
) -> None:
    _, demos = case
    batch = learn(demos)
    shuffled = demos[:]
    random.Random(seed).shuffle(shuffled)
    model = TEM()
    for d in shuffled:
        model.add(d)
        model._check()
    assert model == batch
    assert model.n_demos == len(demos)
    assert learn(shuffled) == batch


@given(models_with_demos(max_actions=9, max_demos=5))
def test_learning_ignores_repeats(case: tuple[object, list[tuple[str, ...]]]) -> None:
    _, demos = case
    assert learn(demos + demos[::-1]) == learn(demos)


@given(models_with_demos(max_actions=9, max_demos=5))
def test_every_demo_is_accepted(case: tuple[object, list[tuple[str, ...]]]) -> None:
    _, demos = case
    model = learn(demos)
    assert all(model.accepts(d) for d in demos)


@given(models_with_demos(max_actions=9, max_demos=4), st.integers(0, 2**32 - 1))
def test_add_returns_whether_the_model_changed(
    case: tuple[object, list[tuple[str, ...]]], seed: int
) -> None:
    nested, demos = case
    model = learn(demos)
    target = parse(ref_text(nested))
    plan = target.sample(random.Random(seed))
    was_accepted = model.accepts(plan)
    before = model.copy()
    changed = model.add(plan)
    assert changed == (not was_accepted)
    assert (model == before) == (not changed)


def test_learning_from_all_plans_gives_back_the_model() -> None:
    rng = random.Random(5)
    for _ in range(200):
        nested = random_model(rng, rng.randint(1, 6))
        target = parse(ref_text(nested))
        assert learn(target.plans()) == target


# -- the thesis' worked examples (errata applied) -----------------------------------

SERIES_1 = ["abcdefghijkl", "bdacefgkljih", "kljihabdcefg"]
SERIES_2 = ["abcdefghjkl", "hjkldefgbac", "ljkhdefgbca"]


def test_series_1() -> None:
    model = learn([list(d) for d in SERIES_1])
    assert model.notation(compact=True) == "{<[abcd]efg>{hij<kl>}}"
    assert str(model) == "{<[a b c d] e f g> {h i j <k l>}}"
    # Chapter 3: the intermediate groups named in the text
    groups = {"".join(g.actions) for g in model.groups()}
    assert {"abcd", "hijkl", "kl", "abcdefg"} <= groups


def test_series_1_has_twelve_actions() -> None:  # erratum 4
    assert len(learn([list(d) for d in SERIES_1]).actions) == 12


def test_series_2() -> None:
    model = learn([list(d) for d in SERIES_2])
    assert model.notation(compact=True) == "{[abc]<defg>{h<jk>l}}"


def test_chapter_3_example_tem() -> None:
    """{ab<cd>} produces only abcd and cdba; {{ab}<cd>} the four listed orders."""
    model = parse("{ab<cd>}", compact=True)
    assert sorted("".join(p) for p in model.plans()) == ["abcd", "cdba"]
    other = parse("{{ab}<cd>}", compact=True)
    assert sorted("".join(p) for p in other.plans()) == ["abcd", "bacd", "cdab", "cdba"]
    assert learn([list(p) for p in other.plans()]) == other


def test_chapter_4_example_1() -> None:
    """Example 1 with erratum 1: the new demo is onklmjifhagebcd."""
    # T_i is U = <W X Z> with W = {abcde}, X = [fgh], Z = {Y mno}, Y = <ijkl>
    # (Figure 4.1); any demos that teach it will do.
    t_i = parse("<{abcde}[fgh]{<ijkl>mno}>", compact=True)
    model = learn(t_i.teaching_set())
    assert model == t_i
    assert model.add(list("onklmjifhagebcd"))
    assert model == parse("{{on[<kl>m{ji}]}[fhag{e{bcd}}]}", compact=True)


def test_chapter_4_example_1_printed_demo_gives_bcde() -> None:
    """The demo as printed (onklmjifhagbcde) yields {bcde}, not {e{bcd}} (erratum 1)."""
    t_i = parse("<{abcde}[fgh]{<ijkl>mno}>", compact=True)
    model = learn(t_i.teaching_set())
    model.add(list("onklmjifhagbcde"))
    assert "{b c d e}" in str(model)


def test_u_group_of_four_from_two_demos() -> None:
    assert learn([list("abcd"), list("bdac")]).notation(compact=True) == "[abcd]"


def test_three_child_u_group_needs_the_right_three_demos() -> None:  # erratum 2
    assert learn([list("abc"), list("cba"), list("acb")]).notation(compact=True) == "{a{bc}}"
    assert learn([list("abc"), list("acb"), list("bac")]).notation(compact=True) == "[abc]"


def test_single_demo_is_a_single_s_group() -> None:
    assert str(learn([["a", "b", "c"]])) == "<a b c>"
    assert str(learn([["x"]])) == "x"


def test_two_actions() -> None:
    assert str(learn([["a", "b"]])) == "<a b>"
    assert str(learn([["a", "b"], ["b", "a"]])) == "{a b}"


# -- TESTER -------------------------------------------------------------------------


def test_tester(tester_demos: list[list[str]]) -> None:
    model = learn(tester_demos)
    model._check()
    kinds = Counter(g.kind for g in model.groups())
    assert len(model.actions) == 125
    assert sum(kinds.values()) == 67
    assert kinds == {"u": 26, "r": 23, "s": 18}
    assert max(len(g.children) for g in model.groups()) == 6
    depth = max(model._tree.leaf_depths()) + 1
    assert depth == 8
    assert len(model.teaching_set()) == 3


def test_tester_is_order_independent(tester_demos: list[list[str]]) -> None:
    forward = learn(tester_demos)
    for perm in itertools.permutations(tester_demos):
        assert learn(perm) == forward


#: sha256 of shared/data/tester_demos.txt, the thesis author's file, so that the
#: package's copy is checked even where ../shared is absent.
TESTER_SHA256 = "c79efe2fe50a56973610a9f95e023426572493a1e3706f01c89ed1d6067127bf"


def test_package_copy_of_tester_matches_shared(tester_demos: list[list[str]]) -> None:
    import hashlib
    import os
    from importlib.resources import files
    from pathlib import Path

    shipped = files("templan").joinpath("data/tester_demos.txt").read_bytes()
    text = shipped.decode()
    assert [line.split() for line in text.splitlines() if line.strip()] == tester_demos
    assert hashlib.sha256(shipped).hexdigest() == TESTER_SHA256
    shared = Path(os.environ.get("TEMPLAN_SHARED", Path(__file__).parents[2] / "shared"))
    original = shared / "data" / "tester_demos.txt"
    if original.exists():  # beside the repository on the project's machines: the same bytes
        assert original.read_bytes() == shipped


# -- all small models ------------------------------------------------------------------


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5])
def test_every_small_model_relearns_from_its_plans(n: int) -> None:
    for nested in all_models(n):
        target = parse(ref_text(nested))
        plans = list(target.plans())
        assert str(learn(plans)) == ref_text(ref_learn(plans)) == ref_text(nested)


# -- bad input (the model is unchanged after every error) ----------------------------------


def test_bare_string_is_rejected_with_a_hint() -> None:
    with pytest.raises(DemoError, match=r"bare string.*\.split\(\)"):
        learn(["abc"])
    with pytest.raises(DemoError, match="bare string"):
        learn("abc")
    model = learn([["a", "b", "c"]])
    with pytest.raises(DemoError, match=r"list\(\)"):
        model.add("abc")


def test_no_demos() -> None:
    with pytest.raises(DemoError, match="no demos"):
        learn([])
    with pytest.raises(DemoError, match="no demos"):
        learn(iter(()))


def test_not_iterable() -> None:
    with pytest.raises(DemoError, match="iterable"):
        learn(5)  # type: ignore[arg-type]
    with pytest.raises(DemoError, match="not int"):
        learn([5])  # type: ignore[list-item]


@pytest.mark.parametrize(
    ("demos", "pattern"),
    [
        ([[]], "demo 1: empty demo"),
        ([["a", "b", "a"]], r"demo 1, position 2: repeated action 'a' \(first at position 0\)"),
        ([["a", ""]], "demo 1, position 1: bad action name"),
        ([["a", "b c"]], "position 1: bad action name"),
        ([["a", "<b>"]], "position 1: bad action name"),
        ([["a", "b,"]], "position 1: bad action name"),
        ([["a", 3]], "position 1: action names must be strings, not int"),
        ([["a", "b"], ["a", "c"]], "demo 2, position 1: unknown action 'c'"),
        ([["a", "b"], ["a", "b", "b"]], "demo 2, position 2: repeated action"),
        ([["a", "b", "c"], ["a", "c"]], r"demo 2: missing action 'b' \(the demo has 2 of 3"),
        ([["a", "b"], []], "demo 2: empty demo"),
        ([["a", "b"], ["a", None]], "demo 2, position 1: action names must be strings"),
        ([["grasp", "lift"], ["grsp", "lift"]], "did you mean 'grasp'"),
    ],
)
def test_demo_errors_name_demo_position_and_action(demos: list[list[object]], pattern: str) -> None:
    with pytest.raises(DemoError, match=pattern):
        learn(demos)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "bad",
    [
        [],
        ["a", "b"],
        ["a", "b", "c", "d"],
        ["a", "b", "x"],
        ["a", "a", "b"],
        "abc",
        [1, 2, 3],
        None,
    ],
)
def test_failed_add_leaves_the_model_unchanged(bad: object) -> None:
    model = learn([["a", "b", "c"], ["b", "a", "c"]])
    before_text, before_n, before_summary = str(model), model.n_demos, model._generator()
    with pytest.raises(DemoError):
        model.add(bad)  # type: ignore[arg-type]
    assert str(model) == before_text
    assert model.n_demos == before_n
    assert model._generator() == before_summary
    model._check()


def test_error_is_also_a_value_error() -> None:
    with pytest.raises(ValueError):
        learn([["a", "a"]])


def test_learn_does_not_modify_its_input() -> None:
    demos = [["a", "b", "c"], ["c", "b", "a"]]
    copy = [d[:] for d in demos]
    learn(demos)
    assert demos == copy


def test_learn_accepts_a_generator_and_tuples() -> None:
    demos = (tuple(d) for d in ["abc", "bac"])
    assert str(learn(demos)) == "<{a b} c>"


def test_tem_constructor_learns() -> None:
    assert TEM([list("abc"), list("bac")]) == parse("<{a b} c>")
    assert str(TEM()) == "" and TEM().n_demos == 0
