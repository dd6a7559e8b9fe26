"""Readers lifted out of the flat search, and lower bounds that respect the goal.

A *reader* (an action that requires facts, writes none that matter and is
tied by no precedence) never changes the facts, so the flat search of a
domain with no model counts the writers' orders and places the readers in
their gaps at once (`counting._Counter._lift`, `_gen_lifted`): the readers
leave the search state.  Counts must stay exact: here they are compared with
an oracle written for this file (every permutation of the actions,
simulated), on random domains of 8-10 actions rich in readers, with and
without goals, deletes and precedences, with the lifting switched on from
the first state and at the default, and with it limited to a few reader
kinds; and with the counter without lifting on domains of 14-30 actions.

Out of budget, the lower bound must be at least 1 whenever a valid plan
exists (small domains fit in the witnesses' share): the witnesses stop at a
successor that can meet the goal, and when they still find nothing a
depth-first search for one whole plan decides.
"""

from __future__ import annotations

import itertools
import random
import sys
from pathlib import Path

import pytest

import templan
from templan.domain import Domain, counting

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_nomodel import dense_spec, free_spec  # noqa: E402
from random_domains import random_state_spec  # noqa: E402


def valid(spec: dict, plan: tuple[str, ...]) -> bool:
    """Does `plan` (every action once) keep the precedences, requires and goal?"""
    acts = spec["actions"]
    seen: set[str] = set()
    facts = set(spec.get("initial", ()))
    for a in plan:
        e = acts[a]
        if not set(e.get("after", ())) <= seen:
            return False
        if not set(e.get("requires", ())) <= facts:
            return False
        facts = (facts - set(e.get("deletes", ()))) | set(e.get("adds", ()))
        seen.add(a)
    return set(spec.get("goal", ())) <= facts


def oracle(spec: dict) -> int:
    """Every order of the actions, simulated: as sets of actions done and facts true.

    The same sum as over every permutation (up to 8 actions it is that sum,
    :func:`valid` on each), memoised on (actions done, facts): a prefix's
    completions depend on nothing else.
    """
    acts = spec["actions"]
    names = list(acts)
    if len(names) <= 8:
        return sum(1 for p in itertools.permutations(names) if valid(spec, p))
    goal = frozenset(spec.get("goal", ()))
    memo: dict[tuple[frozenset, frozenset], int] = {}
    start = (frozenset(), frozenset(spec.get("initial", ())))
    stack = [start]
    while stack:  # post-order over (done, facts), no recursion
        done, facts = state = stack[-1]
        if state in memo:
            stack.pop()
            continue
        if len(done) == len(names):
            memo[state] = 1 if goal <= facts else 0
            stack.pop()
            continue
        nexts = []
        for a in names:
            e = acts[a]
            if a in done or not set(e.get("after", ())) <= done:
                continue
            if not set(e.get("requires", ())) <= facts:
                continue
            f2 = (facts - set(e.get("deletes", ()))) | set(e.get("adds", ()))
            nexts.append((done | {a}, frozenset(f2)))
        missing = [s for s in nexts if s not in memo]
        if missing:
            stack.extend(missing)
            continue
        memo[state] = sum(memo[s] for s in nexts)
        stack.pop()
    return memo[start]


def reader_spec(rng: random.Random, n: int) -> dict:
    """No model; about half the actions pure readers, the rest writers of 2-4 facts."""
    facts = [f"x{i}" for i in range(rng.randint(2, 4))]
    acts: dict[str, dict] = {}
    for i in range(n):
        e: dict = {}
        if rng.random() < 0.7:
            e["requires"] = rng.sample(facts, rng.choice((1, 1, 2)))
        if rng.random() < 0.5:
            if rng.random() < 0.6:
                e["adds"] = rng.sample(facts, 1)
            if rng.random() < 0.5:
                e["deletes"] = rng.sample(facts, 1)
        acts[f"a{i}"] = e
    for _ in range(rng.randrange(3)):
        i, j = sorted(rng.sample(range(n), 2))
        acts[f"a{j}"].setdefault("after", []).append(f"a{i}")
    spec: dict = {"initial": rng.sample(facts, rng.randrange(len(facts) + 1)), "actions": acts}
    if rng.random() < 0.4:
        spec["goal"] = rng.sample(facts, 1)
    return spec


@pytest.fixture
def lifted_states(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """Counts the lifted states the searches open (a one-item list)."""
    seen = [0]
    gen = counting._Counter._gen_lifted

    def counted(self, *args):  # type: ignore[no-untyped-def]
        seen[0] += 1
        return gen(self, *args)

    monkeypatch.setattr(counting._Counter, "_gen_lifted", counted)
    return seen


@pytest.mark.parametrize("prune_after", [0, counting._PRUNE_AFTER])
@pytest.mark.parametrize("max_lifted", [4, counting._MAX_LIFTED])
@pytest.mark.parametrize("seed", range(12))
def test_lifted_counts_match_every_permutation(
    seed: int,
    prune_after: int,
    max_lifted: int,
    monkeypatch: pytest.MonkeyPatch,
    lifted_states: list[int],
) -> None:
    monkeypatch.setattr(counting, "_PRUNE_AFTER", prune_after)
    monkeypatch.setattr(counting, "_MAX_LIFTED", max_lifted)
    monkeypatch.setattr(counting, "_MIN_LIFTED", 2)  # lift a single reader too
    rng = random.Random(9100 + seed)
    for _ in range(4):
        spec = reader_spec(rng, rng.randint(8, 11))
        try:
            domain = Domain.from_dict(spec)
        except templan.DomainError:
            continue
        assert domain.count() == oracle(spec), spec


def test_the_lifting_runs_on_these_domains(
    monkeypatch: pytest.MonkeyPatch, lifted_states: list[int]
) -> None:
    # So that the comparisons above test it: 13 of these 48 domains lift readers.
    monkeypatch.setattr(counting, "_PRUNE_AFTER", 0)
    monkeypatch.setattr(counting, "_MIN_LIFTED", 2)
    lifted = 0
    for seed in range(12):
        rng = random.Random(9100 + seed)
        for _ in range(4):
            spec = reader_spec(rng, rng.randint(8, 11))
            before = lifted_states[0]
            Domain.from_dict(spec).count()
            lifted += lifted_states[0] > before
    assert lifted >= 8


@pytest.mark.parametrize("seed", range(4))
def test_the_oracle_is_the_sum_over_permutations(seed: int) -> None:
    spec = reader_spec(random.Random(9300 + seed), 8)
    n = sum(1 for p in itertools.permutations(spec["actions"]) if valid(spec, p))
    spec["actions"]["extra"] = {}  # 9 actions: the memoised path, 9 times the count
    assert oracle(spec) == 9 * n


@pytest.mark.parametrize("seed", range(6))
def test_sample_and_plans_on_lifted_domains(seed: int, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(counting, "_PRUNE_AFTER", 0)
    monkeypatch.setattr(counting, "_MIN_LIFTED", 2)
    rng = random.Random(9200 + seed)
    spec = reader_spec(rng, 8)
    expected = {p for p in itertools.permutations(spec["actions"]) if valid(spec, p)}
    domain = Domain.from_dict(spec)
    assert domain.count() == len(expected)
    assert set(domain.plans()) == expected
    if expected:
        for _ in range(20):
            assert tuple(domain.sample(rng=rng)) in expected


#: (family, actions, seed) of domains of 16-28 actions that both counters finish.
LARGER = [
    *(("random", n, s) for n in (16, 20, 24) for s in range(3)),
    ("random", 28, 1),
    *(("dense", 16, s) for s in range(3)),
    ("dense", 20, 1),
    *(("free", n, s) for n in (16, 20, 24) for s in range(3)),
    ("free", 28, 0),
]


def _larger_spec(family: str, n: int, seed: int) -> dict:
    rng = random.Random(50 + 7 * n + seed)
    if family == "random":
        return random_state_spec(n, rng, model=False)
    return dense_spec(n, rng) if family == "dense" else free_spec(n, rng)


@pytest.mark.parametrize("family,n,seed", LARGER)
def test_lifted_counts_match_the_counter_without_lifting(
    family: str, n: int, seed: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    spec = _larger_spec(family, n, seed)
    new = Domain.from_dict(spec).count(max_states=200_000)
    monkeypatch.setattr(counting, "_MIN_LIFTED", 10**9)  # no lifting
    assert Domain.from_dict(spec).count(max_states=200_000) == new, spec


# -- lower bounds ---------------------------------------------------------------------------


def _small_model_spec(rng: random.Random) -> dict:
    sys.path.insert(0, str(ROOT / "tests"))
    from test_domain_counting import random_domain

    return random_domain(rng, 7)


@pytest.mark.parametrize("seed", range(60))
def test_lower_bound_is_at_least_one_when_a_plan_exists(seed: int) -> None:
    # With goals and models kept: the bound is proven (at most the count)
    # and at least 1 when there is a valid plan.  On main before this change
    # 9 of these domains (seeds 0-299) got a bound of 0.
    rng = random.Random(seed)
    spec = _small_model_spec(rng)
    try:
        Domain.from_dict(spec)
    except templan.DomainError:
        return
    exact = sum(1 for p in _orders(spec) if valid(spec, p))
    for states in (1, 3, 10, 40):
        try:
            got = Domain.from_dict(spec).count(max_states=states)
        except templan.BudgetExceededError as err:
            assert err.lower_bound is not None
            assert (err.lower_bound > 0) == (exact > 0), spec
            assert err.lower_bound <= exact, spec
        else:
            assert got == exact, spec


def _orders(spec: dict):  # type: ignore[no-untyped-def]
    if "model" in spec:
        return templan.parse(spec["model"]).plans()
    return itertools.permutations(spec["actions"])


MODEL_SPEC = {
    "actions": {
        "a3": {},
        "a6": {"requires": ["f0", "f1"], "deletes": ["f2"]},
        "a4": {"requires": ["f3"], "adds": ["f3", "f0"], "deletes": ["f3"]},
        "a0": {"deletes": ["f1"]},
        "a5": {"requires": ["f0"], "adds": ["f0"]},
        "a1": {"requires": ["f3"], "adds": ["f1"], "deletes": ["f0"], "after": ["a5"]},
        "a2": {},
    },
    "initial": ["f0", "f3", "f1", "f2"],
    "goal": ["f0"],
    "model": "[<a3 {a6 a4}> {a0 a5} <a1 a2>]",
}

GOAL_SPEC = {
    "actions": {
        "a0": {"requires": ["f0"], "adds": ["f0"], "deletes": ["f0"]},
        "a1": {"requires": ["f0"], "adds": ["f0"], "after": ["a0"]},
        "a2": {"adds": ["f0"]},
        "a3": {"requires": ["f0"], "deletes": ["f0"]},
        "a4": {},
        "a5": {"adds": ["f0"]},
        "a6": {},
    },
    "initial": [],
    "goal": ["f0"],
}


def test_a_model_whose_first_witness_dead_ends_gets_a_bound_of_one() -> None:
    # Regression: the witness of the first group left the next no valid
    # start, so the bound was 0 though the domain has 2 valid plans.
    assert Domain.from_dict(MODEL_SPEC).count() == 2
    with pytest.raises(templan.BudgetExceededError) as info:
        Domain.from_dict(MODEL_SPEC).count(max_states=1)
    assert info.value.lower_bound == 1


def test_the_flat_witness_follows_the_goal() -> None:
    # Regression: the witness ended with f0 false (the goal), so the bound
    # was 0 at 1 and 3 states; it now stops only at a path that can meet it.
    assert Domain.from_dict(GOAL_SPEC).count() == 252
    for states in (1, 3):
        with pytest.raises(templan.BudgetExceededError) as info:
            Domain.from_dict(GOAL_SPEC).count(max_states=states)
        assert 2 <= info.value.lower_bound <= 252
