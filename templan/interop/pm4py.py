"""Models as pm4py process trees, and models learned from event logs.

:func:`to_process_tree` writes a model as a pm4py ``ProcessTree`` with the
same language (set of traces), so pm4py's conformance checking, Petri-net
conversion and visualisation apply to it:

======================  ===================================================
model                   process tree
======================  ===================================================
action                  a leaf labelled with the action
s-group ``<C1 .. Ck>``  sequence ``->(C1, .., Ck)``
u-group ``[C1 .. Ck]``  interleaving ``<>(C1, .., Ck)``
r-group ``{C1 C2}``     interleaving ``<>(C1, C2)``
r-group ``{C1 .. Ck}``  exclusive choice ``X(->(C1, .., Ck), ->(Ck, .., C1))``
======================  ===================================================

pm4py's *interleaving* runs its children in any order **without overlap**:
each child finishes before the next starts (its Petri net passes one
control token from child to child).  That is exactly a u-group, whose
children run in any order and each stays contiguous.  pm4py's *parallel*
operator ``+`` would also let children overlap, which a u-group forbids
(``[<a b> c d]`` rejects ``a c b d``), so it is not used.  An r-group of two
children is the same model as a u-group of two, so it needs no copies; a
longer r-group repeats its children in both orders.

:func:`from_event_log` learns a model from a pm4py event log (an
``EventLog`` or a pandas ``DataFrame``), one demo per case;
:func:`to_event_log` writes plans as such a log.

These functions need the ``interop`` extra: ``pip install "templan[interop]"``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Any

from .._intervals import gc_paused
from .._tree import R, S, Tree, U
from . import _require

if TYPE_CHECKING:  # pragma: no cover
    from ..model import TEM

__all__ = ["to_process_tree", "to_petri_net", "from_event_log", "to_event_log"]

CASE_KEY = "case:concept:name"
ACTIVITY_KEY = "concept:name"
TIMESTAMP_KEY = "time:timestamp"


def _copy(tree: Any, node_class: Any) -> Any:
    """An independent copy of a process tree (iterative)."""
    top = node_class(operator=tree.operator, label=tree.label)
    stack = [(tree, top)]
    while stack:
        old, new = stack.pop()
        for child in old.children:
            twin = node_class(operator=child.operator, label=child.label, parent=new)
            new.children.append(twin)
            stack.append((child, twin))
    return top


def _node(node_class: Any, operator: Any, children: list[Any]) -> Any:
    node = node_class(operator=operator, children=children)
    for child in children:
        child.parent = node
    return node


def to_process_tree(model: TEM) -> Any:
    """The model as a pm4py process tree that accepts the same traces.

    Parameters
    ----------
    model : TEM

    Returns
    -------
    pm4py.objects.process_tree.obj.ProcessTree
        Sequences for s-groups, interleavings for u-groups and two-child
        r-groups, an exclusive choice between the two sequences for longer
        r-groups (see the module docstring for why).

    Raises
    ------
    ImportError
        If pm4py is not installed (``pip install "templan[interop]"``).
    TemplanError
        If the model is empty.

    Notes
    -----
    Built bottom-up without recursion.  Every r-group with three or more
    children doubles its subtree, so the tree has O(n * 2^m) nodes, m the
    largest number of such r-groups on one root-to-leaf path (m is 0 or 1
    for most models).  pm4py's own algorithms (conversion, alignments,
    ``str``) recurse over the tree, so very deep models need a higher
    recursion limit there.

    Examples
    --------
    >>> from templan import parse
    >>> from templan.interop.pm4py import to_process_tree
    >>> print(to_process_tree(parse("<[a b <c d>] {e f}>")))
    ->( <>( 'a', 'b', ->( 'c', 'd' ) ), <>( 'e', 'f' ) )
    >>> print(to_process_tree(parse("{a b c}")))
    X( ->( 'a', 'b', 'c' ), ->( 'c', 'b', 'a' ) )
    """
    obj = _require("pm4py.objects.process_tree.obj", "to_process_tree()")
    node_class, operator = obj.ProcessTree, obj.Operator  # type: ignore[attr-defined]
    tree = model._require()
    kind, children, names = tree.kind, tree.children, tree.names
    built: list[Any] = [None] * len(kind)
    for i in range(tree.n):
        built[i] = node_class(label=names[i])
    for v in reversed(tree.preorder):
        kids = [built[c] for c in children[v]]  # type: ignore[union-attr]
        k = kind[v]
        if k == S:
            node = _node(node_class, operator.SEQUENCE, kids)
        elif k == U or (k == R and len(kids) == 2):
            node = _node(node_class, operator.INTERLEAVING, kids)
        else:
            forward = _node(node_class, operator.SEQUENCE, kids)
            backward = _node(
                node_class, operator.SEQUENCE, [_copy(c, node_class) for c in reversed(kids)]
            )
            node = _node(node_class, operator.XOR, [forward, backward])
        built[v] = node
    return built[tree.root]


def to_petri_net(model: TEM) -> tuple[Any, Any, Any]:
    """The model as a pm4py Petri net that token-based replay reads exactly.

    Each action is one visible transition labelled with the action, so
    every label occurs once, as pm4py's token-based replay assumes; silent
    transitions route the tokens between them.  The net plays exactly the
    model's plans, and token-based replay (like alignments) gives every
    plan fitness 1.0.

    Parameters
    ----------
    model : TEM

    Returns
    -------
    (PetriNet, Marking, Marking)
        The net, its initial marking (a token in the place ``source`` and
        one in the *mutex* place of every u-group) and its final marking (a
        token in ``sink`` and one in every mutex).

    Raises
    ------
    ImportError
        If pm4py is not installed (``pip install "templan[interop]"``).
    TemplanError
        If the model is empty.

    See Also
    --------
    to_process_tree : the same language as a process tree, whose Petri net
        repeats the actions of r-groups of three or more children, which
        token-based replay does not read exactly.

    Notes
    -----
    Each node is a block that starts when its *entry* places are marked and
    ends by marking its *exit* places:

    * an action is its visible transition, from its entry to its exit;
    * an s-group chains its children, the exit of one being the entry of
      the next (a silent transition joins them only when both are
      u-groups);
    * a u-group ``[C1 .. Ck]`` (and a two-child r-group, the same model)
      has a mutex place and a *todo* and a *done* place per child: child i
      takes todo i and the mutex and gives back done i and the mutex when
      it ends, so the children run one at a time, each to its end.  A
      child that is a group starts and ends with a silent transition;
    * an r-group ``{C1 .. Ck}`` (k >= 3) starts with one of two silent
      transitions, *forward* or *backward*, that passes the token to C1 or
      to Ck and marks a todo place, for that direction, for each other
      child.  After a child ends, a silent transition passes the token to
      the next child, enabled by that child's todo place of the chosen
      direction: the direction is kept in these places.  Each child also
      marks a done place; the group ends when Ck (forward) or C1
      (backward) ends and every done place is marked.

    To enable an action, pm4py's replay fires the silent transitions on
    the shortest silent paths (of up to 50 transitions) from marked places
    to the places the action lacks, ignoring the other places those
    transitions need.  So no silent path crosses a group without its
    actions: the mutexes are marked from the first marking to the last and
    no silent transition produces them out of nothing, and an r-group ends
    only on done places that its children mark.  A silent path to an
    action's input then only ends the groups that the previous action
    finished and starts the groups that the action begins, and the silent
    transitions that could be fired wrongly (a direction, a u-group's next
    child) lie on no such path.  The tests check fitness 1.0 on every plan
    of every model of up to six actions and on samples from random models,
    TESTER and the shipped domains, and that the net plays no other trace.
    A plan that enters or leaves more than about 50 nested groups at once
    needs a longer silent path than pm4py looks for.

    Built top-down without recursion in O(n) time.  The net is safe
    (1-bounded) and has O(n) places, transitions and arcs: about 3.4
    places, 2.2 transitions and 9 arcs per action on random models.

    Examples
    --------
    >>> import pm4py
    >>> from templan import parse
    >>> from templan.interop.pm4py import to_event_log, to_petri_net
    >>> model = parse("<{a b c} [d <e f>]>")
    >>> net, im, fm = to_petri_net(model)
    >>> sorted(t.label for t in net.transitions if t.label)
    ['a', 'b', 'c', 'd', 'e', 'f']
    >>> log = to_event_log(model.plans())
    >>> pm4py.fitness_token_based_replay(log, net, im, fm)["log_fitness"]
    1.0
    """
    obj = _require("pm4py.objects.petri_net.obj", "to_petri_net()")
    petri_net_class, marking_class = obj.PetriNet, obj.Marking  # type: ignore[attr-defined]
    tree = model._require()
    with gc_paused():  # pm4py allocates several containers per place, transition and arc
        return _petri_net(tree, petri_net_class, marking_class)


def _petri_net(tree: Tree, petri_net_class: Any, marking_class: Any) -> tuple[Any, Any, Any]:
    """The net of :func:`to_petri_net`, built top-down in one pass over the groups."""
    place_class, transition_class, arc_class = (
        petri_net_class.Place,
        petri_net_class.Transition,
        petri_net_class.Arc,
    )
    kind, children, names = tree.kind, tree.children, tree.names
    net = petri_net_class("templan")
    places, transitions, arcs = net.places, net.transitions, net.arcs
    taken = set(names)  # silent transitions never share a name with an action

    def place(name: str) -> Any:
        p = place_class(name)
        places.add(p)
        return p

    def transition(name: str, inputs: list[Any], outputs: list[Any], label: Any = None) -> None:
        if label is None:
            while name in taken:
                name += "'"
        t = transition_class(name, label)
        transitions.add(t)
        for p in inputs:
            a = arc_class(p, t)
            arcs.add(a)
            p.out_arcs.add(a)
            t.in_arcs.add(a)
        for p in outputs:
            a = arc_class(t, p)
            arcs.add(a)
            t.out_arcs.add(a)
            p.in_arcs.add(a)

    group = {v: i for i, v in enumerate(tree.preorder)}

    def is_u(v: int) -> bool:  # a u-group, or a two-child r-group (the same model)
        k = kind[v]
        return k == U or (k == R and len(children[v]) == 2)  # type: ignore[arg-type]

    # A u-group's mutex (marked in both markings: never produced by a silent
    # transition that a silent path could follow to the end) and its
    # natural entry (a todo place per child) and exit (a done place per child).
    mutex: dict[int, Any] = {}
    u_entry: dict[int, list[Any]] = {}
    u_exit: dict[int, list[Any]] = {}
    for v in tree.preorder:
        if is_u(v):
            g = f"g{group[v]}"
            mutex[v] = place(f"{g}.mutex")
            count = len(children[v])  # type: ignore[arg-type]
            u_entry[v] = [place(f"{g}.todo{j}") for j in range(count)]
            u_exit[v] = [place(f"{g}.done{j}") for j in range(count)]

    def entry(v: int, name: str) -> list[Any]:
        """Places that start `v` with no silent transition of its own."""
        if kind[v] == S:
            v = children[v][0]  # type: ignore[index]  # never an s-group
        return u_entry[v] if v in u_entry else [place(name)]

    def exit_(v: int, name: str) -> list[Any]:
        """Places that `v` marks at its end with no silent transition of its own."""
        if kind[v] == S:
            v = children[v][-1]  # type: ignore[index]
        return u_exit[v] if v in u_exit else [place(name)]

    root = tree.root
    source, sink = place("source"), place("sink")
    enter: list[list[Any]] = [[] for _ in kind]
    leave: list[list[Any]] = [[] for _ in kind]
    enter[root], leave[root] = [source], [sink]
    for v in tree.preorder:
        kids = children[v]
        assert kids is not None
        g = f"g{group[v]}"
        if v in mutex:
            m = mutex[v]
            if enter[v] is not u_entry[v]:
                transition(f"{g}.start", enter[v], u_entry[v])
            if leave[v] is not u_exit[v]:
                transition(f"{g}.end", u_exit[v], leave[v])
            for j, c in enumerate(kids):
                enter[c], leave[c] = [u_entry[v][j], m], [u_exit[v][j], m]
        elif kind[v] == S:
            before = enter[v]
            for i in range(len(kids) - 1):
                c, d = kids[i], kids[i + 1]
                between = u_entry[d] if d in u_entry else exit_(c, f"{g}.after{i}")
                enter[c], leave[c] = before, between
                before = between
            enter[kids[-1]], leave[kids[-1]] = before, leave[v]
        else:  # an r-group of three or more children
            last = len(kids) - 1
            done = []
            for i, c in enumerate(kids):
                enter[c] = entry(c, f"{g}.in{i}")
                leave[c] = [place(f"{g}.out{i}"), place(f"{g}.done{i}")]
                done.append(leave[c][1])
            # todo places of the children still to run, one set per direction
            ahead = [place(f"{g}.todo{i}.forward") for i in range(1, last + 1)]
            behind = [place(f"{g}.todo{i}.backward") for i in range(last)]
            transition(f"{g}.forward", enter[v], [*enter[kids[0]], *ahead])
            transition(f"{g}.backward", enter[v], [*enter[kids[last]], *behind])
            for i in range(last):
                a, b = kids[i], kids[i + 1]
                transition(f"{g}.forward.after{i}", [leave[a][0], ahead[i]], enter[b])
                transition(f"{g}.backward.after{i + 1}", [leave[b][0], behind[i]], enter[a])
            transition(f"{g}.end.forward", [leave[kids[last]][0], *done], leave[v])
            transition(f"{g}.end.backward", [leave[kids[0]][0], *done], leave[v])
    for a in range(tree.n):
        transition(names[a], enter[a], leave[a], names[a])
    initial, final = marking_class(), marking_class()
    initial[source] = final[sink] = 1
    for m in mutex.values():
        initial[m] = final[m] = 1
    return net, initial, final


def _cases_from_dataframe(
    frame: Any, activity_key: str, case_key: str, timestamp_key: str
) -> tuple[list[list[object]], list[object]]:
    for key in (activity_key, case_key):
        if key not in frame.columns:
            raise KeyError(key)
    if timestamp_key in frame.columns:
        frame = frame.sort_values([timestamp_key], kind="stable")
    demos: dict[object, list[object]] = {}
    for case, action in zip(frame[case_key].tolist(), frame[activity_key].tolist()):
        demos.setdefault(case, []).append(action)
    # Cases in the order of their first event.
    return list(demos.values()), list(demos)


def from_event_log(
    log: Any,
    *,
    activity_key: str = ACTIVITY_KEY,
    case_id_key: str = CASE_KEY,
    timestamp_key: str = TIMESTAMP_KEY,
) -> TEM:
    """Learn a model from an event log, one demonstration per case.

    Parameters
    ----------
    log : pandas.DataFrame or pm4py EventLog
        A DataFrame with one row per event (pm4py's format: see
        ``pm4py.format_dataframe``), or an ``EventLog`` (any iterable of
        traces, each an iterable of events that map keys to values).  Each
        case must contain every action exactly once: filter lifecycle
        transitions (keep ``complete``) and incomplete cases first.
    activity_key, case_id_key, timestamp_key : str
        Column (or event attribute) names, pm4py's defaults.  A DataFrame's
        events are ordered by `timestamp_key` when that column exists (ties
        keep row order), else by row order; an EventLog's traces are taken
        in their order.

    Returns
    -------
    TEM
        ``templan.learn`` of the cases, in the order of their first event.

    Raises
    ------
    DemoError
        If a case repeats, lacks or adds an action; the message names the
        demo (0-based case number), the position, the action and the case id.
    KeyError
        If `log` lacks the activity or case column, or an event lacks
        `activity_key`; the message names the key.
    TypeError
        If `log` is neither a DataFrame nor an iterable of traces.

    Notes
    -----
    O(events) plus learning's O(n) per case.  A DataFrame needs pandas only,
    not pm4py.

    Examples
    --------
    >>> import pandas as pd
    >>> from templan.interop.pm4py import from_event_log
    >>> log = pd.DataFrame({"case:concept:name": [1, 1, 1, 2, 2, 2],
    ...                     "concept:name": ["a", "b", "c", "b", "a", "c"]})
    >>> print(from_event_log(log))
    <{a b} c>
    """
    from ..errors import DemoError
    from ..learn import learn

    if hasattr(log, "columns") and hasattr(log, "sort_values"):
        try:
            demos, cases = _cases_from_dataframe(log, activity_key, case_id_key, timestamp_key)
        except KeyError as err:
            raise KeyError(
                f"the event log has no column {err.args[0]!r} "
                f"(columns: {', '.join(map(str, log.columns))})"
            ) from None
    elif isinstance(log, Iterable) and not isinstance(log, (str, bytes)):
        demos = []
        cases = []
        for number, trace in enumerate(log):
            attributes = getattr(trace, "attributes", None) or {}
            cases.append(attributes.get(ACTIVITY_KEY, number))
            demo = []
            for position, event in enumerate(trace):
                try:
                    demo.append(event[activity_key])
                except (KeyError, TypeError):
                    raise KeyError(
                        f"trace {number + 1}, event {position} has no {activity_key!r}"
                    ) from None
            demos.append(demo)
    else:
        raise TypeError(
            f"an event log must be a pandas DataFrame or a pm4py EventLog, not {type(log).__name__}"
        )
    try:
        return learn(demos)  # type: ignore[arg-type]
    except DemoError as err:
        case = cases[err.demo] if err.demo is not None and err.demo < len(cases) else None
        raise DemoError(
            err.reason,
            demo=err.demo,
            position=err.position,
            action=err.action,
            hint="; ".join(
                h for h in (f"case {case!r}" if case is not None else "", err.hint) if h
            ),
        ) from None


def to_event_log(plans: Iterable[Sequence[str]], *, case_prefix: str = "") -> Any:
    """Write plans as a pm4py event-log DataFrame, one case per plan.

    Parameters
    ----------
    plans : iterable of sequence of str
    case_prefix : str
        Case ids are ``case_prefix + str(i)`` for the i-th plan (0-based).

    Returns
    -------
    pandas.DataFrame
        pm4py's columns ``case:concept:name``, ``concept:name`` and
        ``time:timestamp`` (one second per event from 2000-01-01 UTC, so the
        log is the same every time), formatted by ``pm4py.format_dataframe``.

    Raises
    ------
    ImportError
        If pm4py is not installed (``pip install "templan[interop]"``).
    DemoError
        If a plan is a bare string.

    Examples
    --------
    >>> from templan.interop.pm4py import from_event_log, to_event_log
    >>> log = to_event_log([["a", "b", "c"], ["b", "a", "c"]])
    >>> log[["case:concept:name", "concept:name"]].values.tolist()[:4]
    [['0', 'a'], ['0', 'b'], ['0', 'c'], ['1', 'b']]
    >>> print(from_event_log(log))
    <{a b} c>
    """
    pm4py = _require("pm4py", "to_event_log()")
    import pandas as pd

    from ..learn import check_sequence

    cases: list[str] = []
    actions: list[str] = []
    times: list[int] = []
    clock = 0
    for number, plan in enumerate(plans):
        seq = check_sequence(plan, number, "plan")
        for action in seq:
            cases.append(case_prefix + str(number))
            actions.append(action)  # type: ignore[arg-type]
            times.append(clock)
            clock += 1
    frame = pd.DataFrame(
        {
            CASE_KEY: cases,
            ACTIVITY_KEY: actions,
            TIMESTAMP_KEY: pd.Timestamp("2000-01-01", tz="UTC") + pd.to_timedelta(times, unit="s"),
        }
    )
    return pm4py.format_dataframe(  # type: ignore[attr-defined]
        frame, case_id=CASE_KEY, activity_key=ACTIVITY_KEY, timestamp_key=TIMESTAMP_KEY
    )
