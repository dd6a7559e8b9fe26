"""Variants: demos over different action sets, one model per variant.

A TEM models demos that all use the same actions.  Demos of a task that can
be done in several ways, or with optional steps, do not; the thesis
(Chapter 6) suggests one TEM per way.  :func:`learn_variants` groups the
demos by action set, learns one model per group, and :meth:`Variants.check`
says which variant a plan fits, or why it fits none.

With *optional* actions, demos whose action sets differ only in them belong
to one variant: its model is the TEM of the actions every one of its demos
has (the core), plus each optional action allowed once or not at all,
strictly inside the smallest core group that contains it in every demo that
has it (a :class:`~templan.robust.RobustTEM`).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ..check import PlanCheck
from ..errors import DemoError, UnknownActionError
from ..learn import check_sequence, validate_names

if TYPE_CHECKING:  # pragma: no cover
    from ..model import TEM
    from ._free import RobustTEM

__all__ = ["learn_variants", "Variants", "Variant", "VariantCheck"]


@dataclass(frozen=True)
class Variant:
    """One way of doing the task: its actions, its demos and its model.

    Attributes
    ----------
    index : int
        0-based, in order of first demo.
    actions : tuple of str
        Every action of the variant, in the order of its first demo (then
        optional actions that demo lacks).
    optional : tuple of str
        The actions some of its demos lack.
    demos : tuple of int
        Indices of its demos in the input.
    model : TEM or RobustTEM
        A TEM when nothing is optional, else the core TEM with the optional
        actions.
    """

    index: int
    actions: tuple[str, ...]
    optional: tuple[str, ...]
    demos: tuple[int, ...]
    model: TEM | RobustTEM

    @property
    def required(self) -> tuple[str, ...]:
        """The actions every plan of the variant has."""
        opt = set(self.optional)
        return tuple(a for a in self.actions if a not in opt)

    def __str__(self) -> str:
        n = len(self.demos)
        return f"variant {self.index} ({n} demo{'s' if n != 1 else ''}): {self.model}"


@dataclass(frozen=True)
class VariantCheck:
    """Which variant a plan fits, or why it fits none.  Truthy when it fits one.

    Attributes
    ----------
    ok : bool
    variant : int or None
        The first variant the plan fits.
    fits : tuple of int
        Every variant it fits.
    reasons : tuple of str
        One line per variant: ``"fits"``, the actions it lacks or has that
        the variant does not use, or the first problem of its check.
    checks : tuple of PlanCheck or None
        Each variant's check (None when the action sets already differ).
    plan : tuple of str
    """

    ok: bool
    variant: int | None
    fits: tuple[int, ...]
    reasons: tuple[str, ...]
    checks: tuple[PlanCheck | None, ...]
    plan: tuple[str, ...] = ()

    def __bool__(self) -> bool:
        return self.ok

    def __str__(self) -> str:
        if self.ok:
            return f"fits variant {self.variant}"
        lines = ["fits no variant:"]
        lines.extend(f"  variant {i}: {r}" for i, r in enumerate(self.reasons))
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "ok": self.ok,
            "variant": self.variant,
            "fits": list(self.fits),
            "reasons": list(self.reasons),
        }


class Variants:
    """The models of a task's variants, checked together.

    Returned by :func:`learn_variants`; iterate over it for the
    :class:`Variant` objects.

    Examples
    --------
    >>> from templan.robust import learn_variants
    >>> v = learn_variants([list("abcd"), list("bacd"), list("abxd")])
    >>> len(v), [str(x.model) for x in v]
    (2, ['<{a b} c d>', '<a b x d>'])
    >>> v.check(list("bacd")).variant
    0
    >>> print(v.check(list("abdc")))
    fits no variant:
      variant 0: position 2: 'd' is out of order in <{a b} c d> (expected 'c')
      variant 1: lacks 'x'; has 'c', which it does not use
    """

    __slots__ = ("variants",)

    def __init__(self, variants: Sequence[Variant]):
        self.variants = tuple(variants)

    def __len__(self) -> int:
        return len(self.variants)

    def __iter__(self) -> Iterator[Variant]:
        return iter(self.variants)

    def __getitem__(self, i: int) -> Variant:
        return self.variants[i]

    def __str__(self) -> str:
        return "\n".join(str(v) for v in self.variants)

    def __repr__(self) -> str:
        return f"<Variants: {len(self.variants)}>"

    def accepts(self, plan: Sequence[str]) -> bool:
        """Does `plan` fit some variant? O(n) per variant."""
        return bool(self.check(plan))

    def check(self, plan: Sequence[str]) -> VariantCheck:
        """Which variant `plan` fits, or why it fits none.

        Raises
        ------
        DemoError
            If `plan` is a bare string.
        """
        seq = tuple(check_sequence(plan, None, "plan"))
        have = {a for a in seq if isinstance(a, str)}
        fits: list[int] = []
        reasons: list[str] = []
        checks: list[PlanCheck | None] = []
        for v in self.variants:
            allowed = set(v.actions)
            lacks = [a for a in v.required if a not in have]
            extra = sorted(
                {a if isinstance(a, str) else repr(a) for a in seq} - allowed,
                key=lambda a: seq.index(a) if a in seq else 0,
            )
            if lacks or extra:
                parts = []
                if lacks:
                    parts.append("lacks " + ", ".join(repr(a) for a in lacks[:6]))
                if extra:
                    parts.append(
                        "has " + ", ".join(repr(a) for a in extra[:6]) + ", which it does not use"
                    )
                reasons.append("; ".join(parts))
                checks.append(None)
                continue
            result = v.model.check(seq)  # type: ignore[arg-type]
            checks.append(result)
            if result:
                fits.append(v.index)
                reasons.append("fits")
            else:
                reasons.append(str(result.problems[0]))
        return VariantCheck(
            bool(fits),
            fits[0] if fits else None,
            tuple(fits),
            tuple(reasons),
            tuple(checks),
            seq,  # type: ignore[arg-type]
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "variants": [
                {
                    "actions": list(v.actions),
                    "optional": list(v.optional),
                    "demos": list(v.demos),
                    "model": str(v.model),
                }
                for v in self.variants
            ]
        }


def _components(sets: list[frozenset[str]]) -> list[int]:
    """Merge action sets that are equal or differ by one action, transitively.

    Union-find over the distinct sets (O(V^2) for V of them), so demos that
    use the same actions always share a component.
    """
    distinct = list(dict.fromkeys(sets))
    where = {s: i for i, s in enumerate(distinct)}
    parent = list(range(len(distinct)))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i in range(len(distinct)):
        for j in range(i + 1, len(distinct)):
            if len(distinct[i] ^ distinct[j]) == 1:
                parent[find(j)] = find(i)
    return [find(where[s]) for s in sets]


def learn_variants(
    demos: Iterable[Sequence[str]],
    *,
    optional: str | Iterable[str] | None = None,
) -> Variants:
    """Group demos by the actions they use and learn one model per group.

    Parameters
    ----------
    demos : iterable of sequence of str
        Demonstrations, each listing its actions once; different demos may
        use different actions.
    optional : None, "auto" or list of str
        None: one variant per distinct action set.  A list: those actions
        are optional, so demos whose action sets differ only in them share a
        variant.  ``"auto"``: demos with the same action set share a variant,
        and so do action sets that differ by a single action (directly or
        through a chain of such sets); the actions not in all of a
        variant's demos are optional.  On demos that all use the same
        actions this is one variant whose model is ``learn(demos)``.

    Returns
    -------
    Variants
        In order of first demo; ``.check(plan)`` says which fits.

    Raises
    ------
    DemoError
        If there is no demo, a demo is a bare string or empty, or repeats an
        action, or has a bad name (naming the demo and position).
    UnknownActionError
        If an action named `optional` is in no demo.
    ValueError
        If `optional` is a string other than ``"auto"``.

    Notes
    -----
    Grouping is O(total length) (``"auto"``: O(V^2 n) for V distinct action
    sets); each variant is learned in O(K n).  A variant whose demos share
    fewer than two actions is split by exact action set instead.

    Examples
    --------
    >>> from templan.robust import learn_variants
    >>> tea = [
    ...     "boil pour steep drink".split(),
    ...     "boil pour sugar steep drink".split(),
    ...     "boil pour steep sugar drink".split(),
    ... ]
    >>> (v,) = learn_variants(tea, optional=["sugar"])
    >>> print(v.model)
    <boil pour steep drink> + optional sugar inside <pour steep drink>
    >>> v.model.count()                   # without sugar, or in one of 2 places
    3
    """
    from ..learn import learn
    from ._diagnose import materialize
    from ._free import RobustTEM, _Free
    from ._learn import _merge_overlaps, names_option, scope_and_breaks

    optional = names_option("optional", optional)
    items = materialize(demos)
    if not items:
        raise DemoError("no demos: learning needs at least one demonstration")
    names = [validate_names(d, k) for k, d in enumerate(items)]
    sets = [frozenset(d) for d in names]
    if optional is not None and optional != "auto":
        known = frozenset().union(*sets)
        for name in optional:
            if name not in known:  # a typo would silently keep the variants apart
                raise UnknownActionError(name, sorted(known))
    if optional == "auto":
        keys: list[object] = list(_components(sets))
    else:
        opt = frozenset(optional or ())
        keys = [s - opt for s in sets]
    groups: dict[object, list[int]] = {}
    for k, key in enumerate(keys):
        groups.setdefault(key, []).append(k)
    # A group whose demos share fewer than two actions is split by action set.
    final: list[list[int]] = []
    for members in groups.values():
        common = frozenset.intersection(*(sets[k] for k in members))
        if len(common) >= 2 or len({sets[k] for k in members}) == 1:
            final.append(members)
        else:
            by_set: dict[frozenset[str], list[int]] = {}
            for k in members:
                by_set.setdefault(sets[k], []).append(k)
            final.extend(by_set.values())
    final.sort(key=lambda m: m[0])
    variants = []
    for index, members in enumerate(final):
        common = frozenset.intersection(*(sets[k] for k in members))
        first = names[members[0]]
        seen = dict.fromkeys(first)
        for k in members[1:]:
            seen.update(dict.fromkeys(names[k]))
        actions = tuple(seen)
        extra = tuple(a for a in actions if a not in common)
        if not extra:
            model: TEM | RobustTEM = learn([names[k] for k in members])
        else:
            core = learn([tuple(a for a in names[k] if a in common) for k in members])
            tree = core._require()
            free = []
            for a in extra:
                interval, _ = scope_and_breaks(tree, [names[k] for k in members], a)
                lo, hi = interval if interval is not None else (None, None)
                free.append(_Free(a, lo, hi, False))
            _merge_overlaps(free)
            model = RobustTEM._from_free(core, free)
        variants.append(Variant(index, actions, extra, tuple(members), model))
    return Variants(variants)
