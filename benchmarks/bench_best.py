"""Cost-optimal plans: templan's best_plans beside a generic CP-SAT model of the same problem.

    python benchmarks/bench_best.py [--quick] [--limit SECONDS]

For each domain, the cheapest valid plan by `Domain.best_plans(1)` (fresh
domain, minimum of 3 runs) and by OR-Tools CP-SAT (`pip install ortools`,
the `baselines` extra; the column is skipped without it) on a model written
here from the same domain: one position variable per action, a circuit of
successor literals whose arcs carry the travel and transition costs, every
group contiguous (s-groups in order, r-groups one way or the other), the
precedences, and every ``requires`` fact made true by an earlier adder with
no deleter in between.  CP-SAT runs on 2 workers with a time limit; its
status says whether it proved its answer optimal.  Both answers are checked
to cost the same.

Domains (every action has a location, so travel is between consecutive
actions in both formulations):

* robot_kitting with locations: the shipped domain (31 actions, 60 valid
  plans) with the bins, the tray, a scanner, a label printer and the dock
  placed on a floor plan, and pick/place costs;
* warehouse_picking, shipped (11 actions);
* random 60-action domains (random_domains.random_state_spec, 8 facts, n/6
  precedences) with each action at one of 8 random locations and a random
  cost: worst of 5 (2 with --quick).
"""

from __future__ import annotations

import math
import random
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import yaml
from random_domains import random_state_spec

from templan.domain import Domain, load_domain

from harness import machine, time_call, write_csv

ROOT = Path(__file__).resolve().parent.parent


# -- the domains --------------------------------------------------------------------------
def floor_distances(points: dict[str, tuple[float, float]]) -> dict[str, dict[str, float]]:
    names = sorted(points)
    table: dict[str, dict[str, float]] = {}
    for i, a in enumerate(names):
        row = {b: round(math.dist(points[a], points[b]), 1) for b in names[i + 1 :]}
        if row:
            table[a] = row
    return table


def kitting_with_locations() -> dict:
    spec = yaml.safe_load((ROOT / "domains" / "robot_kitting" / "domain.yaml").read_text())
    parts = ["base_plate", "motor", "shaft", "gear_large", "gear_small", "cover"]
    points = {"dock": (0, 0), "scanner": (2, 0), "tray": (5, 2), "printer": (8, 0)}
    for i, part in enumerate(parts):
        points[f"bin_{part}"] = (1.5 * i, 6 + (i % 2))
    where = {
        "fetch_tray": "dock",
        "scan_tray_barcode": "scanner",
        "inspect_kit": "tray",
        "print_label": "printer",
        "attach_label": "tray",
        "close_lid": "tray",
        "deliver_kit": "dock",
    }
    for part in parts:
        where[f"approach_{part}_bin"] = f"bin_{part}"
        where[f"pick_{part}"] = f"bin_{part}"
        where[f"approach_tray_with_{part}"] = "tray"
        where[f"place_{part}"] = "tray"
    for name, entry in spec["actions"].items():
        entry["location"] = where[name]
        if name.startswith(("pick_", "place_")):
            entry["cost"] = 2 if name.startswith("pick_") else 1
    spec["distances"] = floor_distances(points)
    spec["start"] = "dock"
    return spec


def random_costed_spec(seed: int, n: int = 60) -> dict:
    rng = random.Random(seed)
    spec = random_state_spec(n, rng)
    points = {f"p{i}": (rng.uniform(0, 10), rng.uniform(0, 10)) for i in range(8)}
    for entry in spec["actions"].values():
        entry["location"] = rng.choice(sorted(points))
        entry["cost"] = rng.choice([0, 1, 2])
    spec["distances"] = floor_distances(points)
    spec["start"] = "p0"
    return spec


# -- the CP-SAT baseline ---------------------------------------------------------------------
def cpsat_best(domain: Domain, limit: float) -> tuple[str, float | None, float]:
    """(status, best cost found, seconds) of a CP-SAT model of the domain."""
    from ortools.sat.python import cp_model

    names = list(domain.actions)
    n = len(names)
    index = {a: i for i, a in enumerate(names)}
    actions = domain.actions
    costs = domain._costs
    scale = 10  # distances have one decimal
    m = cp_model.CpModel()
    pos = [m.NewIntVar(0, n - 1, f"pos_{a}") for a in names]
    m.AddAllDifferent(pos)
    # Successor circuit through a depot (node n): the plan is the path depot -> ... -> depot.
    arcs = []
    objective = []

    def travel(a: str | None, b: str) -> int:
        here = None if a is None else actions[a].location
        if a is None:
            here = costs.start
        d = costs.distance(here, actions[b].location)
        extra = costs.transitions.get((a, b), 0) if a is not None else 0
        return round((d + extra) * scale)

    for j, b in enumerate(names):
        first = m.NewBoolVar(f"first_{b}")
        arcs.append((n, j, first))
        m.Add(pos[j] == 0).OnlyEnforceIf(first)
        objective.append(travel(None, b) * first)
        last = m.NewBoolVar(f"last_{b}")
        arcs.append((j, n, last))
        m.Add(pos[j] == n - 1).OnlyEnforceIf(last)
        for i, a in enumerate(names):
            if i == j:
                continue
            lit = m.NewBoolVar(f"next_{a}_{b}")
            arcs.append((i, j, lit))
            m.Add(pos[j] == pos[i] + 1).OnlyEnforceIf(lit)
            objective.append(travel(a, b) * lit)
    m.AddCircuit(arcs)
    # The model: every group contiguous, s-groups in order, r-groups one way or the other.
    tree = domain._model._require()
    lo: dict[int, cp_model.IntVar] = {}
    hi: dict[int, cp_model.IntVar] = {}
    for x in range(tree.n):
        lo[x] = hi[x] = pos[index[tree.names[x]]]
    for v in tree.postorder():
        kids = tree.children[v]
        size = tree.end[v] - tree.start[v] + 1
        lo[v] = m.NewIntVar(0, n - 1, f"lo{v}")
        hi[v] = m.NewIntVar(0, n - 1, f"hi{v}")
        m.AddMinEquality(lo[v], [lo[c] for c in kids])
        m.AddMaxEquality(hi[v], [hi[c] for c in kids])
        m.Add(hi[v] - lo[v] == size - 1)
        kind = tree.kind[v]
        if kind == 1:  # s
            for a, b in zip(kids, kids[1:]):
                m.Add(hi[a] < lo[b])
        elif kind == 2:  # r
            forward = m.NewBoolVar(f"fwd{v}")
            for a, b in zip(kids, kids[1:]):
                m.Add(hi[a] < lo[b]).OnlyEnforceIf(forward)
                m.Add(hi[b] < lo[a]).OnlyEnforceIf(forward.Not())
    for before, after in domain.precedences:
        m.Add(pos[index[before]] < pos[index[after]])
    # STRIPS: a required fact was made true by an adder with no deleter after it.
    before_lit: dict[tuple[int, int], cp_model.IntVar] = {}

    def earlier(i: int, j: int) -> cp_model.IntVar:
        lit = before_lit.get((i, j))
        if lit is None:
            lit = m.NewBoolVar(f"b{i}_{j}")
            m.Add(pos[i] < pos[j]).OnlyEnforceIf(lit)
            m.Add(pos[i] > pos[j]).OnlyEnforceIf(lit.Not())
            before_lit[(i, j)] = lit
        return lit

    adders: dict[str, list[int]] = {}
    deleters: dict[str, list[int]] = {}
    for a in names:
        for f in actions[a].adds:
            adders.setdefault(f, []).append(index[a])
        for f in actions[a].deletes:
            if f not in actions[a].adds:
                deleters.setdefault(f, []).append(index[a])
    needs = [(index[a], f) for a in names for f in actions[a].requires]
    needs += [(None, f) for f in sorted(domain.goal)]
    for j, f in needs:
        adds = [i for i in adders.get(f, []) if i != j]
        dels = [i for i in deleters.get(f, []) if i != j]

        def ran(i: int) -> object:
            return earlier(i, j) if j is not None else 1

        if f not in domain.initial:
            if not adds:
                m.AddBoolOr([])  # infeasible
                continue
            if j is not None:
                m.AddBoolOr([earlier(i, j) for i in adds])
        for d in dels:
            # If d ran before j, some adder ran between d and j.
            between = []
            for a in adds:
                lit = m.NewBoolVar(f"w{d}_{a}_{j}")
                m.AddImplication(lit, earlier(d, a))
                if j is not None:
                    m.AddImplication(lit, earlier(a, j))
                between.append(lit)
            if j is None:
                m.AddBoolOr(between)
            else:
                m.AddBoolOr([earlier(d, j).Not(), *between])
        del ran
    m.Minimize(sum(objective))
    solver = cp_model.CpSolver()
    solver.parameters.max_time_in_seconds = limit
    solver.parameters.num_workers = 2
    start = time.perf_counter()
    status = solver.Solve(m)
    seconds = time.perf_counter() - start
    name = solver.StatusName(status)
    if status not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        return name, None, seconds
    fixed = sum(actions[a].cost for a in names)
    return name, solver.ObjectiveValue() / scale + fixed, seconds


def main() -> None:
    quick = "--quick" in sys.argv
    limit = 60.0
    if "--limit" in sys.argv:
        limit = float(sys.argv[sys.argv.index("--limit") + 1])
    try:
        import ortools  # noqa: F401

        have_cpsat = True
    except ImportError:
        have_cpsat = False
        print("ortools is not installed (pip install 'templan[baselines]'): no CP-SAT column")
    print(machine())
    cases = [
        ("robot_kitting with locations", kitting_with_locations()),
        ("warehouse_picking", load_domain(ROOT / "domains" / "warehouse_picking" / "domain.yaml")),
    ]
    for seed in range(2 if quick else 5):
        cases.append((f"random 60 actions, seed {seed}", random_costed_spec(seed)))
    rows: list[list[object]] = []
    header = f"{'domain':34s} {'n':>3s} {'best cost':>10s} {'templan':>10s}  CP-SAT"
    print(header)
    for label, source in cases:
        spec = source.to_dict() if isinstance(source, Domain) else source

        def fresh(s: dict = spec) -> Domain:
            return Domain.from_dict(s)

        lo, med, _ = time_call(lambda d: d.best_plans(1), setup=fresh, repeat=3)
        domain = fresh()
        (best,) = domain.best_plans(1)
        assert domain.validate(best.plan)
        n = len(domain.actions)
        text = f"{label:34s} {n:3d} {best.cost:10.1f} {lo * 1e3:8.1f} ms"
        row: list[object] = [label, n, best.cost, lo, med]
        if have_cpsat:
            status, cost, seconds = cpsat_best(domain, limit)
            same = "" if cost is None else ("same" if abs(cost - best.cost) < 1e-6 else "DIFFERS")
            shown = "-" if cost is None else f"{cost:.1f}"
            text += f"  {seconds * 1e3:9.1f} ms ({status}, {shown}, {same}, {seconds / lo:,.0f}x)"
            row += [status, cost, seconds]
            assert cost is None or status != "OPTIMAL" or abs(cost - best.cost) < 1e-6
        print(text)
        rows.append(row)
    path = write_csv(
        "best",
        [
            "domain",
            "n",
            "best_cost",
            "templan_min_s",
            "templan_median_s",
            "cpsat_status",
            "cpsat_cost",
            "cpsat_s",
        ],
        rows,
    )
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
