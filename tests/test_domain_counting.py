"""The structural counter of domains with state, against brute force and the plain search.

`Domain.count()` with STRIPS preconditions follows the model (group
transfers), interleaves independent parts by multinomials and searches, with
symmetry, only inside the parts that interact.  Here it is compared with a
direct simulation of every order of the actions (small domains) and with the
plain memoised search over (actions done, facts) (`_Engine.search_count`,
domains of up to about 14 actions), on random domains drawn to exercise each
idea: flat domains (no demonstrations), random models, identical blocks
sharing a hub fact, precedences, goals.
"""

from __future__ import annotations

import itertools
import math
import random
import sys
from collections import Counter
from pathlib import Path

import pytest

import templan
from templan.domain import Domain, load_domain

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))

from random_domains import pick_place_spec  # noqa: E402

from random_models import random_tem  # noqa: E402


# -- the oracle: simulate every order -----------------------------------------------------
def brute_count(spec: dict) -> int:
    model = templan.parse(spec["model"]) if "model" in spec else None
    names = list(spec["actions"])
    orders = model.plans() if model is not None else itertools.permutations(names)
    return sum(1 for plan in orders if simulate(spec, plan))


def simulate(spec: dict, plan: tuple[str, ...]) -> bool:
    pos = {a: i for i, a in enumerate(plan)}
    facts = set(spec.get("initial", ()))
    for a in plan:
        entry = spec["actions"][a]
        if any(pos[b] > pos[a] for b in entry.get("after", ())):
            return False
        if not set(entry.get("requires", ())) <= facts:
            return False
        facts = (facts - set(entry.get("deletes", ()))) | set(entry.get("adds", ()))
    return set(spec.get("goal", ())) <= facts


# -- random domains ---------------------------------------------------------------------------
def random_domain(rng: random.Random, n: int, *, flat: bool | None = None) -> dict:
    """Random STRIPS conditions and precedences over a random model or none."""
    if flat is None:
        flat = rng.random() < 0.4
    if flat:
        names = [f"a{i}" for i in range(n)]
        model = None
    else:
        model = random_tem(n, rng=rng, fanout=(2, rng.choice([3, 4, 6])))
        names = list(model.actions)
    nf = rng.randint(1, 5)
    facts = [f"f{i}" for i in range(nf)]
    actions: dict[str, dict] = {a: {} for a in names}
    for a in names:
        entry = actions[a]
        if rng.random() < 0.6:
            entry["requires"] = rng.sample(facts, rng.randint(1, min(2, nf)))
        if rng.random() < 0.5:
            entry["adds"] = rng.sample(facts, rng.randint(1, min(2, nf)))
        if rng.random() < 0.4:
            entry["deletes"] = rng.sample(facts, 1)
        if rng.random() < 0.15:
            b = rng.choice(names)
            if b != a:
                entry["after"] = [b]
    spec: dict = {"name": "random", "actions": actions}
    spec["initial"] = rng.sample(facts, rng.randint(0, nf))
    if rng.random() < 0.4:
        spec["goal"] = rng.sample(facts, 1)
    if model is not None:
        spec["model"] = str(model)
    return spec


def blocks_domain(rng: random.Random, k: int, extra: int) -> dict:
    """k pick/place blocks on one gripper, some stacked, some with their own goal."""
    actions: dict[str, dict] = {}
    for i in range(k):
        actions[f"pick{i}"] = {"requires": ["g"], "deletes": ["g"], "adds": [f"h{i}"]}
        place = {"requires": [f"h{i}"], "deletes": [f"h{i}"], "adds": ["g"]}
        if rng.random() < 0.5:
            place["adds"].append(f"in{i}")
        actions[f"place{i}"] = place
    for i in range(k):
        j = rng.randrange(k)
        if j != i and f"in{j}" in actions[f"place{j}"]["adds"] and rng.random() < 0.4:
            actions[f"place{i}"]["requires"].append(f"in{j}")
    for j in range(extra):
        actions[f"x{j}"] = {"requires": ["g"]} if rng.random() < 0.5 else {}
    spec: dict = {"name": "blocks", "actions": actions, "initial": ["g"]}
    if rng.random() < 0.5:
        spec["goal"] = ["g"]
    if rng.random() < 0.4:
        groups = [f"<pick{i} place{i}>" for i in range(k)] + [f"x{j}" for j in range(extra)]
        spec["model"] = "[" + " ".join(groups) + "]" if len(groups) > 1 else groups[0]
    return spec


def pairs_domain(k: int) -> Domain:
    """The issue's domain: k pick/place pairs sharing one gripper, no demonstrations."""
    return Domain.from_dict(pick_place_spec(k))


# -- tests ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("seed", range(12))
def test_random_small_domains_match_brute_force(seed: int) -> None:
    rng = random.Random(seed)
    for _ in range(25):
        spec = random_domain(rng, rng.randint(2, 7))
        try:
            domain = Domain.from_dict(spec)
        except templan.DomainError:
            continue
        assert domain.count() == brute_count(spec), spec


@pytest.mark.parametrize("seed", range(8))
def test_symmetric_blocks_match_brute_force(seed: int) -> None:
    rng = random.Random(100 + seed)
    for _ in range(6):
        spec = blocks_domain(rng, rng.randint(2, 3), rng.randint(0, 2))
        domain = Domain.from_dict(spec)
        assert domain.count() == brute_count(spec), spec


@pytest.mark.parametrize("seed", range(6))
def test_medium_domains_match_the_plain_search(seed: int) -> None:
    rng = random.Random(200 + seed)
    for _ in range(4):
        if rng.random() < 0.5:
            spec = random_domain(rng, rng.randint(8, 12))
        else:
            spec = blocks_domain(rng, rng.randint(3, 5), rng.randint(0, 3))
        try:
            domain = Domain.from_dict(spec)
        except templan.DomainError:
            continue
        engine = domain._engine()
        assert domain.count() == engine.search_count(), spec


@pytest.mark.parametrize("k", [1, 2, 5, 15, 30])
def test_pick_place_pairs_count_k_factorial(k: int) -> None:
    # Each pick must be followed at once by its place: the k pairs in any order.
    assert pairs_domain(k).count() == math.factorial(k)


def test_pick_place_pairs_plans_and_planner() -> None:
    domain = pairs_domain(15)
    planner = domain.planner()
    assert len(planner.valid_next()) == 15
    planner.step("pick_3")
    assert planner.valid_next() == ("place_3",)
    plan = domain.sample(random.Random(5))
    assert domain.validate(plan)
    first = next(domain.plans())
    assert first[:2] == ("pick_0", "place_0")


def test_robot_kitting_without_demonstrations_matches_a_reduced_search() -> None:
    """The free actions interleave by a multinomial: count the rest by the plain search."""
    import yaml

    spec = yaml.safe_load((ROOT / "domains" / "robot_kitting" / "domain.yaml").read_text())
    spec.pop("demonstrations", None)
    spec.pop("model", None)
    full = Domain.from_dict(spec).count()
    free = [
        a for a, e in spec["actions"].items() if not any(e.get(k) for k in e if k != "description")
    ]
    assert len(free) >= 10
    # Actions tied to the gripper or the tray, counted alone by the plain search:
    tied = {a: e for a, e in spec["actions"].items() if a not in free}
    reduced = Domain.from_dict({**spec, "actions": tied})
    n = len(spec["actions"])
    expected = reduced._engine().search_count() * math.perm(n, len(free))
    assert full == expected


def test_sample_is_uniform_under_state() -> None:
    """Chi-square against the enumeration of every valid plan."""
    rng = random.Random(3)
    spec = blocks_domain(rng, 3, 1)
    domain = Domain.from_dict(spec)
    plans = list(domain.plans())
    assert len(plans) == domain.count() == brute_count(spec)
    assert len(plans) > 5
    draws = 200 * len(plans)
    seen = Counter(domain.sample(rng) for _ in range(draws))
    assert set(seen) <= set(plans)
    expected = draws / len(plans)
    chi2 = sum((seen[p] - expected) ** 2 / expected for p in plans)
    # 99.9% quantile of chi-square with len(plans) - 1 degrees of freedom (Wilson-Hilferty).
    df = len(plans) - 1
    z = 3.09
    limit = df * (1 - 2 / (9 * df) + z * math.sqrt(2 / (9 * df))) ** 3
    assert chi2 < limit, (chi2, limit)


@pytest.mark.parametrize("seed", range(6))
def test_budget_lower_bound_is_proven(seed: int) -> None:
    rng = random.Random(300 + seed)
    spec = random_domain(rng, 9, flat=True)
    domain = Domain.from_dict(spec)
    exact = Domain.from_dict(spec).count()
    for states in (1, 5, 20):
        try:
            got = domain.count(max_states=states)
        except templan.BudgetExceededError as err:
            assert err.lower_bound is not None
            assert 0 <= err.lower_bound <= exact
            assert err.states > states
        else:
            assert got == exact
    # What was computed is kept, and the answer is exact with no budget.
    assert domain.count() == exact


def test_deep_chain_with_state_counts_at_the_default_recursion_limit() -> None:
    n = 3000
    names = [f"a{i}" for i in range(n)]
    text = names[-1]
    for a in reversed(names[:-1]):
        text = "{" + a + " " + text + "}"
    actions: dict[str, dict] = {a: {} for a in names}
    actions["a0"] = {"adds": ["on"]}
    actions[names[-1]] = {"requires": ["on"]}
    actions[names[1]] = {"deletes": ["on"]}
    domain = Domain.from_dict({"name": "chain", "actions": actions, "model": text})
    # a0 must run before the last action and after a1 (so a1's delete comes first):
    # in a chain of r-groups {a0 {a1 {...}}} that fixes the direction of the two
    # outer groups; every inner group may still turn, except that the last action
    # must come after a0, which the outer direction already ensures.
    count = domain.count()
    assert count == domain.model.count() // 4
    plan = domain.sample(random.Random(0))
    assert domain.validate(plan)


def test_shipped_domains_counts_agree_with_the_plain_search() -> None:
    for path in sorted((ROOT / "domains").glob("*/domain.yaml")):
        domain = load_domain(path)
        engine = domain._engine()
        if engine.has_state:
            assert domain.count() == engine.search_count(), path


@pytest.mark.parametrize("k", [3, 15])
def test_pairs_and_a_final_step_count_with_symmetry(k: int) -> None:
    """A step after every part (by a fact or by precedences) keeps the parts alike."""
    by_fact: dict[str, dict] = {}
    by_after: dict[str, dict] = {}
    for i in range(k):
        by_fact[f"pick_{i}"] = {"requires": ["g"], "deletes": ["g"], "adds": [f"h{i}"]}
        by_fact[f"place_{i}"] = {
            "requires": [f"h{i}"],
            "deletes": [f"h{i}"],
            "adds": ["g", f"in{i}"],
        }
        by_after[f"pick_{i}"] = {}
        by_after[f"place_{i}"] = {"after": [f"pick_{i}"]}
    by_fact["deliver"] = {"requires": [f"in{i}" for i in range(k)]}
    by_after["deliver"] = {"after": [f"place_{i}" for i in range(k)]}
    fact_domain = Domain.from_dict({"name": "f", "actions": by_fact, "initial": ["g"]})
    after_domain = Domain.from_dict({"name": "a", "actions": by_after})
    assert fact_domain.count(max_seconds=10) == math.factorial(k)
    assert after_domain.count(max_seconds=10) == math.factorial(2 * k) // 2**k
    for domain in (fact_domain, after_domain):
        plan = domain.sample(random.Random(k), max_seconds=10)
        assert domain.validate(plan) and plan[-1] == "deliver"
    if k == 3:
        assert fact_domain.count() == brute_count({"actions": by_fact, "initial": ["g"]})


# -- transfers shared across models (teaching sessions count many models alike) -------------
def _nearby_models(rng: random.Random, model: templan.TEM, k: int) -> list[templan.TEM]:
    """`model` and `k` models learnt from it and plans that move a random stretch of one."""
    out = [model]
    for _ in range(k):
        base = rng.choice(out)
        plan = list(base.sample(rng))
        i, j = sorted(rng.sample(range(len(plan) + 1), 2))
        if rng.random() < 0.5:
            plan[i:j] = plan[i:j][::-1]
        else:
            plan = plan[:i] + plan[j : j + 1] + plan[i:j] + plan[j + 1 :]
        grown = base.copy()
        grown.add(plan)
        out.append(grown)
    rng.shuffle(out)
    return out


@pytest.mark.parametrize("seed", range(10))
def test_counts_with_shared_transfers_equal_counts_alone(seed: int) -> None:
    """One store of transfers for many models of one domain: the same counts as alone.

    Against brute force (small domains) and a fresh counter per model;
    budgeted counts in between must leave only exact values in the store.
    """
    from templan.domain.counting import _SharedCounts, count_tree

    rng = random.Random(500 + seed)
    checked = used = 0
    for _ in range(6):
        n = rng.randint(3, 12)
        spec = random_domain(rng, n, flat=False)
        if "model" not in spec:
            continue
        try:
            Domain.from_dict(spec)
        except templan.DomainError:
            continue
        store = _SharedCounts()
        base = Domain.from_dict(spec)._engine()
        for model in _nearby_models(rng, templan.parse(spec["model"]), 12):
            here = {**spec, "model": str(model)}
            alone = Domain.from_dict(here).count()
            if n <= 7:
                assert alone == brute_count(here), here
            shared = Domain.from_dict(here)
            shared._engine().shared_counts = store
            if rng.random() < 0.3:
                try:
                    shared.count(max_states=rng.randint(1, 10))
                except templan.BudgetExceededError:
                    pass
                shared = Domain.from_dict(here)  # a fresh counter: the store alone carries over
                shared._engine().shared_counts = store
            assert shared.count() == alone, here
            # The compiled preconditions over the model's tree, without a domain for it.
            assert count_tree(base, model._require(), store) == alone, here
            assert count_tree(base, model._require()) == alone, here
            if alone:
                plan = shared.sample(rng)
                assert shared.validate(plan) and model.accepts(plan)
            checked += 1
        used += bool(store.values)
    assert checked > 20 and used > 0


@pytest.mark.parametrize("seed", range(6))
def test_sample_tree_draws_as_the_domain_of_the_model(seed: int) -> None:
    """The compiled preconditions over a model draw the plan its own domain draws.

    With one store shared by many models (as a teaching session draws its
    questions' plans), from the same random state: the same plan as
    ``Domain.sample`` of a domain made for the model, or None when it has
    no valid plan; with state and with precedences only.
    """
    from templan.domain.counting import _SharedCounts, sample_tree

    rng = random.Random(700 + seed)
    drawn = 0
    for flat in (False, True, False):
        spec = random_domain(rng, rng.randint(4, 11), flat=False)
        if "model" not in spec:
            continue
        if flat:  # precedences only
            spec = {
                "name": "prec",
                "model": spec["model"],
                "actions": {a: {"after": v.get("after", [])} for a, v in spec["actions"].items()},
            }
        try:
            base = Domain.from_dict(spec)._engine()
        except templan.DomainError:
            continue
        store = _SharedCounts()
        for model in _nearby_models(rng, templan.parse(spec["model"]), 10):
            here = Domain.from_dict({**spec, "model": str(model)})
            try:
                want: tuple[str, ...] | None = here.sample(random.Random(seed))
            except templan.TemplanError:
                want = None
            got = sample_tree(base, model._require(), random.Random(seed), store)
            assert got == want, (spec, str(model))
            assert sample_tree(base, model._require(), random.Random(seed)) == want
            drawn += want is not None
    assert drawn > 10


def test_shared_transfers_refuse_other_preconditions() -> None:
    """A store fixed by one domain's preconditions is not used for another's."""
    from templan.domain.counting import _SharedCounts

    store = _SharedCounts()
    spec = pick_place_spec(3)
    model = "[<pick_0 place_0> <pick_1 place_1> <pick_2 place_2>]"
    first = Domain.from_dict({**spec, "model": model})
    first._engine().shared_counts = store
    assert first.count() == 6
    other = dict(spec["actions"])
    other["place_2"] = {**other["place_2"], "adds": []}  # the gripper stays full after it
    second = Domain.from_dict({**spec, "actions": other, "model": model})
    second._engine().shared_counts = store
    assert second.count() == 2  # place_2 last
    assert second._engine().counter.shared is None


def test_count_tree_without_state_counts_by_the_rules_or_the_block_search() -> None:
    """Precedences only: linear extensions, and alike blocks in a big u-group."""
    from templan.domain.counting import count_tree

    k = 8
    actions = {f"p{i}": {} for i in range(k)} | {f"q{i}": {"after": [f"p{i}"]} for i in range(k)}
    flat = "[" + " ".join(actions) + "]"
    spec = {"name": "pairs", "actions": actions, "model": flat}
    base = Domain.from_dict(spec)._engine()
    assert not base.has_state
    want = math.factorial(2 * k) // 2**k
    assert (
        count_tree(base, templan.parse(flat)._require()) == want == Domain.from_dict(spec).count()
    )
    paired = "[" + " ".join(f"{{p{i} q{i}}}" for i in range(k)) + "]"
    assert count_tree(base, templan.parse(paired)._require()) == math.factorial(k)
    small = "<{p0 q0} " + " ".join(a for a in actions if a not in ("p0", "q0")) + ">"
    assert count_tree(base, templan.parse(small)._require()) == 1
