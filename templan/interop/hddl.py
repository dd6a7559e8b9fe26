"""Domains as HDDL: hierarchical PDDL for HTN planners.

:func:`to_hddl` writes a domain as an HDDL domain and problem (the
hierarchical PDDL of the IPC 2020 HTN track, Höller et al., AAAI 2020),
totally ordered and without parameters, so that any HTN planner that reads
HDDL plans in the domain, and every solution of the HTN problem is a plan
the domain accepts:

=======================  ====================================================
model                    HDDL
=======================  ====================================================
action ``a``             primitive ``(:action a)``: precondition the
                         ``done_b`` of every ``b`` in its ``after:`` list and
                         its ``requires`` facts; effect ``done_a``, its adds,
                         the negation of its deletes
s-group ``<C1 .. Ck>``   task ``task_g<i>``, one method ``C1 .. Ck``
r-group ``{C1 .. Ck}``   task ``task_g<i>``, methods ``..._forwards``
                         (``C1 .. Ck``) and ``..._backwards`` (``Ck .. C1``)
u-group ``[C1 .. Ck]``   tasks ``task_g<i>_<l>`` for ``l = 0 .. k-1`` (``l``
                         children done); each has a method per child ``Cj``,
                         precondition ``(not (started_g<i>_<j>))``, subtasks
                         ``Cj`` then ``task_g<i>_<l+1>`` (none after the last)
=======================  ====================================================

``i`` numbers the groups in preorder (as :meth:`templan.TEM.groups` lists
them, the root is ``0``).  ``started_g<i>_<j>`` is false in the initial
state, and every action under child ``Cj`` makes it true, so a u-group runs
each child once, contiguously (a method's subtasks are totally ordered),
in any order.  The problem's task network is the root's task; its goal is
the domain's goal facts; facts are predicates ``fact_<fact>``.  Names are
made safe for PDDL (letters, digits, ``_``), distinct, and mapped back by
:func:`plan_from_hddl`.

A u-group with ``k`` children has ``k`` levels of ``k`` methods (``k**2``
in all) rather than ``k + 1`` methods and a recursive task (which
``recursive=True`` writes instead): the hierarchy
is acyclic, so a planner that explores it (Aries, for one) terminates,
and proves a domain without a valid plan unsolvable, instead of searching
ever deeper decompositions.  Requirements: ``:hierarchy``,
``:method-preconditions``, ``:negative-preconditions`` (for the
``started`` flags; the equivalent encoding with positive ``pending``
flags that the actions delete makes Aries 0.5 report some solvable
problems unsolvable).

:func:`to_hddl` needs no other package.  unified-planning (the
``interop`` extra) reads its output with ``PDDLReader``, and the ``htn``
extra brings an HTN planner for it, Aries (``up-aries``).
"""

from __future__ import annotations

import os
import re
import warnings
from collections.abc import Iterable
from typing import Any

from .._tree import LEAF, R, S
from . import _require, _Source
from .unified_planning import _safe_names

__all__ = ["to_hddl", "plan_from_hddl", "solve_hddl"]

# Words a PDDL parser may take for syntax where it expects a name.
_RESERVED = frozenset(
    "and or not imply either exists forall when define domain problem object number "
    "at over start end all increase decrease assign scale-up scale-down total-time "
    "task method action".split()
)


def _action_names(names: Iterable[str]) -> dict[str, str]:
    """PDDL-safe, distinct, non-reserved names for the actions."""
    safe = _safe_names(names, "")
    used = {s.lower() for s in safe.values()}
    for name, s in safe.items():
        if s.lower() in _RESERVED:
            candidate, k = f"a_{s}", 2
            while candidate.lower() in used:
                candidate = f"a_{s}_{k}"
                k += 1
            used.add(candidate.lower())
            safe[name] = candidate
    return safe


class _Fresh:
    """Hands out names not already used (compared case-insensitively, as PDDL does)."""

    def __init__(self, used: Iterable[str]):
        self.used = {u.lower() for u in used}

    def __call__(self, base: str) -> str:
        name, k = base, 2
        while name.lower() in self.used:
            name = f"{base}_{k}"
            k += 1
        self.used.add(name.lower())
        return name


def _conj(atoms: list[str]) -> str:
    return "(and " + " ".join(atoms) + ")" if atoms else "(and)"


def _build(domain: Any, recursive: bool) -> tuple[str, str, dict[str, str]]:
    """HDDL domain text, problem text, and the action-name map."""
    from .._intervals import gc_paused

    with gc_paused():  # many small strings and lists, no cycles
        return _write(domain, recursive)


def _write(domain: Any, recursive: bool) -> tuple[str, str, dict[str, str]]:
    source = _Source(domain)
    tree = source.tree
    names = tree.names
    kind, children = tree.kind, tree.children
    safe = _action_names(names)
    fresh = _Fresh(safe.values())
    facts = sorted(source.facts)
    safe_fact = _safe_names(facts, "fact")
    done = {a: f"done_{safe[a]}" for a in names}
    title = _action_names([source.name or "templan"])[source.name or "templan"]

    number = {v: k for k, v in enumerate(tree.preorder)}
    task: dict[int, str] = {}  # s/r-group: its task; u-group: its level-0 task
    for v in tree.preorder:
        base = f"task_g{number[v]}"
        task[v] = fresh(base if kind[v] in (S, R) or recursive else f"{base}_0")

    def call(v: int) -> str:
        return f"({safe[names[v]]})" if kind[v] == LEAF else f"({task[v]})"

    # started_g<i>_<j> for every u-group child; the actions under child j add it.
    started: list[str] = []
    adds_started: list[list[str]] = [[] for _ in names]
    start, end = tree.start, tree.end  # leaf (= action) ids are reference indices
    for v in tree.preorder:
        if kind[v] in (S, R):
            continue
        for j, c in enumerate(children[v]):  # type: ignore[arg-type]
            p = f"started_g{number[v]}_{j}"
            started.append(p)
            for leaf in range(start[c], end[c] + 1):
                adds_started[leaf].append(p)

    tasks: list[str] = []
    methods: list[str] = []

    def method(name: str, head: str, pre: list[str], subtasks: list[str]) -> None:
        lines = [f"  (:method {name}", "    :parameters ()", f"    :task ({head})"]
        if pre:
            lines.append(f"    :precondition {_conj(pre)}")
        lines.append(f"    :ordered-subtasks {_conj(subtasks)})")
        methods.append("\n".join(lines))

    for v in tree.preorder:
        kids = children[v]
        assert kids is not None
        g = f"g{number[v]}"
        calls = [call(c) for c in kids]
        if kind[v] in (S, R):
            tasks.append(f"  (:task {task[v]} :parameters ())")
            if kind[v] == S:
                method(fresh(f"m_{g}_in_order"), task[v], [], calls)
            else:
                method(fresh(f"m_{g}_forwards"), task[v], [], calls)
                method(fresh(f"m_{g}_backwards"), task[v], [], calls[::-1])
            continue
        m = len(kids)
        if recursive:
            tasks.append(f"  (:task {task[v]} :parameters ())")
            for j in range(m):
                pre = [f"(not (started_{g}_{j}))"]
                method(fresh(f"m_{g}_child_{j}"), task[v], pre, [calls[j], f"({task[v]})"])
            method(fresh(f"m_{g}_end"), task[v], [f"(started_{g}_{j})" for j in range(m)], [])
            continue
        levels = [task[v]] + [fresh(f"task_{g}_{level}") for level in range(1, m)]
        for level in range(m):
            tasks.append(f"  (:task {levels[level]} :parameters ())")
            rest = [f"({levels[level + 1]})"] if level + 1 < m else []
            for j in range(m):
                method(
                    fresh(f"m_{g}_{level}_child_{j}"),
                    levels[level],
                    [f"(not (started_{g}_{j}))"],
                    [calls[j], *rest],
                )

    actions: list[str] = []
    for leaf, a in enumerate(names):
        info = source.actions[a]
        pre = [f"({done[b]})" for b in dict.fromkeys(info.after)]
        pre += [f"({safe_fact[f]})" for f in dict.fromkeys(info.requires)]
        adds = [safe_fact[f] for f in dict.fromkeys(info.adds)]
        dels = [safe_fact[f] for f in dict.fromkeys(info.deletes) if f not in set(info.adds)]
        adds += adds_started[leaf]
        effect = [f"({done[a]})", *(f"({f})" for f in adds), *(f"(not ({f}))" for f in dels)]
        lines = [f"  (:action {safe[a]}", "    :parameters ()"]
        if pre:
            lines.append(f"    :precondition {_conj(pre)}")
        lines.append(f"    :effect {_conj(effect)})")
        actions.append("\n".join(lines))

    predicates = [*done.values(), *safe_fact.values(), *started]
    domain_text = "\n".join(
        [
            f"(define (domain {title})",
            "  (:requirements :hierarchy :method-preconditions :negative-preconditions)",
            "  (:predicates " + " ".join(f"({p})" for p in predicates) + ")",
            *tasks,
            *methods,
            *actions,
            ")",
            "",
        ]
    )
    init = [f"({safe_fact[f]})" for f in sorted(source.initial)]
    problem_lines = [
        f"(define (problem {title}_problem)",
        f"  (:domain {title})",
        f"  (:htn :parameters () :ordered-subtasks (and {call(tree.root)}))",
        "  (:init" + "".join(" " + x for x in init) + ")",
    ]
    if source.goal:
        problem_lines.append(
            f"  (:goal {_conj([f'({safe_fact[f]})' for f in sorted(source.goal)])})"
        )
    problem_lines += [")", ""]
    return domain_text, "\n".join(problem_lines), safe


def to_hddl(
    domain: Any,
    *,
    recursive: bool = False,
    domain_path: str | None = None,
    problem_path: str | None = None,
) -> tuple[str, str]:
    """The domain as an HDDL domain and problem for HTN planners.

    Parameters
    ----------
    domain : templan.domain.Domain or templan.TEM
        Its model, ``after:`` precedences, facts (deletes applied before
        adds), ``initial`` and ``goal``.  A bare model is a domain without
        preconditions.
    recursive : bool, default False
        Write each u-group of ``k`` children as one recursive task with
        ``k + 1`` methods (run a child not started yet, then the task
        again; or end, once every child has started) instead of ``k``
        levels of ``k`` methods.  Linear rather than quadratic in ``k``,
        but a planner may then search forever on a domain without a valid
        plan (Aries 0.5 does).
    domain_path, problem_path : str, optional
        Also write the domain and the problem to these files.

    Returns
    -------
    (str, str)
        The HDDL domain and problem texts.  Their HTN solutions are exactly
        the domain's valid plans (see the module docstring for the
        encoding); :func:`plan_from_hddl` maps a planner's plan back.

    Raises
    ------
    TypeError
        If `domain` is neither a Domain nor a TEM.
    TemplanError
        If `domain` is an empty model.
    OSError
        If a file cannot be written.

    Notes
    -----
    O(n * depth + size of the preconditions + sum of k**2 over the
    u-groups of k children; k with `recursive`) text, written without
    recursion.  Needs no optional package.

    Examples
    --------
    >>> from templan.domain import Domain
    >>> from templan.interop.hddl import to_hddl
    >>> domain = Domain.from_dict({
    ...     "actions": {"boil": {}, "cup": {}, "tea": {}, "pour": {"after": ["boil"]}},
    ...     "model": "<[boil cup tea] pour>",
    ... })
    >>> domain_text, problem_text = to_hddl(domain)
    >>> print(domain_text[domain_text.index("(:method m_g1_0_child_0"):].split("(:method")[1])
     m_g1_0_child_0
        :parameters ()
        :task (task_g1_0)
        :precondition (and (not (started_g1_0)))
        :ordered-subtasks (and (boil) (task_g1_1)))
    <BLANKLINE>
    >>> print(domain_text[domain_text.index("(:action pour"):].strip())
    (:action pour
        :parameters ()
        :precondition (and (done_boil))
        :effect (and (done_pour)))
    )
    >>> print(problem_text)
    (define (problem a_domain_problem)
      (:domain a_domain)
      (:htn :parameters () :ordered-subtasks (and (task_g0)))
      (:init)
    )
    <BLANKLINE>
    """
    domain_text, problem_text, _ = _build(domain, recursive)
    if domain_path is not None:
        with open(domain_path, "w", encoding="utf-8") as f:
            f.write(domain_text)
    if problem_path is not None:
        with open(problem_path, "w", encoding="utf-8") as f:
            f.write(problem_text)
    return domain_text, problem_text


_STEP = re.compile(r"^\s*(?:\d+\s*:\s*)?\(?\s*([^\s()]+)")


def plan_from_hddl(plan: Any, domain: Any) -> tuple[str, ...]:
    """The domain actions of a plan for :func:`to_hddl`'s problem.

    Parameters
    ----------
    plan : unified-planning plan, or iterable
        A plan an engine returned (``result.plan``: a ``HierarchicalPlan``
        or ``SequentialPlan``), its action instances, or the primitive
        actions' names (``"pour"``, ``"(pour)"``, ``"3: (pour)"``, as
        planners print them; case does not matter).
    domain : templan.domain.Domain or templan.TEM
        The domain the HDDL was written from.

    Returns
    -------
    tuple of str
        The plan in the domain's action names.

    Raises
    ------
    UnknownActionError
        If a step is not one of the HDDL domain's actions.

    Examples
    --------
    >>> from templan import parse
    >>> from templan.interop.hddl import plan_from_hddl
    >>> plan_from_hddl(["(Pick_Up)", "1: (put_down)"], parse("{pick-up put_down}"))
    ('pick-up', 'put_down')
    """
    from ..errors import UnknownActionError

    names = _Source(domain).tree.names
    back = {s.lower(): a for a, s in _action_names(names).items()}
    plan = getattr(plan, "action_plan", plan)  # a HierarchicalPlan's primitive actions
    steps = getattr(plan, "actions", plan)
    out = []
    for step in steps:
        name = getattr(getattr(step, "action", None), "name", step)
        action = None
        if isinstance(name, str):
            match = _STEP.match(name)
            if match is not None:
                action = back.get(match.group(1).lower())
        if action is None:
            raise UnknownActionError(name, sorted(_action_names(names).values()))
        out.append(action)
    return tuple(out)


def solve_hddl(
    domain: Any,
    *,
    engine: str = "aries",
    timeout: float | None = None,
    recursive: bool = False,
) -> tuple[str, ...] | None:
    """Plan with an HTN planner: :func:`to_hddl`, read back and solved by unified-planning.

    The HDDL text goes through unified-planning's ``PDDLReader`` (which
    reads HDDL) and a ``OneshotPlanner`` for hierarchical problems; the
    plan comes back in the domain's action names.

    Parameters
    ----------
    domain : templan.domain.Domain or templan.TEM
    engine : str, default "aries"
        A unified-planning engine that solves hierarchical problems
        (``"aries"`` comes with the ``htn`` extra, as ``up-aries``).
    timeout : float, optional
        Seconds the engine may take (None: no limit), passed to it.  Aries
        0.5 does not stop at it on hierarchical problems (it went on for
        minutes past 20 s on TESTER's 125 actions): run it in a process of
        its own when it must stop.
    recursive : bool, default False
        Passed to :func:`to_hddl` (keep False for Aries: it may not stop
        on a recursive problem without a plan).

    Returns
    -------
    tuple of str or None
        The engine's plan, which :meth:`templan.Domain.validate` accepts,
        or None when the engine reports the problem unsolvable
        (``UNSOLVABLE_PROVEN`` or ``UNSOLVABLE_INCOMPLETELY``).

    Raises
    ------
    ImportError
        If unified-planning or the engine is not installed.
    BudgetExceededError
        If the engine runs out of `timeout`.
    TemplanError
        If the engine fails otherwise (out of memory, an internal error,
        the problem kind unsupported); the message gives its status.

    Notes
    -----
    Aries starts a server process for each call and plans by constraint
    solving over the acyclic hierarchy, so it also proves a domain without
    a valid plan unsolvable; its log goes to ``os.devnull`` (not to a new
    temporary file, its default), and the ``ResourceWarning`` of its
    killed process is silenced.  Building the reader's grammar takes about
    a second per call.

    Examples
    --------
    >>> from templan.domain import Domain
    >>> from templan.interop.hddl import solve_hddl
    >>> d = Domain.from_dict({"actions": {"a": {}, "b": {}, "c": {"after": ["b"]}},
    ...                       "model": "<a [b c]>"})
    >>> solve_hddl(d)
    ('a', 'b', 'c')
    >>> solve_hddl(Domain.from_dict({"actions": {"a": {"requires": ["f"]}, "b": {}}})) is None
    True
    """
    from ..errors import BudgetExceededError, TemplanError

    domain_text, problem_text, _ = _build(domain, recursive)
    shortcuts = _require("unified_planning.shortcuts", "solve_hddl()")
    io = _require("unified_planning.io", "solve_hddl()")
    problem = io.PDDLReader().parse_problem_string(domain_text, problem_text)  # type: ignore[attr-defined]
    env = shortcuts.get_environment()  # type: ignore[attr-defined]
    credits, env.credits_stream = env.credits_stream, None
    try:
        planner = shortcuts.OneshotPlanner(name=engine)  # type: ignore[attr-defined]
    except Exception as err:
        if "aries" in engine:
            _require("up_aries", "solve_hddl(engine='aries')", extra="htn")
        raise ImportError(f"solve_hddl(): no unified-planning engine {engine!r}: {err}") from err
    finally:
        env.credits_stream = credits
    with planner, open(os.devnull, "w", encoding="utf-8") as log, warnings.catch_warnings():
        warnings.simplefilter("ignore", ResourceWarning)  # Aries kills, never waits for, its server
        result = planner.solve(problem, timeout=timeout, output_stream=log)
    status = result.status.name
    if status.startswith("SOLVED"):
        return plan_from_hddl(result.plan, domain)
    if status.startswith("UNSOLVABLE"):
        return None
    if status == "TIMEOUT":
        raise BudgetExceededError(
            "solve_hddl", seconds=float(timeout or 0.0), max_seconds=timeout, hint="raise timeout"
        )
    raise TemplanError(f"HTN planner {engine!r} ended with {status}")
