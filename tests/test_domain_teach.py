"""Teaching under preconditions: valid demonstrations only, the fewest, and why not more.

The oracle enumerates every valid plan of small random domains, learns the
most specific model from all of them (``M* = learn(valid plans)``), and tries
every subset of valid plans by size for the smallest that learns ``M*``.
"""

from __future__ import annotations

import itertools
import random
import subprocess
import sys
from pathlib import Path

import pytest

import templan
from templan.domain import Domain, load_domain

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "benchmarks"))

from random_domains import (  # noqa: E402
    kitting_without_demos,
    pick_place_domain,
    random_state_domain,
)
from test_domain_counting import blocks_domain, random_domain, simulate  # noqa: E402

DOMAINS = sorted((ROOT / "domains").glob("*/domain.yaml"))


def brute_teaching(spec: dict, model: templan.TEM) -> tuple[templan.TEM, int] | None:
    valid = [p for p in model.plans() if simulate(spec, p)]
    if not valid or len(valid) > 40:
        return None
    target = templan.learn(valid)
    for size in range(1, 7):
        for subset in itertools.combinations(valid, size):
            if templan.learn(list(subset)) == target:
                return target, size
    raise AssertionError("no subset of at most 6 valid plans teaches M*")  # pragma: no cover


@pytest.mark.parametrize("seed", range(10))
def test_small_random_domains_match_brute_force(seed: int) -> None:
    rng = random.Random(seed)
    checked = 0
    for _ in range(30):
        if rng.random() < 0.8:
            spec = random_domain(rng, rng.randint(2, 5))
        else:
            spec = blocks_domain(rng, 2, rng.randint(0, 1))
        try:
            domain = Domain.from_dict(spec)
        except templan.DomainError:
            continue
        model = domain.model
        expected = brute_teaching(spec, model)
        if expected is None:
            continue
        target, size = expected
        taught = domain.teaching_set()
        assert all(simulate(spec, p) for p in taught), spec
        assert taught.model == target, spec
        assert templan.learn(list(taught)) == target, spec
        assert len(taught) == size, (spec, list(taught))
        assert taught.minimal
        assert bool(taught.unshown) == (target != model), spec
        checked += 1
    assert checked >= 10


@pytest.mark.parametrize("path", DOMAINS, ids=lambda p: p.parent.name)
def test_shipped_domains_teach_their_model_with_valid_demos(path: Path) -> None:
    domain = load_domain(path)
    taught = domain.teaching_set()
    assert all(domain.validate(p) for p in taught)
    assert templan.learn(list(taught)) == taught.model == domain.model
    assert len(taught) == len(domain.model.teaching_set())
    assert taught.minimal and not taught.unshown


def test_teach_pipes_into_validate_on_every_shipped_domain() -> None:
    """`templan teach D | templan domain validate D -` passes (in-process, as a pipe would)."""
    from click.testing import CliRunner

    from templan.cli import cli

    runner = CliRunner()
    for path in DOMAINS:
        teach = runner.invoke(cli, ["teach", str(path)])
        assert teach.exit_code == 0, teach.stderr
        check = runner.invoke(cli, ["domain", "validate", str(path), "-"], input=teach.stdout)
        assert check.exit_code == 0, (path, teach.stdout, check.stdout)
        assert check.stdout.count("OK") == len(teach.stdout.splitlines())


def test_teach_pipes_through_real_processes() -> None:
    path = str(DOMAINS[0])
    teach = subprocess.run(
        [sys.executable, "-m", "templan", "teach", path], capture_output=True, text=True, check=True
    )
    check = subprocess.run(
        [sys.executable, "-m", "templan", "domain", "validate", path, "-"],
        input=teach.stdout,
        capture_output=True,
        text=True,
    )
    assert check.returncode == 0, (teach.stdout, check.stdout)


def test_a_fixed_direction_is_reported_with_its_precedence() -> None:
    domain = Domain.from_dict(
        {
            "actions": {"fill": {}, "boil": {"after": ["fill"]}, "cup": {}},
            "model": "[{fill boil} cup]",
        }
    )
    taught = domain.teaching_set()
    assert [str(u) for u in taught.unshown] == [
        "{fill boil}: it only runs forwards: boil must come after fill"
    ]
    assert str(taught.model) == "{<fill boil> cup}"
    assert all(domain.validate(p) for p in taught)
    assert taught.minimal and len(taught) == 2


def test_state_preconditions_that_keep_blocks_together() -> None:
    taught = pick_place_domain(15).teaching_set()
    assert len(taught) == 2 and taught.minimal
    (unshown,) = taught.unshown
    assert "always keep <pick_0 place_0>" in unshown.reason
    assert templan.learn(list(taught)) == taught.model
    assert taught.model.count() == pick_place_domain(15).count()


def test_large_domain_without_demonstrations() -> None:
    domain = kitting_without_demos()
    taught = domain.teaching_set()
    assert all(domain.validate(p) for p in taught)
    assert templan.learn(list(taught)) == taught.model
    # Same valid plans under the domain as its own model.
    from templan.domain.teach import _with_model

    assert _with_model(domain, taught.model).count() == domain.count()


@pytest.mark.parametrize("seed", [27, 37, 75, 208])
def test_random_30_action_domains_reach_the_bound(seed: int) -> None:
    # 27 and 37 needed 4 valid demos before the demos were redrawn for what the
    # others leave unshown (and u-group wishes offered more than two orders);
    # 75 and 208 needed 5 and 6 before a kept block of u-group children could
    # be wished broken on its own (two precedences) rather than by fixing the
    # order of every child: 3 is the fewest without preconditions, so 3 is
    # proven minimal.
    domain = random_state_domain(30, random.Random(seed))
    taught = domain.teaching_set()
    assert all(domain.validate(p) for p in taught)
    assert templan.learn(list(taught)) == taught.model
    assert len(taught) == len(taught.model.teaching_set()) == 3
    assert taught.minimal


def test_with_model_adds_precedences() -> None:
    from templan.domain.teach import _with_model

    domain = Domain.from_dict({"actions": {"a": {}, "b": {}, "c": {}}, "model": "[a b c]"})
    assert domain.count() == 6
    ordered = _with_model(domain, domain.model, [("a", "c"), ("c", "b")])
    assert ordered.count() == 1
    assert list(ordered.plans()) == [("a", "c", "b")]
    assert domain.count() == 6  # the domain itself is unchanged


def test_teaching_takes_a_budget() -> None:
    with pytest.raises(templan.BudgetExceededError, match="teaching stopped"):
        kitting_without_demos().teaching_set(max_states=5)


def test_a_domain_without_plans_cannot_be_taught() -> None:
    domain = Domain.from_dict({"actions": {"a": {"requires": ["x"]}, "b": {}}})
    with pytest.raises(templan.TemplanError, match="no valid plan"):
        domain.teaching_set()


def test_deep_chain_teaching_set_draws_its_witnesses() -> None:
    # Step 1 walked to every witness, counting the completions of every candidate at
    # every step (each O(depth)): 45,078 counts and 5.4 s at depth 150.  A witness is
    # now first drawn uniformly from the valid plans and kept if the learned model
    # rejects it, which it does here nearly always.
    from test_domain_planner import _counting_completions, deep_r_chain

    domain = deep_r_chain(150)
    calls = _counting_completions(domain)
    taught = domain.teaching_set()
    assert all(domain.validate(p) for p in taught)
    assert templan.learn(list(taught)) == taught.model
    assert len(taught) == 3 and taught.minimal
    assert calls[0] <= 2 * 150


def test_witness_is_a_plan_the_learned_model_rejects() -> None:
    # Both ways of drawing a witness (rejection, and the walk it falls back on) give a
    # valid plan outside the learned model, and together they give each such plan.
    from templan.domain import teach
    from templan.domain.teach import _with_model

    domain = Domain.from_dict(
        {
            "actions": {"a": {}, "b": {"after": ["a"]}, "c": {}, "d": {}},
            "model": "[{a b} c d]",
        }
    )
    learned = templan.learn([("a", "b", "c", "d")])
    sub = _with_model(domain, learned)._engine()
    eng = domain._engine()
    valid = {p for p in itertools.permutations("abcd") if domain.accepts(p)}
    outside = {p for p in valid if not learned.accepts(p)}
    for draws in (teach._WITNESS_DRAWS, 0):
        old, teach._WITNESS_DRAWS = teach._WITNESS_DRAWS, draws
        try:
            rng = random.Random(3)
            budget = teach.Budget("t", None, None)
            seen = {teach._witness(eng, sub, rng, budget) for _ in range(300)}
        finally:
            teach._WITNESS_DRAWS = old
        assert seen == outside, draws


@pytest.mark.parametrize("seed", range(4))
def test_order_floor_is_the_fewest_valid_orders_of_a_four_child_u_group(seed: int) -> None:
    """``_order_floor`` against the orders the valid plans (all listed) give each u-group.

    The floor is the most, over the u-groups of four children, of the fewest
    of their valid orders that keep no block together, and never below the
    bound without preconditions: every teaching set has at least that many
    demos (each orders the group one valid way, and together they must keep
    no block).
    """
    from templan.domain.budget import Budget
    from templan.domain.teach import _order_floor, _prime, _Requirements
    from templan.teach import teaching_set_size

    rng = random.Random(900 + seed)
    checked = 0
    for _ in range(400):
        spec = random_domain(rng, rng.randint(5, 7), flat=False)
        try:
            domain = Domain.from_dict(spec)
        except templan.DomainError:
            continue
        plans = [p for p in domain.model.plans() if simulate(spec, p)]
        if not plans or len(plans) > 3000:
            continue
        target = templan.learn(plans)
        tree = target._require()
        req = _Requirements(target)
        fours = [v for v in req.unodes if len(tree.children[v]) == 4]
        if not fours:
            continue
        low = teaching_set_size(target)
        expected = low
        for v in fours:
            kids = tree.children[v]
            actions = [tree.names[tree.start[c] : tree.end[c] + 1] for c in kids]
            orders = set()
            for plan in plans:
                first = [min(plan.index(a) for a in group) for group in actions]
                orders.add(tuple(sorted(range(4), key=first.__getitem__)))
            fewest = next(
                size
                for size in range(1, len(orders) + 1)
                if any(_prime(c) for c in itertools.combinations(sorted(orders), size))
            )
            expected = max(expected, fewest)
        got = _order_floor(domain, target, req, low, 99, Budget("test", None, None))
        assert got == expected, (spec, str(target))
        checked += 1
    assert checked >= 8, checked


def test_four_demos_are_proven_fewest_when_a_u_group_has_four_valid_orders() -> None:
    """Seed 43 of 30 actions: a four-child u-group whose four valid orders are all needed.

    Three is the bound without preconditions, so the four demos were not
    proven minimal and every further construction was tried; the valid
    orders of the group prove four (``_order_floor``).
    """
    from random_domains import random_state_spec

    domain = Domain.from_dict(random_state_spec(30, random.Random(43)))
    taught = domain.teaching_set()
    assert len(taught) == 4 and len(taught.model.teaching_set()) == 3
    assert taught.minimal
