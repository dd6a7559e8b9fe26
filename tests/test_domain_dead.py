"""Dead-state pruning, dynamic splitting and the flat search of the structural counter.

`Domain.count()` proves some domains have no valid plan without search
(relaxed reachability with precedences, supply and demand of consumed facts),
prunes dead states inside the search, splits a state into parts once the
facts that tied them are settled, and counts components of actions by their
signatures (requires, adds, deletes).  Each must keep counts exact: here
they are compared with simulating every order of the actions, on random
domains with and without valid plans, and `sample()`, `plans()` and
`planner().valid_next()` are checked against the same list of valid plans.

A component's search switches that machinery on only after
``_PRUNE_AFTER`` states of the plain block search, so the small domains
here are checked with it on from the first state (0), switched on in the
middle of the search (2) and at the default.
"""

from __future__ import annotations

import itertools
import math
import random
import sys
from pathlib import Path

import pytest

import templan
from templan.domain import Domain, counting
from templan.domain.counting import _unreachable

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_nomodel import broken_spec, dense_spec, free_spec  # noqa: E402
from test_domain_counting import brute_count, random_domain, simulate  # noqa: E402

DEFAULT_PRUNE_AFTER = counting._PRUNE_AFTER


@pytest.fixture(params=[0, 2, DEFAULT_PRUNE_AFTER], ids=lambda p: f"prune_after={p}")
def prune_after(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> int:
    """When a component's search switches dead states, splitting and the flat search on."""
    monkeypatch.setattr(counting, "_PRUNE_AFTER", request.param)
    return request.param


def valid_plans(spec: dict) -> set[tuple[str, ...]]:
    names = list(spec["actions"])
    return {p for p in itertools.permutations(names) if simulate(spec, p)}


def check_all(spec: dict) -> None:
    """count, plans, sample and valid_next against every order of the actions."""
    expected = valid_plans(spec)
    domain = Domain.from_dict(spec)
    assert domain.count() == len(expected), spec
    assert set(domain.plans()) == expected, spec
    if not expected:
        with pytest.raises(templan.TemplanError):
            domain.sample(random.Random(0))
        return
    rng = random.Random(1)
    for _ in range(3):
        assert domain.sample(rng) in expected
    # valid_next offers exactly the actions that start a valid plan.
    planner = Domain.from_dict(spec).planner()
    assert set(planner.valid_next()) == {p[0] for p in expected}, spec
    first = min(expected)
    planner = planner.step(first[0])
    assert set(planner.valid_next()) == {p[1] for p in expected if p[0] == first[0]}, spec


def small_random(rng: random.Random, n: int) -> dict:
    """A random no-model domain over a few facts, often with no valid plan."""
    pick = rng.randrange(4)
    if pick == 0:
        return dense_spec(n, rng, n_facts=rng.randint(2, 4))
    if pick == 1:
        return broken_spec(max(n, 4), rng)
    if pick == 2:
        return free_spec(n, rng, n_facts=rng.randint(2, 4))
    facts = [f"f{i}" for i in range(rng.randint(1, 3))]
    actions: dict[str, dict] = {}
    for i in range(n):
        entry: dict[str, list[str]] = {}
        if rng.random() < 0.7:
            entry["requires"] = rng.sample(facts, 1)
        if rng.random() < 0.5:
            entry["adds"] = rng.sample(facts, 1)
        if rng.random() < 0.6:
            entry["deletes"] = rng.sample(facts, 1)
        if i and rng.random() < 0.3:
            entry["after"] = [f"a{rng.randrange(i)}"]
        actions[f"a{i}"] = entry
    spec: dict = {"initial": rng.sample(facts, rng.randint(0, len(facts))), "actions": actions}
    if rng.random() < 0.3:
        spec["goal"] = rng.sample(facts, 1)
    return spec


@pytest.mark.parametrize("seed", range(60))
def test_counts_and_walks_match_every_order(seed: int, prune_after: int) -> None:
    rng = random.Random(seed)
    check_all(small_random(rng, rng.randint(3, 7)))


@pytest.mark.parametrize("seed", range(20))
def test_model_domains_match_brute_force_whenever_pruning_starts(
    seed: int, prune_after: int
) -> None:
    # Random models (and some domains without one) with STRIPS conditions:
    # the block search with dead states and splitting, from any state on.
    rng = random.Random(500 + seed)
    for _ in range(12):
        spec = random_domain(rng, rng.randint(2, 8))
        try:
            domain = Domain.from_dict(spec)
        except templan.DomainError:
            continue
        expected = brute_count(spec)
        assert domain.count() == expected, spec
        if expected:
            plan = domain.sample(random.Random(seed))
            assert simulate(spec, plan), spec
            assert len(set(domain.plans())) == expected, spec


def test_model_domains_keep_the_plain_block_search() -> None:
    # robot_kitting without demonstrations: its one big component takes a few
    # hundred states of the block search, too few for the flat search to be
    # switched on (it cost 2.4x the time there, for the same states).
    from random_domains import kitting_spec

    domain = Domain.from_dict(kitting_spec())
    assert domain.count() == 6_028_296_649_145_971_200_000
    tags = {key[0] for key in domain._engine().counter.memo}
    assert "P" not in tags and "C" in tags


def test_many_small_domains_count_exactly(prune_after: int) -> None:
    rng = random.Random(2026)
    zeros = 0
    for _ in range(150):
        spec = small_random(rng, rng.randint(2, 7))
        expected = len(valid_plans(spec))
        zeros += expected == 0
        assert Domain.from_dict(spec).count() == expected, spec
    assert zeros >= 20  # domains with no valid plan were drawn too


@pytest.mark.parametrize("seed", range(8))
def test_flat_search_equals_plain_search_at_twelve_actions(seed: int, prune_after: int) -> None:
    # Too many orders to list: the plain memoised search over (actions done,
    # facts) is the reference.
    spec = dense_spec(12, random.Random(seed), n_facts=4)
    domain = Domain.from_dict(spec)
    assert domain.count() == domain._engine().search_count()
    if prune_after == 0:  # the flat search ran
        assert any(key[0] == "P" for key in domain._engine().counter.memo)


def test_no_plan_is_proved_without_search() -> None:
    for seed in range(6):
        domain = Domain.from_dict(broken_spec(80, random.Random(seed)))
        assert domain.count(max_states=1) == 0  # no state needed
        assert list(domain.plans(max_states=1)) == []


def test_unreachable_conditions() -> None:
    f, g = 1, 2
    # b requires f; nothing adds it.
    assert _unreachable([0, f], [0, 0], [0, 0], 0, 0, [])
    # b requires f; its only adder a must come after b.
    assert _unreachable([0, f], [f, 0], [0, 0], 0, 0, [(1, 0)])
    assert not _unreachable([0, f], [f, 0], [0, 0], 0, 0, [(0, 1)])
    # Two consumers of f (require and delete it), f true, no adder: only one can run.
    assert _unreachable([f, f], [0, 0], [f, f], f, 0, [])
    # ... an adder that does not need f makes room for the second one.
    assert not _unreachable([f, f, 0], [0, 0, f], [f, f, 0], f, 0, [])
    # ... an adder that needs f cannot run once f is gone.
    assert _unreachable([f, f, f | g], [0, 0, f], [f, f, 0], f | g, 0, [])
    # The goal needs a fact nothing makes true.
    assert _unreachable([0], [0], [0], 0, g, [])
    # A cycle through a fact and a precedence: a needs f from b, b after a.
    assert _unreachable([f, 0], [0, f], [0, 0], 0, 0, [(0, 1)])


def test_settled_facts_split_a_state_into_parts(prune_after: int) -> None:
    # `open` starts false and only `unlock` adds it; nothing deletes it, so once
    # it is true every reader is free: 1 * 6! orders of the readers, times the
    # interleavings, and a reader of it cannot start first.
    actions = {"unlock": {"adds": ["open"]}}
    for i in range(6):
        actions[f"use{i}"] = {"requires": ["open", "hand"], "deletes": ["hand"]}
        actions[f"free{i}"] = {"adds": ["hand"], "requires": ["open"]}
    spec = {"initial": ["hand"], "actions": actions}
    domain = Domain.from_dict(spec)
    assert domain.count() == domain._engine().search_count()
    assert domain.planner().valid_next() == ("unlock",)


def two_gripper_spec(k: int) -> dict:
    """k pick/place pairs on gripper A and k on gripper B: two independent parts."""
    actions: dict[str, dict] = {}
    for g, start in (("A", 0), ("B", k)):
        for i in range(start, start + k):
            actions[f"pick{i}"] = {
                "requires": [f"free{g}"],
                "deletes": [f"free{g}"],
                "adds": [f"hold{i}"],
            }
            actions[f"place{i}"] = {
                "requires": [f"hold{i}"],
                "deletes": [f"hold{i}"],
                "adds": [f"free{g}"],
            }
    return {"initial": ["freeA", "freeB"], "actions": actions}


@pytest.mark.parametrize("k", [2, 4, 6])
def test_lower_bound_counts_every_part_of_a_product(k: int) -> None:
    # Out of budget at once, the parts not yet explored used to count zero, and
    # so did their product (the whole domain).  Each part now gets the valid
    # plans found depth first: at least the interleavings of the two parts.
    spec = two_gripper_spec(k)
    exact = Domain.from_dict(spec).count()
    assert exact == math.comb(4 * k, 2 * k) * math.factorial(k) ** 2
    with pytest.raises(templan.BudgetExceededError) as info:
        Domain.from_dict(spec).count(max_states=1)
    assert math.comb(4 * k, 2 * k) <= info.value.lower_bound <= exact


@pytest.mark.parametrize("seed", range(40))
def test_lower_bound_is_proven_and_finds_a_plan(seed: int, prune_after: int) -> None:
    # Against every order of the actions: a budget of 1 to 40 states gives a
    # bound no larger than the count.  Without a model and a goal, it is at
    # least 1 when there is a valid plan (small domains fit in the
    # witnesses' share); on a model, a witness of one group may leave the
    # next group no valid start, so there it may stay 0.
    rng = random.Random(700 + seed)
    for spec, sure in (
        (small_random(rng, rng.randint(3, 6)), True),
        (random_domain(rng, 7), False),
    ):
        spec.pop("goal", None)
        try:
            Domain.from_dict(spec)
        except templan.DomainError:
            continue
        exact = brute_count(spec)
        for states in (1, 3, 10, 40):
            try:
                got = Domain.from_dict(spec).count(max_states=states)
            except templan.BudgetExceededError as err:
                assert err.lower_bound is not None
                assert 0 <= err.lower_bound <= exact, spec
                if sure:
                    assert (err.lower_bound > 0) == (exact > 0), spec
            else:
                assert got == exact, spec
