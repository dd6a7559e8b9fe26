"""Lazy execution of a model: the :class:`Executor`.

After a valid prefix, the *valid next actions* are exactly the actions that
can still be completed to a plan the model accepts.  The executor follows
the thesis' lazy traversal: it knows the innermost group that has started
and not finished (the *current* group), the completed children of every
group, and the direction each started r-group runs in.  A next action is
valid when it enters the current group through a child that may come next
(s: the next one; r: the next one in its direction; u: any unfinished one)
and enters every group below through an allowed first child (s: the first;
r: the first or the last; u: any).

Because every group is contiguous, this is also a dead-end-free rule: a
valid action always leaves a completable prefix.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING

from ._tree import LEAF, R, S, Tree, U
from .errors import PlanError, UnknownActionError

if TYPE_CHECKING:  # pragma: no cover
    from .model import TEM

__all__ = ["Executor"]

_NOTHING_STARTED = -1
_COMPLETE = -2


class Executor:
    """Step through a model one action at a time (lazy traversal).

    Obtain one with :meth:`TEM.executor`.

    Parameters
    ----------
    model : TEM
    prefix : iterable of str, optional
        Actions to execute first.

    Raises
    ------
    DemoError
        If `prefix` is a bare string (``"a b"``): use ``.split()``.
    PlanError, UnknownActionError
        If `prefix` is not the start of a plan of `model`.

    Examples
    --------
    >>> from templan import parse
    >>> ex = parse("<[a b c] {d e}>").executor()
    >>> ex.valid_next()
    ('a', 'b', 'c')
    >>> ex.step("b").step("a").valid_next()
    ('c',)
    >>> ex.step("c").valid_next()
    ('d', 'e')
    >>> ex.undo()
    'c'
    >>> ex.prefix
    ('b', 'a')
    """

    __slots__ = ("_active", "_cur", "_dirn", "_done", "_history", "_ndone", "_prefix", "_tree")

    def __init__(self, model: TEM, prefix: Iterable[str] = ()):
        tree = model._require()
        size = len(tree.kind)
        self._tree: Tree = tree
        self._done = bytearray(size)
        self._ndone = [0] * size
        self._active = [-1] * size
        self._dirn = [0] * size
        self._cur = _NOTHING_STARTED
        self._history: list[tuple[int, list[tuple[int, int, int, int, int]], int]] = []
        self._prefix: list[str] = []
        for action in _prefix_of(prefix):
            self.step(action)

    # -- state ----------------------------------------------------------------
    @property
    def prefix(self) -> tuple[str, ...]:
        """The actions executed so far."""
        return tuple(self._prefix)

    @property
    def done(self) -> bool:
        """True when every action has been executed."""
        return self._cur == _COMPLETE

    def __len__(self) -> int:
        return len(self._prefix)

    def __repr__(self) -> str:
        shown = " ".join(self._prefix[-8:])
        if len(self._prefix) > 8:
            shown = "... " + shown
        return f"<Executor {len(self._prefix)}/{self._tree.n} done: {shown}>"

    def copy(self) -> Executor:
        """An independent executor in the same state. O(number of nodes)."""
        other = Executor.__new__(Executor)
        other._tree = self._tree
        other._done = bytearray(self._done)
        other._ndone = self._ndone[:]
        other._active = self._active[:]
        other._dirn = self._dirn[:]
        other._cur = self._cur
        other._history = self._history[:]
        other._prefix = self._prefix[:]
        return other

    # -- questions --------------------------------------------------------------
    def _entries(self) -> list[int]:
        """Children of the current group that may start next."""
        cur = self._cur
        if cur == _COMPLETE:
            return []
        tree = self._tree
        if cur == _NOTHING_STARTED:
            return [tree.root]
        kids = tree.children[cur]
        assert kids is not None
        if tree.kind[cur] == U:
            done = self._done
            return [c for c in kids if not done[c]]
        nd = self._ndone[cur]
        return [kids[nd] if self._dirn[cur] == 1 else kids[len(kids) - 1 - nd]]

    def _next_leaves(self) -> list[int]:
        """Leaf ids of the valid next actions, in canonical order."""
        tree = self._tree
        kind, children = tree.kind, tree.children
        stack = self._entries()
        result: list[int] = []
        pop, push, append = stack.pop, stack.append, result.append
        while stack:
            v = pop()
            k = kind[v]
            if k == LEAF:
                append(v)
            elif k == S:
                push(children[v][0])  # type: ignore[index]
            elif k == R:
                kids = children[v]
                push(kids[0])  # type: ignore[index]
                push(kids[-1])  # type: ignore[index]
            else:
                stack.extend(children[v])  # type: ignore[arg-type]
        result.sort()
        return result

    def valid_next(self) -> tuple[str, ...]:
        """The actions that can come next, in canonical order.

        Exactly the actions ``a`` such that ``prefix + [a]`` can still be
        completed to a valid plan.  O(depth + number of answers) for s and
        r groups; a u-group with k children adds O(k).
        """
        names = self._tree.names
        return tuple(names[i] for i in self._next_leaves())

    def is_valid(self, action: str) -> bool:
        """Would :meth:`step` accept `action` now? O(depth).

        Raises
        ------
        UnknownActionError
            If `action` is not one of the model's actions.
        """
        return self._diagnose(self._leaf(action)) is None

    def _leaf(self, action: str) -> int:
        index = self._tree.index
        leaf = index.get(action) if isinstance(action, str) else None
        if leaf is None:
            raise UnknownActionError(action, self._tree.names)
        return leaf

    def _diagnose(self, leaf: int) -> tuple[int, str] | None:
        """None if `leaf` may come next, else (broken node, reason)."""
        tree = self._tree
        cur = self._cur
        if cur == _COMPLETE:
            return tree.root, "the plan is complete"
        if self._done[leaf]:
            return leaf, "repeated"
        parent, kind, children = tree.parent, tree.kind, tree.children
        dirn = self._dirn
        # Climb to the first started ancestor (the meeting point).
        x = leaf
        p = parent[x]
        while p >= 0 and dirn[p] == 0:
            x = p
            p = parent[x]
        if p < 0:
            meeting = -1
        else:
            meeting = p
        if meeting != cur:
            # The action lies outside the open child of `meeting`.
            return self._active[meeting], "split apart"
        if cur >= 0:
            kids = children[cur]
            assert kids is not None
            if kind[cur] != U:
                nd = self._ndone[cur]
                expected = kids[nd] if dirn[cur] == 1 else kids[len(kids) - 1 - nd]
                if x != expected:
                    return cur, "out of order"
        # Every unstarted group on the way down must be entered at an allowed child.
        y = leaf
        p = parent[y]
        while p >= 0 and dirn[p] == 0:
            k = kind[p]
            if k != U:
                kids = children[p]
                assert kids is not None
                if y != kids[0] and (k == S or y != kids[-1]):
                    if k == S and y == kids[-1]:
                        return p, "not reversible"
                    return p, "out of order"
            y = p
            p = parent[y]
        return None

    # -- moves ----------------------------------------------------------------------
    def step(self, action: str) -> Executor:
        """Execute `action`; return the executor (for chaining).

        Raises
        ------
        PlanError
            If `action` is not valid now; the message says which group it
            breaks and what is valid.  The state is then unchanged.
        UnknownActionError
            If `action` is not one of the model's actions.

        Notes
        -----
        Amortised O(depth): every group is started once and finished once.
        """
        leaf = self._leaf(action)
        failure = self._diagnose(leaf)
        if failure is not None:
            self._raise(action, failure)
        self._advance(leaf)
        return self

    def _raise(self, action: str, failure: tuple[int, str]) -> None:
        from .check import _abbreviate

        node, reason = failure
        tree = self._tree
        if reason in ("split apart", "out of order", "not reversible"):
            verb = {
                "split apart": "would split apart",
                "out of order": "is out of order in",
                "not reversible": "would run backwards",
            }[reason]
            text = f"it {verb} {_abbreviate(tree, node)}"
            if reason == "not reversible":
                text += ", which is not reversible"
        elif reason == "repeated":
            text = "it was already executed"
        else:
            text = reason
        raise PlanError(action, len(self._prefix), text, self.valid_next())

    def _advance(self, leaf: int) -> None:
        """Execute a leaf known to be valid, recording how to undo it."""
        tree = self._tree
        parent, kind, children = tree.parent, tree.kind, tree.children
        dirn, active, ndone, done = self._dirn, self._active, self._ndone, self._done
        saved: list[tuple[int, int, int, int, int]] = []
        save = saved.append
        # Start every group between the leaf and the meeting point.
        x = leaf
        p = parent[x]
        while p >= 0:
            save((p, ndone[p], active[p], dirn[p], done[p]))
            if dirn[p] != 0:
                active[p] = x
                break
            if kind[p] == R:
                kids = children[p]
                dirn[p] = -1 if (x == kids[-1] and x != kids[0]) else 1  # type: ignore[index]
            else:
                dirn[p] = 1
            active[p] = x
            x = p
            p = parent[x]
        # Finish the leaf, and every group it completes.
        # (The first len(saved) ancestors of the leaf are already saved.)
        done[leaf] = 1
        x = leaf
        p = parent[x]
        cur = _COMPLETE
        height = 0
        nsaved = len(saved)
        while p >= 0:
            if height >= nsaved:
                save((p, ndone[p], active[p], dirn[p], done[p]))
            height += 1
            count = ndone[p] + 1
            ndone[p] = count
            active[p] = -1
            if count == len(children[p]):  # type: ignore[arg-type]
                done[p] = 1
                x = p
                p = parent[x]
                continue
            cur = p
            break
        self._history.append((leaf, saved, self._cur))
        self._cur = cur
        self._prefix.append(tree.names[leaf])

    def undo(self) -> str:
        """Take back the last action; return it.

        Raises
        ------
        PlanError
            If nothing has been executed.
        """
        if not self._history:
            raise PlanError(None, 0, "nothing to undo")
        leaf, saved, cur = self._history.pop()
        dirn, active, ndone, done = self._dirn, self._active, self._ndone, self._done
        done[leaf] = 0
        for v, nd, act, dr, dn in reversed(saved):
            ndone[v] = nd
            active[v] = act
            dirn[v] = dr
            done[v] = dn
        self._cur = cur
        return self._prefix.pop()


def _prefix_of(prefix: Iterable[str]) -> Iterable[str]:
    """`prefix`, refusing a bare string (``"get_cup"`` would be the actions g, e, t, ...)
    and what is not a sequence at all (``5``: a DemoError, not "'int' object is not
    iterable")."""
    from .learn import check_sequence

    return check_sequence(prefix, None, "prefix")  # type: ignore[return-value]
