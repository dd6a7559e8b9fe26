"""templan.interop.py_trees: behaviour trees ticked to completion with stub actions."""

from __future__ import annotations

import random
import sys
from typing import Any

import pytest

from templan import TEM, TemplanError, UnknownActionError, learn, parse
from templan._reference import ref_text

from strategies import all_models, random_model


@pytest.fixture
def py_trees() -> Any:
    return pytest.importorskip(
        "py_trees", reason='py_trees comes with pip install "templan[interop]"'
    )


class Recorder:
    """Stub action behaviours that run for a random number of ticks and log when they finish."""

    def __init__(self, py_trees: Any, rng: random.Random, fail: str | None = None):
        self.py_trees = py_trees
        self.rng = rng
        self.fail = fail
        self.log: list[str] = []
        self.started: list[str] = []

    def __call__(self, name: str) -> Any:
        py_trees, recorder = self.py_trees, self
        status = py_trees.common.Status

        class Stub(py_trees.behaviour.Behaviour):  # type: ignore[misc]
            def initialise(self) -> None:
                self.ticks = recorder.rng.randint(0, 3)
                recorder.started.append(name)

            def update(self) -> Any:
                if self.ticks > 0:
                    self.ticks -= 1
                    return status.RUNNING
                if name == recorder.fail:
                    return status.FAILURE
                recorder.log.append(name)
                return status.SUCCESS

        return Stub(name=name)


def _run(py_trees: Any, root: Any, limit: int = 10_000) -> int:
    """Tick until the root succeeds or fails; return the number of ticks."""
    status = py_trees.common.Status
    ticks = 0
    while root.status not in (status.SUCCESS, status.FAILURE):
        root.tick_once()
        ticks += 1
        assert ticks < limit
    return ticks


def test_ticked_to_completion_runs_accepted_orders(py_trees: Any) -> None:
    from templan.interop.py_trees import progress, to_py_trees

    model = parse("<[a b <c d>] {e f g} {h i}>")
    orders = set()
    for seed in range(60):
        rng = random.Random(seed)
        stubs = Recorder(py_trees, rng)
        root = to_py_trees(model, stubs, rng=rng)
        ticks = _run(py_trees, root)
        assert root.status == py_trees.common.Status.SUCCESS
        plan = tuple(stubs.log)
        assert model.accepts(plan), plan
        assert stubs.started == stubs.log  # one action at a time, none restarted
        assert progress(root).prefix == plan and progress(root).done
        assert ticks >= 1
        orders.add(plan)
    assert len(orders) >= 10  # of the model's 24 plans


@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_every_plan_appears_over_seeds(py_trees: Any, n: int) -> None:
    """Random choices reach every plan of small models, and nothing else."""
    from templan.interop.py_trees import progress, to_py_trees

    for nested in all_models(n):
        model = parse(ref_text(nested))
        seen = set()
        for seed in range(12 * model.count()):
            root = to_py_trees(model, rng=random.Random(seed))
            root.tick_once()  # stubs succeed at once: one tick runs everything
            assert root.status == py_trees.common.Status.SUCCESS
            seen.add(progress(root).prefix)
        assert seen == set(model.plans()), ref_text(nested)


def test_random_models(py_trees: Any) -> None:
    from templan.interop.py_trees import progress, to_py_trees

    rng = random.Random(5)
    for _ in range(30):
        model = parse(ref_text(random_model(rng, rng.randint(5, 12))))
        stubs = Recorder(py_trees, rng)
        root = to_py_trees(model, stubs, rng=rng)
        _run(py_trees, root)
        assert root.status == py_trees.common.Status.SUCCESS
        assert model.accepts(stubs.log) and tuple(stubs.log) == progress(root).prefix


def test_without_rng_the_canonical_order_runs(py_trees: Any, tester_demos: list[list[str]]) -> None:
    from templan.interop.py_trees import progress, to_py_trees

    for model in (parse("<[a b <c d>] {e f g} {h i}>"), learn(tester_demos)):
        root = to_py_trees(model)
        root.tick_once()
        assert root.status == py_trees.common.Status.SUCCESS
        assert progress(root).prefix == next(model.plans()) == model.actions


def test_tree_shapes(py_trees: Any) -> None:
    from templan.interop.py_trees import AnyOrder, to_py_trees

    composites = py_trees.composites
    root = to_py_trees(parse("<[a b <c d>] {e f g} {h i}>"))
    assert isinstance(root, composites.Sequence) and root.memory
    u, r3, r2 = root.children
    assert isinstance(u, AnyOrder) and u.name == "[a b <c d>]"
    assert isinstance(r3, composites.Selector) and r3.memory
    forward, backward = r3.children
    assert [c.name for c in forward.children] == ["e", "f", "g"]
    assert [c.name for c in backward.children] == ["g", "f", "e"]
    assert forward.children[0] is not backward.children[-1]  # separate copies
    assert isinstance(r2, AnyOrder)  # {h i} is [h i]
    guard = u.children[0]
    assert isinstance(guard, py_trees.decorators.Decorator) and guard.name == "a"
    assert isinstance(guard.decorated, py_trees.behaviours.Success)
    # with py_trees' own tree manager
    tree = py_trees.trees.BehaviourTree(root)
    tree.tick()
    assert root.status == py_trees.common.Status.SUCCESS
    long = to_py_trees(parse("<[a b c d e f g h] i>"))
    assert long.name == "<a ... i> (9 actions)"


@pytest.mark.parametrize(
    "text", ["{a {b c d} e}", "{{a b c} {d e f} g}", "<{a b c} [{d {e f g} h} i]>"]
)
def test_nested_r_groups_run_exactly_their_plans(py_trees: Any, text: str) -> None:
    """An r-group holding r-groups of 3+ children keeps one copy of its children."""
    from templan.interop.py_trees import Reversible, progress, to_py_trees

    model = parse(text)
    seen = set()
    for seed in range(10 * model.count()):
        rng = random.Random(seed)
        stubs = Recorder(py_trees, rng)
        root = to_py_trees(model, stubs, rng=rng)
        _run(py_trees, root)
        assert root.status == py_trees.common.Status.SUCCESS
        assert stubs.started == stubs.log == list(progress(root).prefix)
        seen.add(tuple(stubs.log))
    assert seen == set(model.plans())
    if text == "{a {b c d} e}":
        root = to_py_trees(model)
        assert isinstance(root, Reversible) and [c.name for c in root.children] == [
            "a",
            "{b c d}",
            "e",
        ]
        assert isinstance(root.children[1], py_trees.composites.Selector)


def test_nested_r_groups_give_a_linear_size_tree(py_trees: Any) -> None:
    """Copying both directions at every level would double the tree per level."""
    from templan.interop.py_trees import to_py_trees

    depth = 14  # copies at every level: 2^14 copies of {a b c}
    text = "{a b c}"
    for i in range(depth):
        text = f"{{x{i} {text} y{i}}}"
    model = parse(text)
    root = to_py_trees(model)
    size = sum(1 for _ in root.iterate())
    n = len(model.actions)
    assert size <= 4 * n, (size, n)  # guards, actions, groups, and one copy of {a b c}


def test_single_action(py_trees: Any) -> None:
    from templan.interop.py_trees import progress, to_py_trees

    root = to_py_trees(parse("wave"))
    root.tick_once()
    assert root.status == py_trees.common.Status.SUCCESS
    assert progress(root).prefix == ("wave",)


def test_a_failing_action_fails_the_tree_without_repeating_actions(py_trees: Any) -> None:
    from templan.interop.py_trees import progress, to_py_trees

    model = parse("<a {b c d} e>")
    for seed in range(10):
        rng = random.Random(seed)
        stubs = Recorder(py_trees, rng, fail="c")
        root = to_py_trees(model, stubs, rng=rng)
        _run(py_trees, root)
        assert root.status == py_trees.common.Status.FAILURE
        assert progress(root).prefix == tuple(stubs.log)
        assert stubs.log in (["a", "b"], ["a", "d"])  # then c failed
        assert len(stubs.started) == len(set(stubs.started)) == 3


def test_actions_mapping_of_factories(py_trees: Any) -> None:
    from templan.interop.py_trees import progress, to_py_trees

    def make(name: str) -> Any:
        return lambda: py_trees.behaviours.TickCounter(
            name=name, duration=2, completion_status=py_trees.common.Status.SUCCESS
        )

    model = parse("{a b c}")
    root = to_py_trees(model, {a: make(a) for a in ("a", "c")})  # b gets the stub
    ticks = _run(py_trees, root)
    assert root.status == py_trees.common.Status.SUCCESS
    assert (
        progress(root).prefix == ("a", "b", "c") and ticks == 5
    )  # a: 3 ticks, b and c start on the 3rd
    assert isinstance(root.children[0].children[0].decorated, py_trees.behaviours.TickCounter)


def test_bad_arguments(py_trees: Any) -> None:
    from templan.interop.py_trees import progress, to_py_trees

    model = parse("<a b>")
    with pytest.raises(TypeError, match=r"actions\['a'\] must be a callable"):
        to_py_trees(model, {"a": py_trees.behaviours.Success(name="a")})
    with pytest.raises(UnknownActionError, match=r"unknown action 'bb' \(did you mean 'b'"):
        to_py_trees(parse("<a b>"), {"bb": lambda: py_trees.behaviours.Success(name="b")})
    with pytest.raises(TypeError, match="actions must be a mapping"):
        to_py_trees(model, 3)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="returned int, not a behaviour"):
        to_py_trees(model, lambda name: 3)
    same = py_trees.behaviours.Success(name="x")
    with pytest.raises(TypeError, match="already in use"):
        to_py_trees(model, lambda name: same)
    with pytest.raises(TemplanError, match="empty"):
        to_py_trees(TEM())
    with pytest.raises(TypeError, match="takes the root returned by to_py_trees"):
        progress(py_trees.behaviours.Success(name="x"))


def test_deep_model_builds_without_recursion(py_trees: Any) -> None:
    """py_trees itself ticks recursively, so a deep model is only built (20,000 deep here:
    py_trees spends ~50 microseconds per behaviour, so 100,000 would take most of a minute)."""
    from test_deep import chain_text

    from templan.interop.py_trees import to_py_trees

    assert sys.getrecursionlimit() <= 10_000
    n = 20_000
    root = to_py_trees(parse(chain_text(n)))
    depth, node = 0, root
    while len(node.children) == 2:
        assert node.children[0].name == f"a{depth}"
        node = node.children[1]
        depth += 1
    assert depth == n - 1 and node.name == f"a{n - 1}"


# -- with a domain ---------------------------------------------------------------------

KITCHEN = """
name: kitchen
initial: [hand_empty]
actions:
  grasp_cup: {requires: [hand_empty], adds: [holding_cup], deletes: [hand_empty]}
  place_cup: {requires: [holding_cup], adds: [hand_empty, cup_placed], deletes: [holding_cup]}
  grasp_jug: {requires: [hand_empty], adds: [holding_jug], deletes: [hand_empty]}
  pour: {requires: [holding_jug, cup_placed]}
  put_jug: {requires: [holding_jug], adds: [hand_empty], deletes: [holding_jug], after: [pour]}
  napkin: {}
  spoon: {after: [place_cup]}
model: "[<grasp_cup place_cup> <grasp_jug pour put_jug> napkin spoon]"
"""


def test_guarded_by_the_domain(py_trees: Any) -> None:
    from templan.domain import load_domain
    from templan.interop.py_trees import progress, to_py_trees

    domain = load_domain(KITCHEN)
    valid = set(domain.plans())
    assert 1 < len(valid) < domain.model.count()  # the preconditions remove plans
    seen = set()
    for seed in range(40 * len(valid)):
        rng = random.Random(seed)
        stubs = Recorder(py_trees, rng)
        root = to_py_trees(domain.model, stubs, domain, rng=rng)
        _run(py_trees, root)
        assert root.status == py_trees.common.Status.SUCCESS
        plan = tuple(stubs.log)
        assert domain.validate(plan), plan
        assert progress(root).prefix == plan and progress(root).facts >= {"cup_placed"}
        seen.add(plan)
    assert seen == valid
    # Without the domain the same tree shape runs plans the domain rejects.
    unguarded = set()
    for seed in range(200):
        root = to_py_trees(domain.model, rng=random.Random(seed))
        root.tick_once()
        unguarded.add(progress(root).prefix)
    assert any(not domain.validate(p) for p in unguarded)


def test_domain_must_match_the_model(py_trees: Any) -> None:
    from templan.domain import load_domain
    from templan.interop.py_trees import to_py_trees

    domain = load_domain(KITCHEN)
    with pytest.raises(TemplanError, match="not the domain's model"):
        to_py_trees(
            parse("<grasp_cup place_cup grasp_jug pour put_jug napkin spoon>"), domain=domain
        )


def test_missing_extra_gives_a_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    from templan.interop import py_trees as module

    monkeypatch.setattr(module, "_CLASSES", {})
    for name in [m for m in sys.modules if m == "py_trees" or m.startswith("py_trees.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "py_trees", None)
    with pytest.raises(
        ImportError,
        match=r"to_py_trees\(\) needs the 'py_trees' package.*"
        r'pip install "templan\[interop\]"',
    ):
        module.to_py_trees(parse("<a b>"))


@pytest.mark.parametrize("nested", [False, True])
def test_an_r_group_tries_the_other_way_when_its_first_action_fails(
    py_trees: Any, nested: bool
) -> None:
    """Selector (innermost) and Reversible (nested) r-groups fall back the same way."""
    from templan.interop.py_trees import progress, to_py_trees

    model = parse("{a {b c d} e}" if nested else "{a c e}")
    stubs = Recorder(py_trees, random.Random(0), fail="a")
    root = to_py_trees(model, stubs)
    _run(py_trees, root)
    assert root.status == py_trees.common.Status.FAILURE
    middle = ["b", "c", "d"] if nested else ["c"]
    assert stubs.log == ["e", *middle] == list(progress(root).prefix)  # then 'a' fails again
    assert stubs.started == ["a", "e", *middle, "a"]
    ok = Recorder(py_trees, random.Random(0), fail="e")
    root = to_py_trees(model, ok)
    _run(py_trees, root)
    assert root.status == py_trees.common.Status.FAILURE  # 'a' ran: no way back
    assert ok.log == ["a", *middle] and ok.started == ["a", *middle, "e"]  # 'e' tried once
