"""HTN export: GTPyhop and Aries (through HDDL) planning in templan domains.

    python benchmarks/bench_htn.py [--quick]

For each domain, side by side in one run:

* ``templan first plan``: ``Domain.plans(limit=1)`` on a fresh domain (its
  memoised search, no dead end explored twice), the baseline;
* ``to_gtpyhop``: building the GTPyhop problem;
* ``GTPyhop find_plan``: GTPyhop's iterative depth-first search with
  backtracking over methods (no memo; it deep-copies the state at every
  action), stopped after 20 s;
* ``to_hddl``: writing the HDDL text;
* ``UP reads HDDL``: unified-planning's ``PDDLReader`` parses the text
  (its grammar built beforehand);
* ``Aries``: the Aries HTN planner (``up-aries``) solves the problem read,
  in a server process of its own (stopped after 60 s; each run in a fresh
  Python process, killed with Aries past the limit).

Domains: the shipped ones (12 to 31 actions), TESTER (125 actions, the
thesis' Chapter 5 model) with 40 random precedences consistent with one of
its plans, and random 30- and 60-action domains with STRIPS facts and
precedences (``random_domains.random_state_spec``; each has a valid plan).
Every plan found is checked with ``Domain.validate``.  Minimum of 3 runs
after a warm-up (Aries and the reader: of 2 runs, no warm-up); results in
benchmarks/results/htn.csv.
"""

from __future__ import annotations

import random
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from random_domains import random_state_spec

import templan
from templan.domain import Domain, load_domain
from templan.errors import BudgetExceededError
from templan.interop.gtpyhop import to_gtpyhop
from templan.interop.hddl import to_hddl

from harness import machine, time_call, write_csv

ROOT = Path(__file__).resolve().parent.parent
TESTER = ROOT / "templan" / "data" / "tester_demos.txt"
GTPYHOP_SECONDS = 20.0


def tester_domain(rng: random.Random) -> Domain:
    demos = [line.split() for line in TESTER.read_text().splitlines() if line.strip()]
    model = templan.learn(demos)
    plan = model.sample(rng)
    pairs: set[tuple[str, str]] = set()
    while len(pairs) < 40:
        i, j = sorted(rng.sample(range(len(plan)), 2))
        pairs.add((plan[i], plan[j]))
    after: dict[str, list[str]] = {a: [] for a in model.actions}
    for a, b in sorted(pairs):
        after[b].append(a)
    actions = {a: {"after": after[a]} for a in after}
    return Domain.from_dict({"name": "tester_40_prec", "actions": actions, "model": model})


def domains(quick: bool) -> list[Domain]:
    out = [load_domain(p) for p in sorted(ROOT.glob("domains/*/domain.yaml"))]
    rng = random.Random(20)
    out.append(tester_domain(rng))
    for n in (30,) if quick else (30, 60):
        out.append(Domain.from_dict(random_state_spec(n, rng)))
    return out


ARIES_SECONDS = 60.0

# Run in a process of its own (a new session, so that Aries' server process can be killed
# with it): Aries 0.5 does not stop at unified-planning's timeout on hierarchical problems.
_ARIES_CHILD = """
import json, os, sys, time, warnings
from templan.domain import Domain
from templan.interop.hddl import plan_from_hddl, to_hddl
from unified_planning.io import PDDLReader
from unified_planning.shortcuts import OneshotPlanner, get_environment
get_environment().credits_stream = None
domain = Domain.from_dict(json.load(sys.stdin))
texts = to_hddl(domain)
reader = PDDLReader()
t0 = time.perf_counter()
problem = reader.parse_problem_string(*texts)
t1 = time.perf_counter()
print(json.dumps({"read": t1 - t0}), flush=True)
with OneshotPlanner(name="aries") as planner, open(os.devnull, "w") as log:
    warnings.simplefilter("ignore", ResourceWarning)
    result = planner.solve(problem, output_stream=log)
t2 = time.perf_counter()
plan = plan_from_hddl(result.plan, domain)
print(json.dumps({"read": t1 - t0, "solve": t2 - t1, "valid": bool(domain.validate(plan))}))
"""


def aries(domain: Domain) -> tuple[float, float | None]:
    """Seconds to read the HDDL with unified-planning, and for Aries (None past the limit)."""
    import json
    import os
    import signal
    import subprocess

    child = subprocess.Popen(
        [sys.executable, "-c", _ARIES_CHILD],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        out, _ = child.communicate(json.dumps(domain.to_dict()), timeout=ARIES_SECONDS + 10)
    except subprocess.TimeoutExpired:
        os.killpg(child.pid, signal.SIGKILL)
        out, _ = child.communicate()
        return json.loads(out.strip().splitlines()[0])["read"], None
    read, found = (json.loads(line) for line in out.strip().splitlines()[-2:])
    assert found["valid"], domain.name
    return read["read"], found["solve"] if found["solve"] <= ARIES_SECONDS else None


def fmt(seconds: float | None, limit: float = GTPYHOP_SECONDS) -> str:
    if seconds is None:
        return f"> {limit:g} s"
    return f"{seconds * 1000:.1f} ms" if seconds < 1 else f"{seconds:.2f} s"


def main() -> None:
    quick = "--quick" in sys.argv
    rows: list[list[object]] = []
    print(machine())
    header = ["domain", "actions", "templan first plan", "to_gtpyhop", "GTPyhop find_plan"]
    header += ["to_hddl", "HDDL kB", "UP reads HDDL", "Aries"]
    print(" | ".join(header))
    for domain in domains(quick):
        n = len(domain.actions)
        spec = domain.to_dict()
        first = time_call(
            lambda d: next(iter(d.plans(limit=1))),
            repeat=3,
            setup=lambda: Domain.from_dict(spec),
        )
        build = time_call(lambda: to_gtpyhop(domain), repeat=3)
        problem = to_gtpyhop(domain)
        try:
            plan = problem.find_plan(max_seconds=GTPYHOP_SECONDS)
            assert plan is not None and domain.validate(plan), domain.name
            gt: float | None = time_call(problem.find_plan, repeat=3)[0]
        except BudgetExceededError:
            gt = None
        write = time_call(lambda: to_hddl(domain), repeat=3)[0]
        size = sum(len(t) for t in to_hddl(domain)) / 1000
        runs = [aries(domain)]
        if runs[0][1] is not None:  # a second run, unless the first ran out of time
            runs.append(aries(domain))
        read = min(r[0] for r in runs)
        solve = None if runs[0][1] is None else min(r[1] for r in runs)  # type: ignore[type-var]
        rows.append([domain.name, n, first[0], build[0], gt, write, round(size, 1), read, solve])
        print(
            f"{domain.name} | {n} | {fmt(first[0])} | {fmt(build[0])} | {fmt(gt)} | "
            f"{fmt(write)} | {size:.1f} | {fmt(read, ARIES_SECONDS)} | "
            f"{fmt(solve, ARIES_SECONDS)}"
        )
    path = write_csv(
        "htn",
        [
            "domain",
            "actions",
            "templan_first_plan_s",
            "to_gtpyhop_s",
            "gtpyhop_find_plan_s",
            "to_hddl_s",
            "hddl_kB",
            "up_read_hddl_s",
            "aries_s",
        ],
        [["" if v is None else v for v in row] for row in rows],
    )
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
