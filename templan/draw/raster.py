"""PNG and PDF pictures of a model: the SVG picture, converted by CairoSVG.

CairoSVG (maintained by CourtBouillon, the authors of WeasyPrint) renders
SVG with the Cairo graphics library; it is the optional ``render`` extra,
``pip install "templan[render]"``, and needs Cairo itself (``libcairo2``
on Debian and Ubuntu, present on most desktops).  It is imported only when
a PNG or PDF is asked for.
"""

from __future__ import annotations

import math
from typing import Any

from .svg import to_svg

__all__ = ["to_png", "to_pdf", "INSTALL_HINT"]

#: How to get the converter.
INSTALL_HINT = 'pip install "templan[render]"'

# Cairo cannot make an image wider or taller than this (pixels).
_CAIRO_LIMIT = 32767


def _cairosvg() -> Any:
    """The cairosvg module, or an ImportError saying how to install it."""
    try:
        import cairosvg
    except ImportError as err:
        raise ImportError(f"PNG and PDF output needs CairoSVG: {INSTALL_HINT}") from err
    except OSError as err:  # cairocffi found no Cairo library
        raise ImportError(
            "PNG and PDF output needs the Cairo library for CairoSVG "
            f"(Debian/Ubuntu: apt-get install libcairo2): {err}"
        ) from err
    return cairosvg


def _size(svg: str) -> tuple[float, float]:
    head = svg[: svg.index(">", svg.index("<svg")) + 1]
    width = float(head.split(' width="', 1)[1].split('"', 1)[0])
    height = float(head.split(' height="', 1)[1].split('"', 1)[0])
    return width, height


def _pixels(size: float) -> str:
    """A picture's side in pixels, for a message: ``1200``, or ``1.2e+308`` when huge."""
    return str(round(size)) if size < 1e15 else f"{size:.3g}"


def to_png(model_or_domain: object, *, scale: float = 2.0, **options: Any) -> bytes:
    """The SVG picture of a model (or domain) as PNG bytes.

    Parameters
    ----------
    model_or_domain : TEM or domain
        What to draw (see :func:`templan.draw.to_svg`).
    scale : float
        Pixels per SVG pixel: 2 (the default) gives sharp text on
        high-density screens and in print, 1 the picture's own size.
    **options
        Passed to :func:`templan.draw.to_svg` (``width``, ``font_size``,
        ``show_facts``, ...).

    Returns
    -------
    bytes
        A PNG image (white background).

    Raises
    ------
    ImportError
        If CairoSVG (the ``render`` extra) or the Cairo library is missing.
    ValueError
        If `scale` is not a positive finite number, or the image would be
        smaller than a pixel or larger than Cairo can make (32,767 pixels
        a side): draw SVG instead, or give a smaller `scale` or `width`.

    Notes
    -----
    O(n) to build the SVG, then Cairo's rendering time, about proportional
    to the image's area.
    """
    if isinstance(scale, bool) or not isinstance(scale, (int, float)):
        raise TypeError(f"scale must be a number, not {type(scale).__name__}")
    if not 0 < scale < math.inf:
        raise ValueError(f"scale must be a positive finite number, not {scale!r}")
    svg = to_svg(model_or_domain, **options)
    width, height = _size(svg)
    if min(width, height) * scale < 1:
        raise ValueError(
            f"the picture would be {width * scale:.3g} x {height * scale:.3g} pixels, less "
            "than a pixel: pass a larger scale"
        )
    if max(width, height) * scale > _CAIRO_LIMIT:
        raise ValueError(
            f"the picture would be {_pixels(width * scale)} x {_pixels(height * scale)} "
            f"pixels, more than a PNG can be made here ({_CAIRO_LIMIT} a side): write SVG, "
            "or pass a smaller scale or width"
        )
    data: bytes = _cairosvg().svg2png(bytestring=svg.encode("utf-8"), scale=scale)
    return data


def to_pdf(model_or_domain: object, **options: Any) -> bytes:
    """The SVG picture of a model (or domain) as a one-page PDF, in vector form.

    Parameters
    ----------
    model_or_domain : TEM or domain
        What to draw (see :func:`templan.draw.to_svg`).
    **options
        Passed to :func:`templan.draw.to_svg`.

    Returns
    -------
    bytes
        A PDF document whose page is the picture's size (1 px = 0.75 pt).

    Raises
    ------
    ImportError
        If CairoSVG (the ``render`` extra) or the Cairo library is missing.

    Notes
    -----
    O(n) to build the SVG and to convert it; text stays text.
    """
    svg = to_svg(model_or_domain, **options)
    data: bytes = _cairosvg().svg2pdf(bytestring=svg.encode("utf-8"))
    return data
