"""templan.interop.networkx: the tree as a DiGraph and back; a domain's precedence graph."""

from __future__ import annotations

import random
import sys

import networkx as nx
import pytest
from hypothesis import given

from templan import TEM, ModelFormatError, TemplanError, learn, parse
from templan._reference import ref_text
from templan.interop.networkx import from_networkx, to_networkx

from strategies import all_models, models


def _check_graph(model: TEM, graph: nx.DiGraph) -> None:
    assert nx.is_arborescence(graph)
    groups = list(model.groups())
    assert graph.number_of_nodes() == len(model.actions) + len(groups)
    root = graph.graph["root"]
    assert graph.in_degree(root) == 0
    for a in model.actions:
        assert graph.nodes[a]["kind"] == "action"
        assert graph.out_degree(a) == 0
    kinds = sorted(graph.nodes[v]["kind"] for v in graph if not isinstance(v, str))
    assert kinds == sorted(g.kind for g in groups)
    for v in graph:
        indexes = [graph.edges[v, c]["index"] for c in graph.successors(v)]
        assert indexes == list(range(len(indexes)))


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5])
def test_round_trip_every_small_model(n: int) -> None:
    for nested in all_models(n):
        model = parse(ref_text(nested))
        graph = to_networkx(model)
        _check_graph(model, graph)
        back = from_networkx(graph)
        assert back == model and str(back) == str(model)
        back._check()


@given(models(max_actions=12))
def test_round_trip_random_models(nested: object) -> None:
    model = parse(ref_text(nested))
    graph = to_networkx(model)
    _check_graph(model, graph)
    assert from_networkx(graph) == model


def test_round_trip_tester(tester_demos: list[list[str]]) -> None:
    model = learn(tester_demos)
    graph = to_networkx(model)
    _check_graph(model, graph)
    assert from_networkx(graph) == model
    # The preorder keys: the root is 0 and parents come before children.
    assert graph.graph["root"] == 0
    assert all(u < v for u, v in graph.edges if isinstance(v, int))


def test_tree_structure_matches_the_model() -> None:
    model = parse("<[a b <c d>] {e f}>")
    graph = to_networkx(model)
    assert dict(graph.nodes(data="kind")) == {
        0: "s",
        1: "u",
        2: "s",
        3: "r",
        "a": "action",
        "b": "action",
        "c": "action",
        "d": "action",
        "e": "action",
        "f": "action",
    }
    assert list(graph.successors(1)) == ["a", "b", 2]
    assert list(nx.dfs_preorder_nodes(graph, 0)) == [0, 1, "a", "b", 2, "c", "d", 3, "e", "f"]
    # leaves under a group = the group's actions
    assert sorted(a for a in nx.descendants(graph, 1) if isinstance(a, str)) == list("abcd")


def test_from_graphs_built_by_hand() -> None:
    g = nx.DiGraph()
    g.add_node("task", kind="s")
    g.add_node("setup", kind="u")
    g.add_edge("task", "serve", index=1)  # inserted first, ordered by index
    g.add_edge("task", "setup", index=0)
    g.add_edges_from([("setup", "plate"), ("setup", "cup"), ("setup", "spoon")])
    model = from_networkx(g)
    assert str(model) == "<[plate cup spoon] serve>"
    # relabelled group keys and a reordered u-group give an equal model
    h = nx.relabel_nodes(to_networkx(model), {0: "top", 1: "table"})
    assert from_networkx(h) == model
    k = nx.DiGraph()
    k.add_node(0, kind="s")
    k.add_node(1, kind="u")
    k.add_edges_from([(0, 1), (0, "serve"), (1, "spoon"), (1, "plate"), (1, "cup")])
    assert from_networkx(k) == model
    # without index attributes, successor order counts: an s-group cares
    k2 = nx.DiGraph()
    k2.add_node(0, kind="s")
    k2.add_edges_from([(0, "serve"), (0, 1)])
    k2.add_node(1, kind="u")
    k2.add_edges_from([(1, "spoon"), (1, "plate"), (1, "cup")])
    assert from_networkx(k2) != model


def test_from_networkx_normalises() -> None:
    g = nx.DiGraph()
    g.add_node(0, kind="s")
    g.add_node(1, kind="s")
    g.add_node(2, kind="u")
    g.add_edges_from([(0, "a"), (0, 1), (1, "b"), (1, 2), (2, "c"), (2, "d")])
    assert str(from_networkx(g)) == "<a b {c d}>"


def test_single_action() -> None:
    model = parse("only")
    graph = to_networkx(model)
    assert list(graph.nodes(data="kind")) == [("only", "action")]
    assert graph.graph["root"] == "only"
    assert from_networkx(graph) == model


def _graph(edges: list[tuple[object, object]], kinds: dict[object, str]) -> nx.DiGraph:
    g = nx.DiGraph()
    g.add_edges_from(edges)
    for v, k in kinds.items():
        g.nodes[v]["kind"] = k
    return g


@pytest.mark.parametrize(
    ("graph", "message"),
    [
        (nx.Graph([(0, "a"), (0, "b")]), "must be directed"),
        (nx.DiGraph(), "no nodes"),
        (_graph([(0, "a"), (0, "b"), (1, "c"), (1, "d")], {0: "s", 1: "s"}), "this graph has 2"),
        (_graph([(0, 1), (1, 0)], {0: "s", 1: "s"}), "it has a cycle"),
        (_graph([(0, "a"), (0, "b"), (1, "a")], {0: "s", 1: "s"}), "'a' has 2 parents"),
        (_graph([(0, "a"), (0, "b"), (1, 2), (2, 1)], {0: "s"}), "2 nodes are not reachable"),
        (_graph([(0, "a"), (0, "b")], {0: "x"}), "node 0 has kind 'x'"),
        (_graph([(0, "a"), (0, "b")], {}), "node 0 has kind None"),
        (_graph([(0, "a"), (0, 1)], {0: "s", 1: "u"}), "node 1 is a u-group with no children"),
        (_graph([(0, "a"), (0, 1), (1, "b")], {0: "s", 1: "u"}), "group 1 has one child"),
        (_graph([(0, "a"), (0, 7)], {0: "s"}), "leaf 7 is not a valid action name"),
        (_graph([(0, "a"), (0, "b c")], {0: "s"}), "leaf 'b c' is not a valid"),
        (_graph([(0, "a"), (0, "")], {0: "s"}), "leaf '' is not a valid"),
    ],
)
def test_malformed_graphs(graph: nx.DiGraph, message: str) -> None:
    with pytest.raises(ModelFormatError, match=message):
        from_networkx(graph)


def test_cycle_below_the_root_is_reported() -> None:
    g = _graph([(0, "a"), (0, 1), (1, 2), (2, 1), (1, "b")], {0: "s", 1: "u", 2: "u"})
    with pytest.raises(ModelFormatError, match=r"2 parents|not reachable"):
        from_networkx(g)


def test_empty_model() -> None:
    with pytest.raises(TemplanError, match="empty"):
        to_networkx(TEM())


def test_deep_chain(deep: int) -> None:
    from test_deep import chain_text

    N = deep
    assert sys.getrecursionlimit() * 10 <= N
    chain = parse(chain_text(N))
    graph = to_networkx(chain)
    assert graph.number_of_nodes() == 2 * N - 1
    back = from_networkx(graph)
    assert back == chain and chain.accepts(back.sample(random.Random(0)))


# -- a domain's precedence graph -----------------------------------------------------------


def test_precedence_graph_of_a_domain() -> None:
    from templan.domain import Domain
    from templan.interop.networkx import precedence_graph

    domain = Domain.from_dict(
        {
            "name": "tea",
            "actions": {
                "kettle": {},
                "boil": {"after": ["kettle"]},
                "cup": {},
                "pour": {"after": ["boil", "cup"]},
                "milk": {},
            },
            "model": "[<kettle boil> cup pour milk]",
        }
    )
    graph = precedence_graph(domain)
    assert list(graph.nodes) == ["kettle", "boil", "cup", "pour", "milk"]
    assert set(graph.edges) == set(domain.precedences)
    assert set(graph.edges) == {("kettle", "boil"), ("boil", "pour"), ("cup", "pour")}
    assert graph.graph["name"] == "tea" and nx.is_directed_acyclic_graph(graph)
    # every valid plan is a topological order of the graph
    plans = list(domain.plans())
    assert plans
    for plan in plans:
        position = {a: i for i, a in enumerate(plan)}
        assert all(position[a] < position[b] for a, b in graph.edges)
    assert nx.has_path(graph, "kettle", "pour") and not nx.has_path(graph, "milk", "pour")


def test_precedence_graph_shows_a_cycle() -> None:
    from templan.domain import Domain
    from templan.interop.networkx import precedence_graph

    domain = Domain.from_dict(
        {"actions": {"a": {"after": ["c"]}, "b": {"after": ["a"]}, "c": {"after": ["b"]}}}
    )
    graph = precedence_graph(domain)
    assert sorted(nx.find_cycle(graph)) == [("a", "b"), ("b", "c"), ("c", "a")]
    assert domain.count() == 0


def test_interop_import_is_light() -> None:
    """`import templan.interop` (and its names) loads no toolkit until a function runs."""
    import subprocess

    code = (
        "import sys, templan.interop, templan.interop.pm4py, templan.interop.py_trees, "
        "templan.interop.unified_planning, templan.interop.networkx, templan.constraints; "
        "heavy = {'networkx', 'pm4py', 'pandas', 'unified_planning', 'py_trees', 'up_pyperplan'};"
        " print(sorted(heavy & set(sys.modules)))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
    import templan.interop as interop

    assert interop.to_networkx is to_networkx
    assert set(interop.__all__) <= set(dir(interop))
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        interop.nope
