"""Domains: counting, validating and planning with preconditions.

    python benchmarks/bench_domain.py [--quick] [--targets] [--teach-seeds A:B]

0. The targets of the "preconditions at real scale" issue, each timed for
   the structural counter (``Domain.count()``, fresh domain, min of 5) beside
   the plain memoised search over (actions done, facts) that counted state
   domains before (``_Engine.search_count``, stopped by a time budget): the
   shipped robot_kitting with its demonstrations removed (31 actions, one
   u-group), 15 pick/place pairs sharing a gripper (30 actions, no model),
   and random 60-action domains (a random model with random STRIPS
   preconditions and n/6 ``after:`` precedences, see random_domains.py),
   worst of 20.  Then, for each, a planner walk (valid_next + step) and a
   uniform sample, and how the counter scales on random domains with no
   model at all (every order of the actions: exponential for any counter).
0b. ``Domain.teaching_set()`` on the shipped domains, the two domains above
   and random 30-, 60- and 100-action domains (seeds 0-9, or ``A`` to
   ``B - 1`` with ``--teach-seeds A:B``): demos, the lower bound (the fewest
   demos of the model without preconditions), whether the size is proven
   minimal, the groups valid demos cannot show, and the CPU time; every demo
   is checked valid and the demos checked to teach ``result.model``.

1. TESTER (the thesis' Chapter 5 target, 125 actions) with 40 random
   precedences, all consistent with one plan of the model (so the domain
   has valid plans): ``count()`` exact on a fresh domain, ``validate`` of a
   valid and of an invalid 125-action plan, ``valid_next()`` + ``step``
   averaged over a whole plan, ``plans()`` per plan.
2. State (STRIPS) preconditions on 30-action domains: the shipped
   ``domains/robot_kitting`` (31 actions) and random models of 30 actions
   with random requires/adds/deletes consistent with one plan: ``count()``
   by memoised search on a fresh domain (cold memo), and a planner walk.
3. Precedence-only scaling on random models, n = 10^2 .. 10^4 (10^5 without
   --quick), n / 3 precedences each: count, validate, walk per step.

Targets (issue 3): TESTER count < 1 s, validate < 1 ms, valid_next + step
< 1 ms on average; 30-action state count < 2 s.  Minimum of 5 runs after a
warm-up (median and max in benchmarks/results/domain.csv).
"""

from __future__ import annotations

import random
import sys
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from random_domains import (
    add_witness_precedences,
    kitting_spec,
    pick_place_spec,
    random_state_spec,
)

import templan
from templan.domain import Domain, load_domain
from templan.domain.budget import Budget
from templan.errors import BudgetExceededError

from harness import machine, time_call, write_csv
from random_models import random_tem

ROOT = Path(__file__).resolve().parent.parent
TESTER = ROOT / "templan" / "data" / "tester_demos.txt"


def precedence_spec(model: templan.TEM, k: int, rng: random.Random) -> dict:
    """k random precedences, all satisfied by one random plan of `model`."""
    witness = model.sample(rng)
    actions: dict[str, dict] = {a: {} for a in model.actions}
    add_witness_precedences(actions, witness, k, rng)
    return {"name": "bench", "actions": actions, "model": model}


def walk(domain: Domain, plan: tuple[str, ...]) -> None:
    planner = domain.planner()
    for a in plan:
        planner.valid_next()
        planner.step(a)


def plain_search(spec: dict, seconds: float) -> tuple[float | None, int | None, str]:
    """Seconds the plain search takes on a fresh domain (None if stopped), its count."""
    import time

    domain = Domain.from_dict(spec)
    start = time.perf_counter()
    try:
        count = domain._engine().search_count(Budget("count", max_seconds=seconds))
    except BudgetExceededError as err:
        return None, None, f"stopped at {seconds:g} s ({err.states:,} states)"
    return time.perf_counter() - start, count, ""


def targets(quick: bool, rows: list[list[object]]) -> None:
    """Section 0: the issue's three targets, structural counter beside the plain search."""
    limit = 5.0 if quick else 60.0
    cases = [
        ("robot_kitting, no demonstrations", kitting_spec()),
        ("15 pick/place pairs, one gripper", pick_place_spec(15)),
    ]
    print(f"\n0. Counting with state: structure vs plain search (search stopped at {limit:g} s)")
    header = f"{'domain':44s} {'count':>24s} {'structural':>12s} {'plain search':>30s}"
    print(header)
    for label, spec in cases:
        lo, med, _ = time_call(lambda d: d.count(), setup=lambda s=spec: Domain.from_dict(s))
        count = Domain.from_dict(spec).count()
        t, plain_count, note = plain_search(spec, limit)
        plain = note if t is None else f"{t * 1e3:10.1f} ms ({t / lo:,.0f}x)"
        assert t is None or plain_count == count
        print(f"{label:44s} {count:>24d} {lo * 1e3:9.1f} ms {plain:>30s}")
        rows.append([f"target: {label}: structural count", len(spec["actions"]), lo, med, ""])
        rows.append(
            [
                f"target: {label}: plain search",
                len(spec["actions"]),
                t if t else f">{limit}",
                "",
                "",
            ]
        )
    seeds = range(5 if quick else 20)
    worst = (0.0, -1)
    stopped = 0
    ratios = []
    for seed in seeds:
        spec = random_state_spec(60, random.Random(seed))
        lo, _, _ = time_call(
            lambda d: d.count(), setup=lambda s=spec: Domain.from_dict(s), repeat=3
        )
        if lo > worst[0]:
            worst = (lo, seed)
        t, plain_count, _ = plain_search(spec, limit / 5)
        if t is None:
            stopped += 1
        else:
            assert plain_count == Domain.from_dict(spec).count()
            ratios.append(t / lo)
    spec = random_state_spec(60, random.Random(worst[1]))
    count = Domain.from_dict(spec).count()
    plain = f"{stopped} of {len(seeds)} stopped at {limit / 5:g} s"
    if ratios:
        plain += f", others {min(ratios):,.1f}x-{max(ratios):,.1f}x the structural time"
    label = f"random 60 actions, worst of {len(seeds)} (seed {worst[1]})"
    print(f"{label:44s} {count:>24d} {worst[0] * 1e3:9.1f} ms   {plain}")
    rows.append(["target: random 60-action domains: worst structural count", 60, worst[0], "", ""])
    rows.append(["target: random 60-action domains: plain search stopped", 60, stopped, "", ""])

    print("\n   planner walk and uniform sample on the same domains")
    cases.append((label, spec))
    for label, spec in cases:
        domain = Domain.from_dict(spec)
        domain.count()
        plan = domain.sample(random.Random(1))
        n = len(plan)
        step = time_call(
            lambda d: walk(d, plan), setup=lambda s=spec: Domain.from_dict(s), repeat=3
        )
        draw = time_call(lambda: domain.sample(random.Random(2)), repeat=5)
        print(
            f"   {label:44s} valid_next + step {step[0] / n * 1e3:8.3f} ms/step (cold)   "
            f"sample {draw[0] * 1e3:8.2f} ms"
        )
        rows.append([f"target: {label}: valid_next + step per step (cold)", n, step[0] / n, "", ""])
        rows.append([f"target: {label}: sample (warm)", n, draw[0], "", ""])

    print("\n   no model at all (random STRIPS domains, every order of the actions)")
    for n in (8, 12, 16, 20) if quick else (8, 12, 16, 18, 20, 24):
        spec = random_state_spec(n, random.Random(n), model=False)
        domain = Domain.from_dict(spec)
        import time

        start = time.perf_counter()
        try:
            count: object = domain.count(max_seconds=limit / 5)
            text = f"{time.perf_counter() - start:8.3f} s  count {count}"
        except BudgetExceededError as err:
            text = f"stopped at {limit / 5:g} s, at least {err.lower_bound:.3e} plans"
        print(f"   n = {n:3d}: {text}")
        rows.append([f"no model: random state domain: count ({text.strip()})", n, "", "", ""])


def _teach_seeds(quick: bool) -> range:
    """Seeds of section 0b's random domains: ``--teach-seeds A:B``, else 0-9 (0-2 quick)."""
    if "--teach-seeds" in sys.argv:
        lo, hi = sys.argv[sys.argv.index("--teach-seeds") + 1].split(":")
        return range(int(lo), int(hi))
    return range(3 if quick else 10)


def teaching(quick: bool, rows: list[list[object]]) -> None:
    """Section 0b: Domain.teaching_set() on the issue's domains and on random ones."""
    import time

    print("\n0b. Teaching under preconditions: Domain.teaching_set() (fresh domain, one run, CPU)")
    print(
        f"   {'domain':44s} {'demos':>5s} {'bound':>5s} {'minimal':>8s} {'unshown':>7s}"
        f" {'seconds':>8s}"
    )
    cases: list[tuple[str, Callable[[], Domain]]] = []
    for path in sorted((ROOT / "domains").glob("*/domain.yaml")):
        cases.append((path.parent.name, lambda p=path: load_domain(p)))
    for label, spec in [
        ("robot_kitting, no demonstrations", kitting_spec()),
        ("15 pick/place pairs, one gripper", pick_place_spec(15)),
    ] + [
        (f"random {n} actions, seed {seed}", random_state_spec(n, random.Random(seed)))
        for n in (30, 60, 100)
        for seed in _teach_seeds(quick)
    ]:
        cases.append((label, lambda s=spec: Domain.from_dict(s)))
    times: dict[str, list[float]] = {}
    at_bound: dict[str, list[bool]] = {}
    sizes: dict[str, list[tuple[int, int]]] = {}
    for label, make in cases:
        domain = make()
        start = time.process_time()
        demos = domain.teaching_set()
        seconds = time.process_time() - start
        assert all(domain.validate(d) for d in demos), label
        assert templan.learn([list(d) for d in demos]) == demos.model, label
        bound = len(demos.model.teaching_set())  # the fewest demos without preconditions
        group = label.split(",")[0] if label.startswith("random") else label
        times.setdefault(group, []).append(seconds)
        at_bound.setdefault(group, []).append(len(demos) == bound)
        sizes.setdefault(group, []).append((len(demos), bound))
        rows.append(
            [f"teaching: {label}: {len(demos)} demos (bound {bound})", len(domain.actions), seconds]
            + ["", ""]
        )
        if not label.startswith("random"):
            print(
                f"   {label:44s} {len(demos):5d} {bound:5d} {demos.minimal!s:>8s}"
                f" {len(demos.unshown):7d} {seconds:8.3f}"
            )
    for group in (g for g in times if g.startswith("random")):
        ts = sorted(times[group])
        shown = sum(d for d, _ in sizes[group])
        least = sum(b for _, b in sizes[group])
        print(
            f"   {group + f' ({len(ts)} domains)':44s} at the bound"
            f" {sum(at_bound[group])}/{len(ts)}, {shown} demos (bound {least}),"
            f" median {ts[len(ts) // 2]:.3f} s, {min(ts):.3f}-{max(ts):.3f} s"
        )


def main() -> None:
    quick = "--quick" in sys.argv
    rows: list[list[object]] = []

    def report(label: str, n: int, t: tuple[float, float, float], per: int = 1) -> None:
        lo, med, hi = (x / per for x in t)
        rows.append([label, n, f"{lo:.6g}", f"{med:.6g}", f"{hi:.6g}"])
        print(f"{label:52s} n={n:<6d} min {lo * 1e3:10.4f} ms   median {med * 1e3:10.4f} ms")

    print(machine())
    targets(quick, rows)
    teaching(quick, rows)
    if "--targets" in sys.argv:
        path = write_csv("domain_targets", ["operation", "n", "min_s", "median_s", "max_s"], rows)
        print(f"wrote {path}")
        return
    # 1. TESTER + 40 precedences.
    demos = [line.split() for line in TESTER.read_text().splitlines() if line.strip()]
    tester = templan.learn(demos)
    rng = random.Random(2024)
    spec = precedence_spec(tester, 40, rng)
    domain = Domain.from_dict(spec)
    total = domain.count()
    print(f"TESTER: {tester.count()} model plans, {total} with 40 precedences")
    report(
        "tester: count (fresh domain)",
        125,
        time_call(lambda d: d.count(), setup=lambda: Domain.from_dict(spec)),
    )
    plan = next(iter(domain.plans()))
    bad = list(plan)
    bad[0], bad[-1] = bad[-1], bad[0]
    report("tester: validate (valid plan)", 125, time_call(lambda: domain.validate(plan)))
    report("tester: validate (invalid plan)", 125, time_call(lambda: domain.validate(bad)))
    sample = domain.sample(random.Random(1))
    report(
        "tester: valid_next + step, per step", 125, time_call(lambda: walk(domain, sample)), per=125
    )

    def first_plans(k: int = 1000) -> None:
        for _ in domain.plans(limit=k):
            pass

    report("tester: plans(), per plan (first 1000)", 125, time_call(first_plans), per=1000)
    report("tester: diagnose", 125, time_call(domain.diagnose))

    # 2. State domains of about 30 actions.
    kitting_path = ROOT / "domains" / "robot_kitting" / "domain.yaml"
    kitting = load_domain(kitting_path)
    print(f"robot_kitting: {len(kitting.actions)} actions, {kitting.count()} plans")
    report(
        "robot_kitting: count (fresh domain, cold memo)",
        len(kitting.actions),
        time_call(lambda d: d.count(), setup=lambda: load_domain(kitting_path)),
    )
    kplan = kitting.sample(random.Random(3))
    report(
        "robot_kitting: valid_next + step, per step (cold memo)",
        len(kitting.actions),
        time_call(lambda d: walk(d, kplan), setup=lambda: load_domain(kitting_path)),
        per=len(kplan),
    )
    worst = 0.0
    for seed in range(5 if quick else 20):
        r = random.Random(seed)
        sspec = random_state_spec(30, r, n_prec=0)
        t = time_call(lambda d: d.count(), setup=lambda s=sspec: Domain.from_dict(s), repeat=3)
        worst = max(worst, t[0])
    rows.append(["random 30-action state domains: worst count", 30, f"{worst:.6g}", "", ""])
    print(
        f"{'random 30-action state domains: worst count (min of 3)':52s} n=30     "
        f"{worst * 1e3:10.4f} ms"
    )

    # 3. Precedence-only scaling.
    for n in (100, 1000, 10_000) if quick else (100, 1000, 10_000, 100_000):
        r = random.Random(n)
        model = random_tem(n, rng=r)
        pspec = precedence_spec(model, n // 3, r)
        d = Domain.from_dict(pspec)
        repeat = 3 if n >= 10_000 else 5
        report(
            "random: count (fresh domain)",
            n,
            time_call(
                lambda x: x.count(), setup=lambda s=pspec: Domain.from_dict(s), repeat=repeat
            ),
        )
        p = d.sample(r)
        report("random: validate", n, time_call(lambda: d.validate(p), repeat=repeat))
        report(
            "random: valid_next + step, per step",
            n,
            time_call(lambda: walk(d, p), repeat=repeat),
            per=n,
        )
    path = write_csv("domain", ["operation", "n", "min_s", "median_s", "max_s"], rows)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
