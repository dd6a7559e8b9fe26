"""The Chapter 5 experiment: lazy sampler, learning loop, statistics, helpers."""

from __future__ import annotations

import json
import math
import random
import statistics
import sys
from collections import Counter
from fractions import Fraction
from pathlib import Path

import pytest
from hypothesis import given, settings

import templan
from templan import TEM, TemplanError, learn, parse
from templan._reference import ref_text
from templan.errors import DemoError
from templan.experiment import (
    THESIS,
    ExperimentResult,
    _lazy_sample_stepwise,
    _LazySampler,
    command,
    lazy_sample,
    plot_histogram,
    run,
    start_counts,
)
from templan.experiment import tester as load_tester

from strategies import all_models, models, random_model

# Exact distribution of the number of demos for TESTER, computed by
# `python benchmarks/bench_experiment.py --exact` (every group's arrangement
# is independent, so the stopping time is the largest of independent
# per-group times): mean and standard deviation.
EXACT = {"lazy": (13.101, 3.553), "uniform": (12.354, 3.050)}

SMALL_MODELS = [
    "{a [b c d]}",
    "[{a b} c <d e>]",
    "{[a b c] {d e}}",
    "<a {b c} [d e f]>",
    "{a {b c}}",
    "[a <b c> {d e f}]",
]


# -- helpers -------------------------------------------------------------------
def executor_distribution(model: TEM) -> dict[tuple[str, ...], Fraction]:
    """Exact plan probabilities when every step picks uniformly from valid_next()."""
    out: dict[tuple[str, ...], Fraction] = {}
    stack = [(model.executor(), Fraction(1))]
    while stack:
        ex, p = stack.pop()
        if ex.done:
            out[ex.prefix] = out.get(ex.prefix, Fraction(0)) + p
            continue
        options = ex.valid_next()
        for a in options:
            stack.append((ex.copy().step(a), p / len(options)))
    return out


def factorised_probability(model: TEM, plan: tuple[str, ...]) -> Fraction:
    """The plan's probability under the per-group rule of templan.experiment."""
    pos = {a: i for i, a in enumerate(plan)}

    def f(node: templan.Node) -> int:
        if node.is_leaf:
            return 1
        kids = node.children
        if node.kind == "s":
            return f(kids[0])
        if node.kind == "r":
            return f(kids[0]) + f(kids[-1])
        return sum(f(c) for c in kids)

    p = Fraction(1)
    for g in model.groups():
        kids = list(g.children)
        order = sorted(kids, key=lambda c: min(pos[a] for a in c.actions))
        if g.kind == "r":
            first, last = f(kids[0]), f(kids[-1])
            p *= Fraction(first if order == kids else last, first + last)
        elif g.kind == "u":
            rest = sum(f(c) for c in kids)
            for c in order:
                p *= Fraction(f(c), rest)
                rest -= f(c)
    return p


def chi_square_ok(counts: Counter[tuple[str, ...]], probs: dict[tuple[str, ...], Fraction]) -> bool:
    """Pearson's statistic below df + 5 sd (about p = 1e-4), and no plan outside the support."""
    draws = sum(counts.values())
    if set(counts) - set(probs):
        return False
    stat = sum(
        (counts.get(plan, 0) - draws * float(p)) ** 2 / (draws * float(p))
        for plan, p in probs.items()
    )
    df = len(probs) - 1
    return stat < df + 5 * math.sqrt(2 * df)


def naive_counts(target: TEM, runs: int, seed: int, protocol: str) -> list[int]:
    """The experiment the obvious way: TEM.add and == after every demo."""
    rng = random.Random(seed)
    sampler = _LazySampler(target._tree)
    counts = []
    for _ in range(runs):
        model = TEM()
        k = 0
        while True:
            k += 1
            plan = sampler.draw(rng.random) if protocol == "lazy" else target.sample(rng)
            model.add(plan)
            if model == target:
                break
        counts.append(k)
    return counts


# -- the lazy protocol factorises ----------------------------------------------
@pytest.mark.parametrize("n", [1, 2, 3, 4, 5])
def test_factorisation_is_the_executor_distribution(n: int) -> None:
    """Uniform choice among valid next actions == independent per-group choices, exactly."""
    for nested in all_models(n):
        model = parse(ref_text(nested))
        exact = executor_distribution(model)
        assert len(exact) == model.count()
        for plan, p in exact.items():
            assert factorised_probability(model, plan) == p, (str(model), plan)


@pytest.mark.parametrize("text", SMALL_MODELS)
def test_lazy_sampler_matches_stepwise_executor(text: str) -> None:
    model = parse(text)
    exact = executor_distribution(model)
    rng = random.Random(2024)
    sampler = _LazySampler(model._tree)
    draws = 200 * len(exact)
    assert chi_square_ok(Counter(sampler.draw(rng.random) for _ in range(draws)), exact)
    # The reference sampler (stepping an Executor) passes the same test...
    rng = random.Random(7)
    stepwise = Counter(_lazy_sample_stepwise(model, rng) for _ in range(draws))
    assert chi_square_ok(stepwise, exact)


def test_chi_square_rejects_the_uniform_protocol() -> None:
    """...and the test has power: uniform-over-plans draws fail it on a skewed model."""
    model = parse("{a [b c d]}")  # forward with probability 1/4, not 1/2
    exact = executor_distribution(model)
    rng = random.Random(1)
    assert not chi_square_ok(Counter(model.sample(rng) for _ in range(1200)), exact)


@pytest.mark.parametrize("text", SMALL_MODELS + ["[a <b c> d {e f} [g h i] j k]"])
def test_child_by_child_path_matches_tables(text: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """u-groups too big for a table are drawn child by child, with the same law."""
    import templan.experiment as experiment

    monkeypatch.setattr(experiment, "_TABLE_MAX_CHILDREN", 2)
    model = parse(text)
    sampler = _LazySampler(model._tree)
    # every u-group takes the child-by-child path
    assert len(sampler._big) == sum(g.kind == "u" for g in model.groups())
    rng = random.Random(3)
    if model.count() <= 200:
        exact = executor_distribution(model)
        draws = 200 * len(exact)
        assert chi_square_ok(Counter(sampler.draw(rng.random) for _ in range(draws)), exact)
    else:  # 7 children that 10 actions can start, each first with probability 1/10
        first = Counter(sampler.draw(rng.random)[0] for _ in range(10000))
        assert set(first) == set("abdefghijk")
        for a in first:
            assert abs(first[a] / 10000 - 1 / 10) < 0.015


@settings(max_examples=60)
@given(models(max_actions=30))
def test_lazy_sample_is_accepted(nested: object) -> None:
    model = parse(ref_text(nested))
    rng = random.Random(0)
    for _ in range(5):
        plan = lazy_sample(model, rng)
        assert model.accepts(plan)
        assert isinstance(plan, tuple) and all(type(a) is str for a in plan)


def test_lazy_sample_default_rng_and_empty_model() -> None:
    assert parse("<a b>").accepts(lazy_sample(parse("<a b>")))
    with pytest.raises(TemplanError, match="empty"):
        lazy_sample(TEM())


def test_start_counts() -> None:
    counts = start_counts(parse("[{<a b> c} d <[e f g] h>]"))
    assert counts == {
        "[{<a b> c} d <[e f g] h>]": 6,
        "{<a b> c}": 2,
        "<a b>": 1,
        "<[e f g] h>": 3,
        "[e f g]": 3,
    }


# -- the learning loop ------------------------------------------------------------
def test_loop_equals_add_and_compare_on_tester() -> None:
    target = load_tester()
    for protocol in ("lazy", "uniform"):
        fast = run(target, runs=12, seed=5, protocol=protocol).counts
        assert list(fast) == naive_counts(target, 12, 5, protocol)


def test_loop_equals_add_and_compare_on_random_models() -> None:
    rng = random.Random(11)
    for trial in range(150):
        target = parse(ref_text(random_model(rng, rng.randint(1, 12))))
        for protocol in ("lazy", "uniform"):
            fast = run(target, runs=3, seed=trial, protocol=protocol).counts
            assert list(fast) == naive_counts(target, 3, trial, protocol), str(target)


def test_tree_is_built_once_per_experiment(monkeypatch: pytest.MonkeyPatch) -> None:
    """The witnesses are sufficient as well as necessary (so comparing costs one build)."""
    import templan._intervals as intervals

    builds = []
    real = intervals.build_tree
    monkeypatch.setattr(intervals, "build_tree", lambda *a, **k: builds.append(1) or real(*a, **k))
    run(runs=20, seed=4)
    run(runs=20, seed=4, protocol="uniform")
    rng = random.Random(9)
    for trial in range(100):
        run(parse(ref_text(random_model(rng, rng.randint(1, 12)))), runs=2, seed=trial)
    assert len(builds) == 20 + 20 + 200


@pytest.mark.parametrize("protocol", ["lazy", "uniform"])
def test_stopping_time_agrees_with_the_brute_force_learner(protocol: str) -> None:
    """The demos of one TESTER experiment relearn TESTER by ref_learn, one fewer does not."""
    from templan._reference import ref_learn

    target = load_tester()
    (k,) = run(target, runs=1, seed=8, protocol=protocol).counts
    rng = random.Random(8)
    sampler = _LazySampler(target._tree)
    demos = [
        sampler.draw(rng.random) if protocol == "lazy" else target.sample(rng) for _ in range(k)
    ]
    assert parse(ref_text(ref_learn(demos))) == target
    assert parse(ref_text(ref_learn(demos[:-1]))) != target


@pytest.mark.parametrize("n", [3, 4, 5])
def test_learned_plans_are_target_plans(n: int) -> None:
    """Why comparing counts is enough: demos of T learn a model whose plans are T's."""
    rng = random.Random(n)
    for nested in all_models(n):
        target = parse(ref_text(nested))
        plans = set(target.plans())
        demos = [target.sample(rng) for _ in range(rng.randint(1, 3))]
        learned = learn(demos)
        assert set(learned.plans()) <= plans
        assert (learned.count() == target.count()) == (learned == target)


def test_single_s_group_needs_one_demo() -> None:
    assert run(parse("<a b c>"), runs=5).counts == (1, 1, 1, 1, 1)
    assert run(parse("<a b c>"), runs=3, protocol="uniform").counts == (1, 1, 1)


# -- statistics ------------------------------------------------------------------
@pytest.mark.parametrize("protocol", ["lazy", "uniform"])
def test_short_run_statistics(protocol: str) -> None:
    """30 experiments on TESTER land where the exact distribution says (5 standard errors)."""
    mean, sd = EXACT[protocol]
    result = run(runs=30, seed=1, protocol=protocol)
    assert result.runs == 30 and result.total_iterations == sum(result.counts)
    se = sd / math.sqrt(30)
    assert mean - 5 * se < result.mean < mean + 5 * se
    assert 0.4 * sd < result.std < 2.0 * sd
    assert mean - 4 < result.median < mean + 4
    assert result.min >= 3  # TESTER needs three demos (some u-group has three children)
    assert result.max < 40


def test_deterministic_per_seed() -> None:
    a = run(runs=10, seed=42)
    b = run(runs=10, seed=42)
    c = run(runs=10, seed=43)
    assert a.counts == b.counts
    assert a.counts != c.counts
    u = run(runs=10, seed=42, protocol="uniform")
    assert u.counts == run(runs=10, seed=42, protocol="uniform").counts


def test_result_figures() -> None:
    counts = (13, 9, 17, 12, 12, 20, 8)
    r = ExperimentResult(counts=counts, seconds=0.5, protocol="lazy", seed=3, n_actions=125)
    assert r.runs == 7 and r.total_iterations == 91 and r.mean == 13
    assert r.std == pytest.approx(statistics.stdev(counts))
    assert r.sem == pytest.approx(statistics.stdev(counts) / math.sqrt(7))
    assert (r.median, r.min, r.max) == (12, 8, 20)
    assert r.seconds_per_iteration == pytest.approx(0.5 / 91)
    assert r.frequencies() == {8: 1, 9: 1, 12: 2, 13: 1, 17: 1, 20: 1}
    assert ExperimentResult(counts=(1, 2)).median == 1.5
    assert ExperimentResult(counts=(4,)).std == 0.0
    with pytest.raises(ValueError, match="at least one"):
        ExperimentResult(counts=())


def test_histogram_text() -> None:
    r = run(runs=60, seed=0)
    lines = r.histogram().splitlines()
    assert lines[0].split() == ["demos", "runs"]
    rows = [line.split() for line in lines[1:]]
    assert sum(int(row[1]) for row in rows) == 60
    assert int(rows[0][0]) == r.min and int(rows[-1][0]) == r.max
    assert max(len(row[2]) for row in rows if len(row) == 3) == 50
    wide = ExperimentResult(counts=tuple(range(1, 101))).histogram(width=10)
    assert len(wide.splitlines()) == 1 + 25 and "97-100" in wide


def test_summary_and_dict_show_both() -> None:
    r = run(runs=5, seed=0)
    text = r.summary()
    assert "35.906" in text and "24.402" in text and "0.02507" in text
    assert f"{r.mean:.3f}" in text
    d = json.loads(json.dumps(r.to_dict()))
    assert d["counts"] == list(r.counts) and d["thesis"] == THESIS
    assert d["protocol"] == "lazy" and d["n_actions"] == 125


# -- arguments, target, command ---------------------------------------------------
def test_bad_arguments() -> None:
    with pytest.raises(ValueError, match="unknown protocol 'lazzy'"):
        run(runs=1, protocol="lazzy")
    for bad in (0, -3, 1.5, True):
        with pytest.raises(ValueError, match="positive integer"):
            run(runs=bad)  # type: ignore[arg-type]
    with pytest.raises(TemplanError, match="empty"):
        run(TEM(), runs=1)


def test_tester_is_the_shipped_demos(tester_demos: list[list[str]]) -> None:
    model = load_tester()
    assert model == learn(tester_demos)
    assert str(model) == str(learn(tester_demos))
    kinds = Counter(g.kind for g in model.groups())
    assert (len(model.actions), kinds["u"], kinds["r"], kinds["s"]) == (125, 26, 23, 18)


def test_command_text_and_json(tmp_path: Path) -> None:
    text = command(runs=4, seed=2)
    assert text.startswith("4 experiments on TESTER (125 actions), protocol lazy, seed 2")
    assert "thesis" in text and "demos  runs" in text
    demos = tmp_path / "demos.txt"
    demos.write_text("a b c d\nb a d c\n")
    out = command(target_file=str(demos), runs=6, seed=0, protocol="uniform", as_json=True)
    d = json.loads(out)
    assert d["n_actions"] == 4 and d["runs"] == 6 and d["protocol"] == "uniform"
    assert all(c >= 2 for c in d["counts"])  # <{a b} {c d}> needs both flips
    bad = tmp_path / "bad.txt"
    bad.write_text("a b c\n# a comment\na b\n")
    with pytest.raises(DemoError, match=r"bad.txt:3: missing action 'c'"):
        command(target_file=str(bad), runs=1)
    bad.write_text("a b c\n\na b x\n")
    with pytest.raises(DemoError, match=r"bad.txt:3: position 2: unknown action 'x'") as info:
        command(target_file=str(bad), runs=1)
    assert (info.value.demo, info.value.position, info.value.action) == (1, 2, "x")
    bad.write_text("# nothing\n")
    with pytest.raises(DemoError, match="no demonstrations"):
        command(target_file=str(bad), runs=1)
    with pytest.raises(OSError):
        command(target_file=str(tmp_path / "missing.txt"), runs=1)


def test_plot_without_matplotlib(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    for name in ("matplotlib", "matplotlib.figure", "matplotlib.backends.backend_agg"):
        monkeypatch.setitem(sys.modules, name, None)
    result = ExperimentResult(counts=(3, 4))
    with pytest.raises(ImportError, match=r'pip install "templan\[viz\]"'):
        result.plot(str(tmp_path) + "/h.png")
    with pytest.raises(ImportError, match=r'pip install "templan\[viz\]"'):
        command(runs=1, plot=str(tmp_path) + "/h.png")


def test_plot_writes_png(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib", reason='the optional "viz" extra')
    path = str(tmp_path) + "/hist.png"
    a = run(runs=20, seed=0)
    b = run(runs=20, seed=0, protocol="uniform")
    plot_histogram([a, b], path, title="TESTER", mark_thesis=True)
    with open(path, "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ValueError, match="nothing to plot"):
        plot_histogram([], path)
    out = str(tmp_path) + "/cmd.svg"
    command(runs=2, plot=out)
    with open(out) as f:
        assert "<svg" in f.read(500)


def test_runs_match_the_exact_distribution(runslow: bool) -> None:
    """Chapter 5 runs against the exact law: 2 x 200 experiments, or the thesis' full
    2 x 1000 with --runslow (mean within 4 standard errors, std within 25 % or 15 %)."""
    runs, spread = (1000, 0.15) if runslow else (200, 0.25)
    for protocol in ("lazy", "uniform"):
        mean, sd = EXACT[protocol]
        result = run(runs=runs, seed=0, protocol=protocol)
        assert abs(result.mean - mean) < 4 * sd / math.sqrt(runs)
        assert (1 - spread) * sd < result.std < (1 + spread) * sd


# -- why TESTER needs about 13 demos, in templan's terms --------------------------------
def resolution_time(target: TEM, demos: list[tuple[str, ...]]) -> int | None:
    """The first K at which demos[:K] resolve every group of `target`, from the definitions.

    A u-group is resolved when no union of 2 to k-1 of its children is
    contiguous in every demo so far; an r-group when the demos have run it
    both ways; an r-group inside an r-group also when they have turned it
    both ways relative to its parent.  Nothing here asks for a group to be
    seen in one particular orientation.  None if the demos never do.
    """
    from itertools import combinations

    groups = list(target.groups())
    unions = [
        frozenset().union(*combo)
        for g in groups
        if g.kind == "u"
        for size in range(2, len(g.children))
        for combo in combinations([frozenset(c.actions) for c in g.children], size)
    ]
    turns = [g for g in groups if g.kind == "r"]
    inner = [g for g in turns if g.parent is not None and g.parent.kind == "r"]
    seen: dict[tuple[str, int], set[bool]] = {}

    def forward(g: templan.Node, pos: dict[str, int]) -> bool:
        return pos[g.children[0].actions[0]] < pos[g.children[-1].actions[0]]

    for k, plan in enumerate(demos, 1):
        pos = {a: i for i, a in enumerate(plan)}
        unions = [u for u in unions if max(pos[a] for a in u) - min(pos[a] for a in u) < len(u)]
        for i, g in enumerate(turns):
            seen.setdefault(("alone", i), set()).add(forward(g, pos))
        for i, g in enumerate(inner):
            relative = forward(g, pos) != forward(g.parent, pos)  # type: ignore[arg-type]
            seen.setdefault(("in parent", i), set()).add(relative)
        if not unions and all(len(both) == 2 for both in seen.values()):
            return k
    return None


@pytest.mark.parametrize("protocol", ["lazy", "uniform"])
def test_tester_is_relearned_when_every_group_is_resolved(protocol: str) -> None:
    """The exact-distribution argument on TESTER: learn(...) == TESTER first at the demo
    where every group is resolved, for 25 seeds, and that demo runs some r-groups
    backwards (no group has to be seen in a particular orientation, the event
    the author's equality test waits for)."""
    target = load_tester()
    sampler = _LazySampler(target._tree)
    r_groups = [g for g in target.groups() if g.kind == "r"]
    backwards = 0
    for seed in range(25):
        rng = random.Random(seed)
        demos: list[tuple[str, ...]] = []
        model = TEM()
        while model != target:
            plan = sampler.draw(rng.random) if protocol == "lazy" else target.sample(rng)
            demos.append(plan)
            model.add(plan)
            assert len(demos) < 200
        assert resolution_time(target, demos) == len(demos), seed
        last = {a: i for i, a in enumerate(demos[-1])}
        turned = [g for g in r_groups if last[g.children[0].actions[0]] > last[g.actions[-1]]]
        backwards += bool(turned)
    assert backwards >= 24  # all 23 r-groups forwards in the last demo: rare


def test_resolution_time_is_none_until_resolved() -> None:
    target = parse("{a [b c d]}")
    assert resolution_time(target, [tuple("abcd")]) is None
    assert (
        resolution_time(target, [tuple("abcd"), tuple("dcba")]) is None
    )  # [b c d]: <b c d> so far
    assert resolution_time(target, [tuple("abcd"), tuple("bdca"), tuple("acbd")]) == 3
    nested = parse("{{a b} c}")  # both r-groups seen both ways, but always turned together:
    demos = [tuple("abc"), tuple("cba")]
    assert resolution_time(nested, demos) is None and learn(demos) != nested  # {a b c}
    demos.append(tuple("bac"))
    assert resolution_time(nested, demos) == 3 and learn(demos) == nested
