"""Robust learning on injections it draws itself: outliers, floaters, variants, clean data.

Run ``python benchmarks/bench_robust.py`` (``--quick`` for a smaller run,
``--captaincook PATH`` to add real recordings, see below; ``--seed S`` for fresh
draws, 0 the published ones).  Writes
``benchmarks/results/robust_*.csv`` and prints one table per experiment,
reported per number of clean demos K.

Targets are drawn at random: 10 to 40 actions, from three generators
(``random_models.random_tem`` with fan-out 2-6 and 3-8, and the test suite's
``strategies.random_model``), and the clean demos of each data set either
uniformly (``model.sample``) or by lazy traversal (uniform among the valid
next actions), half and half.  Every trial is seeded.

* outliers: K clean demos (5..10) plus one mistaken demo at a random place:
  a random permutation of the actions, or a clean plan with two actions
  swapped (resampled until the target rejects it); found = ``learn(demos,
  outliers=1)`` sets aside exactly that demo.  Missed swaps are counted by
  the mistake's widening of the others' model (``robust_outlier_misses.csv``).
* floaters: K clean demos (3..10), one action of the model (drawn at
  random) moved to a uniformly random place of every demo; found =
  ``learn(demos, floating="auto").floating`` is exactly that action.
* clean: K clean demos (2..10), nothing injected: how often a demo is set
  aside (``outliers=1``) or an action called floating.
* variants: ``learn_variants(demos, optional="auto")`` on clean demos (one
  variant, the plain model), with one optional action left out of some
  demos (one variant, that action optional, the core the model of the other
  actions), and on two tasks with different actions (two variants).
* TESTER: one floating action inserted into TESTER's three demos (and
  into them plus 1 or 7 drawn from TESTER), as before.
* real recordings (``--captaincook PATH``, a checkout of the public
  CaptainCook4D annotations repository, github.com/CaptainCook4D/annotations):
  for each recipe, the recordings without errors whose steps are exactly
  the recipe's, the ones that respect the recipe's task graph: how many
  robust learning sets aside or calls floating, and the share of task-graph
  orders (drawn at random) the plain and the robust model accept (robust:
  ``floating="auto", outliers=1``; also ``outliers=1`` and ``floating="auto"``
  alone).  With
  ``--captaincook-all``, also the recordings annotated with errors (of
  technique, measurement, timing, ...) whose steps are exactly the recipe's
  in an order its task graph allows: valid orders too.
* time: ``learn_robust`` and ``diagnose_demos`` on TESTER and random models.
"""

from __future__ import annotations

import argparse
import json
import random
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from templan import TEM, learn, parse
from templan._reference import ref_text
from templan.robust import diagnose_demos, learn_robust, learn_variants

from harness import fit_exponent, machine, time_call, write_csv
from random_models import random_tem

TESTER_FILE = Path(__file__).resolve().parent.parent.parent / "shared" / "data" / "tester_demos.txt"


def tester_demos() -> list[list[str]]:
    path = TESTER_FILE
    if not path.exists():  # the copy shipped with the package
        from importlib.resources import files

        text = files("templan").joinpath("data/tester_demos.txt").read_text()
    else:
        text = path.read_text()
    return [line.split() for line in text.splitlines() if line.strip()]


# -- drawing data ------------------------------------------------------------------------
def random_target(rng: random.Random, lo: int = 10, hi: int = 40) -> TEM:
    """A random model of lo..hi actions from one of three generators."""
    from strategies import random_model

    n = rng.randint(lo, hi)
    g = rng.random()
    if g < 0.4:
        return random_tem(n, rng=rng)
    if g < 0.6:
        return random_tem(n, fanout=(3, 8), rng=rng)
    return parse(ref_text(random_model(rng, n)))


def lazy(model: TEM, rng: random.Random) -> tuple[str, ...]:
    """A plan by lazy traversal: uniform among the valid next actions at every step."""
    ex = model.executor()
    while not ex.done:
        ex.step(rng.choice(ex.valid_next()))
    return ex.prefix


def clean_demos(model: TEM, k: int, rng: random.Random) -> list[tuple[str, ...]]:
    """`k` plans of `model`, all uniform or all by lazy traversal (a coin decides)."""
    if rng.random() < 0.5:
        return [tuple(model.sample(rng)) for _ in range(k)]
    return [lazy(model, rng) for _ in range(k)]


def permutation_outlier(model: TEM, rng: random.Random) -> tuple[str, ...]:
    while True:
        d = list(model.actions)
        rng.shuffle(d)
        if not model.accepts(d):
            return tuple(d)


def swap_outlier(demo: tuple[str, ...], model: TEM, rng: random.Random) -> tuple[str, ...]:
    while True:
        d = list(demo)
        i, j = rng.sample(range(len(d)), 2)
        d[i], d[j] = d[j], d[i]
        if not model.accepts(d):
            return tuple(d)


def inject(demos: list[list[str]], names: list[str], rng: random.Random) -> list[list[str]]:
    out = []
    for d in demos:
        d = list(d)
        for name in names:
            d.insert(rng.randint(0, len(d)), name)
        out.append(d)
    return out


# -- experiments -------------------------------------------------------------------------
#: Why a mistaken demo was not set aside, from its verdict among the others.
MISS_REASONS = ("at most 1 bit", "under 2 bits", "not the widest", "the widest, not set aside")


def miss_reason(data: list[tuple[str, ...]], at: int) -> str:
    """Why `learn(data, outliers=1)` kept the mistaken demo `data[at]`.

    Its widening (``log2`` of how much it multiplies the others' plans): at
    most 1 bit, under ``min_bits`` (2), no more than some clean demo's, or
    the widest but not enough evidence (its gap's chance, or no edit that
    explains it).
    """
    verdicts = diagnose_demos(data, max_outliers=1).verdicts
    bits = verdicts[at].bits
    if bits <= 1 + 1e-9:
        return MISS_REASONS[0]
    if bits < 2:
        return MISS_REASONS[1]
    if any(v.bits >= bits - 1e-9 for v in verdicts if v.demo != at):
        return MISS_REASONS[2]
    return MISS_REASONS[3]


def outliers(
    trials: int, seed: int, misses: dict[int, dict[str, int]] | None = None
) -> list[tuple[object, ...]]:
    """Per K: (K, kind, trials, found, a clean demo set aside).

    With `misses`, also counts per K why missed swaps were missed
    (:func:`miss_reason`).
    """
    rows = []
    for k in range(5, 11):
        counts = {"permutation": [0, 0], "swap": [0, 0]}
        if misses is not None:
            misses[k] = dict.fromkeys(MISS_REASONS, 0)
        for t in range(trials):
            rng = random.Random(seed * 1_000_003 + 1000 * k + t)
            target = random_target(rng)
            demos = clean_demos(target, k, rng)
            at = rng.randrange(k + 1)
            for kind in counts:
                if kind == "permutation":
                    bad = permutation_outlier(target, rng)
                else:
                    bad = swap_outlier(clean_demos(target, 1, rng)[0], target, rng)
                data = demos[:at] + [bad] + demos[at:]
                got = {v.demo for v in learn(data, outliers=1).report.outliers}
                counts[kind][0] += got == {at}
                counts[kind][1] += bool(got - {at})
                if misses is not None and kind == "swap" and at not in got:
                    misses[k][miss_reason(data, at)] += 1
        for kind, (found, wrong) in counts.items():
            rows.append((k, kind, trials, found, wrong))
    return rows


def move_floater(demos: list[tuple[str, ...]], name: str, rng: random.Random) -> list[list[str]]:
    """The demos with action `name` moved to a uniformly random place of each."""
    out = []
    for d in demos:
        rest = [a for a in d if a != name]
        rest.insert(rng.randint(0, len(rest)), name)
        out.append(rest)
    return out


def floaters(trials: int, seed: int) -> list[tuple[object, ...]]:
    """Per K: (K, trials, found, another action named, the floater missed)."""
    rows = []
    for k in (3, 4, 5, 6, 8, 10):
        found = wrong = missed = 0
        for t in range(trials):
            rng = random.Random(seed * 1_000_003 + 1000 * k + t)
            target = random_target(rng)
            clean = clean_demos(target, k, rng)
            f = rng.choice(target.actions)
            demos = move_floater(clean, f, rng)
            got = set(learn(demos, floating="auto").floating)
            found += got == {f}
            wrong += bool(got - {f})
            missed += f not in got
        rows.append((k, trials, found, wrong, missed))
    return rows


def clean(trials: int, seed: int) -> list[tuple[object, ...]]:
    """Per K: (K, sets, with a demo set aside, with a floating action)."""
    rows = []
    for k in range(2, 11):
        aside = floating = 0
        for t in range(trials):
            rng = random.Random(seed * 1_000_003 + 1000 * k + t)
            target = random_target(rng)
            demos = clean_demos(target, k, rng)
            aside += bool(learn(demos, outliers=1).report.outliers)
            floating += bool(learn(demos, floating="auto").floating)
        rows.append((k, trials, aside, floating))
    return rows


def tester_floating(trials: int, extra: int, seed: int) -> tuple[int, int, int]:
    """TESTER's demos (+ `extra` drawn from TESTER) with X: (found, wrong, missed)."""
    base = tester_demos()
    target = learn(base)
    found = wrong = missed = 0
    for t in range(trials):
        rng = random.Random(seed * 100_003 + t)
        demos = base + [list(target.sample(rng)) for _ in range(extra)]
        model = learn(inject(demos, ["X"], rng), floating="auto")
        got = set(model.floating)
        found += got == {"X"} and model.core == target
        wrong += bool(got - {"X"})
        missed += "X" not in got
    return found, wrong, missed


def variants(trials: int, seed: int) -> list[tuple[object, ...]]:
    """(case, trials, exact) for the three variant cases."""
    rows = []
    same = optional = two = 0
    for t in range(trials):
        rng = random.Random(seed * 1_000_003 + t)
        target = random_target(rng)
        demos = clean_demos(target, rng.randint(2, 8), rng)
        (v, *more) = learn_variants(demos, optional="auto")
        same += not more and v.model == learn(demos) and not v.optional
        # one optional action: left out of some (not all) demos
        x = rng.choice(target.actions)
        k = rng.randint(3, 8)
        full = clean_demos(target, k, rng)
        lacking = set(rng.sample(range(k), rng.randint(1, k - 1)))
        data = [tuple(a for a in d if a != x) if i in lacking else d for i, d in enumerate(full)]
        got = list(learn_variants(data, optional="auto"))
        core = learn([tuple(a for a in d if a != x) for d in data])
        optional += (
            len(got) == 1
            and got[0].optional == (x,)
            and got[0].model.core == core  # type: ignore[union-attr]
            and all(got[0].model.accepts(d) for d in data)
        )
        # two tasks over different actions
        other = random_target(rng)
        names = {a: f"y{a}" for a in other.actions}
        b = [tuple(names[a] for a in d) for d in clean_demos(other, 3, rng)]
        mixed = demos + b
        got = list(learn_variants(mixed, optional="auto"))
        two += len(got) == 2 and got[0].model == learn(demos) and got[1].model == learn(b)
    rows.append(("clean demos: one variant, the plain model", trials, same))
    rows.append(("one action missing from some demos: it is optional", trials, optional))
    rows.append(("two tasks with different actions: two variants", trials, two))
    return rows


def timings(quick: bool) -> list[tuple[str, int, float, float, float]]:
    rows = []
    base = tester_demos()
    rng = random.Random(1)
    demos = inject(base, ["X"], rng)
    learn_robust(demos)  # warm the chance-level cache
    rows.append(("learn_robust TESTER+X (3 demos)", 126, *time_call(lambda: learn_robust(demos))))
    target = learn(base)
    ten = [list(target.sample(rng)) for _ in range(10)]
    ten[4] = list(swap_outlier(tuple(ten[4]), target, rng))
    diagnose_demos(ten)
    rows.append(("diagnose_demos, 10 TESTER demos", 125, *time_call(lambda: diagnose_demos(ten))))
    sets = []  # random models, 5-10 clean demos, every other set with a swapped demo
    for t in range(20 if quick else 60):
        r = random.Random(777 + t)
        target = random_target(r)
        k = r.randint(5, 10)
        data = clean_demos(target, k, r)
        if t % 2:
            data.insert(r.randrange(k + 1), swap_outlier(clean_demos(target, 1, r)[0], target, r))
        sets.append(data)

    def all_sets() -> None:
        for data in sets:
            learn(data, outliers=1)

    rows.append((f"learn, outliers=1: {len(sets)} random sets", 0, *time_call(all_sets, repeat=3)))
    sizes = [100, 1000, 5000] if not quick else [100, 1000]
    for n in sizes:
        m = random_tem(n, rng=random.Random(n))
        r = random.Random(n + 1)
        five = inject([list(m.sample(r)) for _ in range(5)], ["X"], r)
        learn(five, floating="auto")
        rows.append(
            (
                f"learn(floating='auto'), 5 demos, n={n}",
                n,
                *time_call(lambda: learn(five, floating="auto"), repeat=3),
            )
        )
    return rows


# -- real recordings ------------------------------------------------------------------------
def captaincook_recipes(
    path: Path, errors_too: bool = False
) -> list[tuple[str, list[list[str]], dict[str, str], dict[str, set[str]]]]:
    """Per recipe with 3+ usable recordings: (recipe, recordings, step labels, task graph).

    The recordings are those without errors (with `errors_too`, any) whose
    steps are exactly the recipe's and respect its task graph, as lists of
    ``s<step id>``; the graph maps each step id to the ids that must come
    before it.
    """
    import subprocess

    def show(rel: str) -> str:
        file = path / rel
        if file.exists():
            return file.read_text()
        return subprocess.run(
            ["git", "-C", str(path), "show", f"HEAD:{rel}"],
            check=True,
            capture_output=True,
            text=True,
        ).stdout

    errors = json.loads(show("annotation_json/error_annotations.json"))
    steps = json.loads(show("annotation_json/step_annotations.json"))
    normal = {r["recording_id"] for r in errors if errors_too or not r["is_error"]}
    by_activity: dict[str, list[list[str]]] = {}
    for rid, rec in steps.items():
        if rid not in normal:
            continue
        order = [s["description"] for s in sorted(rec["steps"], key=lambda s: s["start_time"])]
        by_activity.setdefault(rid.split("_")[0], []).append(order)
    names = {}
    for line in show("annotation_csv/activity_step_description.csv").splitlines()[1:]:
        parts = line.split('","')
        if len(parts) >= 2:
            names[parts[0].strip('"')] = parts[1].strip('"')
    out = []
    for activity, recs in sorted(by_activity.items(), key=lambda kv: int(kv[0])):
        recipe = names.get(activity, activity)
        graph_file = f"task_graphs/{recipe.lower().replace(' ', '')}.json"
        try:
            graph = json.loads(show(graph_file))
        except (subprocess.CalledProcessError, OSError, json.JSONDecodeError):
            continue
        labels = {k: v for k, v in graph["steps"].items() if v not in ("START", "END")}
        by_text = {v: k for k, v in labels.items()}
        after: dict[str, set[str]] = {k: set() for k in labels}
        for a, b in graph["edges"]:
            if str(a) in labels and str(b) in labels:
                after[str(b)].add(str(a))
        valid = []
        for order in recs:
            ids = [by_text.get(s) for s in order]
            if None in ids or sorted(ids) != sorted(labels) or len(set(ids)) != len(ids):
                continue  # repeated, missing or unknown steps
            seen: set[str] = set()
            ok = True
            for x in ids:
                if not after[x] <= seen:
                    ok = False
                seen.add(x)  # type: ignore[arg-type]
            if ok:
                valid.append([f"s{x}" for x in ids])
        if len(valid) >= 3:
            out.append((recipe, valid, labels, after))
    return out


def captaincook(path: Path, seed: int, errors_too: bool = False) -> list[tuple[object, ...]]:
    """Per recipe: (recipe, recordings, set aside, floating, plain share, robust share,
    share with ``outliers=1`` alone, share with ``floating="auto"`` alone).

    *Robust* is ``floating="auto", outliers=1``, the combination the docs
    recommend for messy data; set aside and floating are its.
    """
    rows = []
    rng = random.Random(seed)
    for recipe, valid, labels, after in captaincook_recipes(path, errors_too):
        plain = learn(valid)
        robust = learn(valid, floating="auto", outliers=1)
        alone = (learn(valid, outliers=1), learn(valid, floating="auto"))
        orders = []
        for _ in range(200):  # random linear extensions of the task graph
            done: list[str] = []
            left = set(labels)
            while left:
                ready = sorted(x for x in left if after[x] <= set(done))
                pick = rng.choice(ready)
                done.append(pick)
                left.remove(pick)
            orders.append([f"s{x}" for x in done])
        rows.append(
            (
                recipe,
                len(valid),
                len(robust.report.outliers),
                len(robust.floating),
                round(sum(plain.accepts(o) for o in orders) / len(orders), 3),
                round(sum(robust.accepts(o) for o in orders) / len(orders), 3),
                *(round(sum(m.accepts(o) for o in orders) / len(orders), 3) for m in alone),
            )
        )
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer trials")
    parser.add_argument("--captaincook", type=Path, help="a checkout of CaptainCook4D/annotations")
    parser.add_argument(
        "--captaincook-all",
        action="store_true",
        help="also recordings annotated with errors whose step order the task graph allows",
    )
    parser.add_argument("--only", help="run one experiment: outliers, floaters, clean, ...")
    parser.add_argument(
        "--seed",
        type=int,
        default=0,
        help="added to every experiment's seed (0: the published figures; others: fresh draws)",
    )
    args = parser.parse_args()
    base = args.seed * 100
    quick = args.quick
    t0 = time.time()
    print(machine())

    def want(name: str) -> bool:
        return args.only is None or args.only == name

    if want("outliers"):
        trials = 20 if quick else 100
        print(f"\noutliers: K clean demos + 1 mistaken, learn(outliers=1); {trials} sets per row")
        print(f"{'K':>3} {'mistake':<12} {'found':>6} {'%':>6} {'clean set aside':>16}")
        misses: dict[int, dict[str, int]] = {}
        rows = outliers(trials, seed=base + 1, misses=misses)
        for k, kind, n, found, wrong in rows:
            print(f"{k:>3} {kind:<12} {found:>6} {100 * found / n:>6.1f} {wrong:>16}")
        for kind in ("permutation", "swap"):
            found = sum(r[3] for r in rows if r[1] == kind)  # type: ignore[misc]
            total = sum(r[2] for r in rows if r[1] == kind)  # type: ignore[misc]
            print(f"    {kind}: {found} / {total} = {100 * found / total:.1f}% with K = 5..10")
        write_csv("robust_outliers", ["clean_demos", "mistake", "sets", "found", "wrong"], rows)
        print("\nswaps missed, by the mistake's widening of the others' model")
        print(f"{'K':>3} " + " ".join(f"{r:>26}" for r in MISS_REASONS))
        why = []
        for k, counts_k in misses.items():
            print(f"{k:>3} " + " ".join(f"{counts_k[r]:>26}" for r in MISS_REASONS))
            why.append((k, *(counts_k[r] for r in MISS_REASONS)))
        write_csv("robust_outlier_misses", ["clean_demos", *MISS_REASONS], why)

    if want("floaters"):
        trials = 30 if quick else 150
        print(
            f"\nfloaters: K clean demos, one action moved at random, floating='auto'; {trials} sets"
        )
        print(f"{'K':>3} {'found':>6} {'%':>6} {'other named':>12} {'missed':>7}")
        rows = floaters(trials, seed=base + 2)
        for k, n, found, wrong, missed in rows:
            print(f"{k:>3} {found:>6} {100 * found / n:>6.1f} {wrong:>12} {missed:>7}")
        write_csv("robust_floating", ["clean_demos", "sets", "found", "wrong", "missed"], rows)

    if want("clean"):
        trials = 30 if quick else 150
        print(f"\nclean data: K clean demos, nothing injected; {trials} sets per row")
        print(f"{'K':>3} {'demo set aside':>15} {'floater named':>14}")
        rows = clean(trials, seed=base + 3)
        for k, n, aside, floating in rows:
            print(
                f"{k:>3} {aside:>8} ({100 * aside / n:.1f}%)"
                f" {floating:>7} ({100 * floating / n:.1f}%)"
            )
        write_csv("robust_clean", ["clean_demos", "sets", "set_aside", "floating"], rows)

    if want("variants"):
        trials = 30 if quick else 200
        print(f"\nvariants: learn_variants(optional='auto'); {trials} sets per row")
        rows = variants(trials, seed=base + 4)
        for case, n, exact in rows:
            print(f"  {case:<54} {exact:>4} / {n}")
        write_csv("robust_variants", ["case", "sets", "exact"], rows)

    if want("tester"):
        trials = 30 if quick else 100
        print("\nTESTER: one action X at a random position of every demo (found, wrong, missed)")
        rows = []
        for extra in (0, 1, 7):
            found, wrong, missed = tester_floating(trials, extra, seed=base + 1)
            rows.append((3 + extra, trials, found, wrong, missed))
            print(
                f"  {3 + extra:>2} demos: {found} / {trials}, other named {wrong}, missed {missed}"
            )
        write_csv("robust_tester", ["demos", "trials", "found", "wrong", "missed"], rows)

    if args.captaincook is not None and want("captaincook"):
        which = "every valid order" if args.captaincook_all else "without errors"
        print(f"\nreal recordings (CaptainCook4D, {which}): per recipe")
        print("  (aside, float, robust: floating='auto', outliers=1; shares of valid orders)")
        print(
            f"  {'recipe':<34} {'rec':>4} {'aside':>6} {'float':>6} {'plain':>6} {'robust':>7}"
            f" {'out=1':>6} {'auto':>6}"
        )
        rows = captaincook(args.captaincook, seed=base + 5, errors_too=args.captaincook_all)
        for recipe, n, aside, floating, plain, robust, out1, auto in rows:
            print(
                f"  {recipe:<34} {n:>4} {aside:>6} {floating:>6} {plain:>6} {robust:>7}"
                f" {out1:>6} {auto:>6}"
            )
        total = sum(r[1] for r in rows)  # type: ignore[misc]
        aside = sum(r[2] for r in rows)  # type: ignore[misc]
        print(f"  {len(rows)} recipes, {total} recordings, {aside} set aside")
        write_csv(
            "robust_captaincook_all" if args.captaincook_all else "robust_captaincook",
            [
                "recipe",
                "recordings",
                "set_aside",
                "floating",
                "plain_share",
                "robust_share",
                "outliers1_share",
                "auto_share",
            ],
            rows,
        )

    if want("time"):
        print("\ntimes (s): min, median, max")
        rows_t = timings(quick)
        for name, _n, lo, med, hi in rows_t:
            print(f"  {name:<44} {lo:.4f} {med:.4f} {hi:.4f}")
        scaling = [(n, med) for name, n, _, med, _ in rows_t if name.startswith("learn(")]
        if len(scaling) >= 2:
            print(f"  exponent of n: {fit_exponent(*zip(*scaling)):.2f}")
        write_csv("robust_time", ["what", "n", "min_s", "median_s", "max_s"], rows_t)
    print(f"\n{time.time() - t0:.0f} s in all")


if __name__ == "__main__":
    main()
