"""templan.interop.hddl: the HDDL problem's HTN solutions are the domain's valid plans.

unified-planning's ``PDDLReader`` reads the HDDL back; the solutions of the
problem it read are enumerated here over every method choice, by a small
interpreter of its (propositional, totally ordered) methods and actions,
and compared with :meth:`Domain.plans`.  Aries, the HTN planner of the
``htn`` extra, solves it, and :meth:`Domain.validate` checks its plans.
"""

from __future__ import annotations

import os
import random
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from test_domain_counting import random_domain

from templan import UnknownActionError, parse
from templan._reference import ref_text
from templan.domain import Domain, load_domain

from strategies import all_models

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = sorted(ROOT.glob("domains/*/domain.yaml"))

KITCHEN = """
name: kitchen
initial: [hand_empty]
goal: [jug_away]
actions:
  grasp-cup: {requires: [hand_empty], adds: [holding_cup], deletes: [hand_empty]}
  place.cup: {requires: [holding_cup], adds: [hand_empty, cup_placed], deletes: [holding_cup]}
  grasp_jug: {requires: [hand_empty], adds: [holding_jug], deletes: [hand_empty]}
  pour: {requires: [holding_jug, cup_placed]}
  put_jug: {requires: [holding_jug], adds: [hand_empty, jug_away], deletes: [holding_jug]}
  napkin: {}
  spoon: {after: [place.cup]}
  Spoon: {}
  and: {}
model: "[<grasp-cup place.cup> <grasp_jug pour put_jug> napkin spoon Spoon and]"
"""


@pytest.fixture(scope="module")
def reader() -> Any:
    io = pytest.importorskip(
        "unified_planning.io", reason='unified-planning comes with "templan[interop]"'
    )
    return io.PDDLReader()  # building its grammar takes a second: one reader for all


@pytest.fixture(scope="module")
def aries() -> Iterator[Any]:
    shortcuts = pytest.importorskip(
        "unified_planning.shortcuts", reason='unified-planning comes with "templan[interop]"'
    )
    pytest.importorskip("up_aries", reason='up-aries comes with "templan[htn]"')
    shortcuts.get_environment().credits_stream = None
    with shortcuts.OneshotPlanner(name="aries") as planner, open(os.devnull, "w") as log:
        # Aries runs a server process per call and logs to a new temporary file unless told
        yield lambda problem: planner.solve(problem, timeout=120, output_stream=log)


def _read(reader: Any, domain: Any, recursive: bool = False) -> Any:
    from templan.interop.hddl import to_hddl

    domain_text, problem_text = to_hddl(domain, recursive=recursive)
    return reader.parse_problem_string(domain_text, problem_text)


def _holds(expr: Any, state: frozenset[str]) -> bool:
    if expr.is_fluent_exp():
        return expr.fluent().name in state
    if expr.is_not():
        return not _holds(expr.arg(0), state)
    if expr.is_and():
        return all(_holds(a, state) for a in expr.args)
    if expr.is_bool_constant():
        return bool(expr.bool_constant_value())
    raise AssertionError(f"unexpected condition {expr}")


def _ordered(network: Any) -> list[Any]:
    """The tasks of a totally ordered task network or method, in order."""
    order = network.total_order()
    assert order is not None, "not totally ordered"
    by_id = {s.identifier: s for s in network.subtasks}
    return [by_id[i].task for i in order] if order else [s.task for s in network.subtasks]


def _htn_solutions(problem: Any) -> list[tuple[str, ...]]:
    """Every primitive plan of the HTN problem, over every method choice (depth first)."""
    from unified_planning.model.htn import Task

    methods: dict[str, list[Any]] = {}
    for m in problem.methods:
        assert not m.parameters
        methods.setdefault(m.achieved_task.task.name, []).append(m)
    initial = frozenset(
        f.fluent().name for f, v in problem.initial_values.items() if v.bool_constant_value()
    )
    out: list[tuple[str, ...]] = []
    stack = [(initial, tuple(_ordered(problem.task_network)), ())]
    while stack:
        state, todo, plan = stack.pop()
        if not todo:
            if all(_holds(g, state) for g in problem.goals):
                out.append(plan)
            continue
        head, rest = todo[0], todo[1:]
        if isinstance(head, Task):
            for m in reversed(methods.get(head.name, [])):
                if all(_holds(p, state) for p in m.preconditions):
                    stack.append((state, tuple(_ordered(m)) + rest, plan))
        elif all(_holds(p, state) for p in head.preconditions):
            new = set(state)
            for e in head.effects:
                assert not e.is_conditional()
                (new.add if e.value.bool_constant_value() else new.discard)(e.fluent.fluent().name)
            stack.append((frozenset(new), rest, (*plan, head.name)))
    return out


def _check_exact(reader: Any, domain: Any, recursive: bool = False) -> int:
    from templan.interop.hddl import plan_from_hddl

    problem = _read(reader, domain, recursive)
    plans = [plan_from_hddl(p, domain) for p in _htn_solutions(problem)]
    assert len(plans) == len(set(plans)), "a plan from two method choices"
    source = domain if isinstance(domain, Domain) else _plain(str(domain))
    assert set(plans) == set(source.plans()), source.to_dict()
    return len(plans)


def _plain(text: str) -> Domain:
    model = parse(text)
    return Domain.from_dict({"actions": {a: {} for a in model.actions}, "model": text})


@pytest.mark.parametrize("recursive", [False, True])
def test_every_small_model(reader: Any, recursive: bool) -> None:
    texts = [ref_text(m) for n in (1, 2, 3) for m in all_models(n)]
    texts += [ref_text(m) for m in all_models(4)[::4]]  # reading HDDL is slow: a quarter
    texts += ["[a b c d]", "{a {b {c d}}}", "<[a b c] d>"]
    for text in texts:
        assert _check_exact(reader, parse(text), recursive) == parse(text).count()


def test_random_domains_with_preconditions(reader: Any) -> None:
    rng = random.Random(21)
    counts = []
    for i in range(30):
        domain = Domain.from_dict(random_domain(rng, rng.randint(2, 6)))
        counts.append(_check_exact(reader, domain, recursive=i % 3 == 0))
    assert 0 in counts and max(counts) > 4


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.parent.name)
def test_shipped_domains_exactly(reader: Any, path: Path) -> None:
    domain = load_domain(path)
    assert _check_exact(reader, domain) == domain.count() > 0
    assert _check_exact(reader, domain, recursive=True) == domain.count()


def test_kitchen_names_and_goal(reader: Any) -> None:
    from templan.interop.hddl import to_hddl

    domain = load_domain(KITCHEN)
    assert 0 < domain.count() < domain.model.count()
    assert _check_exact(reader, domain) == domain.count()
    domain_text, problem_text = to_hddl(domain)
    for name in ("grasp_cup", "place_cup", "spoon", "Spoon_2", "a_and"):
        assert f"(:action {name}\n" in domain_text
    assert "(:goal (and (fact_jug_away)))" in problem_text
    assert "(:init (fact_hand_empty))" in problem_text


def test_u_group_methods_are_acyclic(reader: Any) -> None:
    problem = _read(reader, parse("<[a b c d] e>"))
    tasks = {t.name for t in problem.tasks}
    assert tasks == {"task_g0", "task_g1_0", "task_g1_1", "task_g1_2", "task_g1_3"}
    assert len(problem.methods) == 1 + 4 * 4
    for m in problem.methods:  # level l only calls level l + 1
        head = m.achieved_task.task.name
        for sub in _ordered(m):
            if head.startswith("task_g1_") and sub.name.startswith("task_g1_"):
                assert int(sub.name[-1]) == int(head[-1]) + 1
    recursive = _read(reader, parse("<[a b c d] e>"), recursive=True)
    assert {t.name for t in recursive.tasks} == {"task_g0", "task_g1"}
    assert len(recursive.methods) == 1 + 4 + 1


def test_files_and_deep_model(tmp_path: Path) -> None:
    from templan.interop.hddl import to_hddl

    n = 100_000
    text = "".join(f"{{a{i} " for i in range(n - 1)) + f"a{n - 1}" + "}" * (n - 1)
    dom, prob = tmp_path / "domain.hddl", tmp_path / "problem.hddl"
    domain_text, problem_text = to_hddl(parse(text), domain_path=str(dom), problem_path=str(prob))
    assert dom.read_text() == domain_text and prob.read_text() == problem_text
    assert domain_text.count("(:method ") == 2 * (n - 1)
    assert domain_text.count("(:action ") == n


def test_plan_from_hddl(reader: Any) -> None:
    from templan.interop.hddl import plan_from_hddl

    domain = load_domain(KITCHEN)
    names = ["(grasp_cup)", "1: (PLACE_CUP)", "spoon", "Spoon_2"]
    assert plan_from_hddl(names, domain) == ("grasp-cup", "place.cup", "spoon", "Spoon")
    with pytest.raises(UnknownActionError, match="'fly'"):
        plan_from_hddl(["fly"], domain)
    with pytest.raises(UnknownActionError):
        plan_from_hddl([3], domain)


def test_errors() -> None:
    from templan import TEM, TemplanError
    from templan.interop.hddl import to_hddl

    with pytest.raises(TypeError, match="Domain or TEM"):
        to_hddl("<a b>")
    with pytest.raises(TemplanError, match="empty"):
        to_hddl(TEM())


# Aries kills its server process when done but does not wait for it (a ResourceWarning).
@pytest.mark.filterwarnings("ignore::ResourceWarning")
def test_aries_solves_and_domain_validates(reader: Any, aries: Any) -> None:
    from templan.interop.hddl import plan_from_hddl

    domains = [load_domain(KITCHEN)] + [load_domain(p) for p in SHIPPED]
    assert len(domains) >= 5
    for domain in domains:
        result = aries(_read(reader, domain))
        assert result.status.name.startswith("SOLVED"), domain.name
        plan = plan_from_hddl(result.plan, domain)
        check = domain.validate(plan)
        assert check, (domain.name, str(check))


@pytest.mark.filterwarnings("ignore::ResourceWarning")
def test_aries_on_random_domains(reader: Any, aries: Any) -> None:
    """Aries finds a valid plan exactly when there is one (it proves the others unsolvable)."""
    from templan.interop.hddl import plan_from_hddl

    rng = random.Random(22)
    outcomes = []
    for _ in range(12):
        domain = Domain.from_dict(random_domain(rng, rng.randint(2, 6)))
        result = aries(_read(reader, domain))
        if domain.count():
            assert result.status.name.startswith("SOLVED"), domain.to_dict()
            assert domain.validate(plan_from_hddl(result.plan, domain))
        else:
            assert result.plan is None and "UNSOLVABLE" in result.status.name
        outcomes.append(domain.count() > 0)
    assert any(outcomes) and not all(outcomes)


@pytest.mark.filterwarnings("ignore::ResourceWarning")
def test_solve_hddl(aries: Any) -> None:
    from templan.interop.hddl import solve_hddl

    domain = load_domain(KITCHEN)
    plan = solve_hddl(domain, timeout=120)
    assert plan is not None and domain.validate(plan)
    assert solve_hddl(Domain.from_dict({"actions": {"a": {"requires": ["f"]}, "b": {}}})) is None
    with pytest.raises(ImportError, match="no unified-planning engine 'no-such-planner'"):
        solve_hddl(domain, engine="no-such-planner")
