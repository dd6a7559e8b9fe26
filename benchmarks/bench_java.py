"""The Chapter 5 experiment on the thesis author's Java code, beside templan.

    python benchmarks/bench_java.py PQTREE_CHECKOUT [--fix-equality] [--runs 1000]
    python benchmarks/bench_java.py PQTREE_CHECKOUT --fix-equality --runs 0 --check 0 --sizes ""
    python benchmarks/bench_java.py                  # without a checkout: says how, and skips

PQTREE_CHECKOUT is a local copy of the author's public implementation
(``git clone https://github.com/leoRoss/PQTree``; package ``contiguityTree``,
Apache-2.0).  Nothing of it is copied into templan: the script copies its
``src/contiguityTree/*.java`` to a temporary folder, adds templan's own
harness (``benchmarks/java/TemplanHarness.java``), builds with ``javac`` and
runs the experiment with ``java``.  With ``--fix-equality`` it also builds a
second temporary copy with the one-line fix of the equality bug (below).

What it prints, side by side:

* **the experiment** on TESTER, both protocols (``lazy``: uniform among the
  valid next actions at every step; ``uniform``: uniform over plans), fixed
  seeds: mean, standard deviation, median, min and max of the number of
  demos, and the time per iteration (draw a demo, add it, compare) for the
  Java code as published, the Java code with the fix, and
  ``templan.experiment.run``; the Java harness draws with its own samplers
  (same distributions, its own random numbers) and stops when
  ``learned.equals(target)``, as the thesis' harness did;
* **the bug itself**: how many of TESTER's groups, learned by the Java
  code from the three demos, have a field ``size`` other than their number
  of children;
* **the same demos** (``--check`` experiments, seed 7): the Java harness
  prints every demo it drew and its model when it stopped; templan
  relearns the same demos and says at which demo its model first equals
  TESTER, and whether the Java model at its stop does (parsed back into
  templan);
* **one update** (the scaling column): a random model of n = 125, 300,
  1000, 2000 actions, three of its plans learned, then the time to absorb
  a fourth plan that changes the model, Java ``PQTree.absorbPermutation``
  on a copy against ``TEM.add`` on a copy (fastest of a few), and both
  resulting models compared.

Times are CPU times (the Java harness's thread, ``time.process_time`` for
templan: the machine is shared) and wall times; ratios are of CPU times in
this one run.  Writes ``benchmarks/results/java.csv`` and
``benchmarks/results/java_scaling.csv``.

The bug: ``OrderedNode.contentEquals`` (and ``UnOrderedNode.contentEquals``)
compare and loop over the field ``size``, the number of children the node
was constructed with, but the constructor that absorbs a same-direction
ordered child appends that child's children without updating ``size``.
The fix is the line ``size = orderedSubNodes.size();`` after that
constructor's ``addListToSubTasks(...)`` call.  (Comparing and looping over
``orderedSubNodes.size()`` in ``contentEquals`` instead gave the same
counts in 200 experiments, lazy, seed 7.)
"""

from __future__ import annotations

import argparse
import math
import random
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from datetime import date
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import templan
from templan.experiment import THESIS, run, tester

from harness import machine, write_csv
from random_models import random_tem

HERE = Path(__file__).resolve().parent
HARNESS = HERE / "java" / "TemplanHarness.java"
DEMOS = Path(templan.__file__).resolve().parent / "data" / "tester_demos.txt"
#: The line of OrderedNode.java after which the fix goes, and the fix.
FIX_AFTER = "        addListToSubTasks(subTasksToAdd, subTaskDirections, myDirection);\n"
FIX = "        size = orderedSubNodes.size(); // templan's fix: keep size = number of children\n"
SKIP = (
    "bench_java: skipped. Give the path of a checkout of the thesis author's Java code:\n"
    "    git clone https://github.com/leoRoss/PQTree /tmp/PQTree\n"
    "    python benchmarks/bench_java.py /tmp/PQTree --fix-equality"
)


# -- building ----------------------------------------------------------------------
def build(checkout: Path, folder: Path, *, fixed: bool) -> Path:
    """Copy the author's sources and the harness to `folder`, apply the fix if asked, compile."""
    sources = checkout / "src" / "contiguityTree"
    if not (sources / "PQTree.java").is_file():
        raise SystemExit(f"bench_java: {sources} holds no PQTree.java (not a PQTree checkout?)")
    package = folder / "src" / "contiguityTree"
    package.mkdir(parents=True)
    for path in sources.glob("*.java"):
        shutil.copy(path, package / path.name)
    shutil.copy(HARNESS, package / HARNESS.name)
    if fixed:
        ordered = package / "OrderedNode.java"
        text = ordered.read_text()
        if text.count(FIX_AFTER) != 1:
            raise SystemExit(
                "bench_java: OrderedNode.java changed upstream; the fix does not apply"
            )
        ordered.write_text(text.replace(FIX_AFTER, FIX_AFTER + FIX))
    classes = folder / "classes"
    subprocess.run(
        ["javac", "-nowarn", "-d", str(classes), *map(str, sorted(package.glob("*.java")))],
        check=True,
        capture_output=True,
    )
    return classes


def java(classes: Path, *args: object) -> list[str]:
    """Run the harness; its output lines."""
    done = subprocess.run(
        ["java", "-Xss64m", "-cp", str(classes), "contiguityTree.TemplanHarness", *map(str, args)],
        check=True,
        capture_output=True,
        text=True,
    )
    return done.stdout.splitlines()


# -- the experiment ------------------------------------------------------------------
def figures(counts: list[int], cpu: float, wall: float) -> dict[str, float]:
    iterations = sum(counts)
    return {
        "runs": len(counts),
        "mean": statistics.mean(counts),
        "std": statistics.stdev(counts) if len(counts) > 1 else 0.0,
        "median": statistics.median(counts),
        "min": min(counts),
        "max": max(counts),
        "iterations": iterations,
        "cpu_ms_per_iteration": cpu / iterations * 1e3,
        "wall_ms_per_iteration": wall / iterations * 1e3,
    }


def java_experiment(classes: Path, protocol: str, runs: int, seed: int, target: Path) -> dict:
    lines = java(classes, "experiment", protocol, runs, seed, 50, target, DEMOS)
    counts = [int(x) for x in lines[0].split()[1:]]
    _, iterations, _, nanos, _, cpu = lines[1].split()
    assert int(iterations) == sum(counts)
    return figures(counts, int(cpu) / 1e9, int(nanos) / 1e9)


def templan_experiment(protocol: str, runs: int, seed: int) -> dict:
    run(runs=20, seed=seed + 1, protocol=protocol)  # warm up
    c0, t0 = time.process_time(), time.perf_counter()
    result = run(runs=runs, seed=seed, protocol=protocol)
    cpu, wall = time.process_time() - c0, time.perf_counter() - t0
    return figures(list(result.counts), cpu, wall)


def print_experiment(table: dict[str, dict[str, dict]], protocols: list[str]) -> list[list]:
    rows = []
    for protocol in protocols:
        columns = table[protocol]
        names = list(columns)
        print()
        runs = ", ".join(f"{name} {columns[name]['runs']} runs" for name in names)
        print(f"protocol {protocol}: {runs}")
        print(f"{'':26}" + "".join(f"{n:>16}" for n in names) + f"{'thesis':>10}")
        thesis = {
            "mean": THESIS["mean"],
            "std": THESIS["std"],
            "median": THESIS["median"],
            "min": THESIS["min"],
        }
        for key, fmt in (
            ("mean", "{:.3f}"),
            ("std", "{:.2f}"),
            ("median", "{:g}"),
            ("min", "{:g}"),
            ("max", "{:g}"),
            ("cpu_ms_per_iteration", "{:.3f}"),
            ("wall_ms_per_iteration", "{:.3f}"),
        ):
            mark = f"{thesis[key]:g}" if protocol == "lazy" and key in thesis else "-"
            if key == "cpu_ms_per_iteration" and protocol == "lazy":
                mark = f"{THESIS['seconds_per_iteration'] * 1e3:g}"
            cells = "".join(f"{fmt.format(columns[n][key]):>16}" for n in names)
            print(f"{key:26}{cells}{mark:>10}")
        base = columns["templan"]["cpu_ms_per_iteration"]
        ratios = "".join(f"{columns[n]['cpu_ms_per_iteration'] / base:>15.1f}x" for n in names)
        print(f"{'CPU per iteration / templan':26}{ratios}")
        for name in names:
            c = columns[name]
            rows.append(
                [protocol, name, c["runs"], f"{c['mean']:.4f}", f"{c['std']:.4f}", c["median"]]
                + [c["min"], c["max"], c["iterations"]]
                + [f"{c['cpu_ms_per_iteration']:.5g}", f"{c['wall_ms_per_iteration']:.5g}"]
            )
    return rows


# -- the same demos ----------------------------------------------------------------------
def same_demos(classes: Path, protocol: str, runs: int, seed: int, target_file: Path) -> dict:
    """Replay the Java harness's demos in templan: where each would have stopped."""
    target = tester()
    lines = java(classes, "dump", protocol, runs, seed, target_file, DEMOS)
    later = same = early = agree = 0
    examples: list[str] = []
    demos: list[list[str]] = []
    for line in lines:
        if line.startswith("demo "):
            demos.append(line.split()[1:])
            continue
        if not line.startswith("stop "):
            continue
        _, k, text = line.split(" ", 2)
        stop = int(k)
        assert stop == len(demos)
        model = templan.TEM()
        first = None
        for i, demo in enumerate(demos, 1):
            model.add(demo)
            if first is None and model == target:
                first = i
        theirs = templan.parse(text)
        agree += theirs == model  # Java's model is templan's on the same demos
        if first is None:
            early += 1
            if len(examples) < 3:
                wrong = [str(g) for g in theirs.groups() if _group(g) not in _groups(target)]
                missed = [str(g) for g in target.groups() if _group(g) not in _groups(theirs)]
                examples.append(
                    f"stopped at demo {stop}: TESTER's {', '.join(missed[:2])} "
                    f"learned as {', '.join(wrong[:2])}"
                )
        elif first == stop:
            same += 1
        else:
            later += 1
        demos = []
    return {
        "runs": runs,
        "later": later,
        "same": same,
        "early": early,
        "agree": agree,
        "examples": examples,
    }


def _group(g: templan.Node) -> tuple[str, frozenset[str]]:
    return g.kind, frozenset(g.actions)


def _groups(model: templan.TEM) -> set[tuple[str, frozenset[str]]]:
    return {_group(g) for g in model.groups()}


# -- one update -------------------------------------------------------------------------
def scaling(classes: Path, sizes: list[int], folder: Path) -> list[list]:
    files = []
    cases = {}
    for n in sizes:
        rng = random.Random(n)
        target = random_tem(n, rng=rng)
        demos = [target.sample(rng) for _ in range(3)]
        model = templan.learn(demos)
        new = target.sample(rng)
        while model.accepts(new):
            new = target.sample(rng)
        path = folder / f"update_{n}.txt"
        path.write_text("".join(" ".join(d) + "\n" for d in [*demos, new]))
        files.append(path)
        cases[n] = (model, new)
    out = {}
    for line in java(classes, "update", 3, *files):
        _, n, nanos, cpu, text = line.split(" ", 4)
        out[int(n)] = (int(nanos) / 1e9, int(cpu) / 1e9, text)
    print()
    print("one update: a random model of n actions, three plans learned, a fourth absorbed")
    head = f"{'n':>6}{'Java CPU':>12}{'Java wall':>12}{'TEM.add':>12}{'ratio':>9}"
    print(head + f"{'Java exponent':>15}  same model")
    rows = []
    previous = None
    for n in sizes:
        model, new = cases[n]
        best = math.inf
        for _ in range(5):
            copy = model.copy()
            c0 = time.process_time()
            copy.add(new)
            best = min(best, time.process_time() - c0)
        wall, cpu, text = out[n]
        same = templan.parse(text) == copy
        slope = ""
        if previous is not None:
            slope = f"{math.log(cpu / previous[1]) / math.log(n / previous[0]):.2f}"
        previous = (n, cpu)
        print(
            f"{n:>6}{cpu * 1e3:>10.1f}ms{wall * 1e3:>10.1f}ms{best * 1e3:>10.2f}ms"
            f"{cpu / best:>8.0f}x{slope:>15}  {same}"
        )
        rows.append([n, f"{cpu:.5g}", f"{wall:.5g}", f"{best:.5g}", f"{cpu / best:.4g}", same])
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkout", nargs="?", help="a checkout of github.com/leoRoss/PQTree")
    parser.add_argument("--fix-equality", action="store_true", help="also run the fixed code")
    parser.add_argument("--runs", type=int, default=1000, help="0: no experiment")
    parser.add_argument("--uniform-runs", type=int, help="runs of the uniform protocol")
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--check", type=int, default=100, help="experiments replayed in templan")
    parser.add_argument("--sizes", default="125,300,1000,2000", help='"": no scaling')
    args = parser.parse_args()
    if args.checkout is None:
        print(SKIP)
        return
    if shutil.which("javac") is None or shutil.which("java") is None:
        print("bench_java: skipped: javac and java (a JDK, 11 or later) are not on PATH")
        return
    checkout = Path(args.checkout)
    version = subprocess.run(["java", "-version"], capture_output=True, text=True).stderr
    commit = subprocess.run(
        ["git", "-C", str(checkout), "rev-parse", "--short", "HEAD"], capture_output=True, text=True
    ).stdout.strip()
    print(f"# {machine()}; {date.today().isoformat()}")
    print(f"# {version.splitlines()[0]}; PQTree checkout {commit or '(not a git checkout)'}")
    with tempfile.TemporaryDirectory(prefix="bench_java_") as tmp:
        folder = Path(tmp)
        builds = {"Java published": build(checkout, folder / "published", fixed=False)}
        if args.fix_equality:
            builds["Java fixed"] = build(checkout, folder / "fixed", fixed=True)
        target_file = folder / "tester.txt"
        target_file.write_text(str(tester()))
        for name, classes in builds.items():
            lines = java(classes, "stale", DEMOS)
            _, groups, _, stale = lines[0].split()
            shown = [line.split(" ", 3) for line in lines[1:]]
            shown.sort(key=lambda x: (not x[3].startswith("{"), len(x[3])))  # a small r-group
            example = ""
            if shown:
                _, size, children, text = shown[0]
                example = f", e.g. {text} (size {size}, {children} children)"
            print(f"# {name}: TESTER has {groups} groups, {stale} with a stale size{example}")
        protocols = ["lazy", "uniform"] if args.runs else []
        table: dict[str, dict[str, dict]] = {}
        for protocol in protocols:
            runs = args.runs if protocol == "lazy" else args.uniform_runs or args.runs
            table[protocol] = {}
            for name, classes in builds.items():
                table[protocol][name] = java_experiment(
                    classes, protocol, runs, args.seed, target_file
                )
            table[protocol]["templan"] = templan_experiment(protocol, runs, args.seed)
        if protocols:
            rows = print_experiment(table, protocols)
            header = ["protocol", "code", "runs", "mean", "std", "median", "min", "max"]
            header += ["iterations", "cpu_ms_per_iteration", "wall_ms_per_iteration"]
            print(f"wrote {write_csv('java', header, rows)}")
        if args.check:
            print()
            print(f"the same demos: {args.check} experiments (lazy, seed 7) replayed in templan")
            for name, classes in builds.items():
                c = same_demos(classes, "lazy", args.check, 7, target_file)
                print(
                    f"{name}: stopped later than templan in {c['later']}, at the same demo in "
                    f"{c['same']}, while its model was still wrong in {c['early']}; its model "
                    f"was templan's on the same demos in {c['agree']} of {c['runs']}"
                )
                for example in c["examples"]:
                    print(f"    {example}")
        sizes = [int(x) for x in args.sizes.split(",") if x]
        if sizes:
            scale_rows = scaling(builds["Java published"], sizes, folder)
            path = write_csv(
                "java_scaling",
                ["n", "java_cpu_s", "java_wall_s", "templan_add_cpu_s", "ratio", "same_model"],
                scale_rows,
            )
            print(f"wrote {path}")


if __name__ == "__main__":
    main()
