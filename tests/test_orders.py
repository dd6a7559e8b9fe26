"""count(), plans() and sample() against enumeration of permutations."""

from __future__ import annotations

import math
import random
from collections import Counter

import pytest
from hypothesis import given

from templan import TEM, learn, parse
from templan._reference import ref_count, ref_plans, ref_text

from strategies import all_models, models


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5])
def test_plans_equal_reference_for_every_small_model(n: int) -> None:
    for nested in all_models(n):
        model = parse(ref_text(nested))
        plans = list(model.plans())
        assert len(plans) == len(set(plans)) == model.count() == ref_count(nested)
        assert set(plans) == set(ref_plans(nested))
        assert plans[0] == model.actions
        assert all(isinstance(p, tuple) for p in plans)


@given(models(max_actions=8))
def test_plans_unique_counted_and_accepted(nested: object) -> None:
    model = parse(ref_text(nested))
    plans = list(model.plans())
    assert len(plans) == len(set(plans)) == model.count()
    assert all(model.accepts(p) for p in plans)


def test_counts_of_the_thesis_models() -> None:
    assert parse("{<[a b c d] e f g> {h i j <k l>}}").count() == 2 * 24 * 2
    assert parse("<a b c>").count() == 1
    assert parse("[a b c d e f g h i j]").count() == 3628800
    assert TEM().count() == 0


def test_tester_count_is_exact(tester_demos: list[list[str]]) -> None:
    model = learn(tester_demos)
    expected = 1
    for g in model.groups():
        expected *= {"s": 1, "r": 2, "u": math.factorial(len(g.children))}[g.kind]
    assert model.count() == expected
    assert isinstance(model.count(), int)


def product_formula(model: TEM) -> int:
    """count() the slow obvious way: multiply 1, 2 or k! for each group in turn."""
    total = 1
    for g in model.groups():
        total *= {"s": 1, "r": 2, "u": math.factorial(len(g.children))}[g.kind]
    return total


@pytest.mark.parametrize("seed", range(6))
def test_count_equals_the_product_formula_on_wide_models(seed: int) -> None:
    """Big counts: u-groups of 2..100 children (some above the prime-exponent bound 64)."""
    rng = random.Random(seed)
    names = iter(f"a{i}" for i in range(10**6))
    kinds = "<{["

    def group(depth: int) -> str:
        k = rng.choice([2, 3, 4, 5, 6, 7, 30, 63, 64, 65, 100]) if depth < 2 else rng.randint(2, 6)
        kind = rng.choice(kinds) if k > 2 else rng.choice("<{")
        deeper = depth < 3
        kids = [
            group(depth + 1) if deeper and rng.random() < 0.3 else next(names) for _ in range(k)
        ]
        return kind + " ".join(kids) + {"<": ">", "{": "}", "[": "]"}[kind]

    model = parse(group(0))
    assert model.count() == product_formula(model)


def test_count_of_one_wide_u_group_and_a_deep_chain() -> None:
    assert parse("[" + " ".join(f"a{i}" for i in range(300)) + "]").count() == math.factorial(300)
    chain = "a0"
    for i in range(1, 3000):
        chain = f"{{{chain} a{i}}}" if i % 2 else f"[{chain} a{i} b{i}]"
    model = parse(chain)
    assert model.count() == 2**1500 * 6**1499 == product_formula(model)


def test_plans_is_lazy() -> None:
    model = parse("[" + " ".join(f"a{i}" for i in range(20)) + "]")
    it = model.plans()
    first = [next(it) for _ in range(3)]
    assert len(set(first)) == 3


def test_sample_is_uniform() -> None:
    model = parse("<{a b} [c d e]>")  # 12 plans
    rng = random.Random(12345)
    counts = Counter(model.sample(rng) for _ in range(12000))
    assert set(counts) == set(model.plans())
    # chi-square with 11 degrees of freedom; 31.3 is the 0.999 quantile
    chi2 = sum((c - 1000) ** 2 / 1000 for c in counts.values())
    assert chi2 < 31.3


@given(models(max_actions=10))
def test_samples_are_accepted(nested: object) -> None:
    model = parse(ref_text(nested))
    rng = random.Random(0)
    for _ in range(10):
        assert model.accepts(model.sample(rng))


def test_sample_is_deterministic_per_seed() -> None:
    model = parse("[a b c d e f]")
    assert model.sample(random.Random(3)) == model.sample(random.Random(3))
    assert model.accepts(model.sample())
