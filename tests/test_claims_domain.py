"""Claims of docs/domains.md, docs/best.md, docs/teaching.md and docs/active.md about
domains, checked on inputs drawn apart from the project's own generators.

The domains come from a generator of their own (not ``benchmarks/random_domains.py`` nor
``tests/test_domain_counting.py``): a model from the tree generator of
``tests/test_claims.py`` (every group kind, nesting, long s-groups), or none, plus random
facts (requires, adds, deletes), after-precedences, initial facts, sometimes a goal and
sometimes costs (action costs, locations, distances, a start, transitions).  What a valid
plan is and what it costs are the definitions of docs/domains.md and docs/best.md, coded
again here (:func:`keeps`, :func:`cost`); the valid plans are found by a depth-first walk
over every order of the actions, pruned only by those definitions and by
``test_claims.completable`` (itself checked there against enumerating every order), and
checked against every permutation on the smaller domains.  No recursion on tree depth.
"""

from __future__ import annotations

import collections
import itertools
import json
import math
import random
from fractions import Fraction

import yaml
from click.testing import CliRunner
from test_claims import accepts as model_accepts
from test_claims import completable, nodes, random_tree, text, uniform_plan

from templan import BudgetExceededError, InconsistentDomainError, learn
from templan.cli import cli
from templan.domain import Domain

# -- the independent generator ------------------------------------------------------------


def random_spec(
    rng: random.Random,
    n: int,
    *,
    model: bool | None = None,
    state: bool | None = None,
    costs: bool | None = None,
) -> dict:
    """A random domain over actions a0..a(n-1) as a dict of the file format.

    The facts and precedences are mostly drawn along a reference order (a uniform plan of
    the model), so that most domains keep some valid plans, and now and then at random."""
    names = [f"a{i}" for i in range(n)]
    spec: dict = {"actions": {a: {} for a in names}}
    tree = random_tree(rng, n)
    if model if model is not None else rng.random() < 0.75:
        spec["model"] = text(tree)
    else:
        tree = names[0] if n == 1 else ["u", names]
    order = uniform_plan(tree, rng)
    fair = rng.random() < 0.8
    if state if state is not None else rng.random() < 0.8:
        facts = [f"f{i}" for i in range(rng.randint(1, 5))]
        spec["initial"] = rng.sample(facts, rng.randint(0, len(facts)))
        now = set(spec["initial"])
        for a in order:
            entry = spec["actions"][a]
            if rng.random() < 0.5 and (now or not fair):
                pool = sorted(now) if fair and rng.random() < 0.85 else facts
                entry["requires"] = rng.sample(pool, rng.randint(1, min(2, len(pool))))
            for key, p in (("adds", 0.5), ("deletes", 0.3)):
                if rng.random() < p:
                    entry[key] = rng.sample(facts, rng.randint(1, min(2, len(facts))))
            now = (now - set(entry.get("deletes", ()))) | set(entry.get("adds", ()))
        if rng.random() < 0.3 and (now or not fair):
            pool = sorted(now) if fair and rng.random() < 0.8 else facts
            spec["goal"] = rng.sample(pool, rng.randint(1, min(2, len(pool))))
    for i, a in enumerate(order):
        if rng.random() < 0.2:
            others = (
                order[:i] if fair and i and rng.random() < 0.85 else [b for b in names if b != a]
            )
            spec["actions"][a]["after"] = rng.sample(others, rng.randint(1, min(2, len(others))))
    if costs if costs is not None else rng.random() < 0.5:
        places = [f"L{i}" for i in range(rng.randint(1, 4))]
        for a in names:
            entry = spec["actions"][a]
            if rng.random() < 0.7:
                entry["cost"] = rng.choice([0, 1, 2, 3, 0.5, 1.25])
            if rng.random() < 0.7:
                entry["location"] = rng.choice(places)
        spec["distances"] = {
            p: {q: rng.choice([1, 2, 3, 4.5, 0.25]) for q in places[i + 1 :]}
            for i, p in enumerate(places[:-1])
        }
        spec["distances"] = {p: row for p, row in spec["distances"].items() if row}
        if not spec["distances"]:
            del spec["distances"]
        if rng.random() < 0.5:
            spec["start"] = rng.choice(places)
        if rng.random() < 0.5:
            spec["transitions"] = {}
            for _ in range(rng.randint(1, 4)):
                a, b = rng.sample(names, 2)
                spec["transitions"].setdefault(a, {})[b] = rng.choice([1, 2, 5, 0.5])
    return spec


def tree_of(spec: dict):
    """The model as a tree of test_claims (none: one u-group of every action)."""
    if "model" not in spec:
        acts = list(spec["actions"])
        return acts[0] if len(acts) == 1 else ["u", acts]
    return parse_tree(spec["model"])


def parse_tree(notation: str):
    """Bracket notation (as test_claims.text writes it) into nested lists."""
    kinds = {"<": "s", "{": "r", "[": "u"}
    stack: list[list] = [["s", []]]
    for tok in (
        notation.replace("<", " < ")
        .replace(">", " > ")
        .replace("{", " { ")
        .replace("}", " } ")
        .replace("[", " [ ")
        .replace("]", " ] ")
        .split()
    ):
        if tok in kinds:
            node: list = [kinds[tok], []]
            stack[-1][1].append(node)
            stack.append(node)
        elif tok in ">}]":
            stack.pop()
        else:
            stack[-1][1].append(tok)
    return stack[0][1][0]


# -- the definitions, coded again -----------------------------------------------------------


def keeps(spec: dict, plan) -> bool:
    """docs/domains.md, 'What a valid plan is', items 2-4 (item 1 is the model's)."""
    seen: set[str] = set()
    facts = set(spec.get("initial", ()))
    for a in plan:
        entry = spec["actions"][a]
        if not set(entry.get("after", ())) <= seen:
            return False
        if not set(entry.get("requires", ())) <= facts:
            return False
        facts = (facts - set(entry.get("deletes", ()))) | set(entry.get("adds", ()))
        seen.add(a)
    return set(spec.get("goal", ())) <= facts


def _prefix_keeps(spec: dict, prefix) -> bool:
    seen: set[str] = set()
    facts = set(spec.get("initial", ()))
    for a in prefix:
        entry = spec["actions"][a]
        if not set(entry.get("after", ())) <= seen or not set(entry.get("requires", ())) <= facts:
            return False
        facts = (facts - set(entry.get("deletes", ()))) | set(entry.get("adds", ()))
        seen.add(a)
    return True


def valid_plans(spec: dict, tree=None) -> list[tuple[str, ...]]:
    """Every valid plan: a depth-first walk over the orders of the actions that keeps only
    starts the model can complete (test_claims.completable) and whose preconditions hold."""
    tree = tree_of(spec) if tree is None else tree
    acts = sorted(spec["actions"])
    out = []
    stack: list[tuple[str, ...]] = [()]
    while stack:
        prefix = stack.pop()
        if len(prefix) == len(acts):
            if keeps(spec, prefix):
                out.append(prefix)
            continue
        for a in reversed(acts):
            if a not in prefix:
                q = (*prefix, a)
                if completable(tree, list(q)) and _prefix_keeps(spec, q):
                    stack.append(q)
    return out


def cost(spec: dict, plan) -> Fraction:
    """docs/best.md, 'What a plan costs'."""

    def num(x) -> Fraction:
        return Fraction(str(x))

    dist = {}
    for p, row in spec.get("distances", {}).items():
        for q, d in row.items():
            dist[p, q] = dist[q, p] = num(d)
    here = spec.get("start")
    total = Fraction(0)
    for i, a in enumerate(plan):
        entry = spec["actions"][a]
        total += num(entry.get("cost", 0))
        where = entry.get("location")
        if where is not None:
            if here is not None and here != where:
                total += dist[here, where]
            here = where
        if i:
            total += num(spec.get("transitions", {}).get(plan[i - 1], {}).get(a, 0))
    return total


def model_count(tree) -> int:
    if isinstance(tree, str):
        return 1
    return math.prod({"s": 1, "r": 2, "u": math.factorial(len(v[1]))}[v[0]] for v in nodes(tree))


def draw(rng: random.Random, n_range=(6, 11), limit: int = 4000, **kw):
    """A random domain whose model has at most `limit` plans (so brute force is quick)."""
    while True:
        n = rng.randint(*n_range)
        spec = random_spec(rng, n, **kw)
        tree = tree_of(spec)
        if model_count(tree) <= limit:
            return spec, tree


# -- the claims ---------------------------------------------------------------------------------


def test_the_walk_is_every_order_that_keeps_the_definition() -> None:
    """The oracle itself: the pruned walk against filtering every permutation."""
    rng = random.Random(1)
    for _ in range(40):
        spec, tree = draw(rng, (2, 7), limit=10**9)
        acts = list(spec["actions"])
        every = sorted(
            p for p in itertools.permutations(acts) if completable(tree, list(p)) and keeps(spec, p)
        )
        assert sorted(valid_plans(spec, tree)) == every


def _cases(seed: int, count: int, **kw):
    """`count` random domains of 6-11 actions with their valid plans."""
    rng = random.Random(seed)
    for _ in range(count):
        spec, tree = draw(rng, **kw)
        yield rng, spec, tree, valid_plans(spec, tree)


def _following(plans) -> dict[tuple[str, ...], set[str]]:
    out: dict[tuple[str, ...], set[str]] = collections.defaultdict(set)
    for p in plans:
        for k in range(len(p)):
            out[p[:k]].add(p[k])
    return out


def test_validate_count_and_plans_agree_with_brute_force() -> None:
    """docs/domains.md: validate/accepts decide validity as defined, count() is exact
    (with and without state, with a goal, without a model) and plans() lists each valid
    plan once."""
    seen = collections.Counter()
    for kw, count in (({}, 50), ({"state": False}, 25), ({"model": False, "limit": 5040}, 25)):
        for rng, spec, tree, plans in _cases(11, count, **kw):
            domain = Domain.from_dict(spec)
            valid = set(plans)
            assert domain.count() == len(plans), spec
            listed = list(domain.plans())
            assert len(listed) == len(valid) and set(listed) == valid, spec
            acts = list(spec["actions"])
            tries = [tuple(uniform_plan(tree, rng)) for _ in range(20)]
            tries += [tuple(rng.sample(acts, len(acts))) for _ in range(10)] + plans[:10]
            for p in tries:
                ok = model_accepts(tree, list(p)) and keeps(spec, p)
                assert domain.accepts(p) == ok == bool(domain.validate(p)), (spec, p)
            seen["goal" if "goal" in spec else "state" if "initial" in spec else "plain"] += 1
            seen["some" if plans else "none"] += 1
    assert min(seen.values()) >= 15, seen


def test_the_planner_offers_exactly_the_actions_with_a_valid_completion() -> None:
    """docs/domains.md: valid_next() never offers a dead end and offers every action after
    which a valid completion exists; is_valid and step agree."""
    for _rng, spec, _tree, plans in _cases(12, 80):
        domain = Domain.from_dict(spec)
        following = _following(plans)
        if not plans:
            assert domain.planner().valid_next() == ()
        for prefix, nxt in itertools.islice(following.items(), 200):
            planner = domain.planner(prefix)
            assert set(planner.valid_next()) == nxt, (spec, prefix)
            assert {a for a in spec["actions"] if planner.is_valid(a)} == nxt
            if len(prefix) == len(spec["actions"]) - 1:
                assert planner.step(next(iter(nxt))).done


def test_sample_is_uniform_over_the_valid_plans() -> None:
    """docs/domains.md: sample() draws every valid plan with the same probability
    (chi-square, 60 draws a plan, a threshold about 5 standard deviations out)."""
    tested = 0
    for rng, spec, _tree, plans in _cases(13, 120):
        if not 2 <= len(plans) <= 30:
            continue
        domain = Domain.from_dict(spec)
        got = collections.Counter(domain.sample(rng) for _ in range(60 * len(plans)))
        assert set(got) <= set(plans)
        chi = sum((got[p] - 60) ** 2 / 60 for p in plans)
        df = len(plans) - 1
        assert chi < df + 5 * math.sqrt(2 * df) + 10, (spec, chi, df)
        tested += 1
    assert tested >= 15


def test_a_budget_that_runs_out_gives_a_proven_lower_bound() -> None:
    """docs/domains.md, Budgets: count() out of budget raises with lower_bound a number
    no larger than the count; a second call goes on to the exact count; plans(),
    planner() and sample() under a budget either answer right or raise."""
    bounded = 0
    for rng, spec, _tree, plans in _cases(14, 80):
        domain = Domain.from_dict(spec)
        for states in (1, 2, 5, 20, None):
            try:
                assert domain.count(max_states=states) == len(plans)
                break
            except BudgetExceededError as err:
                assert err.lower_bound is not None and err.lower_bound <= len(plans), spec
                bounded += err.lower_bound > 0
        for states in (1, 5, 50):
            try:
                assert sorted(Domain.from_dict(spec).plans(max_states=states)) == sorted(plans)
            except BudgetExceededError:
                pass
            try:
                nxt = Domain.from_dict(spec).planner(max_states=states).valid_next()
                assert set(nxt) == {p[0] for p in plans}
            except BudgetExceededError:
                pass
            if plans:
                try:
                    assert Domain.from_dict(spec).sample(rng, max_states=states) in set(plans)
                except BudgetExceededError:
                    pass
    assert bounded >= 5


def test_a_fact_free_root_out_of_budget_still_gives_a_lower_bound() -> None:
    """Regression (2026-12-18): counting the orders of a fact-free u-group under
    precedences (the facts all settled) ran out of budget with ``lower_bound`` None."""
    spec = {
        "actions": {
            "a0": {},
            "a1": {"requires": ["f0"], "adds": ["f4"], "deletes": ["f3", "f4"]},
            "a2": {"requires": ["f0"]},
            "a3": {"requires": ["f0"], "after": ["a5"]},
            "a4": {"requires": ["f4", "f0"], "adds": ["f1"]},
            "a5": {"requires": ["f0"]},
        },
        "model": "[a4 a5 a2 a1 a0 a3]",
        "initial": ["f0"],
    }
    domain = Domain.from_dict(spec)
    try:
        domain.count(max_states=1)
        raise AssertionError("the budget of one state should run out")
    except BudgetExceededError as err:
        assert err.lower_bound is not None and 1 <= err.lower_bound <= 180
    assert domain.count() == 180 == len(valid_plans(spec))


def test_a_nested_count_out_of_budget_is_no_bound_for_the_whole() -> None:
    """Regression (2026-12-18): a fact-free u-group counted by the block search (13
    pick/check pairs before a final step) that ran out of budget gave its own partial count
    as the bound of the whole domain, which has no valid plan (y deletes what z needs)."""
    acts: dict = {}
    for i in range(13):
        acts[f"c{i}"] = {}
        acts[f"d{i}"] = {"after": [f"c{i}"]}
    acts["w"] = {"after": [f"d{i}" for i in range(13)]}
    acts["y"] = {"deletes": ["f"]}
    acts["z"] = {"requires": ["f"]}
    inner = " ".join(f"c{i} d{i}" for i in range(13))
    spec = {"actions": acts, "model": f"<[{inner} w] y z>", "initial": ["f"]}
    for states in (30, 100):
        try:
            assert Domain.from_dict(spec).count(max_states=states) == 0
        except BudgetExceededError as err:
            assert err.lower_bound == 0
    assert Domain.from_dict(spec).count() == 0


def test_best_plans_are_the_cheapest_valid_plans_in_order() -> None:
    """docs/best.md: best_plans(k) are the k cheapest valid plans, cheapest first, ties in
    the order of the model's actions (lexicographic by their places in the model's
    notation); plan_cost is the cost as defined; ranked_next gives the cheapest valid plan
    through each next action."""
    tested = 0
    for _rng, spec, _tree, plans in _cases(15, 80, costs=True):
        domain = Domain.from_dict(spec)
        place = {a: i for i, a in enumerate(domain.model.actions)}
        ranked = sorted(plans, key=lambda p: (cost(spec, p), [place[a] for a in p]))
        k = min(len(plans), 6)
        got = domain.best_plans(k)
        assert [g.plan for g in got] == ranked[:k], spec
        assert [Fraction(str(g.cost)) for g in got] == [cost(spec, p) for p in ranked[:k]]
        for p in plans[:5]:
            assert Fraction(str(domain.plan_cost(p))) == cost(spec, p)
        if plans:
            cheapest: dict[str, Fraction] = {}
            for p in plans:
                cheapest[p[0]] = min(cheapest.get(p[0], cost(spec, p)), cost(spec, p))
            assert {a: Fraction(str(c)) for a, c in domain.planner().ranked_next()} == cheapest
            tested += 1
    assert tested >= 30


def test_the_teaching_set_is_valid_and_teaches_the_most_specific_model() -> None:
    """docs/teaching.md: every demo is valid, the demos learn result.model, which is
    learn(every valid plan), and result.minimal means no fewer valid demos learn it."""
    tested = 0
    for _rng, spec, _tree, plans in _cases(16, 80):
        if not plans:
            continue
        domain = Domain.from_dict(spec)
        demos = domain.teaching_set()
        target = learn(plans)
        assert all(p in set(plans) for p in demos)
        assert demos.model == target == learn(list(demos)), spec
        if demos.minimal and len(demos) > 1 and len(plans) <= 60:
            for fewer in itertools.combinations(plans, len(demos) - 1):
                assert learn(list(fewer)) != target, (spec, fewer)
        tested += 1
    assert tested >= 40


def test_diagnose_claims() -> None:
    """docs/domains.md, Diagnosing: an error means no valid plan, no valid plan gives a
    no-plans error, never-produced names the facts required or in the goal that nothing
    makes true, a cycle is reported iff the precedences have one, a redundant precedence
    is one every plan of the model keeps, and strict=True raises iff there is an error."""
    import networkx as nx

    for _rng, spec, tree, plans in _cases(17, 120):
        domain = Domain.from_dict(spec)
        found = domain.diagnose()
        kinds = {d.kind for d in found}
        errors = [d for d in found if d.severity == "error"]
        assert not (errors and plans), spec
        assert ("no-plans" in kinds) == (not plans), spec
        actions = spec["actions"].values()
        needed = set(spec.get("goal", ())) | {f for e in actions for f in e.get("requires", ())}
        made = set(spec.get("initial", ())) | {f for e in actions for f in e.get("adds", ())}
        lacking = {
            f
            for d in found
            if d.kind == "never-produced"
            for f in needed - made
            if repr(f) in d.message
        }
        assert lacking == needed - made, spec
        graph = nx.DiGraph([(b, a) for a, e in spec["actions"].items() for b in e.get("after", ())])
        assert ("cycle" in kinds) == (not nx.is_directed_acyclic_graph(graph)), spec
        redundant = [d for d in found if d.kind == "redundant"]
        orders = (
            valid_plans({"actions": {a: {} for a in spec["actions"]}}, tree) if redundant else []
        )
        for d in redundant:
            a, b = d.actions
            assert all(p.index(a) < p.index(b) for p in orders), (spec, d)
        try:
            Domain.from_dict(spec, strict=True)
            assert not errors
        except InconsistentDomainError:
            assert errors


# -- active teaching with a domain -------------------------------------------------------------


def _session_case(seed: int):
    """A hidden task (any model), random preconditions, and the task's valid plans."""
    rng = random.Random(seed)
    n = rng.randint(4, 8)
    task = random_tree(rng, n)
    spec = random_spec(rng, n, model=False, costs=False)
    return rng, task, spec, valid_plans(spec, task)


def test_sessions_with_a_domain_keep_the_preconditions_and_end_at_the_valid_plans() -> None:
    """docs/active.md, With preconditions: every plan proposed keeps them, every question
    but a confirmation is about a plan the model rejects, and truthful answers (with
    demos asked for, or not, checked or not) end at a model with exactly the task's valid
    plans.  Seeds 133, 195, 228, 241, 262, 349 and 352 ended at a wrong model before
    2026-12-18 (an r-group's run of children asked about with a plan the model had)."""
    from templan.active import DemoRequest, TeachingSession

    seeds = [133, 195, 228, 241, 262, 349, 352, *range(40)]
    ran = 0
    for seed in seeds:
        rng, task, spec, plans = _session_case(seed)
        if not plans:
            continue
        domain = Domain.from_dict(spec)
        for options in ({}, {"verify": False}, {"ask_for_demos": True}):
            session = TeachingSession(rng.choice(plans), domain=domain, **options)
            while (q := session.propose()) is not None:
                if isinstance(q, DemoRequest):
                    session.add_demo(rng.choice(plans))
                    continue
                assert keeps(spec, q.plan), (seed, q)
                if q.kind != "recheck":
                    assert session.model.accepts(q.plan) == (q.kind == "confirm"), (seed, q)
                session.answer(model_accepts(task, list(q.plan)) and keeps(spec, q.plan))
            end = valid_plans(spec, parse_tree(str(session.model)))
            assert sorted(end) == sorted(plans), (seed, options, str(session.model))
            ran += 1
    assert ran >= 60


def test_the_new_plans_of_a_run_of_an_r_groups_children() -> None:
    """Regression (2026-12-18): the forced models (`_forced_of`) of a cover that makes a
    run of an r-group's children a group of its own forced only the run backwards, and
    with the r-group backwards that reads as the model does; its models' plans are
    exactly the cover's plans the model rejects (checked for every candidate of random
    models)."""
    from templan import parse
    from templan.active import _candidates, _forced_of, _witness

    rng = random.Random(21)
    kinds = collections.Counter()
    for _ in range(150):
        model = parse(text(random_tree(rng, rng.randint(3, 7))))
        tree = model._require()
        for cand in _candidates(tree):
            if cand[0] == "C":
                continue
            witness = _witness(tree, tree, cand)
            cover = model.copy()
            cover.add(tuple(tree.names[i] for i in witness.order(tree.n)))
            got = [p for m in _forced_of(tree, cand) for p in m.plans()]
            new = {p for p in cover.plans() if not model.accepts(p)}
            assert len(got) == len(set(got)) and set(got) == new, (str(model), cand)
            kinds[cand[0]] += 1
    assert kinds["A"] > 100 and kinds["B"] > 100, kinds


def _is_cover(low, high, memo: dict) -> bool:
    """Is `high` a minimal generalisation of `low`?  By definition: it accepts more, and
    `low` plus any plan of `high` that `low` rejects learns `high`."""
    key = (low.notation(), high.notation())
    if key not in memo:
        new = [q for q in high.plans() if not low.accepts(q)]
        ok = bool(new)
        for q in new:
            grown = low.copy()
            grown.add(q)
            if grown != high:
                ok = False
                break
        memo[key] = ok
    return memo[key]


def test_surely_hidden_cuttings_theorems_4_and_5() -> None:
    """docs/active.md, Theorems 4 and 5, by brute force on this generator's domains (up to
    six actions, models learned from one to three valid plans of a random task): the
    precedences `need` hold in every order that keeps the preconditions; a cutting they
    separate, or that the facts hide, has no such order that keeps the run together with
    its blocks reversed; and, but for the two-block cuttings a model above may dissolve,
    every such order of any cover above the cutting that the model rejects makes, with the
    model, a cover of the model (covers checked by their definition)."""
    from templan.active import (
        _candidates,
        _cutting_may_open,
        _FactBlocks,
        _FactMasks,
        _ForcedPairs,
        _precedences,
        _witness,
    )

    checked = hidden = 0
    for seed in range(30):
        rng, task, spec, plans = _session_case(1000 + seed)
        if not plans or len(spec["actions"]) > 6:
            continue
        n = len(spec["actions"])
        domain = Domain.from_dict(spec)
        free = valid_plans(spec, ["u", sorted(spec["actions"])])
        model = learn([rng.choice(plans) for _ in range(rng.randint(1, 3))])
        tree = model._require()
        names = tree.names
        need = _precedences(domain, tree)
        for y in range(n):
            for x in range(n):
                if need[y] >> x & 1:
                    assert all(p.index(names[x]) < p.index(names[y]) for p in free), spec
        masks = _FactMasks(domain, tree, need)
        memo: dict = {}
        for cand in _candidates(tree):
            if cand[0] != "A" or not _ForcedPairs(tree, cand[1], need).forward:
                continue
            if not (
                _ForcedPairs(tree, cand[1], need).separates(*cand[2:])
                or _FactBlocks(tree, cand[1], masks).hides(*cand[2:])
            ):
                continue
            hidden += 1
            witness = _witness(tree, tree, cand)
            lo, hi = witness.blocks[0][0], witness.blocks[-1][1]
            block = {
                names[z]: j for j, (x, y) in enumerate(witness.blocks) for z in range(x, y + 1)
            }
            for p in free:
                at = [k for k, a in enumerate(p) if a in block]
                order = [block[p[k]] for k in at]
                assert not (at[-1] - at[0] == hi - lo and order == sorted(order, reverse=True))
            if len(cand[4]) == 1 and _cutting_may_open(tree, cand)[0]:
                continue
            cover = model.copy()
            cover.add(tuple(names[i] for i in witness.order(n)))
            for q in free:
                if model.accepts(q):
                    continue
                above = cover.copy()
                above.add(q)
                if cover.accepts(q) or _is_cover(cover, above, memo):
                    grown = model.copy()
                    grown.add(q)
                    assert _is_cover(model, grown, memo), (str(model), cand, q)
                    checked += 1
    assert hidden >= 40 and checked >= 200, (hidden, checked)


# -- the command line ------------------------------------------------------------------------


def test_the_command_line_agrees_with_the_api(tmp_path) -> None:
    """docs/cli.md: `templan domain validate|count|plans|next` answer as the API does
    (and as brute force), with exit code 0 for a valid plan and 1 for an invalid one."""
    runner = CliRunner()
    for number, (rng, spec, tree, plans) in enumerate(_cases(18, 25)):
        path = tmp_path / f"d{number}.yaml"
        path.write_text(yaml.safe_dump(spec), encoding="utf-8")
        file = str(path)

        def run(*args: str, file: str = file) -> tuple[int, str]:
            result = runner.invoke(cli, ["domain", *args[:1], file, *args[1:]])
            return result.exit_code, result.output

        code, out = run("count", "--json")
        assert code == 0 and json.loads(out) == {"count": len(plans)}, spec
        code, out = run("plans", "--json")
        assert code == 0 and sorted(map(tuple, json.loads(out))) == sorted(plans)
        for p in [*plans[:2], tuple(uniform_plan(tree, rng))]:
            code, _ = run("validate", *p)
            assert code == (0 if p in set(plans) else 1), (spec, p)
        for prefix, nxt in itertools.islice(_following(plans).items(), 4):
            code, out = run("next", "--json", *prefix)
            assert code == 0 and set(json.loads(out)["next"]) == nxt, (spec, prefix)
