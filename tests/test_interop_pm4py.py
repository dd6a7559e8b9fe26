"""templan.interop.pm4py, checked with pm4py's own conformance checking (alignments)."""

from __future__ import annotations

import itertools
import random
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from templan import TEM, DemoError, TemplanError, learn, parse
from templan._reference import ref_text

from strategies import all_models, models, random_model

# pm4py's alignments build numpy matrices (a numpy PendingDeprecationWarning, which the suite
# turns into an error and pm4py's soundness check then swallows as "not sound").
pytestmark = pytest.mark.filterwarnings("ignore:the matrix subclass:PendingDeprecationWarning")


@pytest.fixture
def pm4py(monkeypatch: pytest.MonkeyPatch) -> Any:
    module = pytest.importorskip("pm4py", reason='pm4py comes with pip install "templan[interop]"')
    import pm4py.util.constants

    monkeypatch.setattr(pm4py.util.constants, "SHOW_PROGRESS_BAR", False)
    return module


def _fitness_by_trace(pm4py: Any, tree: Any, plans: Sequence[Sequence[str]]) -> dict[tuple, float]:
    """pm4py's alignment fitness of every plan on the Petri net of `tree`."""
    from templan.interop.pm4py import to_event_log

    net, im, fm = pm4py.convert_to_petri_net(tree)
    log = to_event_log(plans)
    result = {}
    for al in pm4py.conformance_diagnostics_alignments(log, net, im, fm):
        trace = tuple(move[0] for move in al["alignment"] if move[0] != ">>")
        result[trace] = al["fitness"]
    assert set(result) == {tuple(p) for p in plans}
    return result


def _log_fitness(pm4py: Any, tree: Any, plans: Sequence[Sequence[str]]) -> dict[str, float]:
    from templan.interop.pm4py import to_event_log

    net, im, fm = pm4py.convert_to_petri_net(tree)
    return pm4py.fitness_alignments(to_event_log(plans), net, im, fm)


def test_demos_fit_perfectly_and_rejected_plans_do_not(pm4py: Any) -> None:
    from templan.interop.pm4py import to_process_tree

    demos = [
        plan.split()
        for plan in (
            "a b c d e f g h i j k l",
            "b d a c e f g k l j i h",
            "k l j i h a b d c e f g",
        )
    ]
    model = learn(demos)
    tree = to_process_tree(model)
    fitness = _log_fitness(pm4py, tree, demos)
    assert fitness["averageFitness"] == 1.0 and fitness["percFitTraces"] == 100.0
    rejected = [
        plan.split()
        for plan in (
            "a b c d e f g h i k j l",  # <k l> in {h i j <k l>} broken
            "a b e c d f g h i j k l",  # [a b c d] split apart
            "a b c d e f g l k j i h",  # {h i j <k l>} reversed, but <k l> too
        )
    ]
    for plan in rejected:
        assert not model.accepts(plan)
    by_trace = _fitness_by_trace(pm4py, tree, rejected)
    assert all(f < 1.0 for f in by_trace.values()), by_trace
    assert _log_fitness(pm4py, tree, rejected)["percFitTraces"] == 0.0


def test_tester_demos_fit(pm4py: Any, tester_demos: list[list[str]]) -> None:
    """TESTER (125 actions): the demos and sampled plans fit perfectly.

    (Aligning a trace that does not fit TESTER's net takes pm4py half a minute, so the
    rejections are checked on the smaller models above and below.)
    """
    from templan.interop.pm4py import to_process_tree

    model = learn(tester_demos)
    tree = to_process_tree(model)
    plans = [*tester_demos, model.sample(random.Random(5))]
    fitness = _log_fitness(pm4py, tree, plans)
    assert fitness["averageFitness"] == 1.0 and fitness["percFitTraces"] == 100.0


def _small_models() -> Iterator[str]:
    for n in (2, 3):
        for nested in all_models(n):
            yield ref_text(nested)
    yield from ("[a b c d]", "[a {b c} d]", "{a b c d}", "<{a b} [c d e]>", "[<a b> c {d e}]")
    rng = random.Random(11)
    for n in (4, 4, 5, 5):
        yield ref_text(random_model(rng, n))


def test_the_process_tree_accepts_exactly_the_models_plans(pm4py: Any) -> None:
    """Every permutation fits the exported tree iff the model accepts it."""
    from templan.interop.pm4py import to_process_tree

    rng = random.Random(3)
    for text in _small_models():
        model = parse(text)
        perms = list(itertools.permutations(model.actions))
        if len(perms) > 30:  # all plans, and 30 random permutations
            perms = sorted(set(model.plans()) | set(rng.sample(perms, 30)))
        fitness = _fitness_by_trace(pm4py, to_process_tree(model), perms)
        for plan in perms:
            assert (fitness[plan] == 1.0) == model.accepts(plan), (text, plan)


def test_interleaving_is_the_u_group_and_parallel_is_not(pm4py: Any) -> None:
    """pm4py's <> keeps each child contiguous; + would let them overlap."""
    from pm4py.objects.process_tree.obj import Operator

    from templan.interop.pm4py import to_process_tree

    model = parse("[<a b> c d]")
    tree = to_process_tree(model)
    assert tree.operator == Operator.INTERLEAVING
    split = ["a", "c", "b", "d"]
    assert not model.accepts(split)
    assert _fitness_by_trace(pm4py, tree, [split])[tuple(split)] < 1.0
    tree.operator = Operator.PARALLEL  # what a u-group is not
    assert _fitness_by_trace(pm4py, tree, [split])[tuple(split)] == 1.0


def test_process_tree_shapes(pm4py: Any) -> None:
    from templan.interop.pm4py import to_process_tree

    leaf = to_process_tree(parse("only"))
    assert leaf.label == "only" and leaf.operator is None and not leaf.children
    tree = to_process_tree(parse("{a <b c> d}"))
    assert str(tree) == "X( ->( 'a', ->( 'b', 'c' ), 'd' ), ->( 'd', ->( 'b', 'c' ), 'a' ) )"
    # the two copies are separate nodes with the right parents
    forward, backward = tree.children
    assert forward.parent is tree and backward.parent is tree
    assert forward.children[1] is not backward.children[1]
    assert all(c.parent is backward for c in backward.children)
    assert all(c.parent is backward.children[1] for c in backward.children[1].children)
    with pytest.raises(TemplanError, match="empty"):
        to_process_tree(TEM())


def test_deep_chain_builds_without_recursion(pm4py: Any, deep: int) -> None:
    from test_deep import chain_text

    from templan.interop.pm4py import to_process_tree

    N = deep
    assert sys.getrecursionlimit() * 10 <= N
    tree = to_process_tree(parse(chain_text(N)))
    depth, node = 0, tree
    while node.children:
        assert len(node.children) == 2 and node.children[0].label == f"a{depth}"
        node = node.children[1]
        depth += 1
    assert depth == N - 1 and node.label == f"a{N - 1}"


# -- event logs ---------------------------------------------------------------------------


def test_from_event_log_round_trip(pm4py: Any, tester_demos: list[list[str]]) -> None:
    from templan.interop.pm4py import from_event_log, to_event_log

    model = learn(tester_demos)
    frame = to_event_log(tester_demos, case_prefix="demo-")
    assert from_event_log(frame) == model
    assert list(frame["case:concept:name"].unique()) == ["demo-0", "demo-1", "demo-2"]
    log = pm4py.convert_to_event_log(frame)
    assert from_event_log(log) == model
    # a log discovered elsewhere: pm4py's own play-out of the exported tree
    from templan.interop.pm4py import to_process_tree

    played = pm4py.play_out(to_process_tree(parse("<[a b <c d>] {e f}>")))
    learned = from_event_log(played)
    assert all(parse("<[a b <c d>] {e f}>").accepts(p) for p in _traces(played))
    assert learned.count() <= 12


def _traces(log: Any) -> list[list[str]]:
    return [[e["concept:name"] for e in trace] for trace in log]


def test_from_event_log_orders_by_timestamp_then_rows() -> None:
    pd = pytest.importorskip("pandas", reason='pandas comes with pip install "templan[interop]"')
    from templan.interop.pm4py import from_event_log

    frame = pd.DataFrame(
        {
            "case:concept:name": ["x", "y", "x", "y", "x", "y"],
            "concept:name": ["c", "a", "b", "b", "a", "c"],
            "time:timestamp": pd.to_datetime([3, 1, 2, 2, 1, 3], unit="s"),
        }
    )
    assert str(from_event_log(frame)) == "<a b c>"
    untimed = frame.drop(columns=["time:timestamp"])
    assert str(from_event_log(untimed)) == "{c b a}"
    renamed = untimed.rename(columns={"case:concept:name": "case", "concept:name": "step"})
    assert from_event_log(renamed, case_id_key="case", activity_key="step") == parse("{a b c}")


def test_from_event_log_errors() -> None:
    pd = pytest.importorskip("pandas", reason='pandas comes with pip install "templan[interop]"')
    from templan.interop.pm4py import from_event_log

    frame = pd.DataFrame(
        {"case:concept:name": ["x", "x", "y", "y", "y"], "concept:name": list("abaab")}
    )
    expected = r"demo 2, position 1: repeated action 'a' \(first at .*\) \(case 'y'\)"
    with pytest.raises(DemoError, match=expected):
        from_event_log(frame)
    with pytest.raises(KeyError, match="no column 'activity'"):
        from_event_log(frame, activity_key="activity")
    with pytest.raises(KeyError, match="trace 1, event 1 has no 'concept:name'"):
        from_event_log([[{"concept:name": "a"}, {"name": "b"}]])
    with pytest.raises(TypeError, match="not int"):
        from_event_log(3)
    with pytest.raises(DemoError):
        from_event_log([])
    assert str(from_event_log([[{"concept:name": "a"}, {"concept:name": "b"}]])) == "<a b>"


def test_to_event_log_rejects_a_bare_string(pm4py: Any) -> None:
    from templan.interop.pm4py import to_event_log

    with pytest.raises(DemoError, match="bare string"):
        to_event_log(["a b c"])


def test_missing_extra_gives_a_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    from templan.interop import pm4py as module

    for name in [m for m in sys.modules if m == "pm4py" or m.startswith("pm4py.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "pm4py", None)
    with pytest.raises(ImportError, match=r'pip install "templan\[interop\]"'):
        module.to_process_tree(parse("<a b>"))
    with pytest.raises(ImportError, match=r"to_event_log\(\) needs the 'pm4py' package"):
        module.to_event_log([["a", "b"]])
    with pytest.raises(ImportError, match=r"to_petri_net\(\) needs the 'pm4py.objects"):
        module.to_petri_net(parse("<a b>"))


# -- Petri nets that token-based replay reads exactly ------------------------------------


def _net_language(net: Any, im: Any, fm: Any) -> set[tuple[str, ...]]:
    """Every visible trace from `im` to exactly `fm`, by a search of the reachability graph.

    Also checks what the docs promise: the net is safe, every marking but `fm` enables
    some transition, `fm` enables none, and every transition fires in some run.
    """
    pre = {t: frozenset(a.source for a in t.in_arcs) for t in net.transitions}
    post = {t: frozenset(a.target for a in t.out_arcs) for t in net.transitions}
    assert all(count == 1 for count in im.values()) and all(c == 1 for c in fm.values())
    final = frozenset(fm)
    traces: set[tuple[str, ...]] = set()
    fired: set[Any] = set()
    seen: set[tuple[frozenset[Any], tuple[str, ...]]] = set()
    stack = [(frozenset(im), ())]
    while stack:
        state = stack.pop()
        if state in seen:
            continue
        seen.add(state)
        marking, trace = state
        enabled = [t for t in net.transitions if pre[t] <= marking]
        if marking == final:
            assert not enabled, "the final marking enables a transition"
            traces.add(trace)
        assert enabled or marking == final, f"dead marking after {trace}"
        for t in enabled:
            rest = marking - pre[t]
            assert not rest & post[t], f"{t.name} puts a second token in a place"
            fired.add(t)
            stack.append((rest | post[t], (*trace, t.label) if t.label else trace))
    assert fired == set(net.transitions), "a transition never fires"
    return traces


def _replay(pm4py: Any, net: Any, im: Any, fm: Any, plans: Any) -> dict[tuple, float]:
    """pm4py's token-based replay fitness of every plan."""
    from templan.interop.pm4py import to_event_log

    plans = {tuple(p) for p in plans}
    result = {}
    for r in pm4py.conformance_diagnostics_token_based_replay(to_event_log(plans), net, im, fm):
        # the replay fires every event's transition (adding missing tokens if it must)
        trace = tuple(t.label for t in r["activated_transitions"] if t.label is not None)
        result[trace] = r["trace_fitness"]
    assert set(result) == plans
    return result


def _random_models(count: int, seed: int) -> Iterator[TEM]:
    """Random models of 6 to 60 actions, of every shape `random_tem` makes."""
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
    from random_models import random_tem

    rng = random.Random(seed)
    for _ in range(count):
        yield random_tem(
            rng.randint(6, 60),
            rng=random.Random(rng.random()),
            fanout=(2, rng.randint(3, 8)),
            split=rng.choice(["random", "even", "chain"]),
            kinds=rng.choice(["sru", "ru", "r", "u"]),
        )


def test_petri_net_plays_exactly_the_plans(pm4py: Any) -> None:
    """Every model of up to five actions and random ones up to seven (the reachability graph)."""
    from templan.interop.pm4py import to_petri_net

    rng = random.Random(8)
    texts = [ref_text(m) for n in range(1, 6) for m in all_models(n)]
    texts += [ref_text(random_model(rng, rng.randint(6, 7))) for _ in range(30)]
    for text in texts:
        model = parse(text)
        net, im, fm = to_petri_net(model)
        labels = [t.label for t in net.transitions if t.label is not None]
        assert sorted(labels) == sorted(model.actions), text  # each action once
        assert _net_language(net, im, fm) == set(model.plans()), text


def test_pm4py_playout_plays_exactly_the_plans(pm4py: Any) -> None:
    """Precision by pm4py's own exhaustive playout."""
    from pm4py.algo.simulation.playout.petri_net import algorithm as playout

    from templan.interop.pm4py import to_petri_net

    for text in ("[{a2 a1} a0 {a4 {a3 a5}}]", "{a [b c d] <e f> g}", "[a {b c d} <e [f g]>]"):
        model = parse(text)
        net, im, fm = to_petri_net(model)
        log = playout.apply(
            net,
            im,
            fm,
            variant=playout.Variants.EXTENSIVE,
            parameters={"maxTraceLength": len(model.actions)},
        )
        assert set(map(tuple, _traces(log))) == set(model.plans()), text


def test_token_replay_fits_exactly_the_plans(pm4py: Any) -> None:
    """Every permutation of every model of up to four actions: fitness 1.0 iff a plan."""
    from templan.interop.pm4py import to_petri_net

    for n in range(1, 5):
        for nested in all_models(n):
            model = parse(ref_text(nested))
            perms = list(itertools.permutations(model.actions))
            fitness = _replay(pm4py, *to_petri_net(model), perms)
            for plan in perms:
                assert (fitness[plan] == 1.0) == model.accepts(plan), (str(model), plan)


def test_alignments_and_precision_on_the_petri_net(pm4py: Any) -> None:
    """Alignments fit exactly the plans; ETC precision of the log of all plans is 1.0."""
    from templan.interop.pm4py import to_event_log, to_petri_net

    rng = random.Random(9)
    for text in ("{a b c d}", "[a {b c d} <e f>]", "<{a [b c d] e} f>"):
        model = parse(text)
        net, im, fm = to_petri_net(model)
        perms = list(itertools.permutations(model.actions))
        traces = sorted(set(model.plans()) | set(rng.sample(perms, 12)))
        aligned = pm4py.conformance_diagnostics_alignments(to_event_log(traces), net, im, fm)
        for al in aligned:
            trace = tuple(move[0] for move in al["alignment"] if move[0] != ">>")
            assert (al["fitness"] == 1.0) == model.accepts(trace), (text, trace)
        log = to_event_log(model.plans())
        assert pm4py.precision_token_based_replay(log, net, im, fm) == 1.0, text


@pytest.mark.parametrize(
    "text", ["{a b c d}", "{a <b c> d}", "{a [b c d] e}", "[{a2 a1} a0 {a4 {a3 a5}}]"]
)
def test_token_replay_fits_where_the_process_tree_falls_short(pm4py: Any, text: str) -> None:
    """Models whose process-tree net token replay scores below 1.0 on some valid plans.

    (By how much, and on which plans, varies from run to run with the random names pm4py
    gives the tree's transitions: benchmarks/bench_petri.py measures it.)
    """
    from templan.interop.pm4py import to_petri_net

    model = parse(text)
    assert set(_replay(pm4py, *to_petri_net(model), model.plans()).values()) == {1.0}


@settings(max_examples=25)
@given(model=models(min_actions=5, max_actions=9), seed=st.integers(0, 2**32 - 1))
def test_token_replay_fits_sampled_plans(model: object, seed: int) -> None:
    pm4py = pytest.importorskip("pm4py")
    from templan.interop.pm4py import to_petri_net

    tem = parse(ref_text(model))
    rng = random.Random(seed)
    plans = [tem.sample(rng) for _ in range(8)]
    assert set(_replay(pm4py, *to_petri_net(tem), plans).values()) == {1.0}


def test_token_replay_fits_random_models(pm4py: Any) -> None:
    from templan.interop.pm4py import to_petri_net

    rng = random.Random(4)
    for model in _random_models(10, seed=20):
        plans = [model.sample(rng) for _ in range(6)]
        assert set(_replay(pm4py, *to_petri_net(model), plans).values()) == {1.0}, str(model)


def test_token_replay_fits_every_plan_of_five_actions_and_more_random_models(
    pm4py: Any, runslow: bool
) -> None:
    """Every model of 5 actions (every tenth by default) and random models."""
    from templan.interop.pm4py import to_petri_net

    for nested in all_models(5)[:: 1 if runslow else 10]:
        model = parse(ref_text(nested))
        assert set(_replay(pm4py, *to_petri_net(model), model.plans()).values()) == {1.0}
    rng = random.Random(5)
    for model in _random_models(100 if runslow else 15, seed=21):
        plans = [model.sample(rng) for _ in range(20)]
        assert set(_replay(pm4py, *to_petri_net(model), plans).values()) == {1.0}, str(model)


def test_token_replay_fits_tester(pm4py: Any, tester_demos: list[list[str]]) -> None:
    """TESTER (125 actions): demos and sampled plans, token replay and alignments."""
    from templan.interop.pm4py import to_event_log, to_petri_net

    model = learn(tester_demos)
    net, im, fm = to_petri_net(model)
    rng = random.Random(6)
    plans = [*tester_demos, *(model.sample(rng) for _ in range(3))]
    assert set(_replay(pm4py, net, im, fm, plans).values()) == {1.0}
    aligned = pm4py.conformance_diagnostics_alignments(to_event_log(plans[2:4]), net, im, fm)
    assert [a["fitness"] for a in aligned] == [1.0, 1.0]


def test_token_replay_fits_the_shipped_domains(pm4py: Any) -> None:
    from templan import load_domain
    from templan.interop.pm4py import to_petri_net

    folders = sorted((Path(__file__).resolve().parent.parent / "domains").glob("*/domain.yaml"))
    assert len(folders) >= 5
    for path in folders:
        domain = load_domain(path)
        rng = random.Random(7)
        plans = [domain.model.sample(rng) for _ in range(10)] + [domain.sample(rng)]
        fitness = _replay(pm4py, *to_petri_net(domain.model), plans)
        assert set(fitness.values()) == {1.0}, path.parent.name


def test_token_replay_follows_silent_paths_through_forty_groups(pm4py: Any) -> None:
    """A plan that starts 39 nested groups at once, and one that ends them all at once."""
    from test_deep import chain_text

    from templan.interop.pm4py import to_petri_net

    model = parse(chain_text(40))  # {a0 {a1 ... {a38 a39}}}
    inside_out = ["a38", "a39", *(f"a{i}" for i in reversed(range(38)))]
    outside_in = [f"a{i}" for i in range(40)]
    assert model.accepts(inside_out) and model.accepts(outside_in)
    fitness = _replay(pm4py, *to_petri_net(model), [inside_out, outside_in])
    assert set(fitness.values()) == {1.0}


def test_petri_net_shapes(pm4py: Any) -> None:
    from templan.interop.pm4py import to_petri_net

    def silent(text: str) -> list[str]:
        net, _, _ = to_petri_net(parse(text))
        return sorted(t.name for t in net.transitions if t.label is None)

    assert silent("<a b c>") == []  # an s-group of actions needs no routing
    assert silent("[a b c]") == ["g0.end", "g0.start"]
    # a start, one silent transition from the first u-group's done places to the
    # second's todo places, an end
    assert silent("<[a b c] [d e f]>") == ["g1.end", "g1.start", "g2.end"]
    assert silent("<a [b c d] e>") == []  # the actions beside take and give the places
    net, im, fm = to_petri_net(parse("only"))
    (t,) = net.transitions
    assert t.label == "only" and [p.name for p in im] == ["source"]
    assert [p.name for p in fm] == ["sink"]
    net, im, fm = to_petri_net(parse("{a b}"))  # a two-child r-group is a u-group
    assert sorted(p.name for p in im) == ["g0.mutex", "source"]
    assert sorted(p.name for p in fm) == ["g0.mutex", "sink"]
    # an action may be named like a silent transition: names stay unique
    net, _, _ = to_petri_net(parse("[g0.start g0.end x]"))
    assert len({t.name for t in net.transitions}) == len(net.transitions) == 5
    with pytest.raises(TemplanError, match="empty"):
        to_petri_net(TEM())


def test_petri_net_of_a_deep_chain_builds_without_recursion(pm4py: Any, deep: int) -> None:
    """10,000 nested groups (100,000 with --runslow): far past the recursion limit."""
    from test_deep import chain_text

    from templan.interop.pm4py import to_petri_net

    assert sys.getrecursionlimit() < deep
    net, im, fm = to_petri_net(parse(chain_text(deep)))
    assert sum(1 for t in net.transitions if t.label is not None) == deep
    assert len(im) == len(fm) == deep  # source or sink, and one mutex per group
