"""The thesis' Chapter 5 experiment: how many random demos until a model is relearned.

One *experiment* draws demos from a target model, adds each to a learned
model (the first demo starts it) and stops when the learned model equals
the target; it records the number of demos drawn.  :func:`run` repeats it
(1000 times in the thesis) and returns an :class:`ExperimentResult` with
the statistics, the time per iteration and a text histogram.

Two ways to draw a demo (the *protocol*):

``"lazy"`` (the thesis and semantics.md)
    a lazy traversal of the target that chooses uniformly among the valid
    next actions at every step.
``"uniform"``
    a plan drawn uniformly from all the target's plans
    (:meth:`templan.TEM.sample`).

The lazy protocol factorises over the groups.  Let ``f(v)`` be the number
of actions that can start node ``v``: 1 for an action, ``f(first child)``
for an s-group, ``f(first) + f(last)`` for an r-group and the sum over the
children for a u-group.  Choosing uniformly among the valid next actions is
the same as choosing, independently at every group, a forward r-group with
probability ``f(first) / (f(first) + f(last))`` and the children of a
u-group one after the other with probability proportional to ``f`` among
those not yet done.  (Entering a group, the valid next actions are the
``f`` actions that start it, split between its children by their ``f``;
inside a child, the choices only concern that child.)  :func:`lazy_sample`
draws a plan that way, one random number per r- or u-group, without
stepping an :class:`~templan.Executor`; ``tests/test_experiment.py`` checks
the factorisation exactly on every model of up to five actions and the
sampler against the step-by-step distribution.

Adding a demo and comparing are cheap too.  The learned model is kept as
its summary of groups (the generator of the common intervals of the demos
and their flips, :mod:`templan._intervals`): adding a demo computes its
generator and combines it, the O(n) core of :meth:`TEM.add`.  The model's
tree is built and compared with the target (``count()``, then ``==``) only
once a short list of *witnesses* holds, facts without which the two
cannot be equal: every r-group of the target seen reversed, and no union
of 2..k-1 consecutive children of a u-group (or of an inner r-group's end
child with its outer neighbour) still contiguous in every demo.  The
witnesses are necessary, so the stopping time is exactly that of comparing
after every demo (``tests/test_experiment.py`` checks it against
``TEM.add`` and ``==``); they turn out to be sufficient too, so the tree is
built once per experiment.

The experiment's figures in the thesis (1000 runs on TESTER, a 2013
MacBook Pro, Java) are in :data:`THESIS`.  They measure a bug in the
equality test of the thesis author's Java code, not the learner: with the
test fixed, that code gives this module's figures (``docs/experiment.md``,
``benchmarks/bench_java.py``).
"""

from __future__ import annotations

import itertools
import json
import math
import random
import statistics
import time
from bisect import bisect_right
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from ._tree import R, S, Tree

if TYPE_CHECKING:  # pragma: no cover
    from .model import TEM

__all__ = [
    "THESIS",
    "PROTOCOLS",
    "ExperimentResult",
    "run",
    "tester",
    "lazy_sample",
    "start_counts",
    "command",
    "plot_histogram",
]

#: The thesis' figures for 1000 experiments on TESTER (Chapter 5): demos
#: ("random traversals") per experiment, and the time per iteration on a
#: 2013 MacBook Pro (2.3 GHz Core i5) with the author's Java code.  The
#: demo counts are those of that code's buggy equality test (see
#: ``docs/experiment.md``); the corrected mean is 13.10.
THESIS: dict[str, float] = {
    "runs": 1000,
    "total_iterations": 35906,
    "mean": 35.906,
    "std": 24.402,
    "median": 29,
    "min": 6,
    "seconds": 900.136,
    "seconds_per_iteration": 0.02507,
}

#: The ways of drawing a demo that :func:`run` knows.
PROTOCOLS = ("lazy", "uniform")

_VIZ_HINT = 'plotting needs matplotlib: pip install "templan[viz]"'


# -- the target ----------------------------------------------------------------
def tester() -> TEM:
    """TESTER, the target of the thesis' Chapter 5 experiment.

    Learned from the three demonstrations shipped in
    ``templan/data/tester_demos.txt`` (125 actions, 67 groups: 26 u, 23 r,
    18 s; source and licence in ``templan/data/README.md``).

    Returns
    -------
    TEM
        A new model each call.

    Examples
    --------
    >>> from templan.experiment import tester
    >>> model = tester()
    >>> len(model.actions), sum(1 for _ in model.groups())
    (125, 67)
    """
    from importlib.resources import files

    from .learn import learn
    from .readers import read_demo_lines

    text = files("templan").joinpath("data/tester_demos.txt").read_text(encoding="utf-8")
    return learn(demo for _, demo in read_demo_lines(text.splitlines()))


tester.__test__ = False  # type: ignore[attr-defined]  # not a test, whatever pytest thinks


# -- the lazy protocol -----------------------------------------------------------
def start_counts(model: TEM) -> dict[str, int]:
    """How many actions can start each group: the weights of the lazy protocol.

    Entering a group, a lazy traversal that chooses uniformly among the
    valid next actions picks one of these actions, so a child is entered
    first with probability proportional to its count.

    Parameters
    ----------
    model : TEM
        A non-empty model.

    Returns
    -------
    dict
        Maps the canonical text of every group to the number of actions
        that can be executed first in it (1 for an action, f(first child)
        for an s-group, f(first) + f(last) for an r-group, the sum over the
        children for a u-group).

    Examples
    --------
    >>> from templan import parse
    >>> from templan.experiment import start_counts
    >>> start_counts(parse("{<a b> [c d e]}"))
    {'{<a b> [c d e]}': 4, '<a b>': 1, '[c d e]': 3}
    """
    tree = model._require()
    f = _start_counts(tree)
    from .notation import format_tree

    return {format_tree(tree, node=v): f[v] for v in tree.preorder}


def _start_counts(tree: Tree) -> list[int]:
    """f(v) for every node id, children before parents. O(number of nodes)."""
    kind, children = tree.kind, tree.children
    f = [1] * len(kind)
    for v in reversed(tree.preorder):
        kids = children[v]
        k = kind[v]
        if k == S:
            f[v] = f[kids[0]]  # type: ignore[index]
        elif k == R:
            f[v] = f[kids[0]] + f[kids[-1]]  # type: ignore[index]
        else:
            total = 0
            for c in kids:  # type: ignore[union-attr]
                total += f[c]
            f[v] = total
    return f


#: u-groups with at most this many children get a table of all their
#: arrangements (6! = 720 entries); bigger ones are drawn child by child.
_TABLE_MAX_CHILDREN = 6


class _LazySampler:
    """Precompiled tables for drawing lazy-traversal plans of one tree.

    Only r- and u-groups involve a choice.  Every other part of the tree is
    fixed, so each choice node stores, for each of its arrangements, the
    stack items that arrangement pushes: tuples of leaf ids for fixed runs
    (s-groups and actions, merged) and node ids for the choice nodes below.
    An arrangement is drawn with one random number and a binary search in
    the cumulative probabilities (r-groups: forward with probability
    f(first) / (f(first) + f(last)); u-groups with up to six children: the
    probability of the order under sequential weighted sampling).  Bigger
    u-groups are drawn child by child.
    """

    __slots__ = ("_big", "_cum", "_names", "_options", "_start")

    def __init__(self, tree: Tree):
        f = _start_counts(tree)
        kind, children = tree.kind, tree.children
        size = len(kind)
        self._names = tree.names
        # parts[v]: the items of node v in its own canonical order, or
        # None for a choice node (which is then an item itself).
        parts: list[Any] = [None] * size
        for v in range(tree.n):
            parts[v] = [(v,)]
        cum: list[Any] = [None] * size
        options: list[Any] = [None] * size
        big: dict[int, tuple[list[Any], list[int]]] = {}
        for v in reversed(tree.preorder):
            kids = children[v]
            assert kids is not None
            k = kind[v]
            items = [_items_of(parts, c) for c in kids]
            if k == S:
                parts[v] = _concat(items)
                continue
            if k == R:
                a, b = f[kids[0]], f[kids[-1]]
                cum[v] = [a / (a + b)]
                options[v] = [_concat(items)[::-1], _concat(items[::-1])[::-1]]
            elif len(kids) <= _TABLE_MAX_CHILDREN:
                weights = [f[c] for c in kids]
                total = sum(weights)
                acc = 0.0
                cum_v = []
                opts = []
                for order in itertools.permutations(range(len(kids))):
                    prob = 1.0
                    rest = total
                    for i in order:
                        prob *= weights[i] / rest
                        rest -= weights[i]
                    acc += prob
                    cum_v.append(acc)
                    opts.append(_concat([items[i] for i in order])[::-1])
                cum_v.pop()  # bisect_right into the first k! - 1 bounds
                cum[v] = cum_v
                options[v] = opts
            else:
                big[v] = (items, [f[c] for c in kids])
        self._cum = cum
        self._options = options
        self._big = big
        self._start = _items_of(parts, tree.root)[::-1]

    def draw(self, rand: Callable[[], float]) -> tuple[str, ...]:
        """One plan; `rand` is a ``random.Random().random``-like function."""
        names = self._names
        return tuple([names[v] for v in self.draw_ids(rand)])

    def draw_ids(self, rand: Callable[[], float]) -> list[int]:
        """One plan as leaf ids (see :meth:`draw`)."""
        cum, options, big = self._cum, self._options, self._big
        out: list[int] = []
        grow = out.extend
        stack = list(self._start)
        pop, extend = stack.pop, stack.extend
        while stack:
            x = pop()
            if x.__class__ is tuple:
                grow(x)
                continue
            c = cum[x]
            if c is not None:
                extend(options[x][bisect_right(c, rand())])
                continue
            items, weights = big[x]
            rest = list(range(len(items)))
            w = list(weights)
            total = sum(w)
            chosen = []
            # Sequential weighted sampling without replacement.  The weights
            # are small integers, so x - w[i] stays exact and below sum(w).
            while len(rest) > 1:
                r = rand() * total
                i = 0
                last = len(rest) - 1
                while i < last and r >= w[i]:
                    r -= w[i]
                    i += 1
                chosen.append(rest.pop(i))
                total -= w.pop(i)
            chosen.append(rest[0])
            extend(_concat([items[i] for i in chosen])[::-1])
        return out


def _items_of(parts: list[Any], v: int) -> list[Any]:
    """The stack items of node `v` in order: its fixed parts, or itself."""
    p = parts[v]
    return [v] if p is None else p


def _concat(item_lists: Sequence[list[Any]]) -> list[Any]:
    """Concatenate item lists, merging neighbouring runs of leaves."""
    out: list[Any] = []
    for items in item_lists:
        for x in items:
            if x.__class__ is tuple and out and out[-1].__class__ is tuple:
                out[-1] = out[-1] + x
            else:
                out.append(x)
    return out


def lazy_sample(model: TEM, rng: random.Random | None = None) -> tuple[str, ...]:
    """A plan drawn by lazy traversal, uniform among the valid next actions at every step.

    This is the thesis' "lazy traversal of the TEM, randomly choosing from
    the possible actions at each step": the same distribution as stepping
    an :class:`~templan.Executor` and choosing uniformly from
    ``valid_next()`` each time, but drawn group by group (see the module
    notes).  It is *not* uniform over plans: an r-group runs forward with
    probability f(first) / (f(first) + f(last)), where f counts the
    actions that can start a node.

    Parameters
    ----------
    model : TEM
        A non-empty model.
    rng : random.Random, optional
        Source of randomness; a fresh unseeded one if omitted.

    Returns
    -------
    tuple of str
        A plan the model accepts.

    Raises
    ------
    TemplanError
        If the model is empty.

    See Also
    --------
    TEM.sample : uniform over all plans.
    run : the experiment that uses it.

    Notes
    -----
    Builds a table of the arrangements of every group first: O(n) plus
    O(k! k) for a u-group of k <= 6 children (bigger u-groups are drawn
    child by child, O(k^2)); then O(n) per draw, no recursion.  :func:`run`
    builds the tables once for all its draws.

    Examples
    --------
    >>> import random
    >>> from templan import parse
    >>> from templan.experiment import lazy_sample
    >>> model = parse("{a [b c d]}")
    >>> plan = lazy_sample(model, random.Random(1))
    >>> model.accepts(plan)
    True
    """
    tree = model._require()
    if rng is None:
        rng = random.Random()
    return _LazySampler(tree).draw(rng.random)


def _lazy_sample_stepwise(model: TEM, rng: random.Random) -> tuple[str, ...]:
    """The lazy protocol the slow, obvious way: step an Executor (tests, benchmarks)."""
    ex = model.executor()
    choice = rng.choice
    while not ex.done:
        ex.step(choice(ex.valid_next()))
    return ex.prefix


# -- the result ------------------------------------------------------------------
@dataclass(frozen=True)
class ExperimentResult:
    """What :func:`run` measured: demos per experiment and time per iteration.

    An *iteration* is drawing one demo, adding it to the learned model and
    comparing the learned model with the target (the thesis' definition).

    Attributes
    ----------
    counts : tuple of int
        Demos drawn in each experiment, in the order run.
    seconds : float
        Wall-clock time of all the iterations.
    protocol : str
        ``"lazy"`` or ``"uniform"``.
    seed : int
        The seed given to :func:`run`.
    n_actions : int
        Number of actions of the target.

    Examples
    --------
    >>> from templan.experiment import ExperimentResult
    >>> r = ExperimentResult(counts=(3, 5, 4), seconds=0.012)
    >>> r.runs, r.total_iterations, r.mean, r.median, r.min, r.max
    (3, 12, 4.0, 4, 3, 5)
    >>> round(r.std, 3), r.seconds_per_iteration
    (1.0, 0.001)
    """

    counts: tuple[int, ...]
    seconds: float = 0.0
    protocol: str = "lazy"
    seed: int = 0
    n_actions: int = 0
    _sorted: tuple[int, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not self.counts:
            raise ValueError("an experiment result needs at least one count")
        object.__setattr__(self, "_sorted", tuple(sorted(self.counts)))

    @property
    def runs(self) -> int:
        """Number of experiments."""
        return len(self.counts)

    @property
    def total_iterations(self) -> int:
        """Demos drawn in all experiments together."""
        return sum(self.counts)

    @property
    def mean(self) -> float:
        """Mean number of demos per experiment."""
        return self.total_iterations / self.runs

    @property
    def std(self) -> float:
        """Sample standard deviation (n - 1 in the denominator); 0 for one run."""
        return statistics.stdev(self.counts) if self.runs > 1 else 0.0

    @property
    def sem(self) -> float:
        """Standard error of the mean, ``std / sqrt(runs)``."""
        return self.std / math.sqrt(self.runs)

    @property
    def median(self) -> float:
        """Median number of demos (an int when it is one)."""
        m = statistics.median(self._sorted)
        return int(m) if m == int(m) else m

    @property
    def min(self) -> int:
        """Fewest demos any experiment needed."""
        return self._sorted[0]

    @property
    def max(self) -> int:
        """Most demos any experiment needed."""
        return self._sorted[-1]

    @property
    def seconds_per_iteration(self) -> float:
        """``seconds / total_iterations``."""
        return self.seconds / self.total_iterations

    def frequencies(self) -> dict[int, int]:
        """Number of experiments for each demo count, in increasing count order."""
        out: dict[int, int] = {}
        for c in self._sorted:
            out[c] = out.get(c, 0) + 1
        return out

    def histogram(self, *, width: int = 50, bin_width: int | None = None) -> str:
        """A text histogram of the demo counts, one line per bin.

        Parameters
        ----------
        width : int
            Characters of the longest bar.
        bin_width : int, optional
            Demo counts per bin; by default 1, or wider so that there are at
            most 25 bins.

        Examples
        --------
        >>> from templan.experiment import ExperimentResult
        >>> print(ExperimentResult(counts=(3, 5, 4, 4)).histogram(width=10))
        demos  runs
            3     1 #####
            4     2 ##########
            5     1 #####
        """
        lo, hi = self.min, self.max
        if bin_width is None:
            bin_width = max(1, math.ceil((hi - lo + 1) / 25))
        freq = self.frequencies()
        bins = []
        start = lo
        while start <= hi:
            stop = start + bin_width - 1
            bins.append((start, stop, sum(freq.get(c, 0) for c in range(start, stop + 1))))
            start = stop + 1
        top = max(n for _, _, n in bins)
        label_width = max(5, len(f"{hi}-{hi}") if bin_width > 1 else len(str(hi)))
        lines = [f"{'demos':>{label_width}}  runs"]
        for a, b, n in bins:
            label = str(a) if bin_width == 1 else f"{a}-{b}"
            bar = "#" * round(width * n / top) if n else ""
            lines.append(f"{label:>{label_width}} {n:>5} {bar}".rstrip())
        return "\n".join(lines)

    def summary(self) -> str:
        """A table of this run's figures beside the thesis' (:data:`THESIS`).

        Examples
        --------
        >>> from templan.experiment import ExperimentResult
        >>> print(ExperimentResult(counts=(3, 5, 4, 4), seconds=0.032).summary())
        ... # doctest: +NORMALIZE_WHITESPACE
                                  templan (lazy)    thesis
        runs                                   4      1000
        total iterations                      16     35906
        mean demos                         4.000    35.906
        standard error of the mean         0.408     0.772
        std                                0.816    24.402
        median                                 4        29
        min                                    3         6
        max                                    5         -
        total seconds                      0.032   900.136
        seconds per iteration           0.002000   0.02507
        """
        t = THESIS
        thesis_sem = t["std"] / math.sqrt(t["runs"])
        rows = [
            ("runs", f"{self.runs}", f"{t['runs']:.0f}"),
            ("total iterations", f"{self.total_iterations}", f"{t['total_iterations']:.0f}"),
            ("mean demos", f"{self.mean:.3f}", f"{t['mean']:.3f}"),
            ("standard error of the mean", f"{self.sem:.3f}", f"{thesis_sem:.3f}"),
            ("std", f"{self.std:.3f}", f"{t['std']:.3f}"),
            ("median", f"{self.median}", f"{t['median']:.0f}"),
            ("min", f"{self.min}", f"{t['min']:.0f}"),
            ("max", f"{self.max}", "-"),
            ("total seconds", f"{self.seconds:.3f}", f"{t['seconds']:.3f}"),
            ("seconds per iteration", f"{self.seconds_per_iteration:.6f}", "0.02507"),
        ]
        head = f"templan ({self.protocol})"
        lines = [f"{'':28}{head:>16}{'thesis':>10}"]
        lines += [f"{name:28}{ours:>16}{theirs:>10}" for name, ours, theirs in rows]
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        """The figures as a JSON-ready dict (with the thesis' under ``"thesis"``).

        Examples
        --------
        >>> from templan.experiment import ExperimentResult
        >>> d = ExperimentResult(counts=(3, 5, 4, 4), seconds=0.032).to_dict()
        >>> d["mean"], d["median"], d["counts"], d["thesis"]["mean"]
        (4.0, 4, [3, 5, 4, 4], 35.906)
        """
        return {
            "protocol": self.protocol,
            "seed": self.seed,
            "n_actions": self.n_actions,
            "runs": self.runs,
            "total_iterations": self.total_iterations,
            "mean": self.mean,
            "sem": self.sem,
            "std": self.std,
            "median": self.median,
            "min": self.min,
            "max": self.max,
            "seconds": self.seconds,
            "seconds_per_iteration": self.seconds_per_iteration,
            "counts": list(self.counts),
            "thesis": dict(THESIS),
        }

    def plot(self, path: str, *, title: str | None = None) -> None:
        """Save a histogram picture (PNG, SVG, PDF by extension); see :func:`plot_histogram`."""
        plot_histogram([self], path, title=title)


# -- running it --------------------------------------------------------------------
def run(
    target: TEM | None = None,
    runs: int = 1000,
    seed: int = 0,
    protocol: str = "lazy",
) -> ExperimentResult:
    """Repeat the Chapter 5 experiment: demos needed to relearn `target`.

    One experiment draws demos from `target` (by `protocol`), adds each to
    a learned model that the first demo starts, and stops when the learned
    model equals `target`; it records how many demos it drew.

    Parameters
    ----------
    target : TEM, optional
        The model to relearn; TESTER (:func:`tester`) by default.
    runs : int
        Number of experiments (the thesis ran 1000).
    seed : int
        Seed of the one ``random.Random`` that all experiments draw from in
        turn: the same seed gives the same counts.
    protocol : {"lazy", "uniform"}
        ``"lazy"``: each demo is a lazy traversal choosing uniformly among
        the valid next actions at every step (:func:`lazy_sample`, the
        thesis' protocol).  ``"uniform"``: each demo is uniform over all
        plans (:meth:`TEM.sample`).

    Returns
    -------
    ExperimentResult
        Counts per experiment, statistics and timing.

    Raises
    ------
    ValueError
        If `runs` is less than 1 or `protocol` is unknown.
    TemplanError
        If `target` is empty.

    Notes
    -----
    Every experiment ends with probability 1 (each arrangement of each
    group has a positive probability).  An iteration costs one O(n) draw,
    one O(n) generator update (the core of :meth:`TEM.add`) and an O(1)
    amortised check of the remaining witnesses (module notes); the tree is
    built and compared once per experiment.  For TESTER, about 0.1 to 0.2
    ms per iteration (``benchmarks/bench_experiment.py``).

    References
    ----------
    L. Rossignac-Milon, *Learning Contiguity-Based Hierarchical Task Models
    from Demonstration*, Georgia Tech, 2014, Chapter 5.

    Examples
    --------
    >>> from templan import parse
    >>> from templan.experiment import run
    >>> result = run(parse("{a [b c d]}"), runs=200, seed=1)
    >>> result.runs, result.min >= 2
    (200, True)
    >>> run(parse("{a [b c d]}"), runs=200, seed=1).counts == result.counts
    True
    """
    if protocol not in PROTOCOLS:
        raise ValueError(f"unknown protocol {protocol!r}: expected 'lazy' or 'uniform'")
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise ValueError(f"runs must be a positive integer, not {runs!r}")
    if target is None:
        target = tester()
    tree = target._require()
    rng = random.Random(seed)
    if protocol == "lazy":
        draw_ids = _LazySampler(tree).draw_ids
        rand = rng.random

        def draw() -> list[int]:
            return draw_ids(rand)

    else:
        index = tree.index
        sample = target.sample

        def draw() -> list[int]:
            return [index[a] for a in sample(rng)]

    from ._intervals import gc_paused

    clock = time.perf_counter
    t0 = clock()
    with gc_paused():
        counts = [_one_experiment(tree, draw) for _ in range(runs)]
    seconds = clock() - t0
    return ExperimentResult(
        counts=tuple(counts), seconds=seconds, protocol=protocol, seed=seed, n_actions=tree.n
    )


def _witnesses(tree: Tree, where: list[int]) -> tuple[list[int], list[tuple[int, int]]]:
    """Facts the demos must establish before the learned model can equal `tree`.

    The learned model's reference order is its first demo; ``where[v]`` is
    the index there of target leaf ``v``.  Returns ``(flips, cuts)``:

    * ``flips``: for every r-group, the boundary ``b`` between its first two
      children in that order, where the learned model needs ``flips[b]``
      (some demo puts ``b + 1`` before ``b``) to make the group an r-group;
    * ``cuts``: index intervals that are not groups of the target, so must
      not be common intervals of the demos: every union of 2..k-1
      consecutive children of a u-group, and for an r-group inside an
      r-group, its end child joined with the neighbouring child of the
      parent (kept together while the inner group never turns relative to
      the outer one).

    All are necessary for equality (a learned model equal to the target has
    the target's groups and kinds); they are cheap to test on the combined
    generator, so the tree is built only once they all hold.
    """
    kind, children, parent = tree.kind, tree.children, tree.parent
    size = len(kind)
    lo = where + [0] * (size - tree.n)
    hi = where + [0] * (size - tree.n)
    ordered: list[Any] = [None] * size
    for v in reversed(tree.preorder):
        kids = sorted(children[v], key=lo.__getitem__)  # type: ignore[arg-type]
        ordered[v] = kids
        lo[v] = lo[kids[0]]
        hi[v] = hi[kids[-1]]
    flips: list[int] = []
    cuts: list[tuple[int, int]] = []
    for v in tree.preorder:
        kids = ordered[v]
        k = kind[v]
        if k == R:
            flips.append(hi[kids[0]])
            p = parent[v]
            if p >= 0 and kind[p] == R:
                siblings = ordered[p]
                t = siblings.index(v)
                if t > 0:
                    cuts.append((lo[siblings[t - 1]], hi[kids[0]]))
                else:
                    cuts.append((lo[kids[-1]], hi[siblings[t + 1]]))
        elif k != S:
            m = len(kids)
            for i in range(m):
                a = lo[kids[i]]
                for j in range(i + 1, m - 1 if i == 0 else m):
                    cuts.append((a, hi[kids[j]]))
    return flips, cuts


def _one_experiment(target: Tree, draw: Callable[[], list[int]]) -> int:
    """Demos drawn until the learned model equals `target` (one experiment).

    The learned model is kept as its summary of groups (the generator of
    the common intervals of the demos and their flips, see
    ``templan._intervals``): adding a demo is computing its generator and
    combining it, the O(n) core of :meth:`TEM.add`.  Its tree is built, and
    compared with the target by ``==``, only when every witness of
    :func:`_witnesses` holds, since equality is impossible before.
    """
    from ._intervals import build_tree, combine, demo_flips, demo_generator
    from .compare import trees_equal
    from .orders import count_tree

    first = draw()
    n = len(first)
    where = [0] * n
    for p, leaf in enumerate(first):
        where[leaf] = p
    names = [target.names[leaf] for leaf in first]
    index = {a: i for i, a in enumerate(names)}
    goal = count_tree(target)
    right, left, flips = [n - 1] * n, [0] * n, [False] * max(n - 1, 0)
    need_flips, need_cuts = _witnesses(target, where)
    drawn = 1
    while True:
        if not need_flips and not need_cuts:
            learned = build_tree(names, right, left, flips, index)
            if count_tree(learned) == goal and trees_equal(learned, target):
                return drawn
        plan = draw()
        drawn += 1
        pos = [0] * n
        for p, leaf in enumerate(plan):
            pos[where[leaf]] = p
        demo_right, demo_left = demo_generator(pos)
        right, left, flips = combine((right, left, flips), (demo_right, demo_left, demo_flips(pos)))
        if need_flips:
            need_flips = [b for b in need_flips if not flips[b]]
        if need_cuts:
            need_cuts = [(i, j) for i, j in need_cuts if left[j] <= i and j <= right[i]]


# -- pictures ------------------------------------------------------------------------
def plot_histogram(
    results: Sequence[ExperimentResult],
    path: str,
    *,
    title: str | None = None,
    mark_thesis: bool = False,
) -> None:
    """Save a histogram of one or more results (side by side bars) to `path`.

    Parameters
    ----------
    results : sequence of ExperimentResult
        Each is drawn in its own colour, labelled by its protocol.
    path : str
        Output file; the extension picks the format (``.png``, ``.svg``, ``.pdf``).
    title : str, optional
        Figure title.
    mark_thesis : bool
        Also draw the thesis' mean and median (:data:`THESIS`) as dashed lines.

    Raises
    ------
    ImportError
        If matplotlib is not installed (``pip install "templan[viz]"``).
    ValueError
        If `results` is empty.
    """
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError as err:
        raise ImportError(_VIZ_HINT) from err
    results = list(results)
    if not results:
        raise ValueError("nothing to plot: give at least one result")
    fig = Figure(figsize=(7, 4))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    lo = min(r.min for r in results)
    hi = max(r.max for r in results)
    k = len(results)
    bar = 0.8 / k
    for i, r in enumerate(results):
        freq = r.frequencies()
        xs = list(range(lo, hi + 1))
        ax.bar(
            [x - 0.4 + bar * (i + 0.5) for x in xs],
            [freq.get(x, 0) for x in xs],
            width=bar,
            label=f"{r.protocol}: mean {r.mean:.2f}, median {r.median}, {r.runs} runs",
        )
    if mark_thesis:
        ax.axvline(
            THESIS["mean"],
            color="black",
            linestyle="--",
            linewidth=1,
            label=f"thesis mean {THESIS['mean']}",
        )
        ax.axvline(
            THESIS["median"],
            color="grey",
            linestyle=":",
            linewidth=1,
            label=f"thesis median {THESIS['median']:.0f}",
        )
    ax.set_xlabel("demos needed to relearn the target")
    ax.set_ylabel("experiments")
    ax.legend()
    if title:
        ax.set_title(title)
    fig.tight_layout()
    import io
    import os

    from ._io import write_bytes

    buffer = io.BytesIO()  # rendered first, then written safely (templan._io)
    suffix = os.path.splitext(os.fspath(path))[1][1:].lower()
    fig.savefig(buffer, format=suffix or None)
    write_bytes(path, buffer.getvalue())


# -- command-line helper ------------------------------------------------------------
def command(
    *,
    target_file: str | None = None,
    runs: int = 1000,
    seed: int = 0,
    protocol: str = "lazy",
    plot: str | None = None,
    as_json: bool = False,
) -> str:
    """What ``templan experiment`` prints: the summary and histogram, or JSON.

    Parameters
    ----------
    target_file : str, optional
        A demo file (one demo a line) whose learned model is the target;
        TESTER by default.
    runs, seed, protocol
        As in :func:`run`.
    plot : str, optional
        Also save a histogram picture there (needs the ``viz`` extra).
    as_json : bool
        Return :meth:`ExperimentResult.to_dict` as JSON (indented by 2, as
        every ``--json`` of the command line) instead of text.

    Returns
    -------
    str
        The text to print (no trailing newline).

    Raises
    ------
    DemoError
        If `target_file` holds no or bad demonstrations; the message starts
        with ``FILE:LINE:``.
    OSError
        If `target_file` cannot be read.
    ImportError
        If `plot` is given and matplotlib is missing; checked before running.
    ValueError
        As in :func:`run`.

    Examples
    --------
    >>> import json
    >>> from templan.experiment import command
    >>> data = json.loads(command(runs=3, seed=0, as_json=True))
    >>> data["runs"], data["n_actions"], data["thesis"]["mean"]
    (3, 125, 35.906)
    >>> print(command(runs=3, seed=0).splitlines()[0])
    3 experiments on TESTER (125 actions), protocol lazy, seed 0
    """
    if plot is not None:
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            raise ImportError(_VIZ_HINT) from None
    target = None
    if target_file is not None:
        target = _learn_file(target_file)
    result = run(target, runs=runs, seed=seed, protocol=protocol)
    if plot is not None:
        result.plot(plot, title=f"{result.runs} experiments, {protocol} protocol")
    if as_json:
        return json.dumps(result.to_dict(), indent=2)
    what = "TESTER" if target_file is None else target_file
    return "\n".join(
        [
            f"{result.runs} experiments on {what} ({result.n_actions} actions), "
            f"protocol {protocol}, seed {seed}",
            "",
            result.summary(),
            "",
            result.histogram(),
        ]
    )


def _learn_file(path: str) -> TEM:
    """The model of a demo file; a DemoError names the file and the line."""
    from .errors import DemoError
    from .learn import learn
    from .readers import read_demo_lines

    with open(path, encoding="utf-8") as handle:
        numbered = list(read_demo_lines(handle, path=path))
    if not numbered:
        raise DemoError(f"{path}: no demonstrations in the file")
    try:
        return learn(demo for _, demo in numbered)
    except DemoError as err:
        if err.demo is None or err.demo >= len(numbered):
            raise
        where = f"{path}:{numbered[err.demo][0]}: "
        if err.position is not None:
            where += f"position {err.position}: "
        located = DemoError(where + err.reason, action=err.action, hint=err.hint)
        located.demo, located.position = err.demo, err.position
        raise located from None
