"""A pure-Python SVG writer for models: plain strings, no dependencies.

The picture follows the thesis' tree figures: the groups top-down, each a
small pill labelled and coloured by its kind, the actions as boxes in a
row at the bottom.  A group's children hang from a horizontal line (its
*bus*) in the kind's colour; on that line, ``▶`` marks between children
say "in this order" (s-group) and ``◀▶`` marks "in this order or reversed"
(r-group); a u-group's line has none.  A group too wide for the picture's
width is wrapped (see :mod:`templan.draw.layout`): its children go on
lines down a vertical spine, with ``▼`` / ``▲▼`` marks between the lines.
A legend explains what the picture shows.

For a domain, each precedence ("b only after a") that orders two children
of a group is drawn as a dashed arrow between those children, and with
``show_facts=True`` each action lists the facts it needs, adds and
deletes.  Groups can be highlighted, for example the result of
:func:`templan.explain.diff`.

Every name is escaped, and every element has a ``<title>`` tooltip (the
full name, or the group's notation), so the file is safe to open in a
browser and readable when zoomed out.
"""

from __future__ import annotations

from typing import Any

from .._tree import LEAF, R, S, Tree, U
from ._common import (
    ACTION_STROKE,
    FILL,
    HIGHLIGHT,
    LETTER,
    PRECEDENCE,
    STROKE,
    facts,
    locate,
    notation_preview,
    resolve,
    short_name,
    split_point,
)
from .layout import WIDTH, Layout, clip_label, layout, shown, text_width

__all__ = ["to_svg", "escape"]

_FONT = "DejaVu Sans, Verdana, Geneva, sans-serif"


def escape(text: str) -> str:
    """Escape `text` for XML character data and attribute values.

    ``& < > " '`` become entities; characters XML 1.0 cannot hold at all
    (most control characters, lone surrogates) are written as ``\\xNN``
    or ``\\uNNNN``.

    Examples
    --------
    >>> escape('a<b & "c"')
    'a&lt;b &amp; &quot;c&quot;'
    >>> escape("bell\\x07")
    'bell\\\\x07'
    """
    out = (
        text.replace("&", "&amp;")
        .replace("<", "&lt;")
        .replace(">", "&gt;")
        .replace('"', "&quot;")
        .replace("'", "&#39;")
    )
    return shown(out)


def _f(v: float) -> str:
    """A coordinate with at most one decimal, deterministic."""
    text = f"{v:.1f}"
    if text[-1] == "0":
        text = text[:-2]
        if text == "-0":
            return "0"
    return text


def _fs(values: list[float]) -> list[str]:
    """:func:`_f` of every value (the same text, without a call per value)."""
    texts = [f"{v:.1f}" for v in values]
    texts = [t[:-2] if t[-1] == "0" else t for t in texts]
    if "-0" in texts:
        texts = ["0" if t == "-0" else t for t in texts]
    return texts


def _css(font_size: float, facts: bool = False, wrapped: bool = False) -> str:
    lines = [
        ".templan text{font-family:" + _FONT + ";fill:#1A1A1A}",
        ".templan .edge{fill:none;stroke-width:1.3}",
        ".templan .action .box{fill:#FFFFFF;stroke:" + ACTION_STROKE + ";stroke-width:1}",
        ".templan .group text,.templan .key text{font-weight:bold}",
        ".templan .precedence{fill:none;stroke:" + PRECEDENCE + ";stroke-width:1.5;"
        "stroke-dasharray:5 3}",
        ".templan .bracket{fill:none;stroke:" + PRECEDENCE + ";stroke-width:2}",
        ".templan .halo{fill:none;stroke-width:3}",
        ".templan .halo.changed{stroke-dasharray:4 2}",
        ".templan .halo.removed{stroke-dasharray:2 2}",
        ".templan .legend text{font-size:" + _f(font_size * 0.95) + "px}",
    ]
    if wrapped:
        lines += [
            ".templan .edge.key-wrap{stroke:" + ACTION_STROKE + "}",
            ".templan .order.key-wrap{fill:" + ACTION_STROKE + ";stroke:none}",
        ]
    if facts:
        lines += [
            ".templan .fact,.templan .legend .fact{font-size:" + _f(font_size * 0.8) + "px}",
            ".templan .fact.needs{fill:" + PRECEDENCE + "}",
            ".templan .fact.deletes{fill:#666666}",
        ]
    for k in (S, R, U):
        c = LETTER[k]
        lines.append(
            f".templan .group.{c} .box,.templan .key.{c} rect"
            f"{{fill:{FILL[k]};stroke:{STROKE[k]};stroke-width:1.5}}"
        )
        lines.append(f".templan .edge.{c}{{stroke:{STROKE[k]}}}")
        lines.append(f".templan .order.{c}{{fill:{STROKE[k]};stroke:none}}")
    for status, colour in HIGHLIGHT.items():
        lines.append(f".templan .halo.{status}{{stroke:{colour}}}")
    return "\n".join(lines)


def _chevrons(kind: int, xs: list[float], y: float, size: float) -> str:
    """Path data of the order marks on a bus, one between consecutive children.

    ``▶`` for an s-group, ``◀▶`` for an r-group, halfway between the
    children (where a two-child group's line comes down, which reads as a
    junction with an arrow).
    """
    parts = []
    a = size * 0.5  # half height
    b = size * 0.6  # length of one arrow head
    g = size * 0.12  # gap between the two heads of an r mark
    for x0, x1 in zip(xs, xs[1:]):
        m = (x0 + x1) / 2
        if kind == S:
            parts.append(
                f"M{_f(m - b / 2)} {_f(y - a)}L{_f(m + b / 2)} {_f(y)}L{_f(m - b / 2)} {_f(y + a)}Z"
            )
        else:
            parts.append(
                f"M{_f(m + g)} {_f(y - a)}L{_f(m + g + b)} {_f(y)}L{_f(m + g)} {_f(y + a)}Z"
                f"M{_f(m - g)} {_f(y - a)}L{_f(m - g - b)} {_f(y)}L{_f(m - g)} {_f(y + a)}Z"
            )
    return "".join(parts)


def _vchevrons(kind: int, ys: list[float], x: float, size: float) -> str:
    """Order marks on a wrapped group's spine, one between consecutive lines.

    ``▼`` for an s-group, ``▲▼`` for an r-group, halfway between the lines.
    """
    parts = []
    a = size * 0.5  # half width
    b = size * 0.6  # length of one arrow head
    g = size * 0.12
    for y0, y1 in zip(ys, ys[1:]):
        m = (y0 + y1) / 2
        if kind == S:
            parts.append(
                f"M{_f(x - a)} {_f(m - b / 2)}L{_f(x)} {_f(m + b / 2)}L{_f(x + a)} {_f(m - b / 2)}Z"
            )
        else:
            parts.append(
                f"M{_f(x - a)} {_f(m + g)}L{_f(x)} {_f(m + g + b)}L{_f(x + a)} {_f(m + g)}Z"
                f"M{_f(x - a)} {_f(m - g)}L{_f(x)} {_f(m - g - b)}L{_f(x + a)} {_f(m - g)}Z"
            )
    return "".join(parts)


def _highlights(tree: Tree, highlight: object) -> dict[int, str]:
    """Node id -> ``added`` / ``changed`` / ``removed`` / ``marked``."""
    if highlight is None:
        return {}
    cache: dict[str, Any] = {}
    marks: dict[int, str] = {}
    if all(hasattr(highlight, a) for a in ("added", "removed", "changed")):
        for status in ("added", "removed", "changed"):
            for change in getattr(highlight, status):
                for node in (getattr(change, "after", None), getattr(change, "before", None)):
                    if node is None:
                        continue
                    v = locate(tree, node, cache)
                    if v is not None:
                        marks[v] = status
                        break
        return marks
    if isinstance(highlight, (str, bytes)):
        raise TypeError("highlight must be a diff or an iterable of groups, not a string")
    for item in highlight:  # type: ignore[attr-defined]
        v = locate(tree, item, cache)
        if v is not None:
            marks[v] = "marked"
    return marks


def _legend(
    font_size: float, width: float, margin: float, entries: list[tuple[str, str]]
) -> tuple[list[str], float, float]:
    """Legend elements, the height they take and the width they need.

    Entries flow left to right and wrap onto more rows to fit `width`.
    """
    fs = font_size
    h = 1.9 * fs
    symbol = 5.0 * fs
    out = ['<g class="legend">']
    x, y = margin, margin
    widest = 0.0
    for key, text in entries:
        w = symbol + 0.4 * fs + text_width(text, fs * 0.95) + 1.6 * fs
        if x > margin and x + w - 1.6 * fs > width - margin:
            x, y = margin, y + h + 0.3 * fs
        out.append(_legend_symbol(key, x, y, symbol, h, fs))
        out.append(
            f'<text x="{_f(x + symbol + 0.4 * fs)}" y="{_f(y + h / 2 + 0.35 * fs)}">'
            f"{escape(text)}</text>"
        )
        widest = max(widest, x + w - 1.6 * fs)
        x += w
    out.append("</g>")
    return out, y - margin + h + 0.8 * fs, widest + margin


def _legend_symbol(key: str, x: float, y: float, width: float, h: float, fs: float) -> str:
    """A pill with its bus and order marks, an arrow, a fact or a highlight outline."""
    mid = y + h / 2
    if key in ("s", "r", "u"):
        k = {"s": S, "r": R, "u": U}[key]
        pill = 2.2 * fs
        bus = f'<path class="edge {key}" d="M{_f(x + pill)} {_f(mid)}H{_f(x + width)}"/>'
        if k != U:
            marks = _chevrons(k, [x + pill, x + width], mid, 0.9 * fs)
            bus += f'<path class="order {key}" d="{marks}"/>'

        return (
            f'{bus}<g class="key {key}"><rect x="{_f(x)}" y="{_f(y)}" width="{_f(pill)}" '
            f'height="{_f(h)}" rx="{_f(h / 2)}"/><text x="{_f(x + pill / 2)}" '
            f'y="{_f(mid + 0.35 * fs)}" text-anchor="middle">{key}</text></g>'
        )
    if key == "wrap":  # a spine with a mark and two lines
        sx = x + 0.6 * fs
        top, low = y + 0.1 * fs, y + h - 0.1 * fs
        d = f"M{_f(sx)} {_f(y - 0.2 * fs)}V{_f(low)}"
        for line_y in (top, low):
            d += f"M{_f(sx)} {_f(line_y)}H{_f(x + width - 0.3 * fs)}"
        marks = _vchevrons(S, [top, low], sx, 0.8 * fs)
        return f'<path class="edge key-wrap" d="{d}"/><path class="order key-wrap" d="{marks}"/>'
    if key == "precedence":
        return (
            f'<path class="precedence" d="M{_f(x)} {_f(mid)}H{_f(x + width - 2)}" '
            f'marker-end="url(#templan-arrow)"/>'
        )
    if key == "facts":
        return (
            f'<text class="fact needs" x="{_f(x)}" y="{_f(mid - 0.15 * fs)}">needs f</text>'
            f'<text class="fact adds" x="{_f(x)}" y="{_f(mid + 0.75 * fs)}">+ f  \u2212 f</text>'
        )
    return (
        f'<rect class="halo {key}" x="{_f(x + 3)}" y="{_f(y + 1)}" width="{_f(width - 6)}" '
        f'height="{_f(h - 2)}" rx="{_f(h / 2 - 1)}"/>'
    )


#: Prefix and class of each kind of fact under an action's box.
_FACT_KINDS = (
    ("requires", "needs ", "needs"),
    ("adds", "+ ", "adds"),
    ("deletes", "\u2212 ", "deletes"),
)


def _fact_lines(
    tree: Tree, info: dict[str, dict[str, tuple[str, ...]]], max_label: int
) -> list[list[tuple[str, str, str]]]:
    """Per action, the lines under its box: ``(class, text, full text)``."""
    out: list[list[tuple[str, str, str]]] = []
    for name in tree.names:
        spec = info.get(name, {})
        rows = []
        for key, prefix, cls in _FACT_KINDS:
            for fact in spec.get(key, ()):
                rows.append((cls, prefix + clip_label(fact, max_label), prefix + fact))
        out.append(rows)
    return out


def to_svg(
    model_or_domain: object,
    *,
    font_size: float = 12.0,
    highlight: object = None,
    legend: bool = True,
    title: str | None = None,
    max_label: int = 24,
    width: float | None = WIDTH,
    show_facts: bool = False,
    show_precedences: bool = True,
) -> str:
    """Draw a model (or a domain's model) as an SVG document.

    Parameters
    ----------
    model_or_domain : TEM or domain
        A model, or any object with a ``.model`` (a domain); a domain's
        precedences are drawn as dashed arrows between the children of the
        group they order.
    font_size : float
        Text size in pixels; the whole picture scales with it.
    highlight : ModelDiff or iterable, optional
        Groups to mark with a coloured outline: the result of
        :func:`templan.explain.diff` (new, changed and, when drawing the
        older model, removed groups), or an iterable of nodes or action
        collections.
    legend : bool
        Draw the legend: the kinds of group the model has, and what else
        the picture shows (wrapped lines, precedences, facts, highlights).
    title : str, optional
        A heading above the legend.
    max_label : int
        Action (and fact) names longer than this are abbreviated, no two
        alike (the tooltip keeps them whole); see
        :func:`templan.draw.layout.abbreviate`.
    width : float or None
        The width to fit, in pixels (960 by default).  A group whose
        actions would make a wider row is *wrapped*: its children follow
        its pill on lines down a vertical spine, read like text.  None
        draws every action in one row, however wide.
    show_facts : bool
        For a domain, write under each action the facts it needs
        (``needs f``), adds (``+ f``) and deletes (``\u2212 f``, a minus sign).
    show_precedences : bool
        For a domain, draw its ``after:`` precedences as arrows.

    Returns
    -------
    str
        A standalone SVG 1.1 document.

    Raises
    ------
    TemplanError
        If the model is empty.
    UnknownActionError
        If a domain's precedence names an unknown action.
    TypeError
        If `model_or_domain` is neither a model nor a domain, or
        `show_facts` is given for a model without a domain.
    ValueError
        If `width` or `max_label` is not positive.

    Notes
    -----
    O(n) time and output size for n actions (plus O(a^2) for a precedence
    arrows): one element per node (``<g class="group s">``, ``<g
    class="action">``), one path of edges and one of order marks per
    group.  Iterative throughout, so 100,000-deep chains draw.

    Examples
    --------
    >>> import templan
    >>> from templan.draw import to_svg
    >>> svg = to_svg(templan.parse("<{a b} c>"))
    >>> svg.startswith("<?xml") and svg.count('class="action"')
    3
    >>> wide = templan.parse("<" + " ".join(f"step_{i}" for i in range(40)) + ">")
    >>> 'width="960"' in to_svg(wide), 'width="960"' in to_svg(wide, width=None)
    (False, False)
    """
    if width is not None and not width > 0:
        raise ValueError(f"width must be a positive number of pixels or None, not {width!r}")
    if max_label < 1:
        raise ValueError(f"max_label must be at least 1, not {max_label!r}")
    model, pairs = resolve(model_or_domain, "to_svg")
    tree = model._require()
    fs = float(font_size)
    margin = fs
    arrows = _precedence_arrows(tree, pairs) if show_precedences else []
    under: list[float] | None = None
    min_width: list[float] | None = None
    fact_rows: list[list[tuple[str, str, str]]] = []
    if show_facts:
        info = facts(model_or_domain, "to_svg")
        fact_rows = _fact_lines(tree, info, max_label)
        ffs = 0.8 * fs
        under = [0.3 * fs + len(rows) * 1.2 * ffs for rows in fact_rows]
        min_width = [
            max((text_width(text, ffs) for _, text, _ in rows), default=0.0) + 0.9 * fs
            for rows in fact_rows
        ]
    lay = layout(
        tree,
        font_size=fs,
        margin=margin,
        max_label=max_label,
        width=width,
        under=under,
        min_width=min_width,
        arrows=[(a, b) for a, b, _ in arrows],
    )
    marks = _highlights(tree, highlight)

    head: list[str] = []
    legend_h = 0.0
    total_w = lay.width
    if title:
        head.append(
            f'<text class="title" x="{_f(margin)}" y="{_f(margin + fs)}" '
            f'font-size="{_f(fs * 1.25)}" font-weight="bold">{escape(title)}</text>'
        )
        legend_h += 1.8 * fs
    if legend:
        entries = _legend_entries(tree, lay, arrows, fact_rows, marks)
        if entries:
            items, lh, need = _legend(fs, total_w, margin, entries)
            if legend_h:
                items = [f'<g transform="translate(0,{_f(legend_h)})">', *items, "</g>"]
            head.extend(items)
            legend_h += lh
            total_w = max(total_w, need)
    height = lay.height + legend_h

    out: list[str] = []
    add = out.append
    add('<?xml version="1.0" encoding="UTF-8"?>')
    add(
        f'<svg xmlns="http://www.w3.org/2000/svg" class="templan" width="{_f(total_w)}" '
        f'height="{_f(height)}" viewBox="0 0 {_f(total_w)} {_f(height)}" '
        f'font-size="{_f(fs)}">'
    )
    add(f"<title>templan model {escape(notation_preview(tree, tree.root, 200))}</title>")
    add("<style>\n" + _css(fs, bool(fact_rows), bool(lay.line_range)) + "\n</style>")
    add(
        '<defs><marker id="templan-arrow" viewBox="0 0 10 10" refX="9" refY="5" '
        'markerWidth="5" markerHeight="5" orient="auto-start-reverse">'
        f'<path d="M0 0L10 5L0 10Z" fill="{PRECEDENCE}"/></marker></defs>'
    )
    add(f'<rect width="{_f(total_w)}" height="{_f(height)}" fill="#FFFFFF"/>')
    out.extend(head)
    add(f'<g class="tree" transform="translate(0,{_f(legend_h)})">')
    _write_tree(out, tree, lay, fs, marks, arrows, fact_rows)
    add("</g>")
    add("</svg>")
    return "\n".join(out) + "\n"


def _legend_entries(
    tree: Tree,
    lay: Layout,
    arrows: list[tuple[int, int, str]],
    fact_rows: list[list[tuple[str, str, str]]],
    marks: dict[int, str],
) -> list[tuple[str, str]]:
    """The legend's entries: only what the picture shows."""
    present = {tree.kind[v] for v in tree.preorder}
    entries = [
        (key, text)
        for k, key, text in (
            (S, "s", "s-group: children in this order"),
            (R, "r", "r-group: in this order or reversed"),
            (U, "u", "u-group: in any order"),
        )
        if k in present
    ]
    if lay.line_range:
        entries.append(("wrap", "a wide group's children go on in lines, read like text"))
    if arrows:
        entries.append(("precedence", "precondition: a → b means b only after a"))
    if any(fact_rows):
        entries.append(("facts", "needs fact f; makes it true (+) or false (\u2212)"))
    shown = set(marks.values())
    for status, text in (
        ("added", "new group"),
        ("changed", "changed kind or order"),
        ("removed", "group that goes away"),
        ("marked", "highlighted"),
    ):
        if status in shown:
            entries.append((status, text))
    return entries


def _precedence_arrows(tree: Tree, pairs: list[tuple[str, str]]) -> list[tuple[int, int, str]]:
    """``(from child, to child, tooltip)`` for each ordered pair of children."""
    index = tree.index
    found: dict[tuple[int, int], list[str]] = {}
    for before, after in pairs:
        a, b = index[before], index[after]
        if a == b:
            continue
        group, ca, cb = split_point(tree, a, b)
        if tree.kind[group] == S:
            continue  # an s-group already fixes the order (or contradicts it)
        found.setdefault((ca, cb), []).append(f"{after} only after {before}")
    return [(ca, cb, "; ".join(texts)) for (ca, cb), texts in found.items()]


def _write_precedences(out: list[str], lay: Layout, arrows: list[tuple[int, int, str]]) -> None:
    """Brackets under the actions an arrow stands for, and the arrows.

    An arrow inside one row is an arc under it; one between lines of a
    wrapped group runs along the group's spine.
    """
    add = out.append
    add('<g class="precedences">')
    d = [f"M{_f(left)} {_f(y)}H{_f(right)}" for left, right, y in lay.brackets]
    if d:
        add(f'<path class="bracket" d="{"".join(d)}"/>')
    for (_, _, text), points in zip(arrows, lay.arrows):
        (x0, y0), rest = points[0], points[1:]
        if len(points) == 4:
            path = f"M{_f(x0)} {_f(y0)}C" + " ".join(f"{_f(a)} {_f(b)}" for a, b in rest)
        else:
            path = f"M{_f(x0)} {_f(y0)}" + "".join(f"L{_f(a)} {_f(b)}" for a, b in rest)
        add(
            f'<path class="precedence" d="{path}" marker-end="url(#templan-arrow)">'
            f"<title>{escape(text)}</title></path>"
        )
    add("</g>")


def _write_tree(
    out: list[str],
    tree: Tree,
    lay: Layout,
    fs: float,
    marks: dict[int, str],
    arrows: list[tuple[int, int, str]],
    fact_rows: list[list[tuple[str, str, str]]],
) -> None:
    add = out.append
    kind, children, names = tree.kind, tree.children, tree.names
    x, y, w, h, bus = lay.x, lay.y, lay.w, lay.h, lay.bus
    ranges = lay.line_range
    l_first, l_last, l_block = lay.line_first, lay.line_last, lay.line_block
    s_lbus = _fs(lay.line_bus)
    r = h / 2
    # Every coordinate is formatted once (each is used several times).
    sx = _fs(x)
    sy = _fs(y)
    sbus = _fs(bus)
    sbottom = _fs([v + h for v in y])
    dy = 0.35 * fs
    stext = _fs([v + r + dy for v in y])
    sleft = _fs([a - b / 2 for a, b in zip(x, w)])
    sw = _fs(w)
    sh, sr = _f(h), _f(r)
    # Edges: parent down to its bus, the bus, the bus down to each child;
    # for a wrapped group, its spine and one bus (or stub) per line.
    add('<g class="edges">')
    for v in tree.preorder:
        kids = children[v]
        assert kids is not None
        span = ranges.get(v)
        if span is None:
            by = sbus[v]
            d = [f"M{sx[v]} {sbottom[v]}V{by}M{sx[kids[0]]} {by}H{sx[kids[-1]]}"]
            for c in kids:
                d.append(f"M{sx[c]} {by}V{sy[c]}")
        else:
            d = [f"M{sx[v]} {sbottom[v]}V{s_lbus[span[1] - 1]}"]
            for line in range(*span):
                by = s_lbus[line]
                if l_block[line]:
                    d.append(f"M{sx[v]} {by}H{sleft[kids[l_first[line]]]}")
                    continue
                d.append(f"M{sx[v]} {by}H{sx[kids[l_last[line]]]}")
                for j in range(l_first[line], l_last[line] + 1):
                    c = kids[j]
                    d.append(f"M{sx[c]} {by}V{sy[c]}")
        add(f'<path class="edge {LETTER[kind[v]]}" d="{"".join(d)}"/>')
    add("</g>")
    add('<g class="orders">')
    mark = 0.9 * fs
    for v in tree.preorder:
        k = kind[v]
        if k == U:
            continue
        kids = children[v]
        assert kids is not None
        span = ranges.get(v)
        if span is None:
            marks_d = _chevrons(k, [x[c] for c in kids], bus[v], mark)
        else:
            l_bus = lay.line_bus
            parts = [
                _chevrons(k, [x[kids[j]] for j in range(l_first[i], l_last[i] + 1)], l_bus[i], mark)
                for i in range(*span)
                if l_last[i] > l_first[i]
            ]
            parts.append(_vchevrons(k, l_bus[span[0] : span[1]], x[v], mark))
            marks_d = "".join(parts)
        add(f'<path class="order {LETTER[k]}" d="{marks_d}"/>')
    add("</g>")
    if arrows:
        _write_precedences(out, lay, arrows)
    add('<g class="nodes">')
    start, end = tree.start, tree.end
    ffs = 0.8 * fs
    for v in [*tree.preorder, *range(tree.n)]:
        status = marks.get(v)
        halo = ""
        if status:
            halo = (
                f'<rect class="halo {status}" x="{_f(x[v] - w[v] / 2 - 3)}" '
                f'y="{_f(y[v] - 3)}" width="{_f(w[v] + 6)}" height="{_f(h + 6)}" '
                f'rx="{_f(r + 3 if kind[v] else 5)}"/>'
            )
        box = f'x="{sleft[v]}" y="{sy[v]}" width="{sw[v]}" height="{sh}"'
        if kind[v] == LEAF:
            tail = ""
            rows = fact_rows[v] if fact_rows else ()
            if rows:
                tip = "; ".join(full for _, _, full in rows)
                texts = "".join(
                    f'<text class="fact {cls}" x="{sx[v]}" '
                    f'y="{_f(y[v] + h + 0.3 * fs + (j + 0.8) * 1.2 * ffs)}" '
                    f'text-anchor="middle">{escape(text)}</text>'
                    for j, (cls, text, _) in enumerate(rows)
                )
                tail = f'<g class="facts"><title>{escape(tip)}</title>{texts}</g>'
            add(
                f'<g class="action" id="n{v}"><title>{escape(names[v])}</title>{halo}'
                f'<rect class="box" {box} rx="3"/><text x="{sx[v]}" y="{stext[v]}" '
                f'text-anchor="middle">{escape(lay.labels[v])}</text>{tail}</g>'
            )
        else:
            letter = LETTER[kind[v]]
            size = end[v] - start[v] + 1
            inside = notation_preview(tree, v) if size <= 12 else short_name(tree, v)
            tip = escape(f"{letter}-group of {size} actions: {inside}")
            add(
                f'<g class="group {letter}" id="n{v}"><title>{tip}</title>{halo}'
                f'<rect class="box" {box} rx="{sr}"/><text x="{sx[v]}" y="{stext[v]}" '
                f'text-anchor="middle">{letter}</text></g>'
            )
    add("</g>")
