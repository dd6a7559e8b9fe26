"""Every public operation on a deep chain, at the default recursion limit.

The chain is 10,000 deep in the default run and 100,000 deep with --runslow
(the ``deep`` fixture of conftest.py).
"""

from __future__ import annotations

import pickle
import random
import sys
from itertools import islice

import pytest

from templan import TEM, learn, parse


def chain_text(n: int, kinds: str = "r") -> str:
    """``{a0 {a1 {... {a(n-2) a(n-1)}}}}``, or alternating s/r groups."""
    parts = []
    for i in range(n - 1):
        k = "r" if kinds == "r" or i % 2 else "s"
        parts.append(("{" if k == "r" else "<") + f"a{i} ")
    closing = "".join("}" if (kinds == "r" or i % 2) else ">" for i in reversed(range(n - 1)))
    return "".join(parts) + f"a{n - 1}" + closing


@pytest.fixture(scope="module")
def chain(deep: int) -> TEM:
    assert sys.getrecursionlimit() * 10 <= deep
    return parse(chain_text(deep))


def test_parse_str_and_equality(chain: TEM, deep: int) -> None:
    n = deep
    text = chain_text(n)
    assert str(chain) == text
    assert parse(str(chain)) == chain
    assert hash(parse(text)) == hash(chain)
    assert len(list(chain.groups())) == n - 1
    chain._check()


def test_count_sample_accepts_check(chain: TEM, deep: int) -> None:
    n = deep
    assert chain.count() == 2 ** (n - 1)
    plan = chain.sample(random.Random(1))
    assert chain.accepts(plan) and chain.check(plan).ok
    bad = list(plan)
    bad.remove("a0")  # a0 must come first or last
    bad.insert(n // 2, "a0")
    assert not chain.accepts(bad)
    result = chain.check(bad)
    assert not result.ok and result.problems[0].position == n // 2
    first = list(islice(chain.plans(), 3))
    assert len(set(first)) == 3 and all(chain.accepts(p) for p in first)


def test_executor_walks_the_whole_chain(chain: TEM, deep: int) -> None:
    n = deep
    ex = chain.executor()
    rng = random.Random(2)
    while not ex.done:
        ex.step(rng.choice(ex.valid_next()))
    assert chain.accepts(ex.prefix)
    for _ in range(10):
        ex.undo()
    assert len(ex.prefix) == n - 10


def test_teaching_set_learn_and_add(chain: TEM) -> None:
    demos = chain.teaching_set()
    assert len(demos) == 3
    model = learn(demos)
    assert model == chain
    incremental = TEM()
    for d in demos:
        incremental.add(d)
    assert incremental == chain


def test_serialise(chain: TEM) -> None:
    assert TEM.from_json(chain.to_json()) == chain
    assert pickle.loads(pickle.dumps(chain)) == chain
    assert chain.copy() == chain


def test_alternating_chain(deep: int) -> None:
    n = deep
    text = chain_text(n, kinds="sr")
    model = parse(text)
    assert str(model) == text
    assert model.count() == 2 ** ((n - 1) // 2)  # the r-groups are the odd levels
    demos = model.teaching_set()
    assert learn(demos) == model
    node = model.node(f"a{n // 2}")
    depth = 0
    while node.parent is not None:
        node = node.parent
        depth += 1
    assert depth == n // 2 + 1


def test_learning_a_deep_chain_from_demos() -> None:
    """Demos that build the chain: identity, then suffix reversals."""
    n = 2_000
    names = [f"x{i}" for i in range(n)]
    model = learn([names, names[::-1]])
    assert str(model) == "{" + " ".join(names) + "}"
