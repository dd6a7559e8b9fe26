"""Text pictures of a model: Graphviz DOT, Mermaid flowcharts, terminal trees.

* :func:`to_dot` writes a Graphviz digraph (``dot -Tsvg``): groups as
  coloured pills, actions as boxes in one row, edges numbered in order.
* :func:`to_mermaid` writes a Mermaid flowchart, which GitHub renders in
  Markdown inside a ````` ```mermaid ````` block.
* :func:`to_tree_text` writes an indented tree with box-drawing characters
  for a terminal (``templan show``), kinds spelled out.

All three walk the tree with an explicit stack (no recursion) and cost
O(n), except that a terminal tree shows at most `max_indent` levels of
guides per line.
"""

from __future__ import annotations

import re

from .._tree import LEAF, R, S, U
from ._common import FILL, LETTER, MEANING, PRECEDENCE, STROKE, resolve, split_point

__all__ = ["to_dot", "to_mermaid", "to_tree_text"]

#: How each kind is shown in DOT and Mermaid labels.
_SYMBOL = {S: "s →", R: "r ↔", U: "u"}


_CONTROL = re.compile("[\x00-\x1f\x7f]")


def _dot_string(text: str) -> str:
    """A double-quoted DOT string.

    Backslashes and quotes are escaped; control characters, which Graphviz
    would copy into its output, are written as ``\\xNN`` text.
    """
    text = _CONTROL.sub(lambda m: f"\\x{ord(m.group()):02x}", text)
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def to_dot(model_or_domain: object, *, name: str = "TEM", legend: bool = True) -> str:
    """The model as a Graphviz DOT digraph.

    Groups are rounded, filled nodes labelled ``s →``, ``r ↔`` or ``u`` in
    the kind's colour; actions are boxes, all on the bottom rank in
    canonical order (``ordering=out``); the edges of s- and r-groups are
    numbered with the children's order.  A domain's precedences between
    children of a u- or r-group are dashed, non-ranking edges.

    Parameters
    ----------
    model_or_domain : TEM or domain
        A model, or any object with a ``.model`` (see :func:`templan.draw.draw`).
    name : str
        The graph's name.
    legend : bool
        Put a one-line key of the kinds under the graph.

    Returns
    -------
    str
        DOT text; ``dot -Tsvg`` renders it.

    Raises
    ------
    TemplanError
        If the model is empty.
    TypeError
        If `model_or_domain` is neither a model nor a domain.

    Notes
    -----
    O(n) text, one node statement per node and one edge per child.

    Examples
    --------
    >>> import templan
    >>> from templan.draw import to_dot
    >>> dot = to_dot(templan.parse("<a b>"), legend=False)
    >>> print("\\n".join(line[:60] for line in dot.splitlines()))
    digraph "TEM" {
      graph [ordering=out, nodesep=0.12, ranksep=0.35];
      node [fontname="DejaVu Sans", fontsize=11, shape=box, styl
      edge [arrowhead=none, fontname="DejaVu Sans", fontsize=9];
      n2 [label="s →", style="rounded,filled", fillcolor="#DCEBF
      n0 [label="a"];
      n1 [label="b"];
      n2 -> n0 [color="#0072B2", label="1"];
      n2 -> n1 [color="#0072B2", label="2"];
      {rank=same; n0; n1;}
    }
    """
    from ._common import notation_preview

    model, pairs = resolve(model_or_domain, "to_dot")
    tree = model._require()
    kind, children, names = tree.kind, tree.children, tree.names
    out = [
        f"digraph {_dot_string(name)} {{",
        "  graph [ordering=out, nodesep=0.12, ranksep=0.35];",
        '  node [fontname="DejaVu Sans", fontsize=11, shape=box, style=rounded, height=0.3];',
        '  edge [arrowhead=none, fontname="DejaVu Sans", fontsize=9];',
    ]
    add = out.append
    if legend:
        add(
            '  graph [labelloc=b, fontname="DejaVu Sans", fontsize=10, label='
            + _dot_string(
                "s → children in this order    r ↔ in this order or reversed    u  in any order"
            )
            + "];"
        )
    for v in tree.preorder:
        k = kind[v]
        add(
            f'  n{v} [label={_dot_string(_SYMBOL[k])}, style="rounded,filled", '
            f'fillcolor="{FILL[k]}", color="{STROKE[k]}", '
            f"tooltip={_dot_string(notation_preview(tree, v))}];"
        )
    for i in range(tree.n):
        add(f"  n{i} [label={_dot_string(names[i])}];")
    for v in tree.preorder:
        k = kind[v]
        colour = STROKE[k]
        for number, c in enumerate(children[v], start=1):  # type: ignore[arg-type]
            label = f', label="{number}"' if k != U else ""
            add(f'  n{v} -> n{c} [color="{colour}"{label}];')
    for before, after in pairs:
        a, b = tree.index[before], tree.index[after]
        if a == b:
            continue
        group, ca, cb = split_point(tree, a, b)
        if kind[group] == S:
            continue
        add(
            f'  n{ca} -> n{cb} [style=dashed, color="{PRECEDENCE}", arrowhead=normal, '
            f"constraint=false, tooltip={_dot_string(f'{after} only after {before}')}];"
        )
    if tree.n > 1:
        add("  {rank=same; " + " ".join(f"n{i};" for i in range(tree.n)) + "}")
    add("}")
    return "\n".join(out) + "\n"


def _mermaid_text(text: str) -> str:
    """Mermaid label text: anything but letters, digits and ``_ -.:`` as ``#code;``."""
    return "".join(
        c if c.isascii() and (c.isalnum() or c in "_-.: ") else f"#{ord(c)};" for c in text
    )


def to_mermaid(model_or_domain: object, *, direction: str = "TD") -> str:
    """The model as a Mermaid flowchart (renders on GitHub and in many wikis).

    Groups are rounded nodes labelled ``s →`` / ``r ↔`` / ``u`` with a class
    per kind (``s``, ``r``, ``u``, coloured by ``classDef``); actions are
    boxes; the edges of s- and r-groups are numbered with the children's
    order.  A domain's precedences are dotted arrows between the children
    they order.

    Parameters
    ----------
    model_or_domain : TEM or domain
        A model, or any object with a ``.model``.
    direction : {"TD", "LR"}
        Top-down (the default) or left to right.

    Returns
    -------
    str
        Flowchart text, to put in a ````` ```mermaid ````` block.

    Raises
    ------
    TemplanError
        If the model is empty.
    ValueError
        If `direction` is not ``"TD"`` or ``"LR"``.

    Notes
    -----
    O(n).  Every label is quoted, and characters Mermaid could read as
    syntax are written as ``#code;`` entities.

    Examples
    --------
    >>> import templan
    >>> from templan.draw import to_mermaid
    >>> print(to_mermaid(templan.parse("{a b}")))
    flowchart TD
      %% templan model {a b}
      %% s: children in this order; r: in this order or reversed; u: in any order
      classDef s fill:#DCEBF7,stroke:#0072B2,color:#000
      classDef r fill:#FBE3D3,stroke:#D55E00,color:#000
      classDef u fill:#D5F0E7,stroke:#009E73,color:#000
      classDef action fill:#FFFFFF,stroke:#4D4D4D,color:#000
      n2(["r #8596;"]):::r
      n0["a"]:::action
      n1["b"]:::action
      n2 -->|1| n0
      n2 -->|2| n1
    """
    if direction not in ("TD", "LR"):
        raise ValueError(f"direction must be 'TD' or 'LR', not {direction!r}")
    from ._common import notation_preview

    model, pairs = resolve(model_or_domain, "to_mermaid")
    tree = model._require()
    kind, children, names = tree.kind, tree.children, tree.names
    preview = notation_preview(tree, tree.root, 80).replace("\n", " ")
    out = [
        f"flowchart {direction}",
        f"  %% templan model {preview}",
        "  %% s: children in this order; r: in this order or reversed; u: in any order",
    ]
    add = out.append
    for k in (S, R, U):
        add(f"  classDef {LETTER[k]} fill:{FILL[k]},stroke:{STROKE[k]},color:#000")
    add("  classDef action fill:#FFFFFF,stroke:#4D4D4D,color:#000")
    for v in tree.preorder:
        k = kind[v]
        add(f'  n{v}(["{_mermaid_text(_SYMBOL[k])}"]):::{LETTER[k]}')
    for i in range(tree.n):
        add(f'  n{i}["{_mermaid_text(names[i])}"]:::action')
    for v in tree.preorder:
        numbered = kind[v] != U
        for number, c in enumerate(children[v], start=1):  # type: ignore[arg-type]
            add(f"  n{v} -->|{number}| n{c}" if numbered else f"  n{v} --> n{c}")
    for before, after in pairs:
        a, b = tree.index[before], tree.index[after]
        if a == b:
            continue
        group, ca, cb = split_point(tree, a, b)
        if kind[group] != S:
            add(f"  n{ca} -.->|after| n{cb}")
    return "\n".join(out) + "\n"


#: How each kind is spelled out in a terminal tree.
_SPELLED = {S: "s-group", R: "r-group", U: "u-group"}


def to_tree_text(model_or_domain: object, *, max_indent: int = 24, ascii: bool = False) -> str:
    """The model as an indented tree for a terminal, kinds spelled out.

    Parameters
    ----------
    model_or_domain : TEM or domain
        A model, or any object with a ``.model``.
    max_indent : int
        Lines show the guides of at most this many levels; deeper ones
        start with ``┆`` (``:`` in ASCII) and the last `max_indent` guides,
        so a 100,000-deep chain stays O(n) text.
    ascii : bool
        Use ``|-- `` and ``\\-- `` instead of box-drawing characters.

    Returns
    -------
    str
        One line per node, ending with a newline.

    Raises
    ------
    TemplanError
        If the model is empty.

    Notes
    -----
    O(n * min(depth, max_indent)) characters, O(n) steps; iterative.

    Examples
    --------
    >>> import templan
    >>> from templan.draw import to_tree_text
    >>> print(to_tree_text(templan.parse("{<[a b c] d> e}")), end="")
    r-group (in this order or reversed)
    ├── s-group (in this order)
    │   ├── u-group (in any order)
    │   │   ├── a
    │   │   ├── b
    │   │   └── c
    │   └── d
    └── e
    """
    if max_indent < 1:
        raise ValueError(f"max_indent must be at least 1, not {max_indent!r}")
    model, _ = resolve(model_or_domain, "to_tree_text")
    tree = model._require()
    kind, children, names = tree.kind, tree.children, tree.names
    if ascii:
        tee, last, pipe, blank, cut = "|-- ", "\\-- ", "|   ", "    ", ":   "
    else:
        tee, last, pipe, blank, cut = "├── ", "└── ", "│   ", "    ", "┆   "

    def label(v: int) -> str:
        k = kind[v]
        if k == LEAF:
            return names[v]
        return f"{_SPELLED[k]} ({MEANING[k]})"

    out = [label(tree.root)]
    # Each line's guides are its parent's plus one, the oldest dropped past
    # max_indent - 1 of them: made once per group (a slice, in C), not per line
    # from a walk up the ancestors (which cost O(max_indent) steps a line).
    width = len(pipe)  # every guide has this many characters
    keep = (max_indent - 1) * width
    # (node, is last child, guides of its line, deeper guides dropped)
    stack: list[tuple[int, bool, str, bool]] = []
    root_kids = children[tree.root]
    if root_kids is not None:
        for j in range(len(root_kids) - 1, -1, -1):
            stack.append((root_kids[j], j == len(root_kids) - 1, "", False))
    append = out.append
    while stack:
        v, is_last, guides, dropped = stack.pop()
        append((cut if dropped else "") + guides + (last if is_last else tee) + label(v))
        kids = children[v]
        if kids is not None:
            inner = guides + (blank if is_last else pipe)
            inner_dropped = dropped
            if len(inner) > keep:
                inner, inner_dropped = inner[len(inner) - keep :] if keep else "", True
            for j in range(len(kids) - 1, -1, -1):
                stack.append((kids[j], j == len(kids) - 1, inner, inner_dropped))
    return "\n".join(out) + "\n"
