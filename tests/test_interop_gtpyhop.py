"""templan.interop.gtpyhop: GTPyhop's solutions are the domain's valid plans."""

from __future__ import annotations

import random
import sys
from pathlib import Path
from typing import Any

import pytest
from test_domain_counting import random_domain

from templan import BudgetExceededError, parse
from templan._reference import ref_text
from templan.domain import Domain, load_domain

from strategies import all_models

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def gtpyhop() -> Any:
    pytest.importorskip("gtpyhop", reason='GTPyhop comes with "templan[htn]"')
    from templan.interop.gtpyhop import _gtpyhop

    return _gtpyhop()


def _plain(text: str) -> Domain:
    model = parse(text)
    return Domain.from_dict({"actions": {a: {} for a in model.actions}, "model": text})


def _check_exact(domain: Domain) -> int:
    """GTPyhop's solutions over every method choice are the valid plans, each once."""
    from templan.interop.gtpyhop import to_gtpyhop

    problem = to_gtpyhop(domain)
    solutions = problem.solutions()
    assert len(solutions) == len(set(solutions)), "a plan from two method choices"
    assert set(solutions) == set(domain.plans()), domain.to_dict()
    plan = problem.find_plan()
    if solutions:
        assert plan is not None and domain.validate(plan)
        assert plan == solutions[0]  # find_plan is the first solution of the same search
    else:
        assert plan is None
    return len(solutions)


@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_every_small_model(gtpyhop: Any, n: int) -> None:
    for nested in all_models(n):
        text = ref_text(nested)
        assert _check_exact(_plain(text)) == parse(text).count()


def test_some_five_and_six_action_models(gtpyhop: Any) -> None:
    for text in ("[a b c d e]", "{a {b c} {d e}}", "<{a b} [c d e]>", "[{a b} c <d e> f]"):
        assert _check_exact(_plain(text)) == parse(text).count()


def test_random_domains_with_preconditions(gtpyhop: Any) -> None:
    rng = random.Random(20)
    counts = [
        _check_exact(Domain.from_dict(random_domain(rng, rng.randint(2, 6)))) for _ in range(50)
    ]
    assert 0 in counts and max(counts) > 4  # some domains have no plan, some several


def test_adds_win_over_deletes(gtpyhop: Any) -> None:
    domain = Domain.from_dict(
        {
            "actions": {"a": {"adds": ["f"], "deletes": ["f"]}, "b": {"requires": ["f"]}},
            "model": "{a b}",
        }
    )
    assert _check_exact(domain) == 1 and list(domain.plans()) == [("a", "b")]


@pytest.mark.parametrize(
    "path", sorted(ROOT.glob("domains/*/domain.yaml")), ids=lambda p: p.parent.name
)
def test_shipped_domains_exactly(gtpyhop: Any, path: Path) -> None:
    domain = load_domain(path)
    assert _check_exact(domain) == domain.count() > 0


def test_method_count_is_linear(gtpyhop: Any) -> None:
    from templan.interop.gtpyhop import to_gtpyhop

    model = parse("<[a b c d e f g h] {i j k} x>")
    problem = to_gtpyhop(model)
    methods = problem.domain._task_method_dict
    assert len(methods["s_group_0"]) == 1
    assert len(methods["u_group_1"]) == 9  # one per child, and one to end the group
    assert len(methods["r_group_2"]) == 2
    assert problem.todo == [("s_group_0",)]
    assert problem.find_plan() == tuple("abcdefghijkx")
    assert len(problem.solutions(limit=7)) == 7
    # Eight u-children ordered by precedences: the search backtracks to the only order.
    chain = Domain.from_dict(
        {
            "actions": {a: {"after": [b]} if b else {} for a, b in zip("hgfedcba", "gfedcba")}
            | {"a": {}},
            "model": "[a b c d e f g h]",
        }
    )
    assert to_gtpyhop(chain).find_plan() == tuple("abcdefgh")


def test_goal_and_name_clashes(gtpyhop: Any) -> None:
    from templan.interop.gtpyhop import to_gtpyhop

    domain = Domain.from_dict(
        {
            "actions": {
                "goal": {"adds": ["f"]},
                "s_group_0": {"deletes": ["f"]},
                "collect": {},
                "u_group_1": {},
            },
            "model": "<s_group_0 [goal collect u_group_1]>",
            "goal": ["f"],
        }
    )
    problem = to_gtpyhop(domain)
    assert problem.todo == [("_s_group_0",), ("_goal",)]
    assert _check_exact(domain) == domain.count() == 6
    unreachable = Domain.from_dict({"actions": {"a": {}, "b": {}}, "goal": ["f"]})
    assert to_gtpyhop(unreachable).find_plan() is None


def test_single_action(gtpyhop: Any) -> None:
    from templan.interop.gtpyhop import to_gtpyhop

    assert to_gtpyhop(parse("a")).find_plan() == ("a",)
    blocked = Domain.from_dict({"actions": {"a": {"requires": ["f"]}}})
    assert to_gtpyhop(blocked).solutions() == []


def test_budget(gtpyhop: Any) -> None:
    from templan.interop.gtpyhop import to_gtpyhop

    problem = to_gtpyhop(parse("[a b c d e f]"))
    with pytest.raises(BudgetExceededError, match="find_plan stopped after 6 states"):
        problem.find_plan(max_states=5)
    with pytest.raises(BudgetExceededError, match="solutions stopped"):
        problem.solutions(max_states=100)
    assert len(problem.solutions()) == 720  # nothing left over from the stopped searches
    with pytest.raises(ValueError, match="max_states"):
        problem.find_plan(max_states=0)
    with pytest.raises(TypeError, match="limit"):
        problem.solutions(limit=1.5)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="limit"):
        problem.solutions(limit=-1)
    assert problem.solutions(limit=0) == []


def test_gtpyhop_directly(gtpyhop: Any) -> None:
    """The recipe of the GTPyhopProblem docstring: GTPyhop's own find_plan."""
    from templan.interop.gtpyhop import plan_from_gtpyhop, to_gtpyhop

    domain = load_domain(ROOT / "domains" / "tea" / "domain.yaml")
    problem = to_gtpyhop(domain)
    level = gtpyhop.get_verbose_level()
    gtpyhop.set_current_domain(problem.domain)
    gtpyhop.set_recursive_planning("iterative_dfs_backtracking")
    gtpyhop.set_verbose_level(0)
    try:
        plan = gtpyhop.find_plan(problem.state.copy(), problem.todo)
    finally:
        gtpyhop.set_verbose_level(level)
        gtpyhop.set_recursive_planning(False)
    assert domain.validate(plan_from_gtpyhop(plan))
    assert problem.state.done == {}  # the initial state is not changed by planning


def test_session_restores_gtpyhop_settings(
    gtpyhop: Any, capsys: pytest.CaptureFixture[str]
) -> None:
    from templan.interop.gtpyhop import to_gtpyhop

    level = gtpyhop.get_verbose_level()
    problem = to_gtpyhop(parse("{a b}"))
    assert problem.find_plan() == ("a", "b")
    assert gtpyhop.get_verbose_level() == level
    assert capsys.readouterr().out == ""
    assert "GTPyhopProblem" in repr(problem)


def test_deep_model(gtpyhop: Any) -> None:
    """A chain of nested r-groups: no recursion in building or planning."""
    from templan.interop.gtpyhop import to_gtpyhop

    def chain(n: int) -> str:
        return "".join(f"{{a{i} " for i in range(n - 1)) + f"a{n - 1}" + "}" * (n - 1)

    deep = to_gtpyhop(parse(chain(100_000)))
    assert len(deep.domain._action_dict) == 100_000
    # GTPyhop deep-copies the state at every action: O(n) each, so plan a shorter chain.
    model = parse(chain(300))
    plan = to_gtpyhop(model).find_plan()
    assert plan is not None and len(plan) == 300 and model.accepts(plan)


def test_errors(gtpyhop: Any, monkeypatch: pytest.MonkeyPatch) -> None:
    from templan import TEM, TemplanError
    from templan.interop.gtpyhop import to_gtpyhop

    with pytest.raises(TypeError, match="Domain or TEM"):
        to_gtpyhop("<a b>")
    with pytest.raises(TemplanError, match="empty"):
        to_gtpyhop(TEM())
    monkeypatch.setitem(sys.modules, "gtpyhop", None)
    with pytest.raises(ImportError, match=r"templan\[htn\]"):
        to_gtpyhop(parse("{a b}"))
