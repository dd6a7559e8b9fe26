"""Learning a model from demonstrations: :func:`learn` and ``TEM.add`` (TEM++).

The model of a set of demos is the tree of their strong common intervals
(groups that overlap no other group).  Each demo contributes a *generator*
of its common intervals with the first demo, computed in O(n) with monotone
stacks; generators combine elementwise (``min`` of ``R``, ``max`` of ``L``),
and the tree is rebuilt from the combination in O(n).  So adding a demo is
O(n), learning K demos is O(K n), and the result depends neither on the
order nor on repetitions of the demos.  See :mod:`templan._intervals`.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Any, Literal, overload

from ._intervals import (
    build_tree,
    combine,
    demo_flips,
    demo_generator,
    gc_paused,
    identity_generator,
)
from ._names import INVISIBLE, invisible
from ._names import rule as invisible_rule
from .errors import DemoError, close_matches, short_repr

if TYPE_CHECKING:  # pragma: no cover
    from .model import TEM
    from .robust import RobustTEM

__all__ = ["learn"]

_BAD_CHAR = re.compile(r"[\s<>{}\[\],]")
_SURROGATE = re.compile("[\ud800-\udfff]")
_BARE_STRING_HINT = (
    "use .split() for names separated by spaces, or list() for one character per action"
)


def check_sequence(demo: object, number: int | None, what: str = "demo") -> Sequence[object]:
    """Reject a bare string or a non-sequence; return `demo` as a sequence."""
    if isinstance(demo, (str, bytes)):
        raise DemoError(
            f"a {what} must be a sequence of action names, not a bare string",
            demo=number,
            hint=_BARE_STRING_HINT,
        )
    if isinstance(demo, Sequence):
        return demo
    try:
        return tuple(demo)  # type: ignore[call-overload, arg-type]
    except TypeError:
        raise DemoError(
            f"a {what} must be a sequence of action names, not {type(demo).__name__}",
            demo=number,
        ) from None


def validate_names(demo: Sequence[object], number: int | None) -> tuple[str, ...]:
    """Check the first demo's names; return them as a tuple.

    A name is a non-empty ``str`` without whitespace or any of ``<>{}[],``.
    """
    given = tuple(demo)
    if not given:
        raise DemoError("empty demo: a demo lists every action once", demo=number)
    if all(type(a) is str for a in given):
        names: tuple[str, ...] = given  # type: ignore[assignment]
    else:
        for p, a in enumerate(given):
            if not isinstance(a, str):
                raise DemoError(
                    f"action names must be strings, not {type(a).__name__}",
                    demo=number,
                    position=p,
                    action=a,
                )
        names = tuple(str(a) for a in given)  # str subclasses: plain copies
    joined = " ".join(names)
    if (
        "" in names
        or _BAD_CHAR.search(joined)
        or joined[0] == "#"  # a '#' that starts a name (the names are joined by spaces)
        or " #" in joined
        or _SURROGATE.search(joined)
        or INVISIBLE.search(joined)
    ):
        for p, a in enumerate(names):
            if not a or _BAD_CHAR.search(a):
                raise DemoError(
                    "bad action name (names are non-empty, without whitespace or any of <>{}[],)",
                    demo=number,
                    position=p,
                    action=a,
                )
            if a[0] == "#":
                raise DemoError(
                    "bad action name (a name cannot start with '#', which starts a comment in"
                    " templan's text files)",
                    demo=number,
                    position=p,
                    action=a,
                )
            if _SURROGATE.search(a):
                raise DemoError(
                    "bad action name (it holds a lone surrogate, which is not text)",
                    demo=number,
                    position=p,
                    action=a,
                )
            bad = invisible(a)
            if bad is not None:
                raise DemoError(
                    f"bad action name ({invisible_rule(a, bad)})",
                    demo=number,
                    position=p,
                    action=a,
                )
    if len(set(names)) != len(names):
        first: dict[str, int] = {}
        for p, a in enumerate(names):
            if a in first:
                raise DemoError(
                    f"repeated action (first at position {first[a]})",
                    demo=number,
                    position=p,
                    action=a,
                )
            first[a] = p
    return names


def positions(
    demo: Sequence[object], index: dict[str, int], names: Sequence[str], number: int | None
) -> list[int]:
    """Return ``pos`` with ``pos[i]`` the position of reference action ``i``.

    Raises DemoError naming the first unknown, repeated or missing action.
    """
    n = len(names)
    get = index.get
    try:
        order = [index[a] for a in demo]  # type: ignore[index]
    except (KeyError, TypeError):
        order = [get(a, -1) if isinstance(a, str) else -1 for a in demo]  # type: ignore[call-overload]
    if len(order) == n and -1 not in order and len(set(order)) == n:
        pos = [0] * n
        for p, i in enumerate(order):
            pos[i] = p
        return pos
    if not order:
        raise DemoError("empty demo: a demo lists every action once", demo=number)
    seen: dict[int, int] = {}
    for p, i in enumerate(order):
        a = demo[p]
        if i < 0:
            if not isinstance(a, str):
                raise DemoError(
                    f"action names must be strings, not {type(a).__name__}",
                    demo=number,
                    position=p,
                    action=a,
                )
            hints = close_matches(a, names)
            raise DemoError(
                "unknown action",
                demo=number,
                position=p,
                action=a,
                hint=("did you mean " + " or ".join(map(repr, hints)) + "?") if hints else "",
            )
        if i in seen:
            raise DemoError(
                f"repeated action (first at position {seen[i]})",
                demo=number,
                position=p,
                action=a,
            )
        seen[i] = p
    missing = [names[i] for i in range(n) if i not in seen]
    extra = f" and {len(missing) - 1} more" if len(missing) > 1 else ""
    raise DemoError(
        f"missing action {short_repr(missing[0])}{extra} "
        f"(the demo has {len(order)} of {n} actions)",
        demo=number,
    )


@overload
def learn(
    demos: Iterable[Sequence[str]],
    *,
    floating: None = None,
    outliers: Literal[0] = 0,
    engine: str = "local",
    scheduler: Any = None,
    partitions: int | None = None,
) -> TEM: ...


@overload
def learn(
    demos: Iterable[Sequence[str]],
    *,
    floating: str | Iterable[str] | None = None,
    outliers: int = 0,
    engine: str = "local",
    scheduler: Any = None,
    partitions: int | None = None,
) -> TEM | RobustTEM: ...


def learn(
    demos: Iterable[Sequence[str]],
    *,
    floating: str | Iterable[str] | None = None,
    outliers: int = 0,
    engine: str = "local",
    scheduler: Any = None,
    partitions: int | None = None,
) -> TEM | RobustTEM:
    """Learn the task model that a set of demonstrations defines.

    The model is the tree of action groups that are contiguous in every
    demo and overlap no other group; it ignores demo order and repetition.

    Parameters
    ----------
    demos : iterable of sequence of str
        One or more demonstrations, each listing every action exactly once.
        Any iterable works, a generator included: demos are read one at a
        time and not kept.
    floating : "auto", list of str, or None
        Robust learning (:func:`templan.robust.learn_robust`): find
        (``"auto"``) or name the *floating* actions, which may happen at any
        time and are modelled apart from the tree.
    outliers : int
        Robust learning: set aside up to this many demos that look mistaken.
    engine : {"local", "dask"}
        ``"dask"`` learns in parallel on Dask (:func:`templan.learn_dask`:
        `demos` may then also be a ``dask.bag.Bag``, a Dask DataFrame of
        events or log file paths); needs ``pip install "templan[dask]"``.
    scheduler, partitions
        With ``engine="dask"``: a ``distributed`` address or client (or
        ``"synchronous"``, ``"threads"``, ``"processes"``) and the number of
        partitions.

    Returns
    -------
    TEM or RobustTEM
        A new model whose canonical order is the first demo's.  With
        `floating` or `outliers`, a :class:`templan.robust.RobustTEM` (the
        core TEM, the floating actions and a ``.report``), equal to the
        plain TEM when nothing was set aside.

    Raises
    ------
    DemoError
        If there is no demo, or a demo is a bare string, is empty, repeats,
        lacks or adds an action. The message names the demo, the position
        and the action.
    UnknownActionError, ValueError
        For a bad `floating` or `outliers` (see
        :func:`templan.robust.learn_robust`), an unknown `engine`, or
        options that do not go together.
    ImportError
        With ``engine="dask"`` when the ``dask`` extra is not installed.

    See Also
    --------
    TEM.add : the same, one demo at a time.
    templan.robust.learn_robust : robust learning, with all its options.

    Notes
    -----
    O(n) time per demo of n actions and O(n) memory in all, via generators
    of common intervals of K permutations (Bergeron et al., 2008). No
    recursion: depth 10^5 is fine.

    References
    ----------
    L. Rossignac-Milon, *Learning Contiguity-Based Hierarchical Task Models
    from Demonstration*, Georgia Tech, 2014, Chapters 3-4.

    Examples
    --------
    >>> from templan import learn
    >>> model = learn(["a b c d".split(), "b a c d".split()])
    >>> print(model)
    <{a b} c d>
    >>> model.count()
    2
    """
    if engine != "local":
        if engine != "dask":
            raise ValueError(f"engine must be 'local' or 'dask', not {engine!r}")
        if floating is not None or outliers:
            raise ValueError("floating and outliers need engine='local'")
        from .scale import learn_dask

        return learn_dask(demos, scheduler=scheduler, partitions=partitions)
    if scheduler is not None or partitions is not None:
        raise ValueError("scheduler and partitions go with engine='dask'")
    if floating is not None or outliers:
        from .robust import learn_robust

        return learn_robust(demos, floating=floating, outliers=outliers)
    from .model import TEM

    if isinstance(demos, (str, bytes)):
        raise DemoError(
            "demos must be an iterable of demos, not a bare string", hint=_BARE_STRING_HINT
        )
    try:
        iterator = iter(demos)
    except TypeError:
        raise DemoError(f"demos must be an iterable of demos, not {type(demos).__name__}") from None
    names: tuple[str, ...] | None = None
    index: dict[str, int] = {}
    summary = None
    count = 0
    for number, demo in enumerate(iterator):
        seq = check_sequence(demo, number)
        if names is None:
            names = validate_names(seq, number)
            index = {a: i for i, a in enumerate(names)}
            right, left = identity_generator(len(names))
            summary = (right, left, [False] * (len(names) - 1))
        else:
            with gc_paused():  # (not around the caller's iterator)
                pos = positions(seq, index, names, number)
                right, left = demo_generator(pos)
                summary = combine(summary, (right, left, demo_flips(pos)))  # type: ignore[arg-type]
        count += 1
    if names is None or summary is None:
        raise DemoError("no demos: learning needs at least one demonstration")
    tree = build_tree(names, summary[0], summary[1], summary[2], index)
    return TEM._from_tree(tree, summary, count)


def add_demo(model: TEM, demo: Sequence[str]) -> bool:
    """Implementation of :meth:`TEM.add` (atomic: validate, then mutate)."""
    from .check import accepts_positions

    number = model._n_demos
    seq = check_sequence(demo, number)
    tree = model._tree
    if tree is None:
        names = validate_names(seq, number)
        index = {a: i for i, a in enumerate(names)}
        right, left = identity_generator(len(names))
        summary = (right, left, [False] * (len(names) - 1))
        model._set(build_tree(names, right, left, summary[2], index), summary, 1)
        return True
    with gc_paused():
        pos = positions(seq, tree.index, tree.names, number)
        if accepts_positions(tree, pos):
            model._n_demos += 1
            return False
        right, left = demo_generator(pos)
        summary = combine(model._generator(), (right, left, demo_flips(pos)))
        new_tree = build_tree(tree.names, summary[0], summary[1], summary[2], tree.index)
    model._set(new_tree, summary, number + 1)
    return True
