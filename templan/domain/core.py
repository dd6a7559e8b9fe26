"""The :class:`Domain`: a task model plus action preconditions.

A domain combines a TEM (contiguity and order, learned from demonstrations
or written in notation) with what the demonstrations cannot show: which
action may only run after which (*precedences*, ``after:``) and which facts
an action needs, makes true and makes false (*state*, ``requires:``,
``adds:``, ``deletes:``, from ``initial:`` facts to ``goal:`` facts).

A plan is **valid in the domain** when the model accepts it, every action
runs after the actions it names in ``after:``, every action's ``requires``
facts are true when it runs, and the ``goal`` facts are true at the end.
Facts change STRIPS-style: after an action, the facts are
``(facts - deletes) | adds``.
"""

from __future__ import annotations

import random
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ..check import PlanCheck, Problem

if TYPE_CHECKING:  # pragma: no cover
    import constraint

    from ..model import TEM
    from .costs import CostedPlan, Costs
    from .planner import Planner, _Engine
    from .teach import DomainTeachingSet

__all__ = ["Domain", "Action", "Diagnostic"]


@dataclass(frozen=True)
class Action:
    """One action of a domain and its preconditions.

    Attributes
    ----------
    name : str
    requires : tuple of str
        Facts that must be true when the action runs.
    adds, deletes : tuple of str
        Facts the action makes true / false (deletes first, then adds).
    after : tuple of str
        Actions that must have run before this one (anywhere earlier).
    description : str
        Free text, for people.
    cost : int or float
        What running it costs (0 by default); see :meth:`Domain.best_plans`.
    location : str or None
        Where it happens (the robot travels there first), if anywhere.
    """

    name: str
    requires: tuple[str, ...] = ()
    adds: tuple[str, ...] = ()
    deletes: tuple[str, ...] = ()
    after: tuple[str, ...] = ()
    description: str = ""
    cost: int | float = 0
    location: str | None = None

    def to_dict(self) -> dict[str, Any]:
        """The action's entry in a domain file (empty keys left out)."""
        out: dict[str, Any] = {}
        if self.description:
            out["description"] = self.description
        for key in ("requires", "adds", "deletes", "after"):
            value = getattr(self, key)
            if value:
                out[key] = list(value)
        if self.cost:
            out["cost"] = self.cost
        if self.location is not None:
            out["location"] = self.location
        return out


@dataclass(frozen=True)
class Diagnostic:
    """One finding of :meth:`Domain.diagnose`.

    Attributes
    ----------
    kind : str
        ``"cycle"`` (precedences in a circle), ``"group-cycle"`` (two
        contiguous groups ordered both ways), ``"contradicts-s-group"``,
        ``"contradicts-r-group"`` (both directions of an r-group forbidden),
        ``"never-produced"`` (a fact required, or in the goal, that is
        neither initial nor added by any action), ``"never-runs"`` (an action
        whose requirements can never all hold), ``"no-plans"`` (the domain
        has no valid plan; the message says why), ``"demo-invalid"`` (a
        demonstration breaks a precondition), ``"redundant"`` (a precedence
        the model already implies).
    severity : str
        ``"error"`` (the domain has no valid plan because of it),
        ``"warning"`` or ``"info"``.
    message : str
        The finding in words.
    actions : tuple of str
        The actions involved.
    group : str or None
        The group involved, in notation (abbreviated when long).
    path : str or None
    line, column : int or None
        Where in the domain file the finding points (1-based), if known.
    """

    kind: str
    severity: str
    message: str
    actions: tuple[str, ...] = ()
    group: str | None = None
    path: str | None = None
    line: int | None = None
    column: int | None = None

    def location(self) -> str:
        """``file:line:column`` (the parts that are known)."""
        parts = [self.path or "<domain>"]
        if self.line is not None:
            parts.append(str(self.line))
            if self.column is not None:
                parts.append(str(self.column))
        return ":".join(parts)

    def __str__(self) -> str:
        return f"{self.location()}: {self.severity}: {self.message}"


@dataclass(frozen=True)
class _DomainProblem(Problem):
    """A :class:`~templan.check.Problem` about a precondition or the goal."""

    def __str__(self) -> str:
        if self.position is None:
            text = f"goal not reached: {self.reason}"
        else:
            text = f"position {self.position}: {self.action!r} {self.reason}"
        if self.detail:
            text += f" ({self.detail})"
        return text


Mark = tuple[int, int]


class Domain:
    """A task model with action preconditions: validate, count, plan.

    Create one with :func:`templan.domain.load_domain` (a YAML file or text)
    or :meth:`Domain.from_dict`; the format is in ``docs/domains.md``.
    A domain is immutable.

    Attributes
    ----------
    name : str
    description : str
    model : TEM
        The task model (a copy is returned; the domain keeps its own).
    actions : mapping of str to Action
        Every action, in the order of the domain file.
    initial, goal : frozenset of str
    demonstrations : tuple of tuple of str
    precedences : tuple of (str, str)
        Every ``(before, after)`` pair from the ``after:`` lists.
    path : str or None
        The file the domain was read from (``"<string>"`` for text).

    Examples
    --------
    >>> from templan.domain import Domain
    >>> domain = Domain.from_dict({
    ...     "name": "tea",
    ...     "actions": {"boil": {}, "cup": {}, "pour": {"after": ["boil", "cup"]}},
    ... })
    >>> print(domain.model)              # no demonstrations, no model: any order
    [boil cup pour]
    >>> domain.count(), domain.model.count()
    (2, 6)
    >>> domain
    <Domain 'tea': 3 actions, 2 precedences, 0 state conditions>
    """

    __slots__ = (
        "_actions",
        "_costs",
        "_demos",
        "_description",
        "_engine_cache",
        "_goal",
        "_initial",
        "_marks",
        "_model",
        "_name",
        "_path",
        "_precedences",
    )

    def __init__(
        self,
        *,
        name: str,
        model: TEM,
        actions: Mapping[str, Action],
        initial: Sequence[str] = (),
        goal: Sequence[str] = (),
        demonstrations: Sequence[Sequence[str]] = (),
        description: str = "",
        path: str | None = None,
        marks: dict[object, Mark] | None = None,
        costs: Costs | None = None,
    ):
        # Internal: the loader has validated everything.
        self._name = name
        self._model = model
        self._actions = dict(actions)
        self._initial = frozenset(initial)
        self._goal = frozenset(goal)
        self._demos = tuple(tuple(d) for d in demonstrations)
        self._description = description
        self._path = path
        self._marks = marks or {}
        self._precedences = tuple((b, a.name) for a in self._actions.values() for b in a.after)
        self._engine_cache: _Engine | None = None
        self._costs = costs

    # -- construction ------------------------------------------------------
    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, strict: bool = False) -> Domain:
        """Build a domain from a dict with the keys of a domain file.

        Parameters
        ----------
        data : mapping
            ``name``, ``description``, ``initial``, ``goal``, ``actions``,
            ``demonstrations``, ``model`` as in a domain file (lists may be
            tuples; ``model`` may also be a :class:`~templan.TEM`).
        strict : bool, default False
            Also raise :class:`~templan.errors.InconsistentDomainError` if
            :meth:`diagnose` finds an error.

        Raises
        ------
        DomainError
            For every schema problem at once; the message names the key
            path (``actions.pour.after[0]``) after ``<domain>:``.

        Examples
        --------
        >>> from templan.domain import Domain
        >>> Domain.from_dict({"actions": {"a": {}, "b": {"after": ["a"]}}}).count()
        1
        """
        from .load import from_dict

        return from_dict(data, strict=strict)

    def to_dict(self) -> dict[str, Any]:
        """The domain as a dict that :meth:`from_dict` reads back.

        The model is written in notation; demonstrations are kept.

        Examples
        --------
        >>> from templan.domain import Domain
        >>> d = Domain.from_dict({"name": "x", "actions": {"a": {}, "b": {"after": ["a"]}}})
        >>> d.to_dict()
        {'name': 'x', 'actions': {'a': {}, 'b': {'after': ['a']}}, 'model': '{a b}'}
        >>> Domain.from_dict(d.to_dict()).count()
        1
        """
        out: dict[str, Any] = {"name": self._name}
        if self._description:
            out["description"] = self._description
        if self._initial:
            out["initial"] = sorted(self._initial)
        if self._goal:
            out["goal"] = sorted(self._goal)
        out["actions"] = {name: a.to_dict() for name, a in self._actions.items()}
        if self._costs is not None:
            out.update(self._costs.to_dict())
        if self._demos:
            out["demonstrations"] = [list(d) for d in self._demos]
        out["model"] = str(self._model)
        return out

    # -- attributes -----------------------------------------------------------
    @property
    def name(self) -> str:
        """The domain's name."""
        return self._name

    @property
    def description(self) -> str:
        """Free text from the file's ``description`` key."""
        return self._description

    @property
    def path(self) -> str | None:
        """The file it was read from, ``"<string>"`` for text, None for a dict."""
        return self._path

    @property
    def model(self) -> TEM:
        """The task model (a copy: changing it does not change the domain)."""
        return self._model.copy()

    @property
    def actions(self) -> Mapping[str, Action]:
        """Every :class:`Action` by name, in file order (a read-only view)."""
        from types import MappingProxyType

        return MappingProxyType(self._actions)

    @property
    def initial(self) -> frozenset[str]:
        """Facts true before the first action."""
        return self._initial

    @property
    def goal(self) -> frozenset[str]:
        """Facts that must be true after the last action."""
        return self._goal

    @property
    def demonstrations(self) -> tuple[tuple[str, ...], ...]:
        """The demonstrations of the domain file (possibly none)."""
        return self._demos

    @property
    def precedences(self) -> tuple[tuple[str, str], ...]:
        """Every ``(before, after)`` pair stated with ``after:``."""
        return self._precedences

    @property
    def facts(self) -> frozenset[str]:
        """Every fact the domain mentions."""
        out = set(self._initial) | set(self._goal)
        for a in self._actions.values():
            out.update(a.requires, a.adds, a.deletes)
        return frozenset(out)

    @property
    def has_state(self) -> bool:
        """True when some action requires a fact or the goal is not empty."""
        return bool(self._goal) or any(a.requires for a in self._actions.values())

    def __repr__(self) -> str:
        n_state = sum(
            len(a.requires) + len(a.adds) + len(a.deletes) for a in self._actions.values()
        )
        n = len(self._actions)
        return (
            f"<Domain {self._name!r}: {n} action{'s' * (n != 1)}, "
            f"{len(self._precedences)} precedence{'s' * (len(self._precedences) != 1)}, "
            f"{n_state} state condition{'s' * (n_state != 1)}>"
        )

    def _engine(self) -> _Engine:
        if self._engine_cache is None:
            from .planner import _Engine

            self._engine_cache = _Engine(self)
        return self._engine_cache

    # -- questions ------------------------------------------------------------
    def validate(self, plan: Sequence[str]) -> PlanCheck:
        """Check `plan` against the model and every precondition.

        Parameters
        ----------
        plan : sequence of str

        Returns
        -------
        PlanCheck
            Truthy when the plan is valid.  When the plan is not a
            permutation of the actions, ``problems`` holds only the model's
            verdict on that (:meth:`TEM.check`: unknown actions, with the
            one each may stand for, repeated and missing ones), since the
            preconditions of a plan with a typo say nothing new.  Otherwise
            it holds the first broken group of the model, if any, then one
            problem per broken precondition with its position and action
            (reason ``"must come after place_cup"`` or ``"requires
            holding_cup, which is false here"``), then one per unmet goal
            fact (position None).

        Raises
        ------
        DemoError
            If `plan` is a bare string.

        Notes
        -----
        O(n + total size of the preconditions).  State is simulated along
        the plan as given, even past a broken precondition.

        Examples
        --------
        >>> from templan.domain import load_domain
        >>> domain = load_domain('''
        ... actions:
        ...   grasp: {requires: [hand_empty], adds: [holding], deletes: [hand_empty]}
        ...   release: {requires: [holding], adds: [hand_empty], deletes: [holding]}
        ... initial: [hand_empty]
        ... ''')
        >>> print(domain.validate(["release", "grasp"]))
        position 0: 'release' requires holding, which is false here
        >>> print(domain.validate(["grsp", "release"]))
        position 0: unknown action 'grsp' (did you mean 'grasp'?)
        >>> bool(domain.validate(["grasp", "release"]))
        True
        """
        return self._engine().validate(plan)

    def accepts(self, plan: Sequence[str]) -> bool:
        """Is `plan` valid in the domain? ``bool(validate(plan))``. O(n)."""
        return bool(self.validate(plan))

    def count(self, *, max_states: int | None = None, max_seconds: float | None = None) -> int:
        """The exact number of valid plans.

        Parameters
        ----------
        max_states, max_seconds : optional
            A work budget: search states to explore, seconds to spend (None:
            no limit).  What was computed before the budget ran out is kept,
            so a second call with a larger budget continues from there.

        Raises
        ------
        BudgetExceededError
            If the budget runs out; its ``lower_bound`` is a proven lower
            bound on the number of valid plans.

        Notes
        -----
        Without state conditions: the product over groups of their allowed
        arrangements (linear extensions for u-groups), no enumeration,
        O(groups + precedences) plus the linear-extension counts.  With
        state: a memoised search over (model progress, true facts); the
        memo is kept in the domain and shared with :meth:`planner`.
        Exponential in the worst case, like any STRIPS counting.

        Examples
        --------
        >>> from templan.domain import Domain
        >>> d = Domain.from_dict({"actions": {"a": {}, "b": {}, "c": {"after": ["a"]}}})
        >>> d.model.count(), d.count()
        (6, 3)
        """
        from .budget import Budget

        return self._engine().count(Budget("count", max_states, max_seconds))

    def plans(
        self,
        limit: int | None = None,
        *,
        max_states: int | None = None,
        max_seconds: float | None = None,
    ) -> Iterator[tuple[str, ...]]:
        """Yield every valid plan once, lazily.

        Parameters
        ----------
        limit : int, optional
            Stop after this many plans.
        max_states, max_seconds : optional
            A work budget for the whole enumeration (search states, seconds;
            None: no limit).

        Yields
        ------
        tuple of str

        Raises
        ------
        TypeError, ValueError
            If `limit` is not None or a non-negative int (raised at the call).
        BudgetExceededError
            From the iterator, when the budget runs out.

        Notes
        -----
        Without state conditions the plans come in the order of
        :meth:`TEM.plans` (the invalid ones skipped, never generated), O(n)
        each.  With state, depth first in canonical order, pruned by the
        memoised dead-end test, so no work is wasted on dead ends twice.

        Examples
        --------
        >>> from templan.domain import Domain
        >>> d = Domain.from_dict({"actions": {"a": {}, "b": {}, "c": {"after": ["a"]}}})
        >>> list(d.plans())
        [('a', 'b', 'c'), ('a', 'c', 'b'), ('b', 'a', 'c')]
        >>> list(d.plans(limit=1))
        [('a', 'b', 'c')]
        """
        if limit is not None:
            if isinstance(limit, bool) or not isinstance(limit, int):
                raise TypeError(f"limit must be an int or None, not {type(limit).__name__}")
            if limit < 0:
                raise ValueError(f"limit must be >= 0, not {limit}")
        from .budget import Budget

        return self._engine().plans(limit, Budget("plans", max_states, max_seconds))

    def sample(
        self,
        rng: random.Random | None = None,
        *,
        max_states: int | None = None,
        max_seconds: float | None = None,
    ) -> tuple[str, ...]:
        """A valid plan drawn uniformly at random.

        Parameters
        ----------
        rng : random.Random, optional
        max_states, max_seconds : optional
            A work budget (search states, seconds; None: no limit).

        Raises
        ------
        TemplanError
            If the domain has no valid plan.
        BudgetExceededError
            If the budget runs out.
        TypeError
            If `rng` is not a random generator (a seed: ``random.Random(7)``).

        Notes
        -----
        Top-down from the counts: every choice (an r-group's direction, the
        order of a u-group's children, the facts a child leaves) is drawn
        with weight equal to the number of valid plans it leaves, so every
        valid plan is equally likely; O(n * branching) memoised look-ups
        once the counts are known.

        Examples
        --------
        >>> import random
        >>> from templan.domain import Domain
        >>> d = Domain.from_dict({"actions": {"a": {}, "b": {}, "c": {"after": ["a"]}}})
        >>> d.sample(random.Random(1)) in set(d.plans())
        True
        """
        from ..orders import check_rng
        from .budget import Budget

        return self._engine().sample(
            check_rng(rng, "sample"), Budget("sample", max_states, max_seconds)
        )

    def planner(
        self,
        prefix: Sequence[str] = (),
        *,
        max_states: int | None = None,
        max_seconds: float | None = None,
    ) -> Planner:
        """A step-by-step executor that never offers a dead end.

        Same interface as :class:`templan.Executor` (``valid_next()``,
        ``step()``, ``undo()``, ``is_valid()``, ``copy()``, ``prefix``,
        ``done``), plus ``facts``.  ``valid_next()`` lists exactly the
        actions after which a valid completion exists.

        Parameters
        ----------
        prefix : sequence of str
            Actions to execute first.
        max_states, max_seconds : optional
            A work budget for each question the planner answers
            (``valid_next()``, ``step()``); None: no limit.

        Raises
        ------
        DemoError
            If `prefix` is a bare string (``"a b"``): use ``.split()``.
        PlanError
            If `prefix` is not the start of a valid plan.
        BudgetExceededError
            From a question whose search runs out of its budget.

        Examples
        --------
        >>> from templan.domain import Domain
        >>> d = Domain.from_dict({"actions": {"a": {}, "b": {}, "c": {"after": ["a"]}}})
        >>> p = d.planner()
        >>> p.valid_next()
        ('a', 'b')
        >>> p.step("b").valid_next()
        ('a',)
        """
        from .planner import Planner

        return Planner(self, prefix, max_states=max_states, max_seconds=max_seconds)

    def plan_cost(self, plan: Sequence[str]) -> int | float:
        """What `plan` costs: its actions' costs, travel and transitions.

        The robot starts at the file's ``start`` location (or where its
        first located action is), travels to each action's ``location``
        before running it (``distances``), and pays ``transitions[a][b]``
        when ``b`` directly follows ``a``.  The plan need not be valid.

        Raises
        ------
        UnknownActionError
            If the plan names an action the domain does not have.

        Examples
        --------
        >>> from templan.domain import load_domain
        >>> d = load_domain('''
        ... actions:
        ...   pick: {location: bin, cost: 1}
        ...   place: {location: tray, cost: 1}
        ... distances: {bin: {tray: 2.5}}
        ... ''')
        >>> d.plan_cost(["pick", "place"])
        4.5
        """
        from ..errors import UnknownActionError
        from .costs import Costs, as_number

        for name in plan:
            if name not in self._actions:
                raise UnknownActionError(name, list(self._actions))
        return as_number((self._costs or Costs()).plan_cost(self._actions, plan))

    def best_plans(
        self,
        k: int = 1,
        *,
        max_states: int | None = None,
        max_seconds: float | None = None,
    ) -> list[CostedPlan]:
        """The `k` cheapest valid plans with their costs, cheapest first.

        Exact: no valid plan is cheaper than the first, and so on; plans of
        equal cost come in lexicographic order of the model's actions
        (``model.actions``), which is the order of :meth:`plans` with state
        (without state :meth:`plans` follows ``TEM.plans()``).  The cost
        of a plan is :meth:`plan_cost`.

        Parameters
        ----------
        k : int, default 1
            How many plans (fewer if the domain has fewer valid plans).
        max_states, max_seconds : optional
            A work budget (None: no limit).

        Returns
        -------
        list of CostedPlan
            ``(cost, plan)`` named tuples.

        Raises
        ------
        TypeError, ValueError
            If `k` is not an int >= 0.
        BudgetExceededError
            If the budget runs out.

        Notes
        -----
        Each group runs without interruption, so only its first and last
        actions meet the outside: every group gets a table of its cheapest
        internal orders by (facts, location, last action) at its start and
        end, and a best-first search over prefixes uses the cheapest
        completion from those tables, an exact heuristic.  O(n * branching)
        look-ups per plan once the tables are built; a u-group of k children
        costs up to 2^k entries (a domain with no model is a travelling
        salesman problem).  See :mod:`templan.domain.best`.

        Examples
        --------
        >>> from templan.domain import load_domain
        >>> d = load_domain('''
        ... actions:
        ...   pick_a: {location: bin_a}
        ...   pick_b: {location: bin_b}
        ...   drop: {location: tray, after: [pick_a, pick_b]}
        ... distances:
        ...   tray: {bin_a: 1, bin_b: 3}
        ...   bin_a: {bin_b: 2.5}
        ... start: tray
        ... ''')
        >>> for cost, plan in d.best_plans(2):
        ...     print(cost, " ".join(plan))
        6.5 pick_a pick_b drop
        6.5 pick_b pick_a drop
        """
        if isinstance(k, bool) or not isinstance(k, int):
            raise TypeError(f"k must be an int, not {type(k).__name__}")
        if k < 0:
            raise ValueError(f"k must be >= 0, not {k}")
        from .budget import Budget
        from .costs import CostedPlan, as_number

        budget = Budget("best plans", max_states, max_seconds)
        found = self._engine().best.best(k, budget)
        return [CostedPlan(as_number(c), p) for c, p in found]

    def teaching_set(
        self,
        *,
        max_states: int | None = None,
        max_seconds: float | None = None,
        seed: int = 0,
    ) -> DomainTeachingSet:
        """The fewest demonstrations, each valid in the domain, that teach its model.

        Every demonstration breaks no precondition, so a robot can carry it
        out and a person can show it; :func:`templan.learn` of them gives
        ``result.model``.  That is the domain's model when valid
        demonstrations can show all of it.  When the preconditions hide a
        group (they fix an r-group's direction, or order a u-group's
        children), no valid demonstration can show it, and ``result.model``
        is the most specific model with the same valid plans under the
        domain; ``result.unshown`` lists the hidden groups and why.

        Parameters
        ----------
        max_states, max_seconds : optional
            A work budget for the whole computation (None: no limit).
        seed : int, default 0
            Seed of the draws (large domains); same seed, same answer.

        Returns
        -------
        DomainTeachingSet
            A tuple of plans, with ``model``, ``unshown`` and ``minimal``
            (True when no fewer valid demonstrations can teach ``model``).

        Raises
        ------
        TemplanError
            If the domain has no valid plan.
        BudgetExceededError
            If the budget runs out.

        Notes
        -----
        Counts decide when the learned model keeps every valid plan, so the
        model taught is exact; the number of demonstrations is proven
        minimal when it meets the bound without preconditions (1, 2 or 3),
        or when the domain has at most 400 valid plans (every smaller set is
        tried).  See :mod:`templan.domain.teach`.

        Examples
        --------
        >>> from templan.domain import Domain
        >>> d = Domain.from_dict({
        ...     "actions": {"boil": {}, "cup": {}, "pour": {"after": ["boil", "cup"]}},
        ... })
        >>> print(d.model)                     # any order, as far as the model knows
        [boil cup pour]
        >>> demos = d.teaching_set()
        >>> [" ".join(p) for p in demos]       # both valid: pour comes last
        ['boil cup pour', 'cup boil pour']
        >>> print(demos.model)                 # what valid demos can teach
        <{boil cup} pour>
        >>> for note in demos.unshown:
        ...     print(note)
        [boil cup pour]: valid plans only show it as <{boil cup} pour>
        """
        from .teach import teaching_set

        return teaching_set(self, max_states=max_states, max_seconds=max_seconds, seed=seed)

    def diagnose(self) -> list[Diagnostic]:
        """Find what is wrong or odd in the domain.

        Returns
        -------
        list of Diagnostic
            Errors first: precedence cycles, precedences contradicting an
            s-group or both directions of an r-group, facts required but
            never produced, actions that can never run, and ``no-plans``
            (with the reason) when there is no valid plan; then warnings
            (a demonstration that breaks a precondition) and notes
            (precedences the model already implies).  Empty for a clean
            domain.

        Notes
        -----
        Uses networkx for cycles.  The ``no-plans`` reason for state
        domains comes from a bounded search for the longest valid start.

        Examples
        --------
        >>> from templan.domain import Domain
        >>> d = Domain.from_dict({"actions": {"a": {}, "b": {"after": ["a"]}}, "model": "<b a>"})
        >>> for finding in d.diagnose():
        ...     print(finding)
        <domain>: error: 'b' after 'a' contradicts the s-group <b a>, which puts 'b' first
        <domain>: error: the domain has no valid plan: its precedences contradict the model
        """
        from .planner import diagnose

        return diagnose(self)

    def to_csp(self) -> constraint.Problem:
        """The domain as a constraint-satisfaction problem (python-constraint).

        One variable per action (named like it) whose value is its position
        ``0..n-1``; constraints: all different, every group contiguous,
        s-groups in order, r-groups in order or reversed, precedences, and,
        with state, one constraint that simulates the facts on a complete
        assignment.  Its solutions are exactly :meth:`plans`.

        Examples
        --------
        >>> from templan.domain import Domain, plan_from_solution
        >>> d = Domain.from_dict({"actions": {"a": {}, "b": {}, "c": {"after": ["a"]}}})
        >>> sorted(plan_from_solution(s) for s in d.to_csp().getSolutions())
        [('a', 'b', 'c'), ('a', 'c', 'b'), ('b', 'a', 'c')]
        """
        from .csp import to_csp

        return to_csp(self)
