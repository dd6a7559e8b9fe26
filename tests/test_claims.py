"""Claims of docs/robust.md, docs/active.md and docs/teaching.md checked on inputs drawn
apart from the project's own generators.

The models here come from a generator written apart from ``benchmarks/random_models.py``
and ``tests/strategies.py``: a tree of nested lists ``[kind, children]`` with kinds
s, r and u, two to six children per group and, now and then, a long s-group of six to
fourteen children; demos are drawn by a lazy traversal whose valid next actions come from
a rule of its own (:func:`completable`, checked here against enumerating every plan) and
uniformly (an independent choice at every group).  Acceptance, counting and the places of
free actions are the definitions of ``docs/concepts.md`` and ``docs/robust.md``, coded
again without templan.  Every loop is iterative (no recursion on tree depth).
"""

from __future__ import annotations

import collections
import itertools
import math
import random

from hypothesis import given, settings
from hypothesis import strategies as st

from templan import ModelFormatError, learn, parse
from templan.active import DemoRequest, TeachingSession, confirmation_questions, question_bound
from templan.errors import DemoError
from templan.robust import RobustTEM, learn_partial, learn_robust

Tree = list  # [kind, children]; a leaf is a str

# -- the independent generator and semantics ---------------------------------------------


def random_tree(rng: random.Random, n: int) -> Tree | str:
    """A random model over actions a0..a(n-1): any kind, nesting, sometimes a long s-group."""
    names = [f"a{i}" for i in range(n)]
    rng.shuffle(names)
    if n == 1:
        return names[0]
    root: Tree = [None, []]
    stack = [(names, root)]
    while stack:
        acts, node = stack.pop()
        m = len(acts)
        kind = rng.choice("sru")
        if kind == "u" and m < 3:
            kind = rng.choice("sr")
        if kind == "s" and m >= 6 and rng.random() < 0.25:
            k = rng.randint(6, min(m, 14))
        else:
            k = rng.randint(3 if kind == "u" else 2, min(m, 6))
        cuts = sorted(rng.sample(range(1, m), k - 1))
        node[0] = kind
        for i, j in zip([0, *cuts], [*cuts, m]):
            if j - i == 1:
                node[1].append(acts[i])
            else:
                child: Tree = [None, []]
                node[1].append(child)
                stack.append((acts[i:j], child))
    return root


def text(tree: Tree | str) -> str:
    brackets = {"s": "<>", "r": "{}", "u": "[]"}
    tokens: list[str] = []
    stack: list[object] = [tree]
    while stack:
        x = stack.pop()
        if isinstance(x, str):
            tokens.append(x)
        elif isinstance(x, tuple):
            tokens.append(x[0])
        else:
            b = brackets[x[0]]
            tokens.append(b[0])
            stack.append((b[1],))
            stack.extend(reversed(x[1]))
    out: list[str] = []
    for tok in tokens:
        if out and tok not in ">}]" and out[-1] not in "<{[":
            out.append(" ")
        out.append(tok)
    return "".join(out)


def leaves(tree: Tree | str) -> list[str]:
    out, stack = [], [tree]
    while stack:
        x = stack.pop()
        if isinstance(x, str):
            out.append(x)
        else:
            stack.extend(reversed(x[1]))
    return out


def nodes(tree: Tree | str) -> list[Tree]:
    out, stack = [], [tree]
    while stack:
        x = stack.pop()
        if not isinstance(x, str):
            out.append(x)
            stack.extend(x[1])
    return out


def _touched(node: Tree, pos: dict[str, int]) -> list[int]:
    """The children of `node` that `pos` places, in the order of their first place."""
    firsts = []
    for i, c in enumerate(node[1]):
        got = [pos[a] for a in leaves(c) if a in pos]
        if got:
            firsts.append((min(got), i))
    return [i for _, i in sorted(firsts)]


def completable(tree: Tree | str, prefix: list[str]) -> bool:
    """Can `prefix` be completed to a plan?  Each group placed so far is contiguous, a
    group started and not finished ends the prefix, and the children met so far are a
    start of the order its kind allows."""
    acts = leaves(tree)
    if len(set(prefix)) != len(prefix) or not set(prefix) <= set(acts):
        return False
    pos = {a: i for i, a in enumerate(prefix)}
    for node in nodes(tree):
        group = leaves(node)
        got = [pos[a] for a in group if a in pos]
        if not got:
            continue
        if max(got) - min(got) + 1 != len(got):
            return False
        if len(got) < len(group) and max(got) != len(prefix) - 1:
            return False
        order, k = _touched(node, pos), len(node[1])
        forward = list(range(len(order)))
        backward = list(range(k - 1, k - 1 - len(order), -1))
        if node[0] == "s" and order != forward:
            return False
        if node[0] == "r" and order not in (forward, backward):
            return False
    return True


def accepts(tree: Tree | str, plan: list[str]) -> bool:
    return sorted(plan) == sorted(leaves(tree)) and completable(tree, list(plan))


def lazy_plan(tree: Tree | str, rng: random.Random) -> list[str]:
    """Uniform among the valid next actions at every step."""
    prefix: list[str] = []
    left = sorted(leaves(tree))
    while left:
        a = rng.choice([a for a in left if completable(tree, [*prefix, a])])
        prefix.append(a)
        left.remove(a)
    return prefix


def uniform_plan(tree: Tree | str, rng: random.Random) -> list[str]:
    """An independent uniform arrangement at every group."""
    out: list[str] = []
    stack: list[object] = [tree]
    while stack:
        x = stack.pop()
        if isinstance(x, str):
            out.append(x)
            continue
        kids = list(x[1])
        if x[0] == "r" and rng.random() < 0.5:
            kids.reverse()
        elif x[0] == "u":
            rng.shuffle(kids)
        stack.extend(reversed(kids))
    return out


def count(tree: Tree | str) -> int:
    return math.prod({"s": 1, "r": 2, "u": math.factorial(len(v[1]))}[v[0]] for v in nodes(tree))


def test_the_independent_semantics_agree_with_enumerating_every_order() -> None:
    """The generator's own rule (completable) against every order of the actions, and
    templan's plans and count against it, on fresh models of up to 6 actions."""
    rng = random.Random(20261218)
    for _ in range(120):
        tree = random_tree(rng, rng.randint(1, 6))
        acts = leaves(tree)
        plans = {p for p in itertools.permutations(acts) if accepts(tree, list(p))}
        model = parse(text(tree))
        assert set(model.plans()) == plans and model.count() == len(plans) == count(tree)
        starts = {p[:k] for p in plans for k in range(len(acts) + 1)}
        for k in range(len(acts) + 1):
            for q in itertools.permutations(acts, k):
                assert completable(tree, list(q)) == (q in starts)


# -- robust: free actions ------------------------------------------------------------------


def _groups(tree: Tree | str) -> list[tuple[str, ...]]:
    """Every group: nodes and runs of 2..k-1 children of s- and r-groups."""
    out = []
    for node in nodes(tree):
        out.append(tuple(leaves(node)))
        if node[0] != "u":
            kids = node[1]
            for i, j in itertools.combinations(range(len(kids) + 1), 2):
                if 2 <= j - i < len(kids):
                    out.append(tuple(a for c in kids[i:j] for a in leaves(c)))
    return out


def _free_valid(
    tree: Tree | str, free: dict[str, tuple[tuple[str, ...] | None, bool]], plan
) -> bool:
    """docs/robust.md: the core actions form a plan of the core; a floating action once,
    an optional one at most once, each strictly inside its scope."""
    if not accepts(tree, [a for a in plan if a not in free]):
        return False
    seen = collections.Counter(plan)
    for name, (scope, required) in free.items():
        if seen[name] > 1 or (required and seen[name] != 1):
            return False
        if seen[name] and scope is not None:
            where = [plan.index(a) for a in scope]
            if not min(where) < plan.index(name) < max(where):
                return False
    return True


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_free_actions_count_list_execute_and_check_as_defined(seed: int) -> None:
    """count, plans, accepts, check, executor and check_prefix of a RobustTEM against
    enumerating every order of the definition (random cores, scopes and kinds)."""
    rng = random.Random(seed)
    tree = random_tree(rng, rng.randint(2, 5))
    groups = _groups(tree)
    free = {
        f"x{j}": (None if rng.random() < 0.3 else rng.choice(groups), rng.random() < 0.6)
        for j in range(rng.randint(1, 2))
    }
    spec = {
        req: {k: (list(s) if s else None) for k, (s, r) in free.items() if r == req}
        for req in (True, False)
    }
    try:
        model = RobustTEM(
            parse(text(tree)), floating=spec[True] or None, optional=spec[False] or None
        )
    except ModelFormatError:  # overlapping scopes are refused
        return
    everything = leaves(tree) + list(free)
    valid = set()
    for k in range(len(leaves(tree)), len(everything) + 1):
        for plan in itertools.permutations(everything, k):
            if _free_valid(tree, free, plan):
                valid.add(plan)
    listed = list(model.plans())
    assert len(listed) == len(set(listed)) and set(listed) == valid and model.count() == len(valid)
    for plan in itertools.permutations(everything):
        assert model.accepts(plan) == (plan in valid) == model.check(plan).ok
    starts = collections.Counter(p[:k] for p in valid for k in range(len(p) + 1))
    following = collections.defaultdict(set)
    for p in valid:
        for k in range(len(p)):
            following[p[:k]].add(p[k])
    for prefix, ways in starts.items():
        ex = model.executor()
        for a in prefix:
            ex = ex.step(a)
        assert set(ex.valid_next()) == following[prefix]
        result = model.check_prefix(prefix)
        assert result and result.completions == ways and set(result.valid_next) == following[prefix]
    for k in range(1, len(everything)):
        for prefix in itertools.permutations(everything, k):
            if prefix not in starts:
                assert not model.check_prefix(prefix)


def test_a_floaters_scope_keeps_the_start_the_groups_above_allow() -> None:
    """Regression (2026-12-18): the scope took the places of the plain model only as the
    demos arranged the groups above the floater's u-group; here `<a1 [a2 x a3]>` can come
    last in the root u-group, so the plain model lets x come last, and the scope left that
    out ('inside [<a1 a2 a3> a0 a4]')."""
    demos = [d.split() for d in ["a1 a2 x a3 a0 a4", "a1 a2 a3 x a4 a0", "a4 a1 x a2 a3 a0"]]
    assert str(learn(demos)) == "[<a1 [a2 x a3]> a0 a4]"
    model = learn_robust(demos, floating=["x"])
    assert model.scope("x") is None
    assert model.accepts("a0 a4 a1 a2 a3 x".split())


def test_a_floater_in_an_r_group_keeps_the_places_its_end_allows() -> None:
    """Regression (2026-12-18): a floater at the end of an r-group of the plain model
    comes next to whatever precedes the r-group, in every arrangement of the groups
    above (here the inner r-group reversed, which neither demo shows)."""
    demos = [d.split() for d in ["a2 a1 x a0 a3", "a2 a0 x a3 a1"]]
    assert str(learn(demos)) == "<a2 {a1 <{x a0} a3>}>"
    model = learn_robust(demos, floating=["x"])
    assert model.accepts("a2 x a0 a3 a1".split())


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_a_floaters_place_never_rejects_a_plan_of_the_plain_model(seed: int) -> None:
    """docs/robust.md: a plan the plain model accepts is rejected by the robust one only
    for the structure restored among the other actions, never for where the floating
    action is (any kind of parent, named or found by auto; every plan of the plain model
    up to 2,000, else 1,000 uniform ones)."""
    rng = random.Random(seed)
    tree = random_tree(rng, rng.randint(3, 16))
    draw = lazy_plan if rng.random() < 0.5 else uniform_plan
    demos = [draw(tree, rng) for _ in range(rng.randint(2, 6))]
    for d in demos:
        d.insert(rng.randint(0, len(d)), "F")
    plain = learn(demos)
    plans = (
        list(plain.plans()) if plain.count() <= 2000 else [plain.sample(rng) for _ in range(1000)]
    )
    for model in (learn_robust(demos, floating=["F"]), learn(demos, floating="auto")):
        if not getattr(model, "floating", ()):
            continue
        assert all(model.accepts(d) for d in demos)
        for plan in plans:
            if model.core.accepts([a for a in plan if a not in model.floating]):
                assert model.accepts(plan), (demos, plan)


# -- robust: partial demos ---------------------------------------------------------------


def _contains(outer, inner) -> bool:
    return all(outer.accepts(d) for d in inner.teaching_set())


def test_learn_partial_answers_only_the_unique_most_specific_model() -> None:
    """docs/robust.md: every answer is the most specific model accepting the complete
    demos and a completion of each prefix (all completions tried)."""
    rng = random.Random(4)
    answered = 0
    for _ in range(150):
        tree = random_tree(rng, rng.randint(3, 6))
        acts = leaves(tree)
        complete = [uniform_plan(tree, rng) for _ in range(rng.randint(1, 3))]
        prefixes = [
            (lazy_plan(tree, rng) if rng.random() < 0.7 else rng.sample(acts, len(acts)))[
                : rng.randint(1, len(acts) - 1)
            ]
            for _ in range(rng.randint(1, 2))
        ]
        completions = [
            [[*p, *r] for r in itertools.permutations([a for a in acts if a not in p])]
            for p in prefixes
        ]
        candidates = {learn(complete + list(c)) for c in itertools.product(*completions)}
        least = [m for m in candidates if all(_contains(o, m) for o in candidates)]
        try:
            got = learn_partial(complete, prefixes)
        except DemoError:
            continue
        answered += 1
        assert least == [got]
    assert answered >= 100


# -- active teaching -----------------------------------------------------------------------


def _session(tree, start, rng, wrong_at=None, **options):
    """Run a session, the person answering by `tree`; check every question on the way."""
    session = TeachingSession(start, **options)
    asked: set[tuple[str, ...]] = set()
    rejected: list[tuple[str, ...]] = []
    number = 0
    while (q := session.propose()) is not None:
        model = session.model
        if isinstance(q, DemoRequest):
            session.add_demo(lazy_plan(tree, rng))
            continue
        assert model.accepts(q.plan) == (q.kind == "confirm")
        if q.kind not in ("confirm", "recheck"):
            assert q.plan not in asked, "no plan is asked twice"
            asked.add(q.plan)
            cover = model.copy()
            cover.add(q.plan)
            assert not any(cover.accepts(r) for r in rejected), "a cover holding a 'no' is asked"
        valid = accepts(tree, list(q.plan)) != (number == wrong_at)
        if not valid:
            rejected.append(q.plan)
        session.answer(valid)
        number += 1
    return session


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_a_session_ends_at_the_task_within_the_bound(seed: int) -> None:
    """Theorems 2 and 3 of docs/active.md and the confirmation count, on fresh targets:
    truthful answers end at exactly the task, within question_bound of the first demo,
    with demos asked for too, and confirming the task asks exactly its covers."""
    rng = random.Random(seed)
    tree = random_tree(rng, rng.randint(2, 10))
    target = parse(text(tree))
    first = (lazy_plan if rng.random() < 0.5 else uniform_plan)(tree, rng)
    plain = _session(tree, first, rng, verify=False)
    assert plain.model == target
    assert plain.questions_asked <= question_bound(learn([first]))
    checked = _session(tree, first, rng)
    assert checked.model == target and checked.conflicts == ()
    search = [q for q, _ in checked.history if q.kind not in ("confirm", "recheck")]
    assert len(search) <= question_bound(learn([first]))  # the checks come on top
    asking = _session(tree, first, rng, ask_for_demos=True)
    assert asking.model == target
    assert asking.cost == len(first) * asking.demos_shown + asking.questions_asked
    confirm = _session(tree, target, rng, verify=False)
    assert confirm.questions_asked == confirmation_questions(target)
    assert not any(ok for _, ok in confirm.history)


def test_the_final_checks_come_on_top_of_the_bound() -> None:
    """docs/active.md, Theorem 3: the bound counts the search; verify=True adds checks."""
    for verify, asked in ((False, 5), (True, 10)):
        session = _session(["s", ["a", "b", "c"]], ["a", "b", "c"], random.Random(0), verify=verify)
        assert session.questions_asked == asked and question_bound(learn([["a", "b", "c"]])) == 5


def test_the_teaching_set_rule_on_fresh_models() -> None:
    """docs/teaching.md: one demo iff no r- or u-group, three iff an r-group has an r-group
    child or a u-group has three children, else two; and the demos learn the model."""
    rng = random.Random(7)
    for _ in range(150):
        tree = random_tree(rng, rng.randint(2, 60))
        model = parse(text(tree))
        demos = model.teaching_set()
        assert learn(list(demos)) == model
        kinds = {v[0] for v in nodes(tree)}
        three = any(
            (v[0] == "u" and len(v[1]) == 3)
            or (v[0] == "r" and any(not isinstance(c, str) and c[0] == "r" for c in v[1]))
            for v in nodes(tree)
        )
        assert len(demos) == (1 if kinds == {"s"} else 3 if three else 2), text(tree)
