"""Work budgets: every domain search stops with a typed error, never runs on."""

from __future__ import annotations

import random
import sys
from pathlib import Path

import pytest

import templan
from templan.domain import Domain

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))

from random_domains import pick_place_spec


def pick_place(k: int) -> Domain:
    """k pick/place pairs sharing one gripper, no demonstrations."""
    return Domain.from_dict(pick_place_spec(k))


def test_budget_arguments_are_checked_at_the_call() -> None:
    d = pick_place(2)
    with pytest.raises(TypeError, match="max_states"):
        d.count(max_states=1.5)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="max_states"):
        d.count(max_states=0)
    with pytest.raises(ValueError, match="max_seconds"):
        d.plans(max_seconds=-1)
    with pytest.raises(TypeError, match="max_seconds"):
        d.planner(max_seconds="1")  # type: ignore[arg-type]


def test_budget_error_is_a_templan_error_with_its_fields() -> None:
    err = templan.BudgetExceededError("count", states=10, seconds=0.5, max_states=10)
    assert isinstance(err, templan.TemplanError)
    assert isinstance(err, RuntimeError)
    assert "count stopped after 10 states" in str(err)
    assert "max_states=10" in str(err)
    assert err.with_hint("use --max-states").hint == "use --max-states"


@pytest.mark.parametrize("k", [3, 5])
def test_count_budget_gives_a_proven_lower_bound(k: int) -> None:
    import math

    d = pick_place(k)
    with pytest.raises(templan.BudgetExceededError) as info:
        d.count(max_states=5)
    err = info.value
    assert err.operation == "count"
    assert err.lower_bound is not None
    assert 0 <= err.lower_bound <= math.factorial(k)
    # The domain stays usable, and a larger budget answers.
    assert d.count() == math.factorial(k)


def test_plans_sample_and_planner_take_a_budget() -> None:
    d = pick_place(6)
    with pytest.raises(templan.BudgetExceededError):
        list(d.plans(max_states=3))
    with pytest.raises(templan.BudgetExceededError):
        d.sample(random.Random(0), max_states=3)
    planner = d.planner(max_states=100_000)
    assert planner.valid_next() == tuple(sorted(f"pick_{i}" for i in range(6)))


def test_precedence_only_counting_takes_the_budget_too() -> None:
    """Linear extensions of one big constrained u-group: #P-complete, so bounded."""
    rng = random.Random(0)
    n = 40
    actions: dict[str, dict] = {f"a{i}": {} for i in range(n)}
    for _ in range(n):
        i, j = sorted(rng.sample(range(n), 2))
        after = actions[f"a{j}"].setdefault("after", [])
        if f"a{i}" not in after:
            after.append(f"a{i}")
    spec = {"name": "poset", "actions": actions}
    domain = Domain.from_dict(spec)
    with pytest.raises(templan.BudgetExceededError) as info:
        domain.count(max_states=1000)
    exact = Domain.from_dict(spec).count()
    assert info.value.lower_bound is not None
    assert 1 <= info.value.lower_bound <= exact
    with pytest.raises(templan.BudgetExceededError):
        Domain.from_dict(spec).sample(random.Random(0), max_states=1000)
