"""Show a model: SVG pictures, Graphviz DOT, Mermaid and terminal trees.

:func:`draw` is the one entry point (``templan.draw(model, "model.svg")``);
the writers behind it can be used directly:

* :func:`to_svg`: a pure-Python SVG picture, the tree top-down with the
  actions in rows that wrap to fit a width, groups coloured by kind, order
  marks and a legend; for a domain, its precedences and (optionally) the
  facts each action needs and adds;
* :func:`to_png`, :func:`to_pdf`: that picture as PNG or PDF (the optional
  ``render`` extra, CairoSVG);
* :func:`to_dot`: Graphviz DOT text;
* :func:`to_mermaid`: a Mermaid flowchart (renders on GitHub);
* :func:`to_tree_text`: an indented terminal tree.

Every writer also takes a domain (any object with a ``.model``) and draws
its precedences between the children they order.  None of them but PNG
and PDF needs a third-party package, and none recurses on the depth of
the tree.

This package is callable: ``templan.draw(model)`` works whether
``templan.draw`` names this function or, once imported, the package.
"""

from __future__ import annotations

import os
import sys
import types
from collections.abc import Callable
from typing import Any, Literal, overload

from .raster import to_pdf, to_png
from .svg import to_svg
from .text import to_dot, to_mermaid, to_tree_text

__all__ = [
    "draw",
    "to_svg",
    "to_png",
    "to_pdf",
    "to_dot",
    "to_mermaid",
    "to_tree_text",
    "FORMATS",
    "BINARY_FORMATS",
]

#: Output formats of :func:`draw`, and the file suffixes that select them.
FORMATS: dict[str, tuple[str, ...]] = {
    "svg": (".svg",),
    "png": (".png",),
    "pdf": (".pdf",),
    "dot": (".dot", ".gv"),
    "mermaid": (".mmd", ".mermaid"),
    "tree": (".txt",),
}

#: The formats whose drawing is bytes, not text (they need the ``render`` extra).
BINARY_FORMATS = frozenset({"png", "pdf"})

_WRITERS: dict[str, Callable[..., str | bytes]] = {
    "svg": to_svg,
    "png": to_png,
    "pdf": to_pdf,
    "dot": to_dot,
    "mermaid": to_mermaid,
    "tree": to_tree_text,
}


def _format_for(path: str | os.PathLike[str] | None, format: str | None) -> str:
    if format is not None:
        if not isinstance(format, str):
            raise TypeError(
                f"format must be a str ({', '.join(_WRITERS)}), not {type(format).__name__}"
            )
        if format not in _WRITERS:
            hint = ""
            if format.lower() in ("jpg", "jpeg", "gif", "webp"):
                hint = "; for a raster picture, write PNG"
            raise ValueError(f"unknown format {format!r}: use one of {', '.join(_WRITERS)}{hint}")
        return format
    if path is None:
        return "svg"
    suffix = os.path.splitext(os.fspath(path))[1].lower()
    for name, suffixes in FORMATS.items():
        if suffix in suffixes:
            return name
    known = ", ".join(s for suffixes in FORMATS.values() for s in suffixes)
    raise ValueError(
        f"cannot tell the format from {os.fspath(path)!r}: name the file {known}, or pass format="
    )


@overload
def draw(
    model_or_domain: object,
    path: None = None,
    *,
    format: Literal["png", "pdf"],
    **options: Any,
) -> bytes: ...
@overload
def draw(
    model_or_domain: object,
    path: None = None,
    *,
    format: Literal["svg", "dot", "mermaid", "tree"] | None = None,
    **options: Any,
) -> str: ...
@overload
def draw(
    model_or_domain: object,
    path: str | os.PathLike[str],
    *,
    format: str | None = None,
    **options: Any,
) -> None: ...
@overload
def draw(
    model_or_domain: object,
    path: str | os.PathLike[str] | None = None,
    *,
    format: str | None = None,
    **options: Any,
) -> str | bytes | None: ...
def draw(
    model_or_domain: object,
    path: str | os.PathLike[str] | None = None,
    *,
    format: str | None = None,
    **options: Any,
) -> str | bytes | None:
    """Draw a model (or a domain's model) as SVG, PNG, PDF, DOT, Mermaid or a text tree.

    Parameters
    ----------
    model_or_domain : TEM or domain
        A model, or any object whose ``.model`` is a TEM (a domain); a
        domain's precedences are drawn as arrows between the children of
        the group they order.
    path : str or path-like, optional
        Where to write the drawing (text as UTF-8).  Without it, the
        drawing is returned.
    format : {"svg", "png", "pdf", "dot", "mermaid", "tree"}, optional
        The output format; by default ``"svg"``, or the one the suffix of
        `path` names (``.svg``, ``.png``, ``.pdf``, ``.dot``/``.gv``,
        ``.mmd``/``.mermaid``, ``.txt``).  PNG and PDF need the optional
        ``render`` extra (``pip install "templan[render]"``).
    **options
        Passed to the writer: :func:`to_svg` (``width``, ``font_size``,
        ``show_facts``, ``show_precedences``, ``highlight``, ``legend``,
        ``title``, ``max_label``; :func:`to_png` and :func:`to_pdf` take
        the same, PNG also ``scale``), :func:`to_dot` (``name``,
        ``legend``), :func:`to_mermaid` (``direction``) or
        :func:`to_tree_text` (``max_indent``, ``ascii``).

    Returns
    -------
    str, bytes or None
        The drawing when `path` is None (bytes for PNG and PDF), else None
        (the file is written).

    Raises
    ------
    ValueError
        If the format is unknown or cannot be told from `path`, or an
        option's value is out of range.
    ImportError
        For PNG or PDF without the ``render`` extra; the message says what
        to install.
    TemplanError
        If the model is empty.
    UnknownActionError
        If a domain's precedence names an action the model lacks.
    TypeError
        If `model_or_domain` is neither a model nor a domain, or an option
        does not belong to the format.
    OSError
        If the file cannot be written (nothing is written then: the
        drawing goes to a temporary file beside `path`, renamed over it
        when complete).

    See Also
    --------
    templan.TEM.explain : the same model in plain English.
    templan.explain.diff : what changed between two models (``highlight=``).

    Notes
    -----
    O(n) for every format; the drawing is built in memory first, so a bad
    option never leaves a half-written file.

    Examples
    --------
    >>> import templan
    >>> model = templan.parse("<{pick place} pour>")
    >>> svg = templan.draw(model)
    >>> svg.count('class="group'), svg.count('class="action"')
    (2, 3)
    >>> print(templan.draw(model, format="tree"), end="")
    s-group (in this order)
    ├── r-group (in this order or reversed)
    │   ├── pick
    │   └── place
    └── pour
    """
    kind = _format_for(path, format)
    data = _WRITERS[kind](model_or_domain, **options)
    if path is None:
        return data
    _write(path, data)
    return None


def _write(path: str | os.PathLike[str], data: str | bytes) -> None:
    """Write `data` to `path` safely (``templan._io``: never half a file; links,
    FIFOs, devices and the file's mode are kept)."""
    from .._io import write_bytes

    write_bytes(path, data if isinstance(data, bytes) else data.encode("utf-8"))


class _CallableModule(types.ModuleType):
    """The package itself forwards calls to :func:`draw`.

    ``templan.draw`` is both a lazily loaded function and this subpackage;
    importing the subpackage makes Python bind the package to the name, so
    the package must behave like the function.
    """

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        return draw(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule


#: Models with more actions than this show as text in notebooks (an SVG
#: of thousands of boxes helps nobody and slows the notebook down).
REPR_LIMIT = 2000


def _repr_svg(model: Any) -> str | None:
    """SVG for Jupyter, or None (no picture) for empty or huge models."""
    if model._tree is None or model._tree.n > REPR_LIMIT:
        return None
    return to_svg(model)


def _repr_html(model: Any) -> str:
    """A notebook cell: the notation and plan count above the picture."""
    from html import escape

    from ..explain import plan_count_text
    from ._common import notation_preview

    tree = model._tree
    if tree is None:
        return "<code>templan.TEM()</code> (empty model)"
    text = notation_preview(tree, tree.root, 300)
    head = (
        f'<div style="font-family:monospace">{escape(text)}</div>'
        f"<div>{tree.n} actions, {len(tree.preorder)} groups, "
        f"{escape(plan_count_text(model.count()))}</div>"
    )
    svg = _repr_svg(model)
    if svg is None:
        return (
            f'<div class="templan-model">{head}<div>(too large to draw here: use '
            "templan.draw(model, 'model.svg'))</div></div>"
        )
    body = svg.split("\n", 1)[1]  # drop the XML declaration
    return f'<div class="templan-model">{head}<div style="overflow-x:auto">{body}</div></div>'
