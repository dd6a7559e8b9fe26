"""summarise / combine / to_model: learning as an associative, commutative reduction."""

from __future__ import annotations

import pickle
import random

import pytest
from hypothesis import given
from hypothesis import strategies as st

from templan import DemoError, learn, parse
from templan.summary import combine, identity, summarise, summarise_all, to_model

from strategies import models_with_demos


@given(models_with_demos(max_actions=9, max_demos=6), st.integers(0, 2**32 - 1))
def test_map_reduce_equals_learn_in_any_grouping(case: tuple[object, list], seed: int) -> None:
    _, demos = case
    ref = demos[0]
    parts = [summarise(d, ref) for d in demos]
    rng = random.Random(seed)
    while len(parts) > 1:  # random reduction tree
        i = rng.randrange(len(parts) - 1)
        parts[i : i + 2] = [combine(parts[i], parts[i + 1])]
    model = to_model(parts[0])
    assert model == learn(demos) and str(model) == str(learn(demos))
    assert model.n_demos == len(demos)
    model._check()


@given(models_with_demos(max_actions=9, max_demos=3), models_with_demos(max_actions=9))
def test_combine_is_associative_and_commutative(case: tuple[object, list], other: object) -> None:
    _, demos = case
    ref = demos[0]
    a, b, c = (summarise(demos[i % len(demos)], ref) for i in range(3))
    assert combine(a, combine(b, c)) == combine(combine(a, b), c) == combine(a, b, c)
    assert combine(a, b) == combine(b, a)


@given(models_with_demos(max_actions=9, max_demos=4), st.integers(0, 2**32 - 1))
def test_reference_may_be_any_plan_of_the_model(case: tuple[object, list], seed: int) -> None:
    _, demos = case
    model = learn(demos)
    ref = model.sample(random.Random(seed))
    assert to_model(summarise_all(demos, ref)) == model
    assert to_model(summarise_all(demos, model)) == model


def test_identity_and_pickle() -> None:
    ref = list("abcd")
    s = summarise(list("bdac"), ref)
    assert combine(identity(ref), s).right == s.right
    assert pickle.loads(pickle.dumps(s)) == s
    assert "2 demo(s)" in repr(combine(s, s))
    assert s != 5
    assert str(to_model(combine(identity(ref), s))) == "[a b c d]"


def test_errors() -> None:
    ref = list("abc")
    with pytest.raises(DemoError, match="bare string"):
        summarise("abc", ref)
    with pytest.raises(DemoError, match="bare string"):
        summarise(list("abc"), "abc")
    with pytest.raises(DemoError, match="position 1: unknown action 'x'"):
        summarise(list("axc"), ref)
    with pytest.raises(DemoError, match="different reference orders"):
        combine(summarise(ref, ref), summarise(list("bac"), list("bac")))
    with pytest.raises(DemoError, match="at least one"):
        combine()
    with pytest.raises(DemoError, match="expected a Summary"):
        combine(5)  # type: ignore[arg-type]
    with pytest.raises(DemoError, match="expected a Summary"):
        to_model(5)  # type: ignore[arg-type]
    with pytest.raises(DemoError, match="demo 2, position 2: repeated"):
        summarise_all([list("abc"), list("aba")], ref)
    with pytest.raises(DemoError, match="no demos"):
        summarise_all([], ref)


def test_thesis_series_1() -> None:
    demos = [list(d) for d in ["abcdefghijkl", "bdacefgkljih", "kljihabdcefg"]]
    model = to_model(summarise_all(demos, demos[0]))
    assert model == parse("{<[abcd]efg>{hij<kl>}}", compact=True)
