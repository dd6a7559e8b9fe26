"""Counting domains with no model: many actions interacting through facts.

    python benchmarks/bench_nomodel.py [--quick] [--old PATH] [--max-states N] [--max-seconds S]
        [--sizes 20,30,...] [--seeds K] [--family random,dense,broken,free]

Domains with no demonstrations and no ``model`` (one u-group over every
action), 20-100 actions, counted by ``Domain.count()`` under the CLI's
default budget (2,000,000 states, 60 s), on a fresh domain, CPU time:

* ``random``: ``random_state_domain(n, rng, model=False)`` (random STRIPS
  requires/adds/deletes over 8 facts and n/6 ``after:`` precedences, all
  consistent with one random plan, so each has valid plans), n = 20..100.
* ``dense``: :func:`dense_spec`, written here with other densities: 5-6
  facts, actions that require, add and delete more often, n/4 precedences;
  consistent with one random plan too.
* ``broken``: a dense domain made to have no valid plan (:func:`broken_spec`):
  a fact that an action requires and nothing adds, or whose every adder must
  come after that action, or a precedence cycle through facts.
* ``free``: random STRIPS with no witness plan (it may or may not have plans).

With ``--old PATH`` each domain is also counted by the templan at PATH (a
worktree of an older commit) in a subprocess, in the same run, so the two
columns are comparable on a loaded machine.  Prints one line per domain:
family, n, seed, then per code: finished/budget/error, count (or lower
bound), CPU seconds; and the totals.  Writes benchmarks/results/nomodel.csv.
"""

from __future__ import annotations

import json
import os
import random
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from random_domains import add_witness_precedences, random_state_spec

__all__ = ["dense_spec", "broken_spec", "free_spec", "family_specs"]

ROOT = Path(__file__).resolve().parent.parent


def dense_spec(n: int, rng: random.Random, *, n_facts: int = 6) -> dict[str, Any]:
    """A no-model domain with more shared facts and deletes, valid plans guaranteed."""
    facts = [f"g{i}" for i in range(n_facts)]
    names = [f"a{i}" for i in range(n)]
    witness = names[:]
    rng.shuffle(witness)
    initial = rng.sample(facts, n_facts // 2)
    current = set(initial)
    actions: dict[str, dict[str, list[str]]] = {}
    for a in witness:
        entry: dict[str, list[str]] = {}
        if current and rng.random() < 0.7:
            entry["requires"] = rng.sample(
                sorted(current), min(len(current), rng.choice((1, 1, 2)))
            )
        if rng.random() < 0.6:
            entry["adds"] = rng.sample(facts, 1)
        if rng.random() < 0.6:
            dels = [f for f in rng.sample(facts, 1) if f not in entry.get("adds", ())]
            if dels:
                entry["deletes"] = dels
        current = (current - set(entry.get("deletes", ()))) | set(entry.get("adds", ()))
        actions[a] = entry
    k = n // 4
    add_witness_precedences(actions, witness, k, rng)
    return {"name": f"dense_{n}", "initial": initial, "actions": actions}


def broken_spec(n: int, rng: random.Random) -> dict[str, Any]:
    """A dense domain with one defect that leaves it no valid plan."""
    spec = dense_spec(n, rng)
    actions = spec["actions"]
    names = sorted(actions)
    how = rng.randrange(3)
    x = rng.choice(names)
    if how == 0:  # a fact required that nothing adds and that starts false
        actions[x].setdefault("requires", []).append("missing")
    else:
        # A fact that starts false, required by x, whose adders all come after x.
        adders = [a for a in rng.sample(names, 3) if a != x]
        actions[x].setdefault("requires", []).append("late")
        for a in adders:
            actions[a].setdefault("adds", []).append("late")
            if how == 1:
                after = actions[a].setdefault("after", [])
                if x not in after:
                    after.append(x)
            else:  # ... or each adder requires what only x makes: a cycle through facts
                actions[a].setdefault("requires", []).append(f"made_by_{x}")
        actions[x].setdefault("adds", []).append(f"made_by_{x}")
    return spec


def free_spec(n: int, rng: random.Random, *, n_facts: int = 8) -> dict[str, Any]:
    """Random STRIPS with no witness plan: it may or may not have plans."""
    facts = [f"h{i}" for i in range(n_facts)]
    actions: dict[str, dict[str, list[str]]] = {}
    for i in range(n):
        entry: dict[str, list[str]] = {}
        if rng.random() < 0.5:
            entry["requires"] = rng.sample(facts, 1)
        if rng.random() < 0.5:
            entry["adds"] = rng.sample(facts, 1)
        if rng.random() < 0.4:
            entry["deletes"] = rng.sample(facts, 1)
        actions[f"b{i}"] = entry
    for _ in range(n // 6):
        i, j = sorted(rng.sample(range(n), 2))
        actions[f"b{j}"].setdefault("after", []).append(f"b{i}")
    return {"name": f"free_{n}", "initial": rng.sample(facts, n_facts // 2), "actions": actions}


def family_specs(
    quick: bool = False, sizes: list[int] | None = None, n_seeds: int | None = None
) -> list[tuple[str, int, int, dict[str, Any]]]:
    """(family, n, seed, spec) for every domain of the benchmark."""
    out = []
    if sizes is None:
        sizes = [20, 30, 40, 50, 60, 70, 80, 100] if not quick else [30, 60, 100]
    seeds = range(n_seeds if n_seeds is not None else 1 if quick else 3)
    for n in sizes:
        for seed in seeds:
            rng = random.Random(1000 * n + seed)
            out.append(("random", n, seed, random_state_spec(n, rng, model=False)))
            out.append(("dense", n, seed, dense_spec(n, random.Random(2000 * n + seed))))
            out.append(("broken", n, seed, broken_spec(n, random.Random(3000 * n + seed))))
            out.append(("free", n, seed, free_spec(n, random.Random(4000 * n + seed))))
    return out


def count_one(spec: dict[str, Any], max_states: int, max_seconds: float) -> dict[str, Any]:
    """Count `spec` on a fresh domain; the outcome, the number and the CPU time."""
    from templan.domain import Domain
    from templan.errors import BudgetExceededError

    t0 = time.process_time()
    domain = Domain.from_dict(spec)
    try:
        value = domain.count(max_states=max_states, max_seconds=max_seconds)
        status = "exact"
    except BudgetExceededError as err:
        value = err.lower_bound
        status = "budget"
    return {"status": status, "value": value, "cpu": time.process_time() - t0}


def _worker() -> None:
    for line in sys.stdin:
        job = json.loads(line)
        out = count_one(job["spec"], job["max_states"], job["max_seconds"])
        out["value"] = None if out["value"] is None else str(out["value"])
        print(json.dumps(out), flush=True)


def main() -> None:
    if "--worker" in sys.argv:
        _worker()
        return
    args = sys.argv[1:]

    def opt(name: str, default: str | None) -> str | None:
        return args[args.index(name) + 1] if name in args else default

    max_states = int(opt("--max-states", "2000000"))  # type: ignore[arg-type]
    max_seconds = float(opt("--max-seconds", "60"))  # type: ignore[arg-type]
    old = opt("--old", None)
    only = opt("--family", None)
    quick = "--quick" in args
    sys.path.insert(0, str(ROOT))
    from harness import machine, write_csv

    print(machine())
    print(f"budget: {max_states} states, {max_seconds} s; CPU seconds per domain")
    proc = None
    if old is not None:
        env = dict(os.environ, PYTHONPATH=str(Path(old).resolve()))
        proc = subprocess.Popen(
            [sys.executable, str(Path(old) / "benchmarks" / "bench_nomodel.py"), "--worker"]
            if (Path(old) / "benchmarks" / "bench_nomodel.py").exists()
            else [sys.executable, __file__, "--worker"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            env=env,
        )
    rows = []
    tally: dict[str, list[float]] = {}
    sizes_opt = opt("--sizes", None)
    sizes = None if sizes_opt is None else [int(x) for x in sizes_opt.split(",")]
    seeds_opt = opt("--seeds", None)
    n_seeds = None if seeds_opt is None else int(seeds_opt)
    for family, n, seed, spec in family_specs(quick, sizes, n_seeds):
        if only and family not in only.split(","):
            continue
        new = count_one(spec, max_states, max_seconds)
        line = f"{family:7s} n={n:3d} seed={seed}  new {new['status']:6s} {new['cpu']:7.2f}s"
        row = [family, n, seed, new["status"], new["value"], f"{new['cpu']:.4f}"]
        t = tally.setdefault("new", [0, 0, 0.0])
        t[0] += 1
        t[1] += new["status"] == "exact"
        t[2] += new["cpu"]
        if proc is not None:
            assert proc.stdin is not None and proc.stdout is not None
            job = {"spec": spec, "max_states": max_states, "max_seconds": max_seconds}
            proc.stdin.write(json.dumps(job) + "\n")
            proc.stdin.flush()
            got = json.loads(proc.stdout.readline())
            line += f"   old {got['status']:6s} {got['cpu']:7.2f}s"
            row += [got["status"], got["value"], f"{got['cpu']:.4f}"]
            t = tally.setdefault("old", [0, 0, 0.0])
            t[0] += 1
            t[1] += got["status"] == "exact"
            t[2] += got["cpu"]
            if got["status"] == new["status"] == "exact" and int(got["value"]) != new["value"]:
                line += "   COUNTS DIFFER"
        print(f"{line}   count {new['value']}", flush=True)
        rows.append(row)
    for who, (total, done, cpu) in tally.items():
        print(f"{who}: {int(done)} of {int(total)} exact, {cpu:.1f} CPU s in all")
    header = ["family", "n", "seed", "status", "value", "cpu_s"]
    if proc is not None:
        header += ["old_status", "old_value", "old_cpu_s"]
        assert proc.stdin is not None
        proc.stdin.close()
        proc.wait()
    path = write_csv("nomodel", header, rows)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
