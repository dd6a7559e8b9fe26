"""Writing exact integers of any size, without Python's int-to-str limit.

Plan counts are exact integers and grow fast: ``[a0 ... a1999]`` has
2000! plans (5,736 digits) and a chain of 10^5 r-groups 2^100000 (30,103
digits).  Since Python 3.11, ``str()``, ``repr()``, f-strings and
``json.dumps`` refuse integers of more than 4,300 digits (a guard against
quadratic conversions of untrusted input), and the limit,
``sys.set_int_max_str_digits``, is process-wide: raising it would change
every other thread and library too.  So where the number is the answer
(``templan count``, ``count`` in JSON) :func:`decimal_text` writes it
exactly through the :mod:`decimal` module, which the limit does not cover,
splitting the number in halves so that the conversion stays fast
(O(M(n) log n) with the decimal module's fast multiplication, about 0.1 s
for a million bits); where it is prose, :func:`short_count` gives
``about 3.3e5735``.
"""

from __future__ import annotations

import decimal
import json
import math
from typing import Any

__all__: list[str] = []  # internal module

#: Integers below this are written by ``str`` (well under Python's limit).
_SMALL = 10**1000
#: Bits below which the decimal module converts an int directly.
_BITS = 1024


def decimal_text(n: int) -> str:
    """The exact decimal digits of `n`, however large (no global state touched).

    Examples
    --------
    >>> decimal_text(-1234)
    '-1234'
    >>> text = decimal_text(2**100000)
    >>> len(text), text[:6], text[-4:]
    (30103, '999002', '9376')
    """
    if -_SMALL < n < _SMALL:
        return str(n)
    sign = "-" if n < 0 else ""
    n = abs(n)
    with decimal.localcontext() as ctx:  # this thread's context only, restored on exit
        ctx.prec = decimal.MAX_PREC
        ctx.Emax = decimal.MAX_EMAX
        ctx.Emin = decimal.MIN_EMIN
        ctx.traps[decimal.Inexact] = True
        powers: dict[int, decimal.Decimal] = {}

        def power(bits: int) -> decimal.Decimal:  # 2**bits as a Decimal, memoised
            value = powers.get(bits)
            if value is None:
                if bits <= _BITS:
                    value = decimal.Decimal(1 << bits)
                else:
                    half = bits >> 1
                    value = power(half) * power(bits - half)
                powers[bits] = value
            return value

        # Recursion on halves of the bits: log2(bits / _BITS) deep, not on input depth.
        def convert(value: int, bits: int) -> decimal.Decimal:
            if bits <= _BITS:
                return decimal.Decimal(value)
            half = bits >> 1
            high = value >> half
            low = value - (high << half)
            return convert(high, bits - half) * power(half) + convert(low, half)

        return sign + str(convert(n, n.bit_length()))


def short_count(n: int) -> str:
    """`n` for prose: exact with separators up to 31 digits, else its magnitude.

    Examples
    --------
    >>> short_count(96), short_count(10**6)
    ('96', '1,000,000')
    >>> import math
    >>> short_count(math.factorial(2000))
    'about 3.3 × 10^5735'
    """  # noqa: RUF002
    if n < 0:
        return "-" + short_count(-n)
    if n.bit_length() <= 100:
        return f"{n:,}"
    # log10 without turning a huge int into text.
    shift = max(0, n.bit_length() - 60)
    log = math.log10(n >> shift) + shift * math.log10(2)
    exponent = math.floor(log)
    mantissa = 10 ** (log - exponent)
    if mantissa >= 9.95:
        mantissa, exponent = 1.0, exponent + 1
    return f"about {mantissa:.1f} × 10^{exponent}"  # noqa: RUF001


def decimal_digits(n: int) -> int:
    """The number of decimal digits of ``abs(n)``, exactly, without ``str(n)``.

    Examples
    --------
    >>> decimal_digits(0), decimal_digits(-999), decimal_digits(10**5000)
    (1, 3, 5001)
    """
    n = abs(n)
    if n < _SMALL:
        return len(str(n))
    guess = int(n.bit_length() * 0.30102999566398120)  # log10(2): the count or one less
    if 10**guess <= n:
        guess += 1
    return guess


def dumps_json(data: Any, **options: Any) -> str:
    """``json.dumps(data, **options)``, writing integers of any size exactly.

    Costs one ``json.dumps`` when no integer is too long for ``str()``.
    Otherwise the standard library's pure-Python encoder (the one
    ``json.dumps`` itself uses with ``indent``) runs again with
    :func:`decimal_text` for integers; where that encoder cannot be given
    one (another Python), a walk finds the big integers, shallow copies of
    the dicts and lists that hold them stand in for them, and their digits
    are put in afterwards.

    Examples
    --------
    >>> text = dumps_json({"count": 2**20000, "name": "x"})
    >>> text.startswith('{"count": 3980') and len(text) > 6000
    True
    """
    try:
        return json.dumps(data, **options)
    except ValueError:  # "Exceeds the limit (4300 digits) for integer string conversion"
        if _EXACT_ENCODER:  # another ValueError (NaN, a cycle) comes again from here
            return json.dumps(data, cls=_ExactEncoder, **options)
        found = _find_big(data)
        if not found:
            raise
    return _dumps_swapped(data, found, options)


def _int_text(n: int) -> str:
    return int.__repr__(n) if -_SMALL < n < _SMALL else decimal_text(n)


def _encoder_takes_intstr() -> bool:
    """Does ``json.encoder._make_iterencode`` take ``_intstr`` (CPython 3.6+)?"""
    import inspect

    make = getattr(json.encoder, "_make_iterencode", None)
    try:
        return make is not None and "_intstr" in inspect.signature(make).parameters
    except (TypeError, ValueError):  # pragma: no cover - not introspectable
        return False


_EXACT_ENCODER = _encoder_takes_intstr()


class _ExactEncoder(json.JSONEncoder):
    """``json.JSONEncoder`` whose integers of any size are written exactly.

    ``iterencode`` is the standard library's, always taking its pure-Python
    branch, with :func:`_int_text` for ``int.__repr__``.
    """

    def iterencode(self, o: Any, _one_shot: bool = False) -> Any:
        markers: dict[int, Any] | None = {} if self.check_circular else None
        if self.ensure_ascii:
            encoder = json.encoder.encode_basestring_ascii
        else:
            encoder = json.encoder.encode_basestring
        allow_nan = self.allow_nan

        def floatstr(value: float) -> str:
            if value != value:
                text = "NaN"
            elif value == math.inf:
                text = "Infinity"
            elif value == -math.inf:
                text = "-Infinity"
            else:
                return float.__repr__(value)
            if not allow_nan:
                raise ValueError("Out of range float values are not JSON compliant: " + repr(value))
            return text

        iterencode = json.encoder._make_iterencode(  # type: ignore[attr-defined]
            markers,
            self.default,
            encoder,
            self.indent,
            floatstr,
            self.key_separator,
            self.item_separator,
            self.sort_keys,
            self.skipkeys,
            _one_shot,
            _intstr=_int_text,
        )
        return iterencode(o, 0)


def _dumps_swapped(data: Any, found: list[_Place], options: dict[str, Any]) -> str:
    """:func:`dumps_json` without the standard encoder's internals."""
    big = [value for _, _, value in found]
    swapped = _swap(data, found)
    nonce = 0
    while True:
        marker = f"@templan-int-{nonce}@"
        written = [0]  # tokens written (a shared dict writes its token more than once)

        def default(value: Any, marker: str = marker, written: list[int] = written) -> str:
            if isinstance(value, _Token):
                written[0] += 1
                return f"{marker}{value.index}{marker}"
            raise TypeError(f"Object of type {type(value).__name__} is not JSON serializable")

        text = json.dumps(swapped, default=default, **options)
        if text.count(marker) == 2 * written[0]:
            break
        nonce += 1  # the data itself holds the marker: pick another
    for i, value in enumerate(big):
        text = text.replace(f'"{marker}{i}{marker}"', decimal_text(value))
    return text


class _Token:
    """Stands for the big integer number `index` while ``json.dumps`` runs."""

    __slots__ = ("index",)

    def __init__(self, index: int):
        self.index = index


#: Where a big integer is: (its container, or None for the top, its key, the integer).
_Place = tuple[Any, Any, int]


def _find_big(data: Any) -> list[_Place]:
    """Every integer of `data` too long for ``str``, with where it is (iteratively).

    A dict or list that appears several times is walked once.
    """
    if type(data) is int:
        return [] if -_SMALL < data < _SMALL else [(None, None, data)]
    found: list[_Place] = []
    seen: set[int] = set()
    stack = [data]
    while stack:
        container = stack.pop()
        if id(container) in seen:
            continue
        seen.add(id(container))
        if isinstance(container, dict):
            items: Any = container.items()
        elif isinstance(container, (list, tuple)):
            items = enumerate(container)
        else:
            continue
        for key, value in items:
            if type(value) is int:
                if not -_SMALL < value < _SMALL:
                    found.append((container, key, value))
            elif isinstance(value, (dict, list, tuple)):
                stack.append(value)
    return found


def _swap(data: Any, found: list[_Place]) -> Any:
    """`data` with each big integer replaced by a :class:`_Token`.

    Only the dicts and lists that hold one, directly or below, are copied
    (once each, so shared ones stay shared), children before parents.
    """
    if found and found[0][0] is None:
        return _Token(0)
    spots: dict[int, dict[Any, int]] = {}
    for index, (container, key, _) in enumerate(found):
        spots.setdefault(id(container), {})[key] = index
    copies: dict[int, Any] = {}  # id of a container that holds a big integer -> its copy
    done: set[int] = set()
    stack: list[tuple[Any, bool]] = [(data, False)]
    while stack:
        node, expanded = stack.pop()
        is_dict = isinstance(node, dict)
        if not expanded:
            if id(node) in done:
                continue
            done.add(id(node))
            stack.append((node, True))
            for value in node.values() if is_dict else node:
                if isinstance(value, (dict, list, tuple)) and id(value) not in done:
                    stack.append((value, False))
            continue
        marks = spots.get(id(node), {})
        twin: Any = None
        for key, value in node.items() if is_dict else enumerate(node):
            if key in marks:
                replacement: Any = _Token(marks[key])
            elif isinstance(value, (dict, list, tuple)) and id(value) in copies:
                replacement = copies[id(value)]
            else:
                continue
            if twin is None:
                twin = dict(node) if is_dict else list(node)
            twin[key] = replacement
        if twin is not None:
            copies[id(node)] = twin
    return copies.get(id(data), data)
