"""Cost-optimal plans: best_plans and ranked_next against brute force; the cost keys."""

from __future__ import annotations

import random
import sys
from pathlib import Path

import pytest

import templan
from templan.domain import Domain, load_domain

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from test_domain_counting import blocks_domain, random_domain  # noqa: E402


def with_costs(rng: random.Random, spec: dict) -> dict:
    """Random locations, costs, distances, a start and transitions on a random domain."""
    places = [f"L{i}" for i in range(rng.randint(1, 4))]
    for entry in spec["actions"].values():
        if rng.random() < 0.7:
            entry["location"] = rng.choice(places)
        if rng.random() < 0.5:
            entry["cost"] = rng.choice([0, 1, 2, 0.5, 1.25])
    used = sorted({e["location"] for e in spec["actions"].values() if "location" in e})
    if used and rng.random() < 0.5:
        spec["start"] = rng.choice(places)
        used = sorted(set(used) | {spec["start"]})
    table = {
        a: {b: rng.choice([0, 0.5, 1, 2, 3]) for b in used[i + 1 :]} for i, a in enumerate(used)
    }
    spec["distances"] = {a: row for a, row in table.items() if row}
    if rng.random() < 0.5:
        names = list(spec["actions"])
        spec["transitions"] = {}
        for _ in range(rng.randint(1, 4)):
            a, b = rng.choice(names), rng.choice(names)
            if a != b:
                spec["transitions"].setdefault(a, {})[b] = rng.choice([1, 5, 0.25])
    return spec


@pytest.mark.parametrize("seed", range(8))
def test_best_plans_match_brute_force(seed: int) -> None:
    """The k cheapest valid plans, ties in the order of plans(): a stable sort by cost."""
    rng = random.Random(seed)
    checked = 0
    for _ in range(25):
        base = (
            random_domain(rng, rng.randint(1, 6))
            if rng.random() < 0.8
            else blocks_domain(rng, 2, 1)
        )
        spec = with_costs(rng, base)
        try:
            domain = Domain.from_dict(spec)
        except templan.DomainError:
            continue
        plans = list(domain.plans())
        expected = sorted(((domain.plan_cost(p), p) for p in plans), key=lambda t: t[0])
        k = rng.randint(1, len(plans) + 2)
        assert [tuple(b) for b in domain.best_plans(k)] == expected[:k], spec
        if plans:
            first: dict[str, float] = {}
            for cost, plan in expected:
                first.setdefault(plan[0], cost)
            index = domain.model._require().index
            want = sorted(first.items(), key=lambda t: (t[1], index[t[0]]))
            assert list(domain.planner().ranked_next()) == want
        checked += 1
    assert checked >= 15


def test_costs_are_exact_decimals() -> None:
    domain = load_domain(
        """
actions:
  a: {cost: 0.1}
  b: {cost: 0.2}
  c: {cost: 0.3, after: [a, b]}
"""
    )
    (best,) = domain.best_plans()
    assert best.cost == 0.6
    assert best.plan == ("a", "b", "c")
    assert domain.plan_cost(["a", "b", "c"]) == 0.6


def test_travel_starts_where_the_file_says() -> None:
    domain = load_domain(
        """
actions:
  far: {location: b}
  near: {location: a}
distances: {a: {b: 5}}
start: a
"""
    )
    assert domain.plan_cost(["near", "far"]) == 5
    assert domain.plan_cost(["far", "near"]) == 10
    assert domain.best_plans(5) == [(5, ("near", "far")), (10, ("far", "near"))]
    planner = domain.planner()
    assert planner.ranked_next() == (("near", 5), ("far", 10))
    planner.step("far")
    assert planner.ranked_next() == (("near", 10),)


def test_cost_keys_errors_name_the_line() -> None:
    text = """actions:
  a: {cost: -1, location: x}
  b: {location: y}
  c: {locaton: z}
transitions:
  a: {bb: 0.1}
"""
    with pytest.raises(templan.DomainError) as info:
        load_domain(text)
    message = str(info.value)
    assert "<string>:2:" in message and "cost of 'a' must be a finite number >= 0" in message
    assert "no distance between 'x' and 'y'" in message
    assert "did you mean 'location'?" in message
    assert "unknown action 'bb' in transitions of 'a' (did you mean 'b'?)" in message


def test_best_plans_arguments_and_budget() -> None:
    domain = load_domain(ROOT / "domains" / "tea" / "domain.yaml")
    with pytest.raises(TypeError):
        domain.best_plans(1.5)  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        domain.best_plans(-1)
    assert domain.best_plans(0) == []
    # Without costs every plan costs 0: the first k plans in canonical order.
    assert [p for _, p in domain.best_plans(3)] == list(domain.plans(limit=3))
    with pytest.raises(templan.BudgetExceededError, match="best plans stopped"):
        load_domain(ROOT / "domains" / "tea" / "domain.yaml").best_plans(5, max_states=2)


def test_round_trip_keeps_the_costs() -> None:
    text = """
actions:
  a: {cost: 1, location: x}
  b: {cost: 2.5, location: y}
distances: {x: {y: 3}}
start: x
transitions: {a: {b: 0.5}}
"""
    domain = load_domain(text)
    again = Domain.from_dict(domain.to_dict())
    assert again.best_plans(2) == domain.best_plans(2)
    assert again.plan_cost(["a", "b"]) == 1 + 2.5 + 3 + 0.5


def test_domain_best_command() -> None:
    from click.testing import CliRunner

    from templan.cli import cli

    path = str(ROOT / "domains" / "warehouse_picking" / "domain.yaml")
    result = CliRunner().invoke(cli, ["domain", "best", path, "-k", "2"])
    assert result.exit_code == 0
    lines = result.stdout.splitlines()
    assert [line.split("\t")[0] for line in lines] == ["43.9", "44.2"]
    domain = load_domain(path)
    assert all(domain.validate(line.split("\t")[1].split()) for line in lines)
    result = CliRunner().invoke(cli, ["domain", "best", "--json", path])
    assert result.exit_code == 0 and '"cost": 43.9' in result.stdout
