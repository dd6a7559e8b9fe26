"""Parsing right-nested s-groups: linear now, quadratic before (issue 16).

``<a0 <a1 <a2 ... z>>>`` normalises to one flat s-group.  The old parser
merged each inner s-group into its parent when the parent closed, copying
the children gathered so far at every level: O(n^2).  Now the merge is done
once, when the tree is built.  This script times, side by side in one run,
for n = 10^2 .. 10^5 levels:

* ``flat``: ``parse("<a0 a1 ... z>")``, the same model written flat (the
  linear baseline);
* ``nested``: ``parse`` of the right-nested text;
* ``old``: the right-nested text with the old merge patched back in
  (only up to 4 * 10^4 levels, once each from 2 * 10^4: it takes minutes beyond).

Run ``python benchmarks/bench_notation.py`` (``--quick`` for n <= 10^4); it
prints the table and writes ``benchmarks/results/notation.csv``.
"""

from __future__ import annotations

import argparse
import gc
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import templan.notation as notation
from templan import parse
from templan._tree import S, U

from harness import fit_exponent, machine, time_call, write_csv

OLD_LIMIT = 40_000


def _old_normalise(kind: int, items: list[object]) -> object:
    """The merge as it was: copy every s-group child's children into the parent."""
    if len(items) == 1:
        return items[0]
    if kind == U and len(items) == 2:
        kind = 2  # R
    if kind == S:
        flat: list[object] = []
        for item in items:
            if isinstance(item, list) and item[0] == S:
                flat.extend(item[1])  # type: ignore[arg-type]
            else:
                flat.append(item)
        items = flat
    return [kind, items]


@contextmanager
def old_parser() -> Iterator[None]:
    saved = notation._normalise
    notation._normalise = _old_normalise
    try:
        yield
    finally:
        notation._normalise = saved


def nested_text(n: int) -> str:
    return "".join(f"<a{i} " for i in range(n)) + "z" + ">" * n


def flat_text(n: int) -> str:
    return "<" + " ".join(f"a{i}" for i in range(n)) + " z>"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="n up to 10^4 only")
    args = parser.parse_args()
    sizes = [100, 1_000, 10_000] + ([] if args.quick else [20_000, 40_000, 100_000])
    print(machine())
    print(f"{'n':>8} {'flat s':>9} {'nested s':>9} {'old s':>9} {'nested/flat':>12} {'old/new':>8}")
    rows = []
    for n in sizes:
        nested, flat = nested_text(n), flat_text(n)
        assert str(parse(nested)) == str(parse(flat))
        repeat = 5 if n <= 20_000 else 3
        gc.collect()
        t_flat = time_call(lambda: parse(flat), repeat=repeat)
        t_nested = time_call(lambda: parse(nested), repeat=repeat)
        t_old: tuple[float, float, float] | None = None
        if n <= OLD_LIMIT:
            with old_parser():
                assert str(parse(nested)) == str(parse(flat))
                once = n >= 20_000  # tens of seconds a run
                t_old = time_call(
                    lambda: parse(nested), repeat=1 if once else 3, warmup=0 if once else 1
                )
        old_med = t_old[1] if t_old else float("nan")
        print(
            f"{n:>8} {t_flat[1]:>9.4f} {t_nested[1]:>9.4f} {old_med:>9.4f} "
            f"{t_nested[1] / t_flat[1]:>12.2f} {old_med / t_nested[1]:>8.1f}"
        )
        for name, t in (("flat", t_flat), ("nested", t_nested), ("old", t_old)):
            if t is not None:
                rows.append([name, n, *(f"{x:.6f}" for x in t)])
    for name in ("flat", "nested", "old"):
        ns = [int(r[1]) for r in rows if r[0] == name]
        ts = [float(r[3]) for r in rows if r[0] == name]
        print(f"{name}: time ~ n^{fit_exponent(ns, ts):.2f}")
    path = write_csv("notation", ["case", "n", "min_s", "median_s", "max_s"], rows)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
