"""Invisible characters in names: control and formatting characters.

An action name (or a fact) identifies one thing; two names that print the
same must not be two actions.  A zero-width space, a direction override or
a byte-order mark shows as nothing, so ``grasp`` and ``gr\\u200basp`` would
print alike and yet be different actions (a demo that repeats an action
would then be learned as one with an extra action).  Such names are
refused with the character and its place.

Refused: control characters that are not whitespace (NUL, ESC, DEL, C1),
and the invisible formatting characters: soft hyphen, Arabic letter mark,
Mongolian vowel separator, zero-width space, direction marks, embeddings,
overrides and isolates, word joiner and invisible operators, byte-order
mark, interlinear annotation marks and tag characters.  The zero-width
non-joiner and joiner (U+200C, U+200D) spell words in Persian and the Indic
scripts and join emoji, so they are allowed between two characters that
are neither ASCII nor refused themselves, and refused elsewhere.
"""

from __future__ import annotations

import re

__all__: list[str] = []

#: Characters refused in names (whitespace is a separator, checked elsewhere).
INVISIBLE = re.compile(
    "[\x00-\x08\x0e-\x1b\x7f-\x84\x86-\x9f\xad\u061c\u180e\u200b-\u200f\u202a-\u202e"
    "\u2060-\u2064\u2066-\u206f\ufeff\ufff9-\ufffb\U000e0000-\U000e007f]"
)
_JOINERS = "\u200c\u200d"


def invisible(name: str) -> int | None:
    """The index of the first refused invisible character of `name`, or None."""
    for m in INVISIBLE.finditer(name):
        i = m.start()
        if name[i] in _JOINERS and _in_word(name, i):
            continue
        return i
    return None


def _in_word(name: str, i: int) -> bool:
    """Is the joiner at `i` between two non-ASCII characters that are not refused?"""
    if i == 0 or i + 1 >= len(name):
        return False
    before, after = name[i - 1], name[i + 1]
    return (
        before > "\x7f"
        and after > "\x7f"
        and not INVISIBLE.match(before)
        and not INVISIBLE.match(after)
        and not before.isspace()
        and not after.isspace()
    )


def describe(ch: str) -> str:
    """``U+200B ZERO WIDTH SPACE``: a character by code point and Unicode name."""
    import unicodedata

    name = unicodedata.name(ch, "")
    code = f"U+{ord(ch):04X}"
    return f"{code} {name}" if name else f"{code} (a control character)"


def rule(name: str, i: int) -> str:
    """Why `name`, whose character `i` is refused, is a bad name (for messages)."""
    return (
        f"it holds {describe(name[i])} at character {i}, an invisible character: names that"
        " look the same must be the same name"
    )


def escape_invisible(text: str) -> str:
    """`text` with every refused invisible character written as ``\\uXXXX``."""
    if not INVISIBLE.search(text):
        return text
    return INVISIBLE.sub(lambda m: repr(m.group())[1:-1], text)


def replace_invisible(name: str, by: str = "_") -> str:
    """`name` with every refused invisible character replaced by `by` (for ``--sanitize``)."""
    while (i := invisible(name)) is not None:
        name = name[:i] + by + name[i + 1 :]
    return name
