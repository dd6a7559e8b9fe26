"""Checking plans against a model: :func:`accepts` and :func:`check`.

A plan is accepted when it is a permutation of the model's actions in which
every group is contiguous, every s-group's children come in order and every
r-group's children come in order or exactly reversed.

:func:`check` says *why* a plan is rejected, in words a person can act on:
the unknown, repeated and missing actions, or else the first position where
the plan leaves the model, the group it breaks ("split apart", "out of
order", "not reversible") and the actions that were expected there.
"""

from __future__ import annotations

from collections.abc import Container, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from ._tree import LEAF, R, S, Tree
from .errors import short_repr
from .learn import check_sequence

if TYPE_CHECKING:  # pragma: no cover
    from .model import TEM

__all__ = ["accepts", "check", "PlanCheck", "Problem"]


@dataclass(frozen=True)
class Problem:
    """One reason why a plan is not valid.

    Attributes
    ----------
    position : int or None
        0-based position in the plan (``None`` for a missing action).
    action : str or None
        The action at that position (or the missing action).
    reason : str
        ``"unknown action"``, ``"repeated"``, ``"missing"``,
        ``"split apart"``, ``"out of order"``, ``"not reversible"`` or, for
        a domain, a precondition in words.
    group : str or None
        The broken group in notation (abbreviated when long).
    expected : tuple of str
        What would have been valid at `position`; for an unknown action,
        the missing action(s) it seems to stand for (a close name, the only
        one left, or several written together), which ``str()`` of the
        :class:`PlanCheck` then does not list as missing again.
    detail : str
        A sentence with more context, possibly empty.
    count : int
        How many times the plan has this problem: an action repeated (or an
        unknown action written) many times is one problem, at its first
        place, with the number of times (so that a plan of two million
        ``'a'`` is two problems, not two million).
    """

    position: int | None
    action: str | None
    reason: str
    group: str | None = None
    expected: tuple[str, ...] = ()
    detail: str = ""
    count: int = 1

    def __str__(self) -> str:
        where = f"position {self.position}: " if self.position is not None else ""
        if self.reason in ("split apart", "out of order", "not reversible"):
            verb = {
                "split apart": "splits apart",
                "out of order": "is out of order in",
                "not reversible": "would run backwards",
            }[self.reason]
            text = f"{where}{short_repr(self.action)} {verb} {self.group}"
            if self.reason == "not reversible":
                text += ", which is not reversible"
        elif self.reason == "missing":
            text = f"missing action {short_repr(self.action)}"
        elif self.reason == "repeated":
            text = f"{where}{short_repr(self.action)} is repeated"
            if self.count > 1:
                text += f" {self.count:,} times"
        elif self.reason == "unknown action":
            text = f"{where}unknown action {short_repr(self.action)}"
            if self.count > 1:
                text += f" ({self.count:,} times)"
        else:
            text = f"{where}{short_repr(self.action)}: {self.reason}"
        if self.detail:
            text += f" ({self.detail})"
        elif self.expected:
            shown = ", ".join(repr(a) for a in self.expected[:8])
            if len(self.expected) > 8:
                shown += f", ... {len(self.expected)} in all"
            text += f" (expected {shown})"
        return text


@dataclass(frozen=True)
class PlanCheck:
    """The verdict on a plan: truthy when valid, with the problems otherwise.

    Attributes
    ----------
    ok : bool
    problems : tuple of Problem
        Empty when `ok`.
    plan : tuple of str
        The plan that was checked.
    """

    ok: bool
    problems: tuple[Problem, ...] = field(default=())
    plan: tuple[str, ...] = field(default=(), repr=False)

    def __bool__(self) -> bool:
        return self.ok

    def __str__(self) -> str:
        if self.ok:
            return "OK"
        # Missing actions on one line, without those an unknown action stands for.
        meant = {a for p in self.problems if p.reason == "unknown action" for a in p.expected}
        lines = [str(p) for p in self.problems if p.reason != "missing" or p.position is not None]
        missing = [
            p.action
            for p in self.problems
            if p.reason == "missing" and p.position is None and p.action not in meant
        ]
        if len(missing) == 1:
            lines.append(f"missing action {missing[0]!r}")
        elif missing:
            shown = ", ".join(repr(a) for a in missing[:8])
            if len(missing) > 8:
                shown += ", ..."
            lines.append(f"missing {len(missing)} actions: {shown}")
        return "\n".join(lines)

    def to_dict(self) -> dict[str, object]:
        """JSON-ready form (used by ``--json`` on the command line)."""
        return {
            "ok": self.ok,
            "problems": [
                {
                    "position": p.position,
                    "action": p.action,
                    "reason": p.reason,
                    "group": p.group,
                    "expected": list(p.expected),
                    "count": p.count,
                    "message": str(p),
                }
                for p in self.problems
            ],
        }


def _plan_positions(tree: Tree, plan: Sequence[object]) -> list[int] | None:
    """``pos[i]`` for a plan that is a permutation of the actions, else None."""
    n = tree.n
    if len(plan) != n:
        return None
    index = tree.index
    try:
        order = [index[a] for a in plan]  # type: ignore[index]
    except (KeyError, TypeError):
        return None
    if len(set(order)) != n:
        return None
    pos = [0] * n
    for p, i in enumerate(order):
        pos[i] = p
    return pos


def accepts_positions(tree: Tree, pos: Sequence[int]) -> bool:
    """Is the permutation given by `pos` (``pos[i]`` = position of action i) valid?

    Bottom-up over the groups: each child spans ``first..last`` positions;
    a node is valid when its children's spans are adjacent in order
    (s-group), in order or all in reverse (r-group), or tile one interval
    (u-group).  O(n).
    """
    kind = tree.kind
    children = tree.children
    first = list(pos)
    last = list(pos)
    first.extend([0] * (len(kind) - tree.n))
    last.extend([0] * (len(kind) - tree.n))
    start, end = tree.start, tree.end
    for v in reversed(tree.preorder):
        kids = children[v]
        k = kind[v]
        c0 = kids[0]  # type: ignore[index]
        if k == S or k == R:
            prev = last[c0]
            forward = True
            for c in kids[1:]:  # type: ignore[index]
                if first[c] != prev + 1:
                    forward = False
                    break
                prev = last[c]
            if forward:
                first[v] = first[c0]
                last[v] = prev
                continue
            if k == S:
                return False
            prev = first[c0]
            for c in kids[1:]:  # type: ignore[index]
                if last[c] != prev - 1:
                    return False
                prev = first[c]
            first[v] = prev
            last[v] = last[c0]
        else:
            lo = first[c0]
            hi = last[c0]
            for c in kids:  # type: ignore[union-attr]
                f = first[c]
                g = last[c]
                if g - f != end[c] - start[c]:
                    return False
                if f < lo:
                    lo = f
                elif g > hi:
                    hi = g
            if hi - lo != end[v] - start[v]:
                return False
            first[v] = lo
            last[v] = hi
    return True


def accepts(model: TEM, plan: Sequence[str]) -> bool:
    """Is `plan` a valid execution order of `model`? O(n).

    See :meth:`TEM.accepts`.
    """
    seq = check_sequence(plan, None, "plan")
    tree = model._tree
    if tree is None:
        return False
    pos = _plan_positions(tree, seq)
    if pos is None:
        return False
    if tree.kind[tree.root] == LEAF:
        return True
    return accepts_positions(tree, pos)


def _abbreviate(tree: Tree, node: int, limit: int = 12) -> str:
    """A group's notation, shortened to about `limit` actions."""
    from .notation import format_tree

    if tree.end[node] - tree.start[node] + 1 <= limit:
        return format_tree(tree, node=node)
    from ._tree import CLOSE, OPEN

    names = tree.names[tree.start[node] : tree.end[node] + 1]
    k = tree.kind[node]
    head = " ".join(names[:3])
    tail = " ".join(names[-2:])
    return f"{OPEN[k]}{head} ... {tail}{CLOSE[k]} ({len(names)} actions)"


def scan_plan(
    seq: Sequence[object], known: Container[object]
) -> tuple[list[Problem], dict[str, int]]:
    """The unknown and repeated actions of `seq`, and the first position of each known one.

    An action repeated many times (or an unknown one written many times) is
    one :class:`Problem` at its first repeat (first place), whose ``count``
    says how many times: memory stays proportional to the distinct names.
    O(len(seq)).
    """
    problems: list[Problem] = []
    seen: dict[str, int] = {}
    again: dict[str, int] = {}  # repeated (or unknown) name -> index in problems
    counts: dict[int, int] = {}  # index in problems -> times, when more than once
    for p, a in enumerate(seq):
        if not isinstance(a, str):
            problems.append(Problem(p, repr(a), "unknown action"))
            continue
        if a in known:
            first = seen.get(a)
            if first is None:
                seen[a] = p
                continue
            i = again.get(a)
            if i is None:
                again[a] = len(problems)
                problems.append(Problem(p, a, "repeated", detail=f"first at position {first}"))
                continue
        else:
            i = again.get(a)
            if i is None:
                again[a] = len(problems)
                problems.append(Problem(p, a, "unknown action"))
                continue
        counts[i] = counts.get(i, 1) + 1
    for i, times in counts.items():
        old = problems[i]
        problems[i] = Problem(old.position, old.action, old.reason, detail=old.detail, count=times)
    return problems, seen


#: Unknown actions for which :func:`_explain_unknown` looks for the missing
#: action they stand for (past that many, the plan is not a few typos).
_EXPLAINED = 100


def _joined(word: str, known: Container[str], lengths: Sequence[int]) -> list[str] | None:
    """`word` cut into two or more `known` names (each at most once), if it can be.

    `lengths` are the lengths of the known names, increasing (the pieces
    tried): O(len(word) * len(lengths)) look-ups.
    """
    if len(word) > 2000:
        return None
    # reach[i]: the cut of word[:i] into names, found left to right (dynamic programming)
    reach: list[list[str] | None] = [None] * (len(word) + 1)
    reach[0] = []
    for i in range(len(word)):
        cut = reach[i]
        if cut is None:
            continue
        for size in lengths:
            j = i + size
            if j > len(word):
                break
            piece = word[i:j]
            if piece in known and piece not in cut and reach[j] is None:
                reach[j] = [*cut, piece]
    found = reach[len(word)]
    return found if found is not None and len(found) >= 2 else None


def _explain_unknown(problems: list[Problem], missing: Sequence[str]) -> list[Problem]:
    """Say which missing action each unknown action stands for.

    An unknown action close to a missing one (or the last unknown one when
    one missing action is left) gets it as `expected`, with "did you mean"
    as its detail; a word made of several missing actions gets them all,
    with "written together".  :class:`PlanCheck` then does not print those
    missing actions again: one typo, one message.  Only the first
    ``_EXPLAINED`` (100) unknown actions are looked at (more are no typos),
    so that this stays O(100 * missing).
    """
    from .errors import close_matches

    left = list(missing)
    left_set = set(left)
    lengths = sorted({len(a) for a in left})
    found: dict[int, tuple[tuple[str, ...], str]] = {}  # index in problems -> expected, detail
    tried = 0
    for i, problem in enumerate(problems):
        word = problem.action
        if problem.reason != "unknown action" or word is None or not left:
            continue
        tried += 1
        if tried > _EXPLAINED:
            break
        match = close_matches(word, left, n=1)
        if match:
            left.remove(match[0])
            left_set.discard(match[0])
            found[i] = ((match[0],), f"did you mean {match[0]!r}?")
            continue
        parts = _joined(word, left_set, lengths)
        if parts is not None:
            for part in parts:
                left.remove(part)
                left_set.discard(part)
            found[i] = (tuple(parts), f"{len(parts)} actions written together? separate them "
                        "with spaces")  # fmt: skip
    rest = [i for i, p in enumerate(problems) if p.reason == "unknown action" and i not in found]
    if len(rest) == 1 and len(left) == 1:  # the only way to complete the plan
        found[rest[0]] = ((left[0],), f"did you mean {left[0]!r}?")
    return [
        Problem(
            p.position, p.action, p.reason, expected=found[i][0], detail=found[i][1], count=p.count
        )
        if i in found
        else p
        for i, p in enumerate(problems)
    ]


def check(model: TEM, plan: Sequence[str]) -> PlanCheck:
    """Check `plan` against `model` and explain what is wrong. O(n).

    See :meth:`TEM.check`.
    """
    from .execute import Executor

    seq = tuple(check_sequence(plan, None, "plan"))
    tree = model._require()
    index = tree.index
    problems, seen = scan_plan(seq, index)
    if len(seen) != tree.n:
        missing = [a for a in tree.names if a not in seen]
        problems = _explain_unknown(problems, missing)
        problems.extend(Problem(None, a, "missing") for a in missing)
    if problems:
        return PlanCheck(False, tuple(problems), seq)  # type: ignore[arg-type]
    pos = [seen[a] for a in tree.names]  # every action once: its position
    if tree.kind[tree.root] == LEAF or accepts_positions(tree, pos):
        return PlanCheck(True, (), seq)  # type: ignore[arg-type]
    # Invalid: walk the plan to find the first action that leaves the model.
    executor = Executor(model)
    for p, a in enumerate(seq):
        leaf = index[a]  # type: ignore[index]
        failure = executor._diagnose(leaf)
        if failure is not None:
            node, reason = failure
            problem = Problem(
                p,
                a,  # type: ignore[arg-type]
                reason,
                _abbreviate(tree, node),
                executor.valid_next(),
            )
            return PlanCheck(False, (problem,), seq)  # type: ignore[arg-type]
        executor._advance(leaf)
    return PlanCheck(True, (), seq)  # type: ignore[arg-type]
