"""Saving and loading models as dicts and JSON.

The format is small and readable::

    {
      "format": "templan.tem",
      "version": 1,
      "actions": ["a", "b", "c"],
      "model": "<{a b} c>",
      "n_demos": 2
    }

``model`` is the canonical notation (which fixes the canonical order of
``actions``); a model's future learning depends only on its tree, so
nothing else is needed.  Loading validates every key and raises
:class:`~templan.errors.ModelFormatError`, never ``KeyError``.
"""

from __future__ import annotations

import json
from typing import TYPE_CHECKING, Any

from .errors import ModelFormatError, NotationError, short_repr, shorten

if TYPE_CHECKING:  # pragma: no cover
    from .model import TEM

__all__ = ["to_dict", "from_dict", "to_json", "from_json", "FORMAT", "VERSION"]

FORMAT = "templan.tem"
VERSION = 1
_KEYS = {"format", "version", "actions", "model", "n_demos"}


def to_dict(model: TEM) -> dict[str, Any]:
    """See :meth:`TEM.to_dict`."""
    return {
        "format": FORMAT,
        "version": VERSION,
        "actions": list(model.actions),
        "model": model.notation(),
        "n_demos": model.n_demos,
    }


def from_dict(data: Any) -> TEM:
    """See :meth:`TEM.from_dict`."""
    from .model import TEM
    from .notation import parse

    if not isinstance(data, dict):
        raise ModelFormatError(f"expected a dict (JSON object), got {type(data).__name__}")
    unknown = sorted(short_repr(k) for k in data if k not in _KEYS)
    if unknown:
        shown = unknown[:10] + ([f"... ({len(unknown)} in all)"] if len(unknown) > 10 else [])
        raise ModelFormatError(
            "unknown key"
            + ("s " if len(unknown) > 1 else " ")
            + ", ".join(shown)
            + f" (expected {', '.join(sorted(_KEYS))})"
        )
    fmt = data.get("format", FORMAT)
    if fmt != FORMAT:
        raise ModelFormatError(f"expected {FORMAT!r}, got {short_repr(fmt)}", "format")
    version = data.get("version", VERSION)
    if type(version) is not int or version > VERSION or version < 1:
        raise ModelFormatError(
            f"unsupported version {short_repr(version)} (this templan reads {VERSION})", "version"
        )
    if "model" not in data:
        raise ModelFormatError("missing key (the model in bracket notation)", "model")
    text = data["model"]
    if not isinstance(text, str):
        raise ModelFormatError(f"expected notation text, got {type(text).__name__}", "model")
    if text == "":
        model = TEM()
    else:
        try:
            model = parse(text)
        except NotationError as err:
            raise ModelFormatError(str(err), "model") from None
    if "actions" in data:
        actions = data["actions"]
        if not isinstance(actions, list) or not all(isinstance(a, str) for a in actions):
            raise ModelFormatError("expected a list of action names", "actions")
        if tuple(actions) != model.actions:
            if sorted(actions) == sorted(model.actions):
                reason = "not in the order the model lists them"
            else:
                extra = sorted(set(actions) - set(model.actions))
                lacking = sorted(set(model.actions) - set(actions))
                reason = "do not match the model's actions"
                if extra:
                    reason += f"; not in the model: {', '.join(map(shorten, extra[:5]))}"
                if lacking:
                    reason += f"; not listed: {', '.join(map(shorten, lacking[:5]))}"
            raise ModelFormatError(reason, "actions")
    n_demos = data.get("n_demos", 0)
    if type(n_demos) is not int or n_demos < 0 or n_demos.bit_length() > 63:
        raise ModelFormatError(
            f"expected a count from 0 to 2^63 - 1, got {short_repr(n_demos)}", "n_demos"
        )
    model._n_demos = n_demos
    return model


def to_json(model: TEM, **kwargs: Any) -> str:
    """See :meth:`TEM.to_json`."""
    kwargs.setdefault("indent", 2)
    return json.dumps(to_dict(model), **kwargs)


def from_json(text: str | bytes) -> TEM:
    """See :meth:`TEM.from_json`."""
    if not isinstance(text, (str, bytes, bytearray)):
        raise ModelFormatError(f"expected JSON text, got {type(text).__name__}")
    try:
        data = json.loads(text, parse_int=_parse_int, object_pairs_hook=_unique_keys)
    except RecursionError:  # valid JSON, maybe, but deeper than json.loads goes
        raise ModelFormatError(
            "JSON nested too deeply to read (a model file nests 2 levels: an object "
            "holding a list of names)"
        ) from None
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise ModelFormatError(f"not valid JSON: {err}") from None
    return from_dict(data)


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """A JSON object; a key given twice is a ModelFormatError (json keeps the last)."""
    data = dict(pairs)
    if len(data) < len(pairs):
        seen: set[str] = set()
        twice = next(k for k, _ in pairs if k in seen or seen.add(k))  # type: ignore[func-returns-value]
        raise ModelFormatError(f"the key {shorten(twice)!r} is given twice")
    return data


def _parse_int(text: str) -> int:
    """A JSON integer; one too long for ``int()`` is a ModelFormatError, not a ValueError."""
    try:
        return int(text)
    except ValueError:  # more digits than sys.get_int_max_str_digits() allows
        digits = len(text.lstrip("-"))
        raise ModelFormatError(
            f"an integer of {digits:,} digits, far too large for a model file"
        ) from None
