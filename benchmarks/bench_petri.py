"""Petri nets for pm4py: ``to_petri_net`` against the process-tree route.

    python benchmarks/bench_petri.py

Both routes give pm4py a Petri net of the model: ``to_petri_net(model)``
directly, or ``pm4py.convert_to_petri_net(to_process_tree(model))``.  In one
run, side by side:

1. TESTER (125 actions): build time, net size, token-based replay of 3
   demos and 10 sampled plans (time and fitness), alignments of 3 plans.
2. Fitness: token-based replay on the shipped domains' models (every plan,
   or 100 samples when there are more than 300) and on 40 random models
   with an r-group of three or more children (20 samples each): how many
   models fit on every plan, and the lowest trace fitness.
3. Build time for random models of 10^2 .. 10^5 actions (the process tree
   route up to 10^3: pm4py's conversion takes seconds there).

The process tree's net gets new random transition names each time, and
pm4py's replay heuristics break ties by name, so its fitness varies from
run to run; ``to_petri_net`` names everything deterministically.  Minimum
of 5 runs after a warm-up for builds (one run for the slowest: the process
tree at 10^3, ``to_petri_net`` at 10^5), of 3 for token replay, one run
for alignments; writes ``benchmarks/results/petri.csv``.
"""

from __future__ import annotations

import random
import sys
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

import pm4py
import pm4py.util.constants

import templan
from templan._tree import R
from templan.interop.pm4py import to_event_log, to_petri_net, to_process_tree

from harness import machine, time_call, write_csv
from random_models import random_tem

pm4py.util.constants.SHOW_PROGRESS_BAR = False
ROOT = Path(__file__).resolve().parent.parent
TESTER = ROOT / "templan" / "data" / "tester_demos.txt"


def petri_net(model: templan.TEM) -> tuple[Any, Any, Any]:
    return to_petri_net(model)


def tree_net(model: templan.TEM) -> tuple[Any, Any, Any]:
    return pm4py.convert_to_petri_net(to_process_tree(model))


ROUTES = (("to_petri_net", petri_net), ("process tree", tree_net))


def replay(net: tuple[Any, Any, Any], plans: list[tuple[str, ...]]) -> list[float]:
    """Token-based replay fitness of each plan."""
    results = pm4py.conformance_diagnostics_token_based_replay(to_event_log(plans), *net)
    return [r["trace_fitness"] for r in results]


def size(net: tuple[Any, Any, Any]) -> str:
    n = net[0]
    silent = sum(1 for t in n.transitions if t.label is None)
    return (
        f"{len(n.places)} places, {len(n.transitions)} transitions "
        f"({silent} silent), {len(n.arcs)} arcs"
    )


def has_long_r_group(model: templan.TEM) -> bool:
    tree = model._require()
    return any(tree.kind[v] == R and len(tree.children[v]) >= 3 for v in tree.preorder)  # type: ignore[arg-type]


def main() -> None:
    rows: list[list[object]] = []

    def report(section: str, model: str, n: int, route: str, what: str, value: object) -> None:
        rows.append([section, model, n, route, what, value])
        shown = f"{value:.4g}" if isinstance(value, float) else str(value)
        print(f"{section:8}{model:18}{route:14}{what:40}{shown}")

    print(f"# {machine()}")
    rng = random.Random(0)
    demos = [line.split() for line in TESTER.read_text().splitlines() if line.strip()]
    tester = templan.learn(demos)
    n = len(tester.actions)
    plans = [tuple(d) for d in demos] + [tester.sample(rng) for _ in range(10)]
    for route, build in ROUTES:
        report("tester", "TESTER", n, route, "build (s)", time_call(lambda: build(tester))[0])
        net = build(tester)
        report("tester", "TESTER", n, route, "size", size(net))
        t = time_call(lambda: replay(net, plans), repeat=3, warmup=0)[0]
        fitness = replay(net, plans)
        report("tester", "TESTER", n, route, f"token replay, {len(plans)} plans (s)", t)
        report(
            "tester",
            "TESTER",
            n,
            route,
            "token replay: plans with fitness 1",
            f"{sum(f == 1.0 for f in fitness)}/{len(plans)}",
        )
        report("tester", "TESTER", n, route, "token replay: lowest fitness", min(fitness))
        log = to_event_log(plans[:3])
        t = time_call(lambda: pm4py.conformance_diagnostics_alignments(log, *net), repeat=1)[0]
        aligned = pm4py.conformance_diagnostics_alignments(log, *net)
        report("tester", "TESTER", n, route, "alignments, 3 plans (s)", t)
        report(
            "tester",
            "TESTER",
            n,
            route,
            "alignments: lowest fitness",
            min(a["fitness"] for a in aligned),
        )

    # 2. fitness on the shipped domains and on random models
    for path in sorted((ROOT / "domains").glob("*/domain.yaml")):
        model = templan.load_domain(path).model
        count = model.count()
        sample = list(model.plans()) if count <= 300 else [model.sample(rng) for _ in range(100)]
        for route, build in ROUTES:
            fitness = replay(build(model), sample)
            report(
                "domains",
                path.parent.name,
                len(model.actions),
                route,
                f"lowest fitness, {len(set(sample))} plans",
                min(fitness),
            )
    models = []
    seeds = random.Random(1)
    while len(models) < 40:
        model = random_tem(seeds.randint(8, 40), rng=random.Random(seeds.random()))
        if has_long_r_group(model):
            models.append(model)
    for route, build in ROUTES:
        worst = []
        for model in models:
            sample = [model.sample(rng) for _ in range(20)]
            worst.append(min(replay(build(model), sample)))
        report(
            "random",
            "40 models 8-40",
            0,
            route,
            "models fitting every sample",
            f"{sum(w == 1.0 for w in worst)}/{len(models)}",
        )
        report("random", "40 models 8-40", 0, route, "lowest fitness", min(worst))

    # 3. build time
    for size_n in (100, 1000, 10_000, 100_000):
        model = random_tem(size_n, rng=random.Random(size_n))
        for route, build in ROUTES:
            if route == "process tree" and size_n > 1000:
                continue  # pm4py's conversion takes 10 s at n = 1000 already
            slow = size_n >= (1000 if route == "process tree" else 100_000)
            t = time_call(lambda: build(model), repeat=1 if slow else 5, warmup=0 if slow else 1)[0]
            report("build", f"random n={size_n}", size_n, route, "build (s)", t)
    path = write_csv(
        "petri",
        ["section", "model", "n", "route", "what", "value"],
        [[*r[:5], f"{r[5]:.6g}" if isinstance(r[5], float) else r[5]] for r in rows],
    )
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
