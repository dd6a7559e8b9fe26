"""Domains as GTPyhop HTN planning problems.

:func:`to_gtpyhop` builds a `GTPyhop <https://github.com/dananau/GTPyhop>`_
planning domain (Dana Nau's hierarchical task-network planner) in which a
task model's groups are tasks, their orderings are methods, and the
domain's actions are GTPyhop actions that check their preconditions:

=======================  ====================================================
model                    GTPyhop
=======================  ====================================================
action ``a``             action ``a``: fails unless every action of its
                         ``after:`` list is done and its ``requires`` facts
                         hold; deletes, then adds its facts
s-group ``<C1 .. Ck>``   task ``s_group_<i>``, one method: ``C1 .. Ck``
r-group ``{C1 .. Ck}``   task ``r_group_<i>``, two methods: ``C1 .. Ck``
                         (forwards) and ``Ck .. C1`` (backwards)
u-group ``[C1 .. Ck]``   task ``(u_group_<i>, left)``, ``left`` the children
                         not run yet; ``k + 1`` methods: one per child ``Cj``
                         (``Cj`` then ``(u_group_<i>, left - j)``, when ``j``
                         is left) and one that ends the group (nothing left)
goal facts               task ``goal``, one method: applicable when the goal
                         facts hold, no subtasks
=======================  ====================================================

``i`` numbers the groups in preorder (as :meth:`templan.TEM.groups` lists
them, the root is ``0``).  A u-group's children each run to completion
before the next is chosen, so each stays contiguous, and its ``k!`` orders
come from ``k + 1`` methods: GTPyhop's depth-first search chooses the next
child among those left, backtracking when a choice leads nowhere.

The state has two state variables, in GTPyhop's style of dicts:
``holds[fact]`` (True or False; every fact the domain mentions) and
``done[action]`` (the step at which the action ran; absent until then).

Every method choice that GTPyhop's search completes gives a plan the domain
accepts, and every valid plan comes from exactly one sequence of method
choices: the solutions over all choices are exactly
:meth:`templan.Domain.plans`.  :meth:`GTPyhopProblem.solutions` lists them
with GTPyhop's own search (a final task, ``collect``, whose one method
records the plan and then fails, makes it backtrack through every choice).

These functions need the ``htn`` extra: ``pip install "templan[htn]"``.
"""

from __future__ import annotations

import contextlib
import io
import sys
from collections.abc import Callable, Sequence
from typing import Any

from .._tree import LEAF, R, S
from . import _require, _Source

__all__ = ["to_gtpyhop", "GTPyhopProblem", "plan_from_gtpyhop"]

_STRATEGY = "iterative_dfs_backtracking"  # no recursion, full backtracking
_KIND_WORD = {S: "s", R: "r"}


def _gtpyhop() -> Any:
    """Import GTPyhop (it prints a banner on import: keep stdout clean)."""
    module = sys.modules.get("gtpyhop")
    if module is not None:
        return module
    with contextlib.redirect_stdout(io.StringIO()):
        return _require("gtpyhop", "to_gtpyhop()", extra="htn")


class _Stop(Exception):
    """Ends a search from inside a callback (enough solutions, or out of budget)."""


class _Hooks:
    """What the callbacks report to while :class:`GTPyhopProblem` runs a search."""

    __slots__ = ("budget", "error", "found", "limit", "stopped")

    def __init__(self) -> None:
        self.budget: Any = None  # a templan.domain.budget.Budget while a search runs
        self.error: BaseException | None = None
        self.found: list[tuple[str, ...]] = []
        self.limit: int | None = None
        self.stopped = False

    def spend(self) -> None:
        budget = self.budget
        if budget is not None:
            try:
                budget.spend()
            except Exception as err:
                self.error = err
                self.stopped = True
                raise _Stop from None


class GTPyhopProblem:
    """A domain as a GTPyhop planning problem: domain, initial state, to-do list.

    Made by :func:`to_gtpyhop`.  Plan with :meth:`find_plan`, or with
    GTPyhop directly::

        gtpyhop.set_current_domain(problem.domain)
        gtpyhop.set_recursive_planning("iterative_dfs_backtracking")
        gtpyhop.find_plan(problem.state.copy(), problem.todo)

    (GTPyhop's default strategy commits to the first applicable method and
    never backtracks, so it can miss plans.)

    Attributes
    ----------
    domain : gtpyhop.Domain
        The actions and methods (creating it made it GTPyhop's current
        domain, as creating any GTPyhop domain does).
    state : gtpyhop.State
        The initial state: ``holds`` (every fact: True or False) and
        ``done`` (empty).
    todo : list of tuple
        The to-do list: the root group's task (or the only action), then
        ``("goal",)`` when the domain has goal facts.
    """

    __slots__ = ("_hooks", "_names", "domain", "state", "todo")

    def __init__(
        self, domain: Any, state: Any, todo: list[tuple[Any, ...]], hooks: _Hooks, names: Any
    ):
        self.domain = domain
        self.state = state
        self.todo = todo
        self._hooks = hooks
        self._names = names

    def __repr__(self) -> str:
        return (
            f"<GTPyhopProblem {self.domain.__name__!r}: {len(self.domain._action_dict)} actions, "
            f"todo {self.todo!r}>"
        )

    def _search(self, todo: list[tuple[Any, ...]], operation: str, budget: Any) -> Any:
        """Run GTPyhop's backtracking search in an isolated session."""
        gtpyhop = _gtpyhop()
        hooks = self._hooks
        hooks.budget = None if budget.unlimited else budget
        hooks.error = None
        hooks.stopped = False
        try:
            session = gtpyhop.PlannerSession(
                domain=self.domain, strategy=_STRATEGY, verbose=0, structured_logging=False
            )
            with contextlib.redirect_stdout(io.StringIO()):  # "Verbose level set to 0."
                result = session.find_plan(self.state.copy(), todo)
        finally:
            hooks.budget = None
        if hooks.error is not None:
            error, hooks.error = hooks.error, None
            raise error
        if not (result.success or hooks.stopped) and result.error != "No plan found":
            raise RuntimeError(f"GTPyhop failed in {operation}: {result.error}")
        return result

    def find_plan(
        self, *, max_states: int | None = None, max_seconds: float | None = None
    ) -> tuple[str, ...] | None:
        """Plan with GTPyhop: the first plan its depth-first search finds.

        Parameters
        ----------
        max_states, max_seconds : optional
            A work budget: action and method calls, seconds (None: no limit).

        Returns
        -------
        tuple of str or None
            A plan the domain accepts (:meth:`templan.Domain.validate`), or
            None when the domain has no valid plan.

        Raises
        ------
        BudgetExceededError
            If the budget runs out.

        Notes
        -----
        GTPyhop's iterative depth-first search with backtracking over
        methods (``"iterative_dfs_backtracking"``), in a
        ``gtpyhop.PlannerSession`` that restores GTPyhop's global settings
        afterwards.  Without preconditions the first plan is the model's
        first (canonical order); with them the search may backtrack, up to
        exponentially often (it keeps no memo of dead ends, unlike
        :meth:`templan.Domain.planner`).  No recursion.

        Examples
        --------
        >>> from templan.domain import Domain
        >>> from templan.interop.gtpyhop import to_gtpyhop
        >>> d = Domain.from_dict({"actions": {"a": {}, "b": {}, "c": {"after": ["b"]}},
        ...                       "model": "<a [b c]>"})
        >>> to_gtpyhop(d).find_plan()
        ('a', 'b', 'c')
        """
        from ..domain.budget import Budget

        budget = Budget("find_plan", max_states, max_seconds)
        result = self._search(self.todo, "find_plan", budget)
        if not result.success:
            return None
        return plan_from_gtpyhop(result.plan)

    def solutions(
        self,
        limit: int | None = None,
        *,
        max_states: int | None = None,
        max_seconds: float | None = None,
    ) -> list[tuple[str, ...]]:
        """Every plan GTPyhop's search finds, over every choice of methods.

        Appends a task whose method records the plan and then fails, so
        GTPyhop backtracks through every method choice; the plans come in
        the order its depth-first search reaches them.

        Parameters
        ----------
        limit : int, optional
            Stop after this many plans.
        max_states, max_seconds : optional
            A work budget: action and method calls, seconds (None: no limit).

        Returns
        -------
        list of tuple of str
            Exactly the domain's valid plans (:meth:`templan.Domain.plans`),
            each once.

        Raises
        ------
        TypeError, ValueError
            If `limit` is not None or a non-negative int.
        BudgetExceededError
            If the budget runs out.

        Notes
        -----
        Explores the whole search tree: for small domains and checks.

        Examples
        --------
        >>> from templan.domain import Domain
        >>> from templan.interop.gtpyhop import to_gtpyhop
        >>> d = Domain.from_dict({"actions": {"a": {}, "b": {}, "c": {"after": ["b"]}},
        ...                       "model": "<a [b c]>"})
        >>> to_gtpyhop(d).solutions()
        [('a', 'b', 'c')]
        >>> to_gtpyhop(d.model).solutions()
        [('a', 'b', 'c'), ('a', 'c', 'b')]
        """
        if limit is not None:
            if isinstance(limit, bool) or not isinstance(limit, int):
                raise TypeError(f"limit must be an int or None, not {type(limit).__name__}")
            if limit < 0:
                raise ValueError(f"limit must be >= 0, not {limit}")
        from ..domain.budget import Budget

        budget = Budget("solutions", max_states, max_seconds)
        if limit == 0:
            return []
        hooks = self._hooks
        hooks.found = []
        hooks.limit = limit
        try:
            self._search([*self.todo, (self._names.collect,)], "solutions", budget)
            return hooks.found
        finally:
            hooks.found = []
            hooks.limit = None


def plan_from_gtpyhop(plan: Sequence[Sequence[Any]]) -> tuple[str, ...]:
    """The action names of a plan GTPyhop returned (``[("a",), ("b",)]``).

    Examples
    --------
    >>> from templan.interop.gtpyhop import plan_from_gtpyhop
    >>> plan_from_gtpyhop([("boil",), ("pour",)])
    ('boil', 'pour')
    """
    return tuple(str(step[0]) for step in plan)


class _Names:
    """Task names that no action uses."""

    __slots__ = ("collect", "goal", "taken")

    def __init__(self, actions: Sequence[str]):
        self.taken = {*actions, "_verify_g", "_verify_mg"}
        self.goal = self.fresh("goal")
        self.collect = self.fresh("collect")

    def fresh(self, base: str) -> str:
        name = base
        while name in self.taken:
            name = "_" + name
        self.taken.add(name)
        return name


def _action(
    name: str,
    after: tuple[str, ...],
    requires: tuple[str, ...],
    adds: Any,
    deletes: Any,
    hooks: Any,
) -> Callable[[Any], Any]:
    def action(state: Any) -> Any:
        hooks.spend()
        done, holds = state.done, state.holds
        for b in after:
            if b not in done:
                return False
        for f in requires:
            if not holds[f]:
                return False
        for f in deletes:
            holds[f] = False
        for f in adds:
            holds[f] = True
        done[name] = len(done)
        return state

    action.__name__ = name
    return action


def _in_order(name: str, subtasks: list[tuple[Any, ...]], hooks: Any) -> Callable[[Any], Any]:
    def method(state: Any) -> Any:
        hooks.spend()
        return list(subtasks)

    method.__name__ = name
    return method


def _choose(name: str, task: str, j: int, child: tuple[Any, ...], hooks: Any) -> Any:
    def method(state: Any, left: tuple[int, ...]) -> Any:
        hooks.spend()
        if j not in left:
            return False
        return [child, (task, tuple(i for i in left if i != j))]

    method.__name__ = name
    return method


def _end(name: str, hooks: Any) -> Callable[[Any, tuple[int, ...]], Any]:
    def method(state: Any, left: tuple[int, ...]) -> Any:
        hooks.spend()
        return [] if not left else False

    method.__name__ = name
    return method


def _goal(name: str, goal: tuple[str, ...], hooks: Any) -> Callable[[Any], Any]:
    def method(state: Any) -> Any:
        hooks.spend()
        holds = state.holds
        return [] if all(holds[f] for f in goal) else False

    method.__name__ = name
    return method


def _collect(name: str, hooks: _Hooks) -> Callable[[Any], Any]:
    def method(state: Any) -> Any:
        done = state.done
        hooks.found.append(tuple(sorted(done, key=done.__getitem__)))
        if hooks.limit is not None and len(hooks.found) >= hooks.limit:
            hooks.stopped = True
            raise _Stop
        return False  # fail: GTPyhop backtracks to the next method choice

    method.__name__ = name
    return method


def to_gtpyhop(domain: Any) -> GTPyhopProblem:
    """A GTPyhop planning problem whose solutions are exactly the domain's valid plans.

    Parameters
    ----------
    domain : templan.domain.Domain or templan.TEM
        Its model, ``after:`` precedences, facts (``requires``, ``adds``,
        ``deletes``; deletes applied before adds), ``initial`` and ``goal``.
        A bare model is a domain without preconditions.

    Returns
    -------
    GTPyhopProblem
        ``domain`` (a ``gtpyhop.Domain``), ``state`` (the initial
        ``gtpyhop.State``) and ``todo`` (the to-do list); see the module
        docstring for the encoding.  :meth:`GTPyhopProblem.find_plan`
        plans with GTPyhop.

    Raises
    ------
    ImportError
        If GTPyhop is not installed (``pip install "templan[htn]"``).
    TypeError
        If `domain` is neither a Domain nor a TEM.
    TemplanError
        If `domain` is an empty model.

    Notes
    -----
    O(n + size of the preconditions) to build: one GTPyhop action per
    action, one method per s-group, two per r-group, ``k + 1`` per u-group
    of ``k`` children.  Built without recursion, and GTPyhop's
    ``"iterative_dfs_backtracking"`` search (the one
    :meth:`GTPyhopProblem.find_plan` uses) needs none either, so deep
    models plan.  Action and task names are the domain's action names and
    ``s_group_<i>``, ``r_group_<i>``, ``u_group_<i>``, ``goal`` (with
    leading underscores added if an action already has the name).

    Examples
    --------
    >>> from templan.domain import load_domain
    >>> from templan.interop.gtpyhop import to_gtpyhop
    >>> domain = load_domain('''
    ... actions:
    ...   boil: {adds: [hot_water]}
    ...   cup: {}
    ...   pour: {requires: [hot_water], after: [cup]}
    ... model: "<[boil cup] pour>"
    ... ''')
    >>> problem = to_gtpyhop(domain)
    >>> problem.todo
    [('s_group_0',)]
    >>> [m.__name__ for m in problem.domain._task_method_dict["r_group_1"]]
    ['r_group_1_forwards', 'r_group_1_backwards']
    >>> problem.find_plan()
    ('boil', 'cup', 'pour')
    >>> problem.solutions() == list(domain.plans())
    True
    """
    from .._intervals import gc_paused

    gtpyhop = _gtpyhop()
    with gc_paused():  # many small objects, no cycles: collections would cost most of it
        return _build(gtpyhop, _Source(domain))


def _build(gtpyhop: Any, source: _Source) -> GTPyhopProblem:
    tree = source.tree
    names = tree.names
    taken = _Names(names)
    hooks = _Hooks()
    kind, children = tree.kind, tree.children

    # Task names first (children refer to their groups' tasks).
    task: dict[int, str] = {}
    for k, v in enumerate(tree.preorder):
        word = _KIND_WORD.get(kind[v], "u")
        task[v] = taken.fresh(f"{word}_group_{k}")

    def item(v: int) -> tuple[Any, ...]:
        """The to-do item that runs node `v`."""
        if kind[v] == LEAF:
            return (names[v],)
        if kind[v] in _KIND_WORD:
            return (task[v],)
        return (task[v], tuple(range(len(children[v]))))  # type: ignore[arg-type]

    methods: list[tuple[str, list[Any]]] = []
    for v in tree.preorder:
        kids = children[v]
        assert kids is not None
        t = task[v]
        subtasks = [item(c) for c in kids]
        if kind[v] == S:
            methods.append((t, [_in_order(f"{t}_in_order", subtasks, hooks)]))
        elif kind[v] == R:
            methods.append(
                (
                    t,
                    [
                        _in_order(f"{t}_forwards", subtasks, hooks),
                        _in_order(f"{t}_backwards", subtasks[::-1], hooks),
                    ],
                )
            )
        else:
            chooses = [
                _choose(f"{t}_child_{j}", t, j, sub, hooks) for j, sub in enumerate(subtasks)
            ]
            methods.append((t, [*chooses, _end(f"{t}_end", hooks)]))

    facts = sorted(source.facts)
    actions = []
    for a in names:
        info = source.actions[a]
        adds = tuple(dict.fromkeys(info.adds))
        deletes = tuple(f for f in dict.fromkeys(info.deletes) if f not in set(adds))
        actions.append(_action(a, tuple(info.after), tuple(info.requires), adds, deletes, hooks))

    gt_domain = gtpyhop.Domain(source.name or "templan")  # becomes GTPyhop's current domain
    gtpyhop.set_current_domain(gt_domain)
    gtpyhop.declare_actions(*actions)
    for t, ms in methods:
        gtpyhop.declare_task_methods(t, *ms)
    todo = [item(tree.root)]
    goal = tuple(sorted(source.goal))
    if goal:
        gtpyhop.declare_task_methods(taken.goal, _goal(f"{taken.goal}_reached", goal, hooks))
        todo.append((taken.goal,))
    gtpyhop.declare_task_methods(taken.collect, _collect(f"{taken.collect}_plan", hooks))
    state = gtpyhop.State(
        f"{source.name or 'templan'}_initial",
        holds={f: f in source.initial for f in facts},
        done={},
    )
    return GTPyhopProblem(gt_domain, state, todo, hooks, taken)
