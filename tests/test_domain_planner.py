"""Domains against brute force: validate, plans, count, sample, planner, diagnose."""

from __future__ import annotations

import itertools
import math
import random
from collections import Counter

import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from templan import DemoError, PlanError, TemplanError, UnknownActionError, parse
from templan._reference import ref_accepts, ref_actions, ref_plans, ref_text
from templan.domain import Domain, load_domain
from templan.domain.rules import count_linear_extensions, linear_extensions

from strategies import all_models, random_model

FACTS = ["f0", "f1", "f2", "f3"]


# -- the direct simulation (the oracle) ------------------------------------------------
def brute_valid(spec: dict, nested: object, plan: tuple[str, ...]) -> bool:
    """Is `plan` valid: accepted by the model, every precondition met, goal reached?"""
    if not ref_accepts(nested, plan):
        return False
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


_MODEL_PLANS: dict[str, list[tuple[str, ...]]] = {}


def model_plans(nested: object) -> list[tuple[str, ...]]:
    """Every plan of the model (the core's plans(), checked against ref_plans elsewhere)."""
    text = ref_text(nested)
    if text not in _MODEL_PLANS:
        _MODEL_PLANS[text] = list(parse(text).plans())
    return _MODEL_PLANS[text]


def brute_plans(spec: dict, nested: object) -> list[tuple[str, ...]]:
    return [p for p in model_plans(nested) if brute_valid(spec, nested, p)]


def random_spec(rng: random.Random, nested: object, *, state: bool, prec: bool) -> dict:
    """Random precedences and STRIPS conditions; half the time consistent with a plan."""
    actions = ref_actions(nested)
    spec: dict = {"actions": {a: {} for a in actions}, "model": ref_text(nested)}
    witness = rng.choice(model_plans(nested))
    consistent = rng.random() < 0.6
    if prec:
        for _ in range(rng.randint(1, 4)):
            if len(actions) < 2:
                break
            if consistent:
                i, j = sorted(rng.sample(range(len(actions)), 2))
                a, b = witness[i], witness[j]
            else:
                a, b = rng.sample(actions, 2)
            after = spec["actions"][b].setdefault("after", [])
            if a not in after:
                after.append(a)
    if state:
        facts = FACTS[: rng.randint(1, 4)]
        spec["initial"] = rng.sample(facts, rng.randint(0, len(facts)))
        current = set(spec["initial"])
        order = witness if consistent else rng.sample(actions, len(actions))
        for a in order:
            entry = spec["actions"][a]
            if rng.random() < 0.6:
                pool = sorted(current) if consistent else facts
                if pool:
                    entry["requires"] = rng.sample(pool, rng.randint(1, min(2, len(pool))))
            if rng.random() < 0.5:
                entry["adds"] = rng.sample(facts, rng.randint(1, min(2, len(facts))))
            if rng.random() < 0.4:
                entry["deletes"] = rng.sample(facts, 1)
            current = (current - set(entry.get("deletes", ()))) | set(entry.get("adds", ()))
        if rng.random() < 0.5:
            pool = sorted(current) if consistent else facts
            if pool:
                spec["goal"] = rng.sample(pool, 1)
    return spec


def check_against_brute_force(spec: dict, nested: object) -> None:
    domain = Domain.from_dict(spec)
    expected = brute_plans(spec, nested)
    got = list(domain.plans())
    assert len(got) == len(set(got)), "plans() repeats a plan"
    assert set(got) == set(expected), (spec, sorted(got), expected)
    assert domain.count() == len(expected)
    for plan in model_plans(nested):
        assert bool(domain.validate(plan)) == (plan in set(expected)), plan
    if not domain.has_state:
        # Same order as the model's plans, the invalid ones skipped.
        model_order = [p for p in domain.model.plans() if p in set(expected)]
        assert got == model_order
    walk_every_prefix(domain, expected)
    if expected:
        assert domain.sample(random.Random(0)) in set(expected)
    else:
        with pytest.raises(TemplanError, match="no valid plan"):
            domain.sample(random.Random(0))
        assert any(d.kind == "no-plans" for d in domain.diagnose())


def walk_every_prefix(domain: Domain, expected: list[tuple[str, ...]]) -> None:
    """DFS over every valid prefix: valid_next is exactly the brute-force set."""
    actions = domain.model.actions
    planner = domain.planner()

    def brute_next(prefix: tuple[str, ...]) -> set[str]:
        k = len(prefix)
        return {p[k] for p in expected if p[:k] == prefix and len(p) > k}

    def check_here() -> list[str]:
        want = brute_next(planner.prefix)
        got = planner.valid_next()
        assert set(got) == want, (domain.to_dict(), planner.prefix, got, want)
        assert list(got) == sorted(got, key=actions.index)
        for a in actions:
            assert planner.is_valid(a) == (a in want), (planner.prefix, a)
        for a in actions:
            if a not in want and not planner.done:
                with pytest.raises(PlanError):
                    planner.copy().step(a)
        return list(got)

    frames = [check_here()]
    while frames:
        if not frames[-1]:
            frames.pop()
            if planner.prefix:
                planner.undo()
            continue
        planner.step(frames[-1].pop())
        if planner.done:
            assert planner.prefix in set(expected)
            assert planner.valid_next() == ()
            frames.append([])
        else:
            frames.append(check_here())
    assert planner.prefix == ()


# -- exhaustive and random comparisons ---------------------------------------------------
@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_every_small_model_with_random_preconditions(n: int) -> None:
    rng = random.Random(n)
    for nested in all_models(n):
        assert sorted(model_plans(nested)) == sorted(ref_plans(nested))
        for state, prec in ((False, True), (True, False), (True, True)):
            check_against_brute_force(random_spec(rng, nested, state=state, prec=prec), nested)


@given(st.integers(1, 7), st.integers(0, 2**32 - 1), st.booleans(), st.booleans())
@settings(max_examples=100)
@example(6, 3, False, True)
def test_random_domains_match_brute_force(n: int, seed: int, state: bool, prec: bool) -> None:
    rng = random.Random(seed)
    nested = random_model(rng, n)
    check_against_brute_force(random_spec(rng, nested, state=state, prec=prec), nested)


@given(st.integers(0, 2**32 - 1))
@settings(max_examples=25)
def test_eight_action_domains(seed: int) -> None:
    rng = random.Random(seed)
    nested = random_model(rng, 8)
    check_against_brute_force(random_spec(rng, nested, state=rng.random() < 0.5, prec=True), nested)


def test_no_demos_no_model_is_one_u_group() -> None:
    spec = {"actions": {a: {} for a in "abcde"}}
    spec["actions"]["c"] = {"after": ["a", "b"]}
    spec["actions"]["e"] = {"after": ["c"]}
    domain = Domain.from_dict(spec)
    assert str(domain.model) == "[a b c d e]"
    nested = ("u", tuple("abcde"))
    check_against_brute_force(spec, nested)
    # a and b in either order, then c, then e (2 ways); d anywhere among 5 places
    assert domain.count() == len(brute_plans(spec, nested)) == 10


# -- linear extensions -----------------------------------------------------------------------
@given(st.integers(0, 7), st.lists(st.tuples(st.integers(0, 6), st.integers(0, 6)), max_size=8))
def test_linear_extensions_match_permutations(k: int, pairs: list[tuple[int, int]]) -> None:
    preds = [0] * k
    for i, j in pairs:
        if i < k and j < k and i != j:
            preds[j] |= 1 << i
    brute = [
        list(p)
        for p in itertools.permutations(range(k))
        if all(p.index(i) < p.index(j) for j in range(k) for i in range(k) if preds[j] >> i & 1)
    ]
    assert [list(o) for o in linear_extensions(preds)] == brute
    assert count_linear_extensions(preds) == len(brute)


def test_linear_extensions_of_large_sparse_orders() -> None:
    # a star (one root before 39 others) and 60 free elements: no blow-up.
    preds = [0] + [1] * 39 + [0] * 60
    assert count_linear_extensions(preds) == math.factorial(100) // 40 * 1
    # a chain of 200 is one order.
    chain = [0] + [1 << i for i in range(199)]
    assert count_linear_extensions(chain) == 1


def test_wide_u_group_with_few_precedences_counts_without_enumerating() -> None:
    names = [f"a{i}" for i in range(200)]
    spec = {"actions": {a: {} for a in names}}
    spec["actions"]["a1"] = {"after": ["a0"]}
    spec["actions"]["a3"] = {"after": ["a2"]}
    domain = Domain.from_dict(spec)
    assert domain.count() == math.factorial(200) // 4
    assert len(list(domain.plans(limit=3))) == 3


# -- validate ----------------------------------------------------------------------------------
KITCHEN = """\
name: kitchen
initial: [hand_empty]
goal: [cup_placed, water_poured]
actions:
  pickup_cup: {requires: [hand_empty], adds: [holding_cup], deletes: [hand_empty]}
  place_cup: {requires: [holding_cup], adds: [hand_empty, cup_placed], deletes: [holding_cup]}
  pour_water: {after: [place_cup], adds: [water_poured]}
  wipe: {}
"""


def test_validate_reasons() -> None:
    domain = load_domain(KITCHEN)
    good = ("pickup_cup", "place_cup", "pour_water", "wipe")
    assert domain.validate(good)
    assert domain.accepts(good)
    result = domain.validate(["pour_water", "place_cup", "pickup_cup", "wipe"])
    assert not result
    texts = [str(p) for p in result.problems]
    assert texts == [
        "position 0: 'pour_water' must come after place_cup (place_cup comes later, at position 1)",
        "position 1: 'place_cup' requires holding_cup, which is false here",
    ]
    reasons = [p.reason for p in result.problems]
    assert reasons[1] == "requires holding_cup, which is false here"
    assert reasons[0] == "must come after place_cup"
    assert result.to_dict()["problems"][1]["message"] == texts[1]


def test_validate_reports_model_problems_too() -> None:
    domain = Domain.from_dict(
        {"actions": {"a": {}, "b": {"after": ["a"]}, "c": {}}, "model": "<a b c>"}
    )
    result = domain.validate(["b", "a", "c"])
    assert [p.reason for p in result.problems] == ["out of order", "must come after a"]
    # one typo, one message: the stand-in for 'a', no knock-on precondition or missing
    result = domain.validate(["b", "x", "c"])
    assert str(result) == "position 1: unknown action 'x' (did you mean 'a'?)"
    result = domain.validate(["b", "b", "c"])
    assert str(result) == "position 1: 'b' is repeated (first at position 0)\nmissing action 'a'"
    with pytest.raises(DemoError, match="bare string"):
        domain.validate("a b c")


def test_validate_several_false_facts() -> None:
    domain = Domain.from_dict(
        {"actions": {"a": {"requires": ["x", "y"]}, "b": {"adds": ["x", "y"]}}, "model": "{a b}"}
    )
    (problem,) = domain.validate(["a", "b"]).problems
    assert problem.reason == "requires x and y, which are false here"
    assert domain.count() == 1


# -- planner -------------------------------------------------------------------------------------
def test_planner_refuses_dead_ends_with_reasons() -> None:
    domain = load_domain(KITCHEN)
    p = domain.planner()
    assert p.valid_next() == ("pickup_cup", "wipe")
    with pytest.raises(PlanError, match="must come after place_cup"):
        p.step("pour_water")
    with pytest.raises(PlanError, match="requires holding_cup, which is false here"):
        p.step("place_cup")
    with pytest.raises(UnknownActionError, match="did you mean 'wipe'"):
        p.step("wip")
    p.step("pickup_cup")
    assert p.facts == {"holding_cup"}
    q = p.copy()
    q.step("place_cup")
    assert p.prefix == ("pickup_cup",) and q.prefix == ("pickup_cup", "place_cup")
    assert p.undo() == "pickup_cup"
    assert p.facts == {"hand_empty"}
    with pytest.raises(PlanError, match="nothing to undo"):
        p.undo()
    assert repr(q) == "<Planner 'kitchen' 2/4 done: pickup_cup place_cup>"
    full = domain.planner(["wipe", "pickup_cup", "place_cup", "pour_water"])
    assert full.done and full.valid_next() == ()


def test_planner_dead_end_message() -> None:
    # Grasping the jug first leaves no way to place the cup: a dead end.
    domain = load_domain(
        """\
initial: [hand_empty]
actions:
  grasp_cup: {requires: [hand_empty], adds: [holding_cup], deletes: [hand_empty]}
  place_cup: {requires: [holding_cup], adds: [hand_empty, cup_placed], deletes: [holding_cup]}
  grasp_jug: {requires: [hand_empty], adds: [holding_jug], deletes: [hand_empty]}
  pour: {requires: [holding_jug, cup_placed]}
model: "[<grasp_cup place_cup> <grasp_jug pour>]"
"""
    )
    p = domain.planner()
    assert not p.is_valid("grasp_jug")
    with pytest.raises(PlanError, match="dead end"):
        p.step("grasp_jug")


def test_planner_group_precedence_message() -> None:
    domain = Domain.from_dict(
        {"actions": {"a": {}, "b": {}, "c": {}, "d": {"after": ["a"]}}, "model": "[<c d> a b]"}
    )
    with pytest.raises(PlanError, match=r"'c' is not valid here: must come after a \(d must"):
        domain.planner().step("c")
    r_domain = Domain.from_dict(
        {"actions": {"a": {}, "b": {}, "c": {"after": ["a"]}}, "model": "{a b c}"}
    )
    with pytest.raises(PlanError, match=r"would run \{a b c\} backwards, but c must come after a"):
        r_domain.planner().step("c")
    assert r_domain.count() == 1


def test_planner_on_a_domain_without_plans() -> None:
    domain = Domain.from_dict({"actions": {"a": {"after": ["b"]}, "b": {}}, "model": "<a b>"})
    p = domain.planner()
    assert p.valid_next() == ()
    with pytest.raises(PlanError, match="no valid plan"):
        p.step("a")
    assert domain.count() == 0 and list(domain.plans()) == []


def test_sample_is_uniform_on_a_small_domain() -> None:
    for spec in (
        {"actions": {"a": {}, "b": {}, "c": {"after": ["a"]}, "d": {}}},
        {
            "initial": ["free"],
            "actions": {
                "a": {"requires": ["free"], "adds": ["x"]},
                "b": {},
                "c": {"requires": ["x"]},
                "d": {},
            },
        },
    ):
        domain = Domain.from_dict(spec)
        rng = random.Random(5)
        counts = Counter(domain.sample(rng) for _ in range(3000))
        assert set(counts) == set(domain.plans())
        expected = 3000 / domain.count()
        assert all(abs(c - expected) < 0.35 * expected for c in counts.values())


def test_plans_limit_is_checked_at_the_call() -> None:
    domain = Domain.from_dict({"actions": {"a": {}, "b": {}}})
    with pytest.raises(ValueError, match=">= 0"):
        domain.plans(limit=-1)
    with pytest.raises(TypeError, match="int or None"):
        domain.plans(limit=2.5)  # type: ignore[arg-type]
    assert list(domain.plans(limit=0)) == []


def deep_r_chain(n: int) -> Domain:
    """{a0 {a1 {a2 ... }}}: depth n, with one precedence and one fact (so with state)."""
    names = [f"a{i}" for i in range(n)]
    text = names[-1]
    for name in reversed(names[:-1]):
        text = f"{{{name} {text}}}"
    actions: dict[str, dict[str, list[str]]] = {a: {} for a in names}
    actions["a1"] = {"after": ["a3"]}
    actions[names[n // 2]] = {"adds": ["f"]}
    actions[names[-1]] = {"requires": ["f"]}
    return Domain.from_dict({"actions": actions, "model": text})


def _counting_completions(domain: Domain) -> list[int]:
    """Count the calls of `domain`'s engine's ``completions_after``: in the list's one item."""
    engine = domain._engine()
    counted = engine.completions_after
    calls = [0]

    def counting(*args: object) -> int:
        calls[0] += 1
        return counted(*args)  # type: ignore[arg-type]

    engine.completions_after = counting  # type: ignore[method-assign]
    return calls


def test_plans_with_state_count_a_candidate_only_when_the_walk_gets_there() -> None:
    # Every step offered ~n/2 candidates and each count walks the n open groups, so the
    # first plan of a 400-deep chain took 30 s (O(n^3)); the walk now counts the
    # candidates it tries, one or two a step here (found by the k20aud audit).
    domain = deep_r_chain(120)
    calls = _counting_completions(domain)
    plans = list(domain.plans(limit=3))
    assert len(plans) == 3 and all(domain.accepts(p) for p in plans)
    assert calls[0] <= 3 * 120
    small = deep_r_chain(8)  # the same walk, every plan, against brute force
    valid = [p for p in itertools.permutations(sorted(small.actions)) if small.accepts(p)]
    got = list(small.plans())
    assert sorted(got) == sorted(valid) and len(got) == small.count() == len(valid) > 0


def test_sample_weights_are_the_linear_extension_counts() -> None:
    from templan.domain.planner import _comparability, _weights

    rng = random.Random(5)
    for _ in range(200):
        k = rng.randint(1, 9)
        preds = [0] * k
        for _ in range(rng.randint(0, k)):
            a, b = sorted(rng.sample(range(k), 2)) if k > 1 else (0, 0)
            if a != b:
                preds[b] |= 1 << a
        remaining = rng.randrange(1, 1 << k)
        options = [1 << i for i in range(k) if remaining >> i & 1 and preds[i] & remaining == 0]
        got = _weights(preds, _comparability(preds), remaining, options, {}, None)
        assert got == [count_linear_extensions(preds, remaining ^ b) for b in options]


def test_sampling_a_wide_u_group_with_few_precedences_counts_little(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # One u-group of 90 actions and 3 precedences: each of the 90 steps weighed every
    # option by a fresh linear-extension count, O(k^3) a draw (0.3 s); the isolated
    # actions now weigh O(1) each, with the same weights, so the same draws (k20aud audit).
    import templan.domain.planner as planner

    actions: dict[str, dict[str, list[str]]] = {f"x{i}": {} for i in range(90)}
    actions["x1"] = {"after": ["x0"]}
    actions["x2"] = {"after": ["x1"]}
    actions["x5"] = {"after": ["x4"]}
    domain = Domain.from_dict({"actions": actions})
    calls = 0
    counted = planner.count_linear_extensions

    def counting(*args: object, **kwargs: object) -> int:
        nonlocal calls
        calls += 1
        return counted(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(planner, "count_linear_extensions", counting)
    plan = domain.sample(random.Random(3))
    assert domain.accepts(plan) and calls < 4 * 90


def test_a_step_counts_the_completions_of_its_own_action_only() -> None:
    # step() and is_valid() checked the dead end by computing every valid next action,
    # so a walk through a 90-action state domain counted each step twice over (k20aud).
    actions: dict[str, dict[str, list[str]]] = {f"x{i}": {} for i in range(30)}
    actions["use"] = {"requires": ["f"], "deletes": ["f"]}
    actions["read"] = {"requires": ["f"]}
    domain = Domain.from_dict({"actions": actions, "initial": ["f"]})
    planner = domain.planner()
    calls = _counting_completions(domain)
    assert planner.is_valid("x0") and calls[0] == 1
    assert not planner.is_valid("use") and calls[0] == 2  # 'read' could never run
    with pytest.raises(PlanError, match="dead end"):
        planner.step("use")  # the message lists the valid next actions: those are counted
    calls[0] = 0
    planner.step("read")
    assert calls[0] == 1
    assert set(planner.valid_next()) == set(actions) - {"read"}


# -- diagnose --------------------------------------------------------------------------------------
def kinds(domain: Domain) -> list[str]:
    return [d.kind for d in domain.diagnose()]


def test_diagnose_cycles() -> None:
    text = """\
actions:
  a: {after: [c]}
  b: {after: [a]}
  c: {after: [b]}
  d: {}
"""
    domain = load_domain(text)
    found = domain.diagnose()
    assert [d.kind for d in found] == ["cycle", "no-plans"]
    assert str(found[0]) == (
        "<string>:3:15: error: precedence cycle: a -> b -> c -> a"
        " (each action must come after the one before it)"
    )
    assert found[0].actions == ("a", "b", "c")


def test_diagnose_group_cycle_without_action_cycle() -> None:
    domain = Domain.from_dict(
        {
            "actions": {"a": {}, "b": {"after": ["c"]}, "c": {}, "d": {"after": ["a"]}},
            "model": "[<a b> <c d> e]".replace(" e", ""),
        }
    )
    assert str(domain.model) == "{<a b> <c d>}"
    # Two children: an r-group, so this is "both directions" rather than a group cycle.
    assert kinds(domain) == ["contradicts-r-group", "no-plans"]
    domain = Domain.from_dict(
        {
            "actions": {"a": {}, "b": {"after": ["c"]}, "c": {}, "d": {"after": ["a"]}, "e": {}},
            "model": "[<a b> <c d> e]",
        }
    )
    found = domain.diagnose()
    assert [d.kind for d in found] == ["group-cycle", "no-plans"]
    assert "order the groups <a b>, <c d> of [<a b> <c d> e] in a circle" in found[0].message


def test_diagnose_s_group_and_redundant() -> None:
    domain = Domain.from_dict(
        {"actions": {"a": {}, "b": {"after": ["a"]}, "c": {"after": ["b"]}}, "model": "<a c b>"}
    )
    found = domain.diagnose()
    assert [d.kind for d in found] == ["contradicts-s-group", "no-plans", "redundant"]
    assert found[0].message == "'c' after 'b' contradicts the s-group <a c b>, which puts 'c' first"
    assert found[2].severity == "info"


def test_diagnose_facts_and_never_runs() -> None:
    domain = Domain.from_dict(
        {
            "initial": ["ready"],
            "goal": ["finished"],
            "actions": {
                "a": {"requires": ["readdy"]},
                "b": {"requires": ["x"], "adds": ["y"]},
                "c": {"requires": ["y"], "adds": ["x"]},
            },
        }
    )
    found = domain.diagnose()
    assert [d.kind for d in found] == [
        "never-produced",
        "never-produced",
        "never-runs",
        "never-runs",
        "never-runs",
        "no-plans",
    ]
    assert "did you mean 'ready'?" in found[0].message
    assert found[1].message == "goal fact 'finished' is neither initial nor added by any action"


def test_diagnose_no_plans_reason_for_state() -> None:
    # b needs a fact that only c makes, but the model puts c last.
    domain = Domain.from_dict(
        {
            "actions": {"a": {}, "b": {"requires": ["x"]}, "c": {"adds": ["x"]}},
            "model": "<a b c>",
        }
    )
    (finding,) = domain.diagnose()
    assert finding.kind == "no-plans"
    assert finding.message == (
        "the domain has no valid plan: no order gets past 1 of 3 actions: after a,"
        " 'b' requires x, which is false there"
    )
    goal = Domain.from_dict(
        {
            "goal": ["x"],
            "actions": {"a": {"adds": ["x"]}, "b": {"deletes": ["x"]}},
            "model": "<a b>",
        }
    )
    (finding,) = goal.diagnose()
    assert "end with the goal x false (for example a b)" in finding.message
    (problem,) = goal.validate(["a", "b"]).problems
    assert (problem.position, problem.action) == (None, None)
    assert str(problem) == "goal not reached: x is false at the end"


def test_diagnose_invalid_demo_is_a_warning() -> None:
    domain = Domain.from_dict(
        {
            "actions": {"a": {}, "b": {"after": ["a"]}, "c": {}},
            "demonstrations": [["a", "b", "c"], ["c", "b", "a"]],
        }
    )
    found = domain.diagnose()
    assert [(d.kind, d.severity) for d in found] == [("demo-invalid", "warning")]
    assert "demonstration 2 breaks the domain" in found[0].message


def test_clean_domain_has_no_findings() -> None:
    assert load_domain(KITCHEN).diagnose() == []


# -- deep models -----------------------------------------------------------------------------------
def test_deep_chain_domain(deep: int) -> None:
    """A deep r-chain (10,000; 100,000 with --runslow) with a precedence that fixes every
    direction."""
    n = deep
    names = [f"a{i}" for i in range(n)]
    text = "".join(f"{{{a} " for a in names[:-1]) + names[-1] + "}" * (n - 1)
    spec = {"actions": {a: {} for a in names}, "model": text}
    spec["actions"]["a0"] = {"after": [names[-1]]}
    domain = Domain.from_dict(spec)
    # a0 after a{n-1}: the root runs backwards; the inner groups stay free.
    assert domain.count() == 2 ** (n - 2)
    plan = next(iter(domain.plans()))
    assert plan[-1] == "a0"
    assert domain.validate(plan)
    p = domain.planner()
    assert "a0" not in p.valid_next()
    for a in plan[:1000]:
        p.step(a)
    assert domain.sample(random.Random(1))[-1] == "a0"
    assert domain.diagnose() == []


def test_model_notation_parse_round_trip() -> None:
    domain = load_domain(KITCHEN)
    again = Domain.from_dict(domain.to_dict())
    assert again.model == domain.model
    assert again.count() == domain.count()
    assert parse(str(domain.model)) == domain.model
