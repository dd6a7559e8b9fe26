"""Top-down layout of a model that fits a given width: rows that wrap.

A group whose whole subtree fits the width is drawn as in the thesis'
figures: its actions side by side in one row at the bottom, each group at
its depth, centred over its first and last child, its children hanging
from a horizontal *bus* halfway down to the next level.  The actions stay
in canonical order, which keeps every group's actions side by side (a
group is an interval of that order), so no two edges ever cross.

A group too wide for the room it has is *wrapped*: its pill sits at the
top left, a vertical *spine* runs down from it, and its children follow
in reading order on *lines* branching off the spine, each line as many
consecutive children as fit (each drawn in a row), a child that is itself
wrapped on a line of its own, indented.  Reading a wrapped group is
reading text: left to right, then the next line.

Everything is computed with plain loops over the tree's preorder, never by
recursion: a tree ~n deep (a chain of nested r-groups) is laid out in O(n).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence

from .._tree import LEAF, Tree
from ._common import LETTER

__all__ = ["Layout", "layout", "text_width", "clip_label", "abbreviate"]

# Advance widths of DejaVu Sans / Verdana, in 1/1000 em (a generous
# estimate: a renderer that falls back to a narrower font still fits).
_WIDTHS: dict[str, int] = {}
for _chars, _w in (
    ("0123456789", 640),
    ("abdghnopqu", 640),
    ("ceksvxyz", 590),
    ("fjilrt!|.,:;'", 360),
    ("mw", 960),
    ("ABCDEFGHKNOPQRSTUVXYZ", 740),
    ("IJ", 360),
    ("MW", 960),
    ('_-+=*/\\#%&@~^?"()', 720),
):
    for _c in _chars:
        _WIDTHS[_c] = _w
_DEFAULT_WIDTH = 780  # anything else (wide glyphs, other scripts)

#: Default width of a picture in pixels (about a page or a notebook cell).
WIDTH = 960.0


def text_width(text: str, font_size: float) -> float:
    """Estimated width of `text` in pixels at `font_size` (pure Python, no font files)."""
    get = _WIDTHS.get
    return sum(get(c, _DEFAULT_WIDTH) for c in text) * font_size / 1000.0


# Characters XML 1.0 cannot hold: shown as \xNN or \uNNNN.
_BAD = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff\ufffe\uffff]")


def _fix(match: re.Match[str]) -> str:
    o = ord(match.group())
    return f"\\x{o:02x}" if o < 0x100 else f"\\u{o:04x}"


def shown(text: str) -> str:
    """`text` as a picture shows it: characters XML cannot hold as ``\\xNN`` or ``\\uNNNN``."""
    return _BAD.sub(_fix, text) if _BAD.search(text) else text


def clip_label(text: str, max_chars: int) -> str:
    """`text`, cut to `max_chars` characters with an ellipsis when longer.

    The cut keeps the start and the end of the name (``approach_tray…gear_large``),
    where names that share a prefix usually differ, at word boundaries when
    one is near; :func:`abbreviate` also keeps the labels of different names
    different.

    Examples
    --------
    >>> clip_label("approach_tray_with_gear_large", 24)
    'approach_tray…gear_large'
    >>> clip_label("pick", 24)
    'pick'
    """
    if len(text) <= max_chars:
        return text
    keep = max(0, max_chars - 1)
    tail = _default_tail(text, keep)
    return _cut(text, keep - tail, tail)


_SEPARATORS = frozenset("_- .:/")


def _default_tail(text: str, keep: int) -> int:
    """How much of the end to keep: about 2/5, moved to a word boundary if one is near.

    A boundary is a separator (``_``, ``-``, space, ...) just before the
    kept end or just after the kept start.
    """
    tail0 = keep * 2 // 5
    best, best_score = tail0, -1.0
    n = len(text)
    for t in range(max(0, tail0 - 3), min(keep, tail0 + 3) + 1):
        head = keep - t
        score = 0.0
        if t and text[n - t - 1] in _SEPARATORS:
            score += 2
        if head < n and text[head] in _SEPARATORS:
            score += 1
        score -= abs(t - tail0) * 0.1
        if score > best_score:
            best, best_score = t, score
    return best


def _cut(text: str, head: int, tail: int) -> str:
    return text[:head] + "…" + (text[len(text) - tail :] if tail else "")


def abbreviate(names: Sequence[str], max_chars: int) -> list[str]:
    """Labels for `names`, at most `max_chars` characters, no two alike.

    A name that fits is kept.  A longer one keeps its start and end around
    an ellipsis (:func:`clip_label`); names whose labels would then read
    the same are cut at another place (more of the end, or of the start),
    all of them at the same place when one works, else each the first way
    no other label has taken; as a last resort a number tells them apart.

    Parameters
    ----------
    names : sequence of str
        Distinct names (the actions of a model).
    max_chars : int
        Longest label, at least 1.  Labels stay within it except for the
        numbered last resort when it is below 8 characters.

    Returns
    -------
    list of str
        One label per name, in order; distinct when the names are.

    Raises
    ------
    ValueError
        If `max_chars` is below 1.

    Notes
    -----
    O(total length) when cuts do not collide; a group of k colliding names
    of length at most L costs O(k * L * max_chars).

    Examples
    --------
    >>> abbreviate(["approach_tray_with_gear_large", "approach_tray_with_gear_small"], 20)
    ['approach_tray_…large', 'approach_tray_…small']
    >>> abbreviate(["x_first_suffix", "x_other_suffix"], 10)
    ['x_f…suffix', 'x_o…suffix']
    """
    if max_chars < 1:
        raise ValueError(f"max_label must be at least 1, not {max_chars!r}")
    out = list(names)
    used = {a for a in names if len(a) <= max_chars}
    keep = max_chars - 1
    tail0 = keep * 2 // 5
    # Other places to cut: more of the end, then more of the start.
    tails = [*range(tail0, keep + 1), *range(tail0 - 1, -1, -1)]
    groups: dict[str, list[int]] = {}
    for i, a in enumerate(names):
        if len(a) > max_chars:
            groups.setdefault(clip_label(a, max_chars), []).append(i)
    for label, members in groups.items():
        if len(members) == 1 and label not in used:
            out[members[0]] = label
            used.add(label)
            continue
        for t in tails:  # one cut that tells them all apart
            labels = [_cut(names[i], keep - t, t) for i in members]
            if len(set(labels)) == len(labels) and used.isdisjoint(labels):
                for i, lab in zip(members, labels):
                    out[i] = lab
                used.update(labels)
                break
        else:
            focus = _focus(names, members, max_chars)
            for i in members:
                label = focus.get(i, "")
                if not label or label in used:
                    label = _first_free(names[i], max_chars, tails, used)
                out[i] = label
                used.add(label)
    return out


def _focus(names: Sequence[str], members: list[int], max_chars: int) -> dict[int, str]:
    """Labels showing where each name first differs from the others of its group.

    The first difference is found against the neighbours in sorted order
    (the longest common prefix with any other name is with one of them),
    so a group of k names costs O(k log k) comparisons.
    """
    width = max_chars - 2
    if width < 1:
        return {}
    order = sorted(members, key=lambda i: names[i])
    out = {}
    for j, i in enumerate(order):
        a = names[i]
        p = 0
        for other in (order[j - 1] if j else None, order[j + 1] if j + 1 < len(order) else None):
            if other is not None:
                b = names[other]
                q = 0
                m = min(len(a), len(b))
                while q < m and a[q] == b[q]:
                    q += 1
                p = max(p, q)
        begin = max(0, p - width // 3)
        if begin <= 1:
            out[i] = a[: max_chars - 1] + "…"
        elif begin + width >= len(a) - 1:
            out[i] = "…" + a[len(a) - max_chars + 1 :]
        else:
            out[i] = "…" + a[begin : begin + width] + "…"
    return out


def _first_free(name: str, max_chars: int, tails: list[int], used: set[str]) -> str:
    """The first cut of `name` not in `used`: head/tail cuts, middle windows, numbers."""
    keep = max_chars - 1
    label = clip_label(name, max_chars)
    if label not in used:
        return label
    for t in tails:
        label = _cut(name, keep - t, t)
        if label not in used:
            return label
    width = max_chars - 2
    if width >= 1:
        for p in range(1, len(name) - width):
            label = "…" + name[p : p + width] + "…"
            if label not in used:
                return label
    number = 2
    while True:
        mark = str(number)
        label = name[: max(1, max_chars - 1 - len(mark))] + "…" + mark
        if label not in used:
            return label
        number += 1


class Layout:
    """Positions and sizes of every node of a tree, in pixels.

    Attributes
    ----------
    x : list of float
        Centre of each node's box, by node id.
    y : list of float
        Top of each node's box.
    w : list of float
        Width of each node's box.
    h : float
        Height of every box.
    bus : list of float
        For a group drawn in a row, the height of the line its children
        hang from (0.0 for a leaf or a wrapped group).
    labels : list of str
        The text shown in each box (the action's label, or the kind letter).
    lines : dict
        For each wrapped group, its lines: ``(first, last, bus_y, block)``
        with the positions of the first and last child on the line (in
        the group's children), the height of the line's bus, and whether
        the line holds one wrapped child or one action (a *block*, joined
        to the spine by a stub to its left side at `bus_y`).  Built on
        demand from the flat arrays below.
    line_range : dict
        For each wrapped group, ``(lo, hi)``: its lines are ``lo .. hi - 1``
        in the flat arrays `line_first`, `line_last`, `line_bus` and
        `line_block` (one entry per line; no list per group).
    brackets : list of tuple
        ``(left, right, y)`` of the bars under the actions a precedence
        arrow stands for.
    arrows : list of list
        One polyline or curve per arrow given to :func:`layout`, in order:
        ``[(x, y), ...]``; four points are a cubic Bézier curve, any other
        number a polyline (a route round wrapped lines).
    width, height : float
        Size of the drawing, margins included.
    top : float
        Where the tree starts (room above is left for a legend).
    """

    __slots__ = (
        "arrows",
        "brackets",
        "bus",
        "h",
        "height",
        "labels",
        "line_block",
        "line_bus",
        "line_first",
        "line_last",
        "line_range",
        "top",
        "w",
        "width",
        "x",
        "y",
    )

    def __init__(self) -> None:
        self.x: list[float] = []
        self.y: list[float] = []
        self.w: list[float] = []
        self.h = 0.0
        self.bus: list[float] = []
        self.labels: list[str] = []
        self.line_range: dict[int, tuple[int, int]] = {}
        self.line_first: list[int] = []
        self.line_last: list[int] = []
        self.line_bus: list[float] = []
        self.line_block: list[bool] = []
        self.brackets: list[tuple[float, float, float]] = []
        self.arrows: list[list[tuple[float, float]]] = []
        self.width = 0.0
        self.height = 0.0
        self.top = 0.0

    @property
    def lines(self) -> dict[int, list[tuple[int, int, float, bool]]]:
        """Lines of each wrapped group: ``(first, last, bus_y, block)`` (see the class)."""
        first, last, bus, block = self.line_first, self.line_last, self.line_bus, self.line_block
        return {
            v: [(first[k], last[k], bus[k], block[k]) for k in range(lo, hi)]
            for v, (lo, hi) in self.line_range.items()
        }


def layout(
    tree: Tree,
    *,
    font_size: float = 12.0,
    level_height: float | None = None,
    gap: float | None = None,
    margin: float = 12.0,
    top: float = 0.0,
    max_label: int = 24,
    measure: Callable[[str, float], float] = text_width,
    width: float | None = None,
    labels: Sequence[str] | None = None,
    under: Sequence[float] | None = None,
    min_width: Sequence[float] | None = None,
    arrows: Sequence[tuple[int, int]] = (),
) -> Layout:
    """Lay out `tree` top-down, wrapping groups too wide for `width`.

    Parameters
    ----------
    tree : Tree
        The model's flat tree.
    font_size : float
        Text size in pixels; every other size scales with it.
    level_height : float, optional
        Vertical distance between depths (default ``3.8 * font_size``).
    gap : float, optional
        Horizontal space between neighbouring action boxes
        (default ``0.45 * font_size``).
    margin : float
        Empty border around the drawing.
    top : float
        Extra room above the tree (for a title and legend).
    max_label : int
        Longer action names are abbreviated (:func:`abbreviate`).
    measure : callable
        ``measure(text, font_size) -> width``; the default estimates the
        widths of DejaVu Sans.
    width : float, optional
        Width to fit, margins included; None draws every action in one
        row however wide.  A group whose row would be wider is wrapped;
        the drawing stays within `width` unless one action's box, or the
        indentation of wrapped groups nested deeper than ``width / (2.2 *
        font_size)`` levels, is wider.
    labels : sequence of str, optional
        The text of each action's box (default: the abbreviated names).
    under : sequence of float, optional
        Room to leave under each action's box (for the facts it needs and
        adds).
    min_width : sequence of float, optional
        Smallest width of each action's box.
    arrows : sequence of (int, int)
        Precedence arrows, each between two children of one group (node
        ids); their routes are in :attr:`Layout.arrows`.

    Returns
    -------
    Layout

    Notes
    -----
    O(n + a^2) for n actions and a arrows: a bottom-up pass for the width
    of every subtree in one row, a top-down pass that decides which groups
    wrap and fills their lines, a left-to-right pass over the actions, a
    bottom-up pass for the heights of wrapped groups and a top-down pass
    for positions.  No recursion.
    """
    n = tree.n
    size = len(tree.kind)
    kind, children, parent = tree.kind, tree.children, tree.parent
    start, end = tree.start, tree.end
    preorder = tree.preorder
    fs = font_size
    lh = 3.8 * fs if level_height is None else level_height
    gp = 0.45 * fs if gap is None else gap
    bh = 1.9 * fs
    pad = 0.45 * fs
    half = (lh - bh) / 2
    step = 0.45 * fs  # between nested brackets
    track = 0.6 * fs  # between the tracks of routed arrows
    out = Layout()
    out.h = bh
    out.top = top
    names = tree.names
    text = list(labels) if labels is not None else abbreviate(names, max_label)
    box_labels = text + [""] * (size - n)
    w = [0.0] * size
    min_leaf = 1.6 * fs
    for i in range(n):
        width_i = max(min_leaf, measure(shown(text[i]), fs) + 2 * pad)
        if min_width is not None and min_width[i] > width_i:
            width_i = min_width[i]
        w[i] = width_i
    group_w = max(2.2 * fs, measure("s", fs) + 2 * pad)
    indent = group_w
    depth = [0] * size
    for v in preorder:
        box_labels[v] = LETTER[kind[v]]
        w[v] = group_w
        d = depth[v] + 1
        for c in children[v]:  # type: ignore[union-attr]
            depth[c] = d
    # 1. Bottom-up: width of each subtree in one row, and its depth in rows.
    row_w = w[:n] + [0.0] * (size - n)
    row_d = [0] * size
    for v in reversed(preorder):
        kids = children[v]
        assert kids is not None
        total = gp * (len(kids) - 1)
        deep = 0
        for c in kids:
            total += row_w[c]
            if row_d[c] > deep:
                deep = row_d[c]
        row_w[v] = total
        row_d[v] = deep + 1
    root = tree.root
    # 2. Top-down: which groups wrap, their lines, and the row context
    #    (the root's row, or one line of a wrapped group) of every other node.
    wrap = [False] * size
    ctx = [-1] * size
    c_depth: list[int] = []  # depth of the context's top nodes
    c_rows: list[int] = []  # depth in rows below them
    # Lines of wrapped groups, flat: first and last child position, kind
    # (0 a row, 1 a wrapped child, 2 a lone action), context; range per group.
    l_first: list[int] = []
    l_last: list[int] = []
    l_kind: list[int] = []
    l_ctx: list[int] = []
    l_range: dict[int, tuple[int, int]] = {}
    limit = None if width is None else width - 2 * margin
    if limit is None or kind[root] == LEAF or row_w[root] <= limit:
        c_depth.append(0)
        c_rows.append(row_d[root])
        ctx[root] = 0
    else:
        wrap[root] = True
    room = [0.0] * size
    if wrap[root]:
        room[root] = limit  # type: ignore[assignment]
    for v in preorder:
        kids = children[v]
        assert kids is not None
        if not wrap[v]:
            q = ctx[v]
            for c in kids:
                ctx[c] = q
            continue
        avail = room[v] - indent
        spans: list[tuple[int, int, int]] = []  # (first, last, block)
        run: list[float] = []  # widths of consecutive children drawn in rows
        for j, c in enumerate(kids):
            if kind[c] != LEAF and row_w[c] > avail:
                if run:
                    _fill_lines(spans, j - len(run), run, avail, gp)
                    run = []
                wrap[c] = True
                room[c] = avail
                spans.append((j, j, 1))
            else:
                run.append(row_w[c])
        if run:
            _fill_lines(spans, len(kids) - len(run), run, avail, gp)
        d = depth[v] + 1
        lo = len(l_first)
        for first, last, block in spans:
            l_first.append(first)
            l_last.append(last)
            if block:
                l_kind.append(1)
                l_ctx.append(-1)
                continue
            q = len(c_depth)
            l_ctx.append(q)
            c_depth.append(d)
            if first == last:
                c = kids[first]
                l_kind.append(2 if kind[c] == LEAF else 0)
                c_rows.append(row_d[c])
                ctx[c] = q
                continue
            l_kind.append(0)
            rows = 0
            for j in range(first, last + 1):
                c = kids[j]
                ctx[c] = q
                if row_d[c] > rows:
                    rows = row_d[c]
            c_rows.append(rows)
        l_range[v] = (lo, len(l_first))
    n_ctx = len(c_depth)
    # 3. Left to right: x of every node within its context.
    rel = [0.0] * size
    c_width = [0.0] * n_ctx
    cursor = 0.0
    last_q = -1
    for i in range(n):
        q = ctx[i]
        if q != last_q:
            if last_q >= 0:
                c_width[last_q] = cursor - gp
            cursor = 0.0
            last_q = q
        rel[i] = cursor + w[i] / 2
        cursor += w[i] + gp
    if last_q >= 0:
        c_width[last_q] = cursor - gp
    for v in reversed(preorder):
        if not wrap[v]:
            kids = children[v]
            assert kids is not None
            rel[v] = (rel[kids[0]] + rel[kids[-1]]) / 2
    # 4. What goes under each context's actions: facts, then brackets and
    #    arcs of the arrows inside it, then tracks of arrows routed round
    #    wrapped lines.
    c_under = [0.0] * n_ctx
    if under is not None:
        for i in range(n):
            if under[i] > c_under[ctx[i]]:
                c_under[ctx[i]] = under[i]
    c_facts = c_under[:]
    arcs_in: dict[int, list[int]] = {}
    routes_of: dict[int, list[int]] = {}  # wrapped group -> arrows routed round its lines
    ends_in: dict[int, list[int]] = {}  # context -> nodes where a routed arrow starts or ends
    for k, (ca, cb) in enumerate(arrows):
        q = ctx[ca]
        if q >= 0 and q == ctx[cb]:
            arcs_in.setdefault(q, []).append(k)
        else:
            routes_of.setdefault(parent[ca], []).append(k)
            for c in (ca, cb):
                q = ctx[c]
                if q >= 0 and c not in ends_in.setdefault(q, []):
                    ends_in[q].append(c)
    level: dict[int, int] = {}  # bracket level of each arrow end (0: a leaf, no bracket)
    c_base = [0.0] * n_ctx  # below the facts and brackets, from the boxes' bottom
    c_tracks: dict[int, list[int]] = {}  # context -> routed ends, in track order
    for q in set(arcs_in) | set(ends_in):
        ends = [c for k in arcs_in.get(q, ()) for c in arrows[k]] + ends_in.get(q, [])
        deepest = _bracket_levels(kind, start, end, ends, level)
        extra = deepest * step
        c_base[q] = c_facts[q] + extra
        if q in arcs_in:
            extra += max(
                _arc_depth(fs, _centre(rel, w, start, end, a), _centre(rel, w, start, end, b))
                for a, b in (arrows[k] for k in arcs_in[q])
            )
        if q in ends_in:
            c_tracks[q] = ends_in[q]
            extra += len(ends_in[q]) * track
        c_under[q] += extra + 0.5 * fs
    # 5. Bottom-up: size of every wrapped group, with its lines' offsets.
    blk_w = [0.0] * size
    blk_h = [0.0] * size
    l_top = [0.0] * len(l_first)
    for v in reversed(preorder):
        if not wrap[v]:
            continue
        kids = children[v]
        assert kids is not None
        t = bh + half
        widest = group_w
        lo, hi = l_range[v]
        for k in range(lo, hi):
            l_top[k] = t
            q = l_ctx[k]
            if l_kind[k] == 1:
                c = kids[l_first[k]]
                bottom = t + blk_h[c]
                right = indent + blk_w[c]
            elif l_kind[k] == 2:  # a lone action: no bus
                bottom = t + bh + c_under[q]
                right = indent + c_width[q]
            else:
                bottom = t + half + c_rows[q] * lh + bh + c_under[q]
                right = indent + c_width[q]
            if right > widest:
                widest = right
            t = bottom + half
        blk_w[v] = widest
        blk_h[v] = t - half
    # 6. Top-down: absolute positions.
    x = [0.0] * size
    y = [0.0] * size
    bus = [0.0] * size
    c_x = [0.0] * n_ctx
    c_top = [0.0] * n_ctx
    base = margin + top
    ox = [0.0] * size
    oy = [0.0] * size
    right_edge = margin + group_w
    l_bus = [0.0] * len(l_first)
    if wrap[root]:
        ox[root], oy[root] = margin, base
        bottom = base + blk_h[root]
    else:
        c_x[0], c_top[0] = margin, base
        bottom = base + c_rows[0] * lh + bh + c_under[0]
    for v in preorder:
        if not wrap[v]:
            continue
        kids = children[v]
        assert kids is not None
        x[v] = ox[v] + group_w / 2
        left, top_v = ox[v] + indent, oy[v]
        y[v] = top_v
        lo, hi = l_range[v]
        for k in range(lo, hi):
            t = top_v + l_top[k]
            kind_k = l_kind[k]
            if kind_k == 1:
                c = kids[l_first[k]]
                ox[c], oy[c] = left, t
                l_bus[k] = t + bh / 2
            elif kind_k == 2:
                q = l_ctx[k]
                c_x[q], c_top[q] = left, t
                l_bus[k] = t + bh / 2
            else:
                q = l_ctx[k]
                c_x[q], c_top[q] = left, t + half
                l_bus[k] = t
    for q in range(n_ctx):
        if c_x[q] + c_width[q] > right_edge:
            right_edge = c_x[q] + c_width[q]
    floor = [c_top[q] + c_rows[q] * lh for q in range(n_ctx)]
    for i in range(n):
        q = ctx[i]
        x[i] = c_x[q] + rel[i]
        y[i] = floor[q]
    for v in preorder:
        if wrap[v]:
            continue
        q = ctx[v]
        x[v] = c_x[q] + rel[v]
        y[v] = c_top[q] + (depth[v] - c_depth[q]) * lh
        bus[v] = y[v] + bh + half
    out.x, out.y, out.w, out.bus, out.labels = x, y, w, bus, box_labels
    out.line_range, out.line_first, out.line_last, out.line_bus = l_range, l_first, l_last, l_bus
    out.line_block = [k != 0 for k in l_kind]
    # 7. Arrows: arcs inside a context, routes round wrapped lines.
    if arrows:
        _place_arrows(
            out,
            tree,
            arrows,
            ctx,
            floor,
            c_facts,
            c_base,
            c_tracks,
            level,
            arcs_in,
            routes_of,
            wrap,
            ox,
            oy,
            fs,
        )
    out.width = max(right_edge + margin, 2 * margin + group_w)
    out.height = bottom + margin
    return out


def _greedy(widths: list[float], cap: float, gap: float) -> list[int]:
    """Where lines start when `widths` fill lines of at most `cap`, greedily."""
    starts = [0]
    used = widths[0]
    for j in range(1, len(widths)):
        if used + gap + widths[j] <= cap:
            used += gap + widths[j]
        else:
            starts.append(j)
            used = widths[j]
    return starts


def _fill_lines(
    lines: list[tuple[int, int, int]], first: int, widths: list[float], avail: float, gap: float
) -> None:
    """Append ``(first, last, 0)`` lines for consecutive children of these `widths`.

    As few lines as fit `avail`, made about equally long: the narrowest
    width that needs no more lines than `avail` does (bisection), so a
    group slightly too wide splits in halves instead of leaving one child
    alone on its last line.
    """
    if len(widths) == 1:
        lines.append((first, first, 0))
        return
    starts = _greedy(widths, avail, gap)
    if len(starts) > 1:
        lo, hi = max(widths), max(avail, max(widths))
        for _ in range(24):
            mid = (lo + hi) / 2
            if len(_greedy(widths, mid, gap)) <= len(starts):
                hi = mid
            else:
                lo = mid
        starts = _greedy(widths, hi, gap)
    ends = [*starts[1:], len(widths)]
    for a, b in zip(starts, ends):
        lines.append((first + a, first + b - 1, 0))


def _centre(rel: list[float], w: list[float], start: list[int], end: list[int], v: int) -> float:
    """Middle of the boxes of the actions under `v` (in any one frame)."""
    first, last = start[v], end[v]
    return (rel[first] - w[first] / 2 + rel[last] + w[last] / 2) / 2


def _arc_depth(fs: float, x1: float, x2: float) -> float:
    return min(6.0 * fs, max(1.6 * fs, 0.18 * abs(x2 - x1)))


def _bracket_levels(
    kind: list[int], start: list[int], end: list[int], ends: list[int], level: dict[int, int]
) -> int:
    """Give each group in `ends` its bracket level (1, 2, ...); return the deepest.

    A bracket sits below every bracket of a smaller group inside it; a leaf
    gets level 0 (no bracket).
    """
    groups = sorted({v for v in ends if kind[v] != LEAF}, key=lambda v: end[v] - start[v])
    deepest = 0
    for i, v in enumerate(groups):
        inner = [level[u] for u in groups[:i] if start[v] <= start[u] and end[u] <= end[v]]
        level[v] = 1 + max(inner, default=0)
        deepest = max(deepest, level[v])
    for v in ends:
        level.setdefault(v, 0)
    return deepest


def _place_arrows(
    out: Layout,
    tree: Tree,
    arrows: Sequence[tuple[int, int]],
    ctx: list[int],
    floor: list[float],
    c_facts: list[float],
    c_base: list[float],
    c_tracks: dict[int, list[int]],
    level: dict[int, int],
    arcs_in: dict[int, list[int]],
    routes_of: dict[int, list[int]],
    wrap: list[bool],
    ox: list[float],
    oy: list[float],
    fs: float,
) -> None:
    x, w, h = out.x, out.w, out.h
    start, end = tree.start, tree.end
    step = 0.45 * fs
    track = 0.6 * fs
    half = (3.8 * fs - h) / 2

    def span(v: int) -> tuple[float, float]:
        first, last = start[v], end[v]
        return x[first] - w[first] / 2, x[last] + w[last] / 2

    def facts_bottom(q: int) -> float:
        return floor[q] + h + c_facts[q]

    brackets = []
    for v, lev in sorted(level.items()):
        if lev and ctx[v] >= 0:
            left, right = span(v)
            brackets.append((left + 2, right - 2, facts_bottom(ctx[v]) + lev * step))
    out.brackets = brackets
    routes: list[list[tuple[float, float]]] = [[] for _ in arrows]
    for q, ks in arcs_in.items():
        base = floor[q] + h + c_base[q]
        for k in ks:
            ca, cb = arrows[k]
            l1, r1 = span(ca)
            l2, r2 = span(cb)
            x1, x2 = (l1 + r1) / 2, (l2 + r2) / 2
            y1 = facts_bottom(q) + level[ca] * step
            y2 = facts_bottom(q) + level[cb] * step
            low = base + _arc_depth(fs, x1, x2)
            routes[k] = [(x1, y1), (x1, low), (x2, low), (x2, y2 + 1)]
    # Routed arrows: down from the start's bracket to a track under its line,
    # left to a lane beside the group's spine, along it, and back in to the end.
    track_y: dict[int, float] = {}
    for q, ends in c_tracks.items():
        below = floor[q] + h + c_base[q]
        for k in arcs_in.get(q, ()):
            below = max(below, routes[k][1][1])
        for j, c in enumerate(ends):
            track_y[c] = below + (j + 1) * track
    for g, ks in routes_of.items():
        spine = x[g]
        for lane_no, k in enumerate(ks):
            lane = spine - 0.35 * fs * (lane_no + 1)
            points: list[tuple[float, float]] = []
            for which, c in enumerate(arrows[k]):
                if wrap[c]:  # under the wrapped child's pill
                    ax = ox[c] + w[c] / 4
                    ay = oy[c] + h
                    ty = ay + half / 2
                else:
                    left, right = span(c)
                    ax = (left + right) / 2
                    ay = facts_bottom(ctx[c]) + level.get(c, 0) * step
                    ty = track_y[c]
                leg = [(ax, ay), (ax, ty), (lane, ty)]
                points.extend(leg if which == 0 else reversed(leg))
            ex, ey = points[-1]
            points[-1] = (ex, ey + 1)
            routes[k] = points
    out.arrows = routes
