"""templan.draw: SVG, DOT, Mermaid and terminal trees of models and domains."""

from __future__ import annotations

import math
import random
import re
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_deep import chain_text

import templan
import templan.draw
from templan import TEM, TemplanError, UnknownActionError, learn, parse
from templan._reference import ref_text
from templan.draw import draw, to_dot, to_mermaid, to_svg, to_tree_text
from templan.draw.layout import WIDTH, abbreviate, clip_label, layout, text_width
from templan.explain import diff

from strategies import all_model_texts, models, random_model

DATA = Path(__file__).resolve().parent / "data"
SVG_NS = "{http://www.w3.org/2000/svg}"

SERIES1 = ["abcdefghijkl", "bdacefgkljih", "kljihabdcefg"]
SERIES2 = ["abcdefghjkl", "hjkldefgbac", "ljkhdefgbca"]


def series1() -> TEM:
    return learn([list(d) for d in SERIES1])


def series2() -> TEM:
    return learn([list(d) for d in SERIES2])


def example1() -> tuple[TEM, TEM]:
    before = parse("<{abcde}[fgh]{<ijkl>mno}>", compact=True)
    after = before.copy()
    after.add(list("onklmjifhagebcd"))  # ERRATA 1: the demo the walkthrough uses
    return before, after


def odd_names() -> TEM:
    """Names that need escaping in XML, DOT and Mermaid (a control character cannot be a
    name: the title shows that one)."""
    return learn(
        [["a\u0301", "x&y", "q\"'", "é;#", "b\\n"], ["x&y", "a\u0301", "é;#", "q\"'", "b\\n"]]
    )


class FakeDomain:
    """Duck-typed domain: a model and (before, after) precedence pairs."""

    def __init__(self, model: TEM, precedences: list[tuple[str, str]]):
        self.model = model
        self.precedences = precedences


TEA = """
name: tea
actions:
  boil: {}
  cup: {}
  pour: {after: [boil, cup]}
  milk: {after: [pour]}
model: "[boil cup {pour milk}]"
"""


def tea_domain() -> object:
    from templan.domain import load_domain

    return load_domain(TEA)


# -- SVG structure -------------------------------------------------------------


def svg_nodes(svg: str) -> tuple[list[ET.Element], list[ET.Element]]:
    """Parse `svg` (must be well-formed) and return its group and action elements."""
    root = ET.fromstring(svg.encode("utf-8"))
    assert root.tag == SVG_NS + "svg"
    groups, actions = [], []
    for g in root.iter(SVG_NS + "g"):
        classes = g.get("class", "").split()
        if "group" in classes:
            groups.append(g)
        elif "action" in classes:
            actions.append(g)
    return groups, actions


def visible(name: str) -> str:
    """`name` as an SVG shows it: control characters XML cannot hold as ``\\xNN``."""
    return re.sub("[\x00-\x08\x0b\x0c\x0e-\x1f]", lambda m: f"\\x{ord(m.group()):02x}", name)


def box_of(element: ET.Element) -> tuple[float, float, float, float]:
    """``(left, top, right, bottom)`` of the box of a group or action element."""
    for rect in element.findall(SVG_NS + "rect"):
        if rect.get("class") == "box":
            x, y = float(rect.get("x", 0)), float(rect.get("y", 0))
            return x, y, x + float(rect.get("width", 0)), y + float(rect.get("height", 0))
    raise AssertionError("no box")


def fact_boxes(
    element: ET.Element, font_size: float = 12
) -> list[tuple[float, float, float, float]]:
    """Rough boxes of the fact lines under an action (text centred on x, baseline y)."""
    out = []
    for text in element.iter(SVG_NS + "text"):
        if "fact" in text.get("class", "").split():
            x, y = float(text.get("x", 0)), float(text.get("y", 0))
            half = text_width(text.text or "", 0.8 * font_size) / 2
            out.append((x - half, y - 0.6 * font_size, x + half, y + 0.15 * font_size))
    return out


def overlapping(boxes: list[tuple[float, float, float, float]]) -> list[tuple[int, int]]:
    """Pairs of boxes that overlap (a sweep over x; touching is not overlapping)."""
    order = sorted(range(len(boxes)), key=lambda i: boxes[i][0])
    found = []
    active: list[int] = []
    for i in order:
        left, top, right, bottom = boxes[i]
        active = [j for j in active if boxes[j][2] > left + 0.01]
        for j in active:
            if boxes[j][1] < bottom - 0.01 and top < boxes[j][3] - 0.01:
                found.append((j, i))
        active.append(i)
    return found


def check_svg(model: TEM, svg: str) -> None:
    """The picture has one element per node, readable and in reading order.

    Checked on the SVG text alone: every box and fact line inside the
    canvas, no two overlapping, the actions in canonical order when read
    like text (left to right, then lower), labels distinct and each fitting
    its box.
    """
    groups, actions = svg_nodes(svg)
    model_groups = list(model.groups())
    assert len(groups) == len(model_groups)
    assert len(actions) == len(model.actions)
    ids = [g.get("id") for g in groups + actions]
    assert len(set(ids)) == len(ids)
    # Each element is labelled with what it is: the kind, or the exact name.
    assert sorted(g.get("class", "").split()[1] for g in groups) == sorted(
        node.kind for node in model_groups
    )
    titles = [a.find(SVG_NS + "title").text for a in actions]  # type: ignore[union-attr]
    assert titles == [visible(a) for a in model.actions]
    canvas_w, canvas_h = svg_size(svg)
    offset = float(re.search(r'class="tree" transform="translate\(0,([0-9.]+)\)"', svg)[1])  # type: ignore[index]
    boxes = [box_of(g) for g in groups + actions]
    for a in actions:
        boxes.extend(fact_boxes(a))
    for left, top, right, bottom in boxes:
        assert left >= 0 and right <= canvas_w + 0.01
        assert top + offset >= 0 and bottom + offset <= canvas_h + 0.01
    assert overlapping(boxes) == []
    leaves = [box_of(a) for a in actions]
    for a, b in zip(leaves, leaves[1:]):
        assert b[1] > a[1] or (b[1] == a[1] and a[2] <= b[0]), (a, b)
    labels = [a.find(SVG_NS + "text").text or "" for a in actions]  # type: ignore[union-attr]
    assert len(set(labels)) == len(labels)
    for label, (left, _, right, _) in zip(labels, leaves):
        assert text_width(label, 12) < right - left


CASES = {
    "series1": series1,
    "series2": series2,
    "example1_before": lambda: example1()[0],
    "example1_after": lambda: example1()[1],
    "one_action": lambda: parse("solo"),
    "odd_names": odd_names,
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_svg_is_well_formed_with_one_element_per_node(name: str) -> None:
    model = CASES[name]()
    check_svg(model, to_svg(model))


def test_svg_of_every_model_up_to_four_actions() -> None:
    for text in all_model_texts(4):
        model = parse(text)
        check_svg(model, to_svg(model, legend=False))


@given(models(max_actions=9))
@settings(max_examples=60)
def test_svg_of_random_models(shape: object) -> None:
    model = parse(ref_text(shape))
    check_svg(model, to_svg(model))


def test_tester_svg_is_readable(tester_demos: list[list[str]]) -> None:
    """125 actions: well-formed, within the default width, no overlaps, text at 12 px."""
    model = learn(tester_demos)
    svg = to_svg(model, title="TESTER")
    check_svg(model, svg)
    assert 'font-size="12"' in svg
    assert svg_size(svg)[0] <= WIDTH
    lay = layout(model._tree, width=WIDTH)
    assert lay.lines, "TESTER is too wide for one row at 960 px"
    # Every label fits its box (the width estimate is generous).
    for i, name in enumerate(model.actions):
        assert text_width(name, 12) < lay.w[i]


def test_svg_order_marks_and_legend() -> None:
    svg = to_svg(series1())
    # One path of order marks per s- and r-group (u-groups have none).
    assert svg.count('<path class="order s"') == 2 + 1  # two s-groups, one in the legend
    assert svg.count('<path class="order r"') == 2 + 1
    for text in ("s-group: children in this order", "r-group: in this order or reversed"):
        assert text in svg
    assert "u-group: in any order" in svg
    plain = to_svg(series1(), legend=False)
    assert 'class="legend"' not in plain and "s-group: children" not in plain


def test_svg_escapes_names_and_keeps_them_in_tooltips() -> None:
    model = odd_names()
    svg = to_svg(model, title='<model> & "title"\x01')
    assert "\x01" not in svg and "&amp;" in svg
    root = ET.fromstring(svg.encode())
    title = root.find(SVG_NS + "text")
    assert title is not None and title.text == '<model> & "title"\\x01'
    _, actions = svg_nodes(svg)
    labels = [a.find(SVG_NS + "text").text for a in actions]  # type: ignore[union-attr]
    assert labels == ["a\u0301", "x&y", "q\"'", "é;#", "b\\n"]


def test_long_names_are_cut_in_boxes_but_whole_in_tooltips() -> None:
    long = "pick_up_the_big_red_cup_from_the_table"
    svg = to_svg(learn([[long, "b"]]), max_label=10)
    _, actions = svg_nodes(svg)
    assert actions[0].find(SVG_NS + "text").text == "pick…table"  # type: ignore[union-attr]
    assert actions[0].find(SVG_NS + "title").text == long  # type: ignore[union-attr]
    with pytest.raises(ValueError, match="max_label must be at least 1"):
        to_svg(learn([[long, "b"]]), max_label=0)


def test_font_size_scales_the_picture() -> None:
    small = ET.fromstring(to_svg(series1(), font_size=10))
    big = ET.fromstring(to_svg(series1(), font_size=20))
    assert float(big.get("width")) > 1.8 * float(small.get("width"))  # type: ignore[arg-type]


# -- golden files --------------------------------------------------------------


def golden(path: Path, text: str, update: bool) -> None:
    """Compare `text` with the file byte for byte, or rewrite it with --update-golden."""
    data = text.encode("utf-8")
    if update:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)
    assert path.exists(), f"missing {path}: run pytest --update-golden and review the file"
    assert path.read_bytes() == data, f"{path.name} differs: review, then --update-golden"


def golden_svgs() -> dict[str, str]:
    before, after = example1()
    change = diff(before, after)
    return {
        "series1.svg": to_svg(series1()),
        "series2.svg": to_svg(series2(), title="Series 2"),
        "example1_before.svg": to_svg(before, highlight=change),
        "example1_after.svg": to_svg(after, highlight=change),
        "tea_domain.svg": to_svg(tea_domain()),
    }


@pytest.mark.parametrize("name", sorted(golden_svgs()))
def test_svg_golden(name: str, update_golden: bool) -> None:
    svg = golden_svgs()[name]
    svg_nodes(svg)
    golden(DATA / "svg" / name, svg, update_golden)


def test_mermaid_golden_series1(update_golden: bool) -> None:
    text = to_mermaid(series1())
    check_mermaid(series1(), text)
    golden(DATA / "golden" / "series1.mmd", text, update_golden)


def test_tree_text_golden_series1(update_golden: bool) -> None:
    golden(DATA / "golden" / "series1.tree", to_tree_text(series1()), update_golden)


def test_dot_golden_series1(update_golden: bool) -> None:
    golden(DATA / "golden" / "series1.dot", to_dot(series1()), update_golden)


# -- DOT -------------------------------------------------------------------------

_DOT_TOKEN = re.compile(
    r'\s*(?:("(?:[^"\\]|\\.)*")|(->)|([A-Za-z_][A-Za-z0-9_]*|-?(?:\.\d+|\d+(?:\.\d*)?))'
    r"|([{}\[\];=,]))"
)


def dot_tokens(text: str) -> list[str]:
    tokens = []
    pos = 0
    text = text.rstrip()
    while pos < len(text):
        m = _DOT_TOKEN.match(text, pos)
        assert m, f"bad DOT at {pos}: {text[pos : pos + 30]!r}"
        tokens.append(m.group(m.lastindex))  # type: ignore[arg-type]
        pos = m.end()
    return tokens


def dot_unquote(token: str) -> str:
    assert token.startswith('"') and token.endswith('"')
    return re.sub(r"\\(.)", r"\1", token[1:-1])


def parse_dot(text: str) -> tuple[dict[str, dict[str, str]], list[tuple[str, str, dict[str, str]]]]:
    """A small structural DOT reader: node and edge statements with attributes.

    Checks the grammar this writer uses (digraph, attribute statements,
    nodes, edges, ``{rank=same; ...}`` subgraphs) and returns the nodes
    with their attributes and the edges.
    """
    tokens = dot_tokens(text)
    assert tokens[0] == "digraph" and tokens[2] == "{" and tokens[-1] == "}"
    i = 3
    nodes: dict[str, dict[str, str]] = {}
    edges: list[tuple[str, str, dict[str, str]]] = []

    def attrs(i: int) -> tuple[dict[str, str], int]:
        out: dict[str, str] = {}
        if tokens[i] != "[":
            return out, i
        i += 1
        while tokens[i] != "]":
            key, eq, value = tokens[i : i + 3]
            assert eq == "=", tokens[i : i + 3]
            out[key] = dot_unquote(value) if value.startswith('"') else value
            i += 3
            if tokens[i] == ",":
                i += 1
        return out, i + 1

    depth = 0
    while i < len(tokens) - 1:
        t = tokens[i]
        if t in ("graph", "node", "edge"):
            _, i = attrs(i + 1)
        elif t == "{":
            depth += 1
            i += 1
        elif t == "}":
            depth -= 1
            i += 1
        elif depth and t == "rank":
            assert tokens[i + 1 : i + 3] == ["=", "same"]
            i += 3
        elif tokens[i + 1] == "->":
            a, b = t, tokens[i + 2]
            found, i = attrs(i + 3)
            edges.append((a, b, found))
        elif depth:
            assert t in nodes, f"{t} in a subgraph before its declaration"
            i += 1
        else:
            assert t not in nodes, f"{t} declared twice"
            nodes[t], i = attrs(i + 1)
        if tokens[i] == ";":
            i += 1
    assert depth == 0
    for a, b, _ in edges:
        assert a in nodes and b in nodes
    return nodes, edges


def check_dot(model: TEM, text: str) -> None:
    nodes, edges = parse_dot(text)
    tree_edges = [(a, b) for a, b, attr in edges if attr.get("style") != "dashed"]
    assert len(nodes) == len(list(model.groups())) + len(model.actions)
    assert len(tree_edges) == len(nodes) - 1
    parents = {b for _, b in tree_edges}
    assert len(parents) == len(tree_edges), "each node has one parent"
    labels = [nodes[f"n{i}"]["label"] for i in range(len(model.actions))]
    assert labels == [visible(a) for a in model.actions]


DOT = shutil.which("dot")


def run_dot(text: str) -> None:
    """Render with Graphviz when it is installed (the structural check always runs)."""
    if DOT is None:
        return
    result = subprocess.run(
        [DOT, "-Tsvg"], input=text.encode(), capture_output=True, timeout=120, check=False
    )
    assert result.returncode == 0, result.stderr.decode()[-2000:]
    assert not result.stderr.strip(), result.stderr.decode()[-2000:]
    ET.fromstring(result.stdout)


@pytest.mark.parametrize("name", sorted(CASES))
def test_dot_is_valid(name: str) -> None:
    model = CASES[name]()
    text = to_dot(model)
    check_dot(model, text)
    run_dot(text)


def test_dot_of_tester_and_domain_is_valid(tester_demos: list[list[str]]) -> None:
    model = learn(tester_demos)
    text = model.to_dot()
    check_dot(model, text)
    run_dot(text)
    domain = tea_domain()
    text = to_dot(domain)
    check_dot(parse("[boil cup {pour milk}]"), text)
    dashed = [e for e in parse_dot(text)[1] if e[2].get("style") == "dashed"]
    # boil -> {pour milk}, cup -> {pour milk}, pour -> milk
    assert [(a, b) for a, b, _ in dashed] == [("n0", "n4"), ("n1", "n4"), ("n2", "n3")]
    run_dot(text)


@given(models(max_actions=8))
@settings(max_examples=40)
def test_dot_structure_of_random_models(shape: object) -> None:
    model = parse(ref_text(shape))
    check_dot(model, to_dot(model))


def test_dot_numbers_the_children_of_ordered_groups() -> None:
    _, edges = parse_dot(to_dot(parse("<[a b c] d>")))
    labels = [attr.get("label") for _, _, attr in edges]
    assert labels == ["1", "2", None, None, None]


# -- Mermaid ---------------------------------------------------------------------

_MERMAID_NODE = re.compile(r'^  (n\d+)(\(\[|\[)"([^"]*)"(\]\)|\]):::(s|r|u|action)$')
_MERMAID_EDGE = re.compile(r"^  (n\d+) (-->|-->\|\d+\||-\.->\|after\|) (n\d+)$")


def check_mermaid(model: TEM, text: str) -> None:
    lines = text.splitlines()
    assert lines[0] in ("flowchart TD", "flowchart LR")
    nodes: dict[str, str] = {}
    edges = []
    for line in lines[1:]:
        if line.startswith(("  %%", "  classDef ")):
            continue
        m = _MERMAID_NODE.match(line)
        if m:
            assert m.group(1) not in nodes
            nodes[m.group(1)] = m.group(3)
            assert re.fullmatch(r"[A-Za-z0-9_\-.: ]*(#\d+;[A-Za-z0-9_\-.: ]*)*", m.group(3))
            continue
        m = _MERMAID_EDGE.match(line)
        assert m, f"not a Mermaid statement this writer makes: {line!r}"
        edges.append((m.group(1), m.group(3), m.group(2)))
    for a, b, _ in edges:
        assert a in nodes and b in nodes
    assert len(nodes) == len(list(model.groups())) + len(model.actions)
    tree_edges = [e for e in edges if not e[2].startswith("-.")]
    assert len(tree_edges) == len(nodes) - 1

    def unescape(label: str) -> str:
        return re.sub(r"#(\d+);", lambda m: chr(int(m.group(1))), label)

    assert [unescape(nodes[f"n{i}"]) for i in range(len(model.actions))] == list(model.actions)


@pytest.mark.parametrize("name", sorted(CASES))
def test_mermaid_is_well_formed(name: str) -> None:
    model = CASES[name]()
    check_mermaid(model, to_mermaid(model))
    check_mermaid(model, to_mermaid(model, direction="LR"))


def test_mermaid_domain_and_options() -> None:
    text = to_mermaid(tea_domain())
    check_mermaid(parse("[boil cup {pour milk}]"), text)
    assert text.count("-.->|after|") == 3
    with pytest.raises(ValueError, match="direction must be 'TD' or 'LR'"):
        to_mermaid(series1(), direction="BT")


# -- terminal tree ---------------------------------------------------------------


def test_tree_text_spells_out_kinds() -> None:
    text = to_tree_text(series1())
    lines = text.splitlines()
    assert lines[0] == "r-group (in this order or reversed)"
    assert "├── u-group (in any order)" in text and "s-group (in this order)" in text
    assert len(lines) == 12 + 5
    assert lines[-1] == "        └── l"
    ascii_text = to_tree_text(series1(), ascii=True)
    assert ascii_text.isascii() and "\\-- l" in ascii_text


@given(models(max_actions=8))
@settings(max_examples=40)
def test_tree_text_has_one_line_per_node(shape: object) -> None:
    model = parse(ref_text(shape))
    lines = to_tree_text(model).splitlines()
    assert len(lines) == len(model.actions) + len(list(model.groups()))
    leaves = [line.split("── ")[-1] for line in lines if "group (" not in line]
    assert leaves == list(model.actions)


def test_tree_text_max_indent() -> None:
    model = parse(chain_text(50))
    lines = to_tree_text(model, max_indent=5).splitlines()
    widest = 4 * 5 + len("└── r-group (in this order or reversed)")
    assert max(len(line) for line in lines) <= widest
    assert lines[-1].startswith("┆")
    with pytest.raises(ValueError, match="max_indent"):
        to_tree_text(model, max_indent=0)


# -- draw() ----------------------------------------------------------------------


def test_draw_returns_text_or_writes_a_file(tmp_path: Path) -> None:
    model = series1()
    assert draw(model) == to_svg(model)
    assert draw(model, format="dot") == to_dot(model)
    for suffix, writer in (
        (".svg", to_svg),
        (".dot", to_dot),
        (".gv", to_dot),
        (".mmd", to_mermaid),
        (".txt", to_tree_text),
    ):
        path = tmp_path / f"model{suffix}"
        assert draw(model, path) is None
        assert path.read_text(encoding="utf-8") == writer(model)
    path = tmp_path / "forced.txt"
    draw(model, str(path), format="mermaid")
    assert path.read_text(encoding="utf-8") == to_mermaid(model)


def test_draw_options_reach_the_writer() -> None:
    model = series1()
    assert draw(model, format="tree", ascii=True) == to_tree_text(model, ascii=True)
    assert draw(model, font_size=20) == to_svg(model, font_size=20)
    with pytest.raises(TypeError):
        draw(model, format="mermaid", font_size=20)


def test_draw_errors(tmp_path: Path) -> None:
    model = series1()
    with pytest.raises(ValueError, match=r"unknown format 'jpg'.*write PNG"):
        draw(model, format="jpg")
    with pytest.raises(ValueError, match=r"cannot tell the format from .*model\.jpg"):
        draw(model, tmp_path / "model.jpg")
    assert not (tmp_path / "model.jpg").exists()
    with pytest.raises(ValueError, match="width must be a positive number"):
        draw(model, width=0)
    with pytest.raises(TypeError, match=r"needs a templan\.TEM or a domain"):
        draw("<a b>")
    with pytest.raises(TemplanError, match="empty"):
        draw(TEM())
    for writer in (to_dot, to_mermaid, to_tree_text):
        with pytest.raises(TypeError, match=r"needs a templan\.TEM"):
            writer(42)


def test_package_is_callable_like_draw() -> None:
    model = parse("<a b>")
    assert templan.draw(model) == draw(model)  # whichever templan.draw names
    assert sys.modules["templan.draw"](model, format="tree") == to_tree_text(model)


# -- domains and highlights ----------------------------------------------------


def test_domain_precedences_become_arrows() -> None:
    domain = tea_domain()
    svg = to_svg(domain)
    check_svg(parse("[boil cup {pour milk}]"), svg)
    assert svg.count('<path class="precedence"') == 3 + 1  # and one in the legend
    assert "milk only after pour" in svg
    assert "precondition: a → b means b only after a" in svg


def test_duck_typed_domain() -> None:
    model = parse("[a b <c d> e]")
    fake = FakeDomain(model, [("a", "c"), ("b", "d"), ("a", "b"), ("c", "d")])
    svg = to_svg(fake)
    # a->{c d} and b->{c d} share nothing; c->d lies in an s-group: no arrow.
    assert svg.count('<path class="precedence"') == 3 + 1
    assert "d only after b" in svg and "d only after c" not in svg

    class ActionsDomain:
        def __init__(self) -> None:
            self.model = model
            self.actions = {"a": {}, "b": {"after": ["a"]}, "e": {"after": "b"}}

    assert to_svg(ActionsDomain()).count('<path class="precedence"') == 2 + 1
    with pytest.raises(UnknownActionError, match="'z'"):
        to_svg(FakeDomain(model, [("a", "z")]))


def test_highlight_a_diff() -> None:
    before, after = example1()
    change = diff(before, after)
    new_svg = to_svg(after, highlight=change)
    assert new_svg.count('<rect class="halo added"') == len(change.added) + 1
    assert new_svg.count('<rect class="halo changed"') == len(change.changed) + 1
    assert 'class="halo removed"' not in new_svg
    old_svg = draw(before, highlight=change)
    assert old_svg.count('<rect class="halo removed"') == len(change.removed) + 1
    assert old_svg.count('<rect class="halo changed"') == len(change.changed) + 1
    assert "group that goes away" in old_svg and "new group" in new_svg


def test_highlight_groups_by_actions() -> None:
    model = series1()
    svg = to_svg(model, highlight=[("k", "l"), {"a", "b", "c", "d"}, "e", ("a", "e")])
    # (a e) is no group, so three marks, plus the legend's.
    assert svg.count('<rect class="halo marked"') == 3 + 1
    with pytest.raises(TypeError, match="not a string"):
        to_svg(model, highlight="kl")


# -- Jupyter ---------------------------------------------------------------------


def test_notebook_display(monkeypatch: pytest.MonkeyPatch) -> None:
    model = series1()
    assert model._repr_svg_() == to_svg(model)
    html = model._repr_html_()
    assert "96 valid plans" in html and "<svg" in html and "<?xml" not in html
    ET.fromstring(html)  # one well-formed element
    assert TEM()._repr_svg_() is None and "empty" in TEM()._repr_html_()
    monkeypatch.setattr(templan.draw, "REPR_LIMIT", 5)
    assert model._repr_svg_() is None
    assert "too large to draw" in model._repr_html_()


def test_model_methods_delegate() -> None:
    model = series2()
    assert model.to_dot() == to_dot(model)
    assert model.to_mermaid(direction="LR") == to_mermaid(model, direction="LR")
    assert model.to_tree_text(ascii=True) == to_tree_text(model, ascii=True)


# -- depth -----------------------------------------------------------------------


def test_deep_chain_draws_without_recursion(deep: int) -> None:
    """A deep chain (10,000; 100,000 with --runslow) through every writer at the default
    recursion limit."""
    n = deep
    assert sys.getrecursionlimit() * 10 <= n
    model = parse(chain_text(n))
    text = to_tree_text(model)
    assert text.count("\n") == 2 * n - 1
    assert max(len(line) for line in text.splitlines()) < 4 * 25 + 50
    dot = to_dot(model)
    assert dot.count(" -> ") == 2 * n - 2
    mermaid = to_mermaid(model)
    assert mermaid.count(" -->|") == 2 * n - 2
    svg = draw(model)
    assert svg.count('<g class="group r"') == n - 1 and svg.count('<g class="action"') == n


# -- pictures in the docs ----------------------------------------------------------

DOCS_IMG = Path(__file__).resolve().parent.parent / "docs" / "img"
DOMAINS = Path(__file__).resolve().parent.parent / "domains"
TESTER_ZOOM = 1.5


def shipped(name: str) -> object:
    from templan.domain import load_domain

    return load_domain(DOMAINS / name / "domain.yaml")


def docs_svgs() -> dict[str, str]:
    before, after = example1()
    return {
        "series1.svg": to_svg(series1()),
        "example1_after.svg": to_svg(after, highlight=diff(before, after)),
        "tea_domain.svg": to_svg(tea_domain()),
        "robot_kitting.svg": to_svg(shipped("robot_kitting")),
        "tea_facts.svg": to_svg(shipped("tea"), show_facts=True),
    }


TESTER_TITLE = "TESTER: 125 actions, 67 groups (thesis, Chapter 5)"


def render_tester_svg(demos: list[list[str]]) -> str:
    return to_svg(learn(demos), title=TESTER_TITLE)


def png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def svg_size(svg: str) -> tuple[float, float]:
    root = ET.fromstring(svg.encode())
    return float(root.get("width", 0)), float(root.get("height", 0))


@pytest.mark.parametrize("name", sorted(docs_svgs()))
def test_docs_pictures_are_current(name: str, update_golden: bool) -> None:
    golden(DOCS_IMG / name, docs_svgs()[name], update_golden)


def test_docs_tester_picture_is_current(tester_demos: list[list[str]], update_golden: bool) -> None:
    """docs/img/tester.png is TESTER's picture as ``templan.draw(..., scale=1.5)`` makes it.

    With --update-golden it is re-rendered (CairoSVG); otherwise its size
    is checked against the SVG (pixels differ between Cairo versions).
    """
    svg = render_tester_svg(tester_demos)
    width, height = svg_size(svg)
    full = DOCS_IMG / "tester.png"
    if update_golden:
        draw(learn(tester_demos), full, title=TESTER_TITLE, scale=TESTER_ZOOM)
    got = png_size(full)
    expected = (round(width * TESTER_ZOOM), round(height * TESTER_ZOOM))
    assert all(abs(a - b) <= 1 for a, b in zip(got, expected)), (full, got, expected)


# -- wide models: wrapped lines, a width to fit --------------------------------------


def depth_bound(model: TEM, font_size: float = 12) -> float:
    """The narrowest any layout can be: the deepest action, every group above it wrapped."""
    tree = model._tree
    lay = layout(tree, width=None)
    depth = [0] * len(tree.kind)
    for v in tree.preorder:
        for c in tree.children[v]:  # type: ignore[union-attr]
            depth[c] = depth[v] + 1
    indent = 2.2 * font_size
    return 2 * font_size + max(depth[i] * indent + lay.w[i] for i in range(tree.n))


@pytest.mark.parametrize("width", [480, 720, 960])
def test_wide_models_fit_the_width(width: int, tester_demos: list[list[str]]) -> None:
    kitting = shipped("robot_kitting")
    for subject, model in ((kitting, kitting.model), (learn(tester_demos),) * 2):  # type: ignore[attr-defined]
        svg = to_svg(subject, width=width)
        check_svg(model, svg)  # type: ignore[arg-type]
        assert svg_size(svg)[0] <= width
        assert 'font-size="12"' in svg  # the text keeps its size: nothing is scaled down


def long_names(rng: random.Random, n: int) -> list[str]:
    """Names with long shared starts and ends, as real action names have."""
    verbs = ["approach_tray_with", "pick_up_the", "place"]
    parts = ["gear_large", "gear_small", "base_plate", "motor", "shaft", "cover"]
    names: set[str] = set()
    while len(names) < n:
        names.add(f"{rng.choice(verbs)}_{rng.choice(parts)}_{rng.randint(0, 20)}_from_the_bin")
    out = sorted(names)
    rng.shuffle(out)
    return out


def test_random_wide_models_fit_the_width() -> None:
    rng = random.Random(17)
    for trial in range(12):
        n = rng.randint(20, 70)
        model = parse(ref_text(random_model(rng, n, long_names(rng, n))))
        for width in (500, 960):
            svg = to_svg(model, width=width)
            check_svg(model, svg)
            assert svg_size(svg)[0] <= max(width, depth_bound(model)), (trial, width)


def test_without_a_width_every_action_is_in_one_row() -> None:
    kitting = shipped("robot_kitting")
    svg = to_svg(kitting, width=None)
    _, actions = svg_nodes(svg)
    assert len({box_of(a)[1] for a in actions}) == 1
    assert svg_size(svg)[0] > 3000
    assert "go on in lines" not in svg
    # A model that fits is drawn the same with or without a width.
    assert to_svg(series1(), width=None) == to_svg(series1())


def test_wrapped_group_marks_and_lines() -> None:
    """A wrapped s-group: one bus per line, ▶ between children on a line, ▼ between lines."""
    names = [f"step_number_{i:02d}" for i in range(24)]
    model = parse("<" + " ".join(names) + ">")
    lay = layout(model._tree, width=600)
    root = model._tree.root
    lines = lay.lines[root]
    assert len(lines) > 1
    assert [a for a, _, _, _ in lines] == [0, *(b + 1 for _, b, _, _ in lines[:-1])]
    assert lines[-1][1] == 23 and not any(block for *_, block in lines)
    buses = [y for _, _, y, _ in lines]
    assert buses == sorted(buses)
    # Lines are about equally long: no line holds fewer than half the children of another.
    sizes = [b - a + 1 for a, b, _, _ in lines]
    assert min(sizes) * 2 >= max(sizes)
    svg = to_svg(model, width=600)
    order = re.search(r'<path class="order s" d="([^"]*)"/>', svg.split('<g class="orders">')[1])
    assert order is not None
    assert order[1].count("Z") == sum(s - 1 for s in sizes) + len(lines) - 1


def test_deep_chain_wraps_without_recursion() -> None:
    model = parse(chain_text(2000))
    lay = layout(model._tree, width=WIDTH)
    assert len(lay.lines) > 1000  # the chain wraps level after level
    svg = to_svg(model)
    assert svg.count('<g class="action"') == 2000


# -- labels: abbreviations never alike ---------------------------------------------------


@given(
    st.lists(st.text(alphabet="ab_1", max_size=6), min_size=1, max_size=40, unique=True),
    st.integers(8, 30),
    st.integers(0, 3),
)
@settings(max_examples=150)
def test_abbreviations_are_unique(middles: list[str], max_chars: int, taken: int) -> None:
    names = [f"approach_tray_with_{m}_from_the_left" for m in middles]
    # Short names that read like the abbreviations of others take those labels first.
    for name in names[:taken]:
        short = clip_label(name, max_chars)
        if short not in names:
            names.append(short)
    labels = abbreviate(names, max_chars)
    assert len(set(labels)) == len(labels)
    for name, label in zip(names, labels):
        assert len(label) <= max_chars
        assert label == name if len(name) <= max_chars else "…" in label


def test_abbreviations_tell_shared_prefixes_apart() -> None:
    names = [
        "approach_tray_with_gear_large",
        "approach_tray_with_gear_small",
        "approach_tray_with_base_plate",
    ]
    assert abbreviate(names, 24) == [
        "approach_tray…gear_large",
        "approach_tray…gear_small",
        "approach_tray…base_plate",
    ]
    assert clip_label("approach_tray_with_gear_large", 24) == "approach_tray…gear_large"
    # The robot kitting domain: no two boxes read the same.
    kitting = shipped("robot_kitting")
    for max_label in (8, 12, 16, 24):
        svg = to_svg(kitting, max_label=max_label)
        _, actions = svg_nodes(svg)
        labels = [a.find(SVG_NS + "text").text for a in actions]  # type: ignore[union-attr]
        assert len(set(labels)) == len(labels) == 31
    # Names that differ only far inside: the label shows where.
    inner = [f"{'x' * 20}{i}{'y' * 20}" for i in range(30)]
    labels = abbreviate(inner, 12)
    assert len(set(labels)) == 30
    assert all(str(i) in label for i, label in enumerate(labels))
    with pytest.raises(ValueError, match="at least 1"):
        abbreviate(inner, 0)


# -- what a domain adds: facts and precedences -------------------------------------------


def test_facts_under_each_action() -> None:
    tea = shipped("tea")
    svg = to_svg(tea, show_facts=True)
    check_svg(tea.model, svg)  # type: ignore[attr-defined]
    _, actions = svg_nodes(svg)
    for element in actions:
        name = element.find(SVG_NS + "title").text  # type: ignore[union-attr]
        spec = tea.actions[name]  # type: ignore[attr-defined]
        expected = (
            [("needs", "needs " + f) for f in spec.requires]
            + [("adds", "+ " + f) for f in spec.adds]
            + [("deletes", "\u2212 " + f) for f in spec.deletes]
        )
        found = [
            (t.get("class", "").split()[1], t.text)
            for t in element.iter(SVG_NS + "text")
            if "fact" in t.get("class", "")
        ]
        assert found == expected, name
    assert "needs fact f" in svg
    plain = to_svg(tea)
    assert 'class="fact' not in plain and "needs fact f" not in plain
    with pytest.raises(TypeError, match="needs a domain"):
        to_svg(series1(), show_facts=True)
    # Duck-typed domains: actions as a mapping of dicts.
    fake = FakeDomain(parse("<a b>"), [])
    fake.actions = {"a": {"adds": "ready"}, "b": {"requires": ["ready"]}}  # type: ignore[attr-defined]
    svg = to_svg(fake, show_facts=True)
    assert ">+ ready<" in svg and ">needs ready<" in svg


def test_facts_in_a_wrapped_picture_do_not_overlap() -> None:
    kitting = shipped("robot_kitting")
    for width in (600, 960):
        svg = to_svg(kitting, show_facts=True, width=width)
        check_svg(kitting.model, svg)  # type: ignore[attr-defined]
        assert svg_size(svg)[0] <= width


def test_precedences_can_be_left_out() -> None:
    domain = tea_domain()
    assert 'class="precedence"' not in to_svg(domain, show_precedences=False)
    assert "precondition:" not in to_svg(domain, show_precedences=False)


def wide_domain() -> FakeDomain:
    names = [f"place_item_number_{i:02d}" for i in range(16)]
    model = parse("[" + " ".join(names) + "]")
    pairs = [(names[0], names[15]), (names[3], names[2]), (names[14], names[1])]
    return FakeDomain(model, pairs)


def test_precedences_between_lines_of_a_wrapped_group() -> None:
    domain = wide_domain()
    svg = to_svg(domain, width=500)
    check_svg(domain.model, svg)
    lay = layout(domain.model._tree, width=500, arrows=[(0, 15), (3, 2), (14, 1)])
    lines = lay.lines[domain.model._tree.root]
    line_of = {j: k for k, (a, b, _, _) in enumerate(lines) for j in range(a, b + 1)}
    assert line_of[0] != line_of[15] and line_of[3] == line_of[2]
    for (a, b), points in zip([(0, 15), (3, 2), (14, 1)], lay.arrows):
        # Each arrow leaves from under its first action and ends under the second.
        for leaf, (px, py) in ((a, points[0]), (b, points[-1])):
            assert abs(px - lay.x[leaf]) < 1 and py >= lay.y[leaf] + lay.h
        if line_of[a] == line_of[b]:
            assert len(points) == 4  # an arc under the line
        else:
            assert len(points) == 6  # down, along the spine, back in
            assert min(px for px, _ in points) < lay.x[domain.model._tree.root]
    assert svg.count('<path class="precedence"') == 3 + 1


# -- the legend: only what the picture shows ----------------------------------------------


def legend_texts(svg: str) -> list[str]:
    root = ET.fromstring(svg.encode())
    for g in root.iter(SVG_NS + "g"):
        if g.get("class") == "legend":
            return [t.text or "" for t in g.findall(SVG_NS + "text")]
    return []


def test_legend_lists_only_what_the_picture_shows() -> None:
    s_text = "s-group: children in this order"
    r_text = "r-group: in this order or reversed"
    u_text = "u-group: in any order"
    assert legend_texts(to_svg(parse("<a b>"))) == [s_text]
    assert legend_texts(to_svg(parse("[a b {c d}]"))) == [r_text, u_text]
    assert legend_texts(to_svg(series1())) == [s_text, r_text, u_text]
    assert legend_texts(to_svg(parse("solo"))) == []
    assert 'class="legend"' not in to_svg(parse("solo"))
    wide = parse("[" + " ".join(f"action_{i}" for i in range(40)) + "]")
    assert legend_texts(to_svg(wide))[1:] == [
        "a wide group's children go on in lines, read like text"
    ]
    assert legend_texts(to_svg(wide, width=None)) == [u_text]
    tea = legend_texts(to_svg(tea_domain()))
    assert tea == [r_text, u_text, "precondition: a → b means b only after a"]


# -- PNG and PDF -------------------------------------------------------------------------

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def png_bytes_size(data: bytes) -> tuple[int, int]:
    assert data[:8] == PNG_MAGIC
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def test_png_and_pdf(tmp_path: Path) -> None:
    from templan.draw import to_pdf, to_png

    model = series1()
    width, height = svg_size(to_svg(model))
    png = draw(model, format="png")
    assert png_bytes_size(png) == (round(width * 2), round(height * 2))
    assert png_bytes_size(to_png(model, scale=1)) == (round(width), round(height))
    pdf = draw(model, format="pdf")
    assert pdf.startswith(b"%PDF-") and b"%%EOF" in pdf[-64:]
    assert to_pdf(model) == pdf or to_pdf(model)[:5] == b"%PDF-"  # (a PDF has a date)
    draw(shipped("tea"), tmp_path / "tea.png", show_facts=True)
    assert (tmp_path / "tea.png").read_bytes()[:8] == PNG_MAGIC
    draw(shipped("robot_kitting"), tmp_path / "kitting.pdf", width=600)
    assert (tmp_path / "kitting.pdf").read_bytes()[:5] == b"%PDF-"
    with pytest.raises(ValueError, match="scale must be a positive finite number"):
        to_png(model, scale=0)
    wide = parse(chain_text(2000))
    with pytest.raises(ValueError, match="more than a PNG can be made"):
        draw(wide, tmp_path / "wide.png", width=None)
    assert not (tmp_path / "wide.png").exists()


@pytest.mark.parametrize("scale", [math.inf, math.nan, -1.0, 1e308, 1e-300])
def test_png_scale_out_of_range_is_a_value_error(scale: float, tmp_path: Path) -> None:
    """An infinite, huge or tiny --scale is bad input, not an OverflowError (found by k21aud)."""
    with pytest.raises(ValueError, match=r"scale|pixel"):
        draw(series1(), tmp_path / "m.png", scale=scale)
    assert not (tmp_path / "m.png").exists()
    with pytest.raises(TypeError, match="scale must be a number"):
        templan.draw.to_png(series1(), scale="2")  # type: ignore[arg-type]


def test_png_without_the_render_extra(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "cairosvg", None)  # import cairosvg now fails
    for fmt in ("png", "pdf"):
        with pytest.raises(ImportError, match=r'pip install "templan\[render\]"'):
            draw(series1(), tmp_path / f"m.{fmt}")
        assert not (tmp_path / f"m.{fmt}").exists()
    assert draw(series1(), format="svg")  # SVG needs nothing


# -- the draw command ---------------------------------------------------------------------


def run_cli(*args: str) -> tuple[int, bytes, str]:
    from click.testing import CliRunner

    from templan.cli import cli

    result = CliRunner().invoke(cli, list(args))
    return result.exit_code, result.stdout_bytes, result.stderr


def test_cli_draw_facts_width_and_formats(tmp_path: Path) -> None:
    tea = str(DOMAINS / "tea" / "domain.yaml")
    kitting = str(DOMAINS / "robot_kitting" / "domain.yaml")
    code, out, _ = run_cli("draw", tea, "--facts")
    assert code == 0 and out.decode() == to_svg(shipped("tea"), show_facts=True)
    code, out, _ = run_cli("draw", tea, "--no-precedences")
    assert code == 0 and b'class="precedence"' not in out
    code, out, _ = run_cli("draw", kitting)
    assert code == 0 and svg_size(out.decode())[0] <= 960
    code, out, _ = run_cli("draw", kitting, "--width", "0")
    assert code == 0 and svg_size(out.decode())[0] > 3000
    code, out, _ = run_cli("draw", kitting, "--width", "600")
    assert code == 0 and out.decode() == to_svg(shipped("robot_kitting"), width=600)
    target = tmp_path / "kitting.png"
    code, out, _ = run_cli("draw", kitting, "--facts", "-o", str(target), "--scale", "1")
    assert code == 0 and out == b""
    expected = svg_size(to_svg(shipped("robot_kitting"), show_facts=True))
    assert png_size(target) == (round(expected[0]), round(expected[1]))
    code, out, _ = run_cli("draw", tea, "-o", str(tmp_path / "tea.pdf"))
    assert code == 0 and (tmp_path / "tea.pdf").read_bytes()[:5] == b"%PDF-"
    code, out, _ = run_cli("draw", "<a b>", "--format", "png")  # stdout is not a terminal
    assert code == 0 and out[:8] == PNG_MAGIC
    code, out, _ = run_cli("draw", "<a b>", "-o", str(tmp_path / "ab.png"), "--json")
    assert code == 0 and b'"drawing": null' in out


def test_cli_draw_errors(tmp_path: Path) -> None:
    code, _, err = run_cli("draw", "<a b>", "--facts")
    assert (
        code == 2
        and err == "templan: error: <a b>: --facts needs a domain file (a model has no facts)\n"
    )
    code, _, err = run_cli("draw", "<a b>", "--facts", "--format", "dot")
    assert code == 2 and "--facts goes with svg, png or pdf" in err
    code, _, err = run_cli("draw", "<a b>", "--format", "pdf", "--json")
    assert code == 2 and "PDF is binary" in err
    code, _, err = run_cli("draw", "<a b>", "-o", str(tmp_path / "m.jpg"))
    assert code == 2 and "cannot tell the format" in err


def test_cli_draw_without_the_render_extra(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "cairosvg", None)
    code, _, err = run_cli("draw", "<a b>", "-o", str(tmp_path / "m.png"))
    assert code == 2 and err.startswith("templan: error: PNG and PDF output needs CairoSVG")
    assert 'pip install "templan[render]"' in err and err[-1] == "\n" and err.count("\n") == 1
    assert not (tmp_path / "m.png").exists()


def test_a_lone_action_on_a_line_hangs_from_a_stub() -> None:
    """A line holding one action joins the spine at the middle of the action's left side."""
    names = [f"operation_step_{i}" for i in range(8)]
    model = parse("".join("{" + a + " " for a in names[:-1]) + names[-1] + "}" * 7)
    tree = model._tree
    lay = layout(tree, width=400)
    for v, lines in lay.lines.items():
        for first, last, bus_y, block in lines:
            c = tree.children[v][first]  # type: ignore[index]
            if tree.kind[c] == 0:  # an action
                assert block and first == last
                assert bus_y == lay.y[c] + lay.h / 2
    svg = to_svg(model, width=400)
    check_svg(model, svg)
    left = lay.x[0] - lay.w[0] / 2
    root = tree.root
    from templan.draw.svg import _f

    stub = f"M{_f(lay.x[root])} {_f(lay.y[0] + lay.h / 2)}H{_f(left)}"
    assert stub in svg


@given(
    models(max_actions=12),
    st.integers(40, 700),
    st.lists(st.tuples(st.integers(0, 11), st.integers(0, 11)), max_size=6),
)
@settings(max_examples=60)
def test_any_width_any_precedences(shape: object, width: int, pairs: list[tuple[int, int]]) -> None:
    """Random models, widths and precedences: a readable picture, every arrow between its ends."""
    from templan.draw._common import split_point
    from templan.draw.svg import _precedence_arrows

    model = parse(ref_text(shape))
    names = model.actions
    chosen = [(names[a % len(names)], names[b % len(names)]) for a, b in pairs]
    domain = FakeDomain(model, chosen)
    svg = to_svg(domain, width=width)
    check_svg(model, svg)
    tree = model._tree
    arrows = _precedence_arrows(tree, chosen)
    expected = {
        split_point(tree, tree.index[a], tree.index[b])[1:]
        for a, b in chosen
        if a != b and tree.kind[split_point(tree, tree.index[a], tree.index[b])[0]] != 1
    }
    assert {(a, b) for a, b, _ in arrows} == expected
    assert svg.count('<path class="precedence"') == len(arrows) + bool(arrows)
    lay = layout(tree, width=width, arrows=[(a, b) for a, b, _ in arrows])
    for (ca, cb, _), points in zip(arrows, lay.arrows):
        for v, (px, py) in ((ca, points[0]), (cb, points[-1])):
            first, last = tree.start[v], tree.end[v]
            left = lay.x[first] - lay.w[first] / 2
            right = lay.x[last] + lay.w[last] / 2
            if v in lay.line_range:  # a wrapped group: under its pill
                assert lay.x[v] - lay.w[v] / 2 <= px <= lay.x[v]
                assert abs(py - (lay.y[v] + lay.h)) <= 1  # (the tip stops 1 px short)
            else:
                assert left <= px <= right and py >= lay.y[first] + lay.h - 0.01
        assert all(0 <= px <= lay.width and 0 <= py <= lay.height for px, py in points)
