"""Domains of chosen shapes against brute force (the k20aud audit's generator).

A second generator, written apart from ``benchmarks/random_domains.py``: the
model is a deep chain of nested groups (depth ~n), a chain of r-groups inside
r-groups, one wide u-group of leaves and small groups, a random nesting, or no
model at all; the facts follow one pattern (a token taken and given back,
facts that enable, facts consumed, facts toggled, random STRIPS, a precedence
chain) or make the domain impossible.  Every answer is checked against all
permutations, with an oracle that simulates the preconditions itself.
"""

from __future__ import annotations

import itertools
import math
import random
from typing import Any

import pytest

from templan import TemplanError, parse
from templan.domain import Domain

SHAPES = ("deep", "rnest", "wide", "mixed", "flat")
PATTERNS = ("tokens", "enable", "consume", "toggle", "random", "chain", "impossible", "none")
CLOSE = {"<": ">", "{": "}", "[": "]"}


def model_text(names: list[str], shape: str, rng: random.Random) -> str | None:
    n = len(names)
    if shape == "flat" or n == 1:
        return None
    if shape in ("deep", "rnest"):
        text = names[-1]
        for name in reversed(names[:-1]):
            kind = rng.choice("<{") if shape == "deep" else ("{" if rng.random() < 0.8 else "<")
            pair = (name, text) if rng.random() < 0.5 else (text, name)
            text = f"{kind}{pair[0]} {pair[1]}{CLOSE[kind]}"
        return text
    if shape == "wide":
        parts, i = [], 0
        while i < n:
            k = 1 if rng.random() < 0.6 or i + 1 >= n else min(n - i, rng.choice([2, 3]))
            kind = rng.choice("<{[") if k == 3 else rng.choice("<{")
            parts.append(names[i] if k == 1 else kind + " ".join(names[i : i + k]) + CLOSE[kind])
            i += k
        rng.shuffle(parts)
        return (
            ("[" if len(parts) >= 3 else "<") + " ".join(parts) + ("]" if len(parts) >= 3 else ">")
        )
    items = names[:]
    rng.shuffle(items)
    while len(items) > 1:
        k = min(len(items), rng.choice([2, 3, 4]))
        start = rng.randrange(len(items) - k + 1)
        kind = rng.choice("<{[") if k >= 3 else rng.choice("<{")
        items[start : start + k] = [kind + " ".join(items[start : start + k]) + CLOSE[kind]]
    return items[0]


def shaped_domain(n: int, shape: str, pattern: str, rng: random.Random) -> dict[str, Any]:
    names = [f"x{i}" for i in range(n)]
    rng.shuffle(names)
    acts: dict[str, dict[str, list[str]]] = {a: {} for a in names}
    facts = [f"f{i}" for i in range(max(2, n // 2))]
    initial = sorted(f for f in facts if rng.random() < 0.4)
    goal: list[str] = []

    def put(a: str, key: str, f: str) -> None:
        if f not in acts[a].setdefault(key, []):
            acts[a][key].append(f)

    if pattern == "tokens":
        initial = ["tok"]
        users = rng.sample(names, n - n % 2)
        for j in range(0, len(users) - 1, 2):
            a, b = users[j], users[j + 1]
            put(a, "requires", "tok"), put(a, "deletes", "tok"), put(a, "adds", f"h{j}")
            put(b, "requires", f"h{j}"), put(b, "deletes", f"h{j}"), put(b, "adds", "tok")
    elif pattern in ("enable", "consume", "toggle", "random"):
        for a in names:
            f, g = rng.choice(facts), rng.choice(facts)
            if pattern == "enable":
                rng.random() < 0.4 and put(a, "adds", f)
                rng.random() < 0.4 and put(a, "requires", g)
            elif pattern == "consume":
                if rng.random() < 0.3:
                    put(a, "requires", f), put(a, "deletes", f)
                rng.random() < 0.5 and put(a, "adds", g)
            elif pattern == "toggle":
                if rng.random() < 0.3:
                    put(a, "adds", f), put(a, "deletes", f)
                rng.random() < 0.3 and put(a, "requires", g)
            else:
                for key, p in (("requires", 0.35), ("adds", 0.45), ("deletes", 0.35)):
                    rng.random() < p and put(a, key, rng.choice(facts))
        if pattern == "random" and rng.random() < 0.3:
            goal = [rng.choice(facts)]
    elif pattern == "chain":
        chain = rng.sample(names, rng.randint(2, n))
        for b, a in zip(chain[1:], chain):
            acts[b].setdefault("after", []).append(a)
    elif pattern == "impossible":
        a, b = rng.sample(names, 2)
        put(a, "requires", "never"), put(b, "adds", "never")
        acts[b].setdefault("after", []).append(a)  # 'never' comes only after its reader
    spec: dict[str, Any] = {"actions": acts}
    text = model_text(names, shape, rng)
    if text is not None:
        spec["model"] = text
    if initial:
        spec["initial"] = initial
    if goal:
        spec["goal"] = goal
    return spec


def valid_by_hand(spec: dict[str, Any], plan: tuple[str, ...]) -> bool:
    """The preconditions, simulated independently of templan."""
    facts, done = set(spec.get("initial", [])), set()
    for a in plan:
        entry = spec["actions"][a]
        if not set(entry.get("after", [])) <= done or not set(entry.get("requires", [])) <= facts:
            return False
        facts = (facts - set(entry.get("deletes", []))) | set(entry.get("adds", []))
        done.add(a)
    return set(spec.get("goal", [])) <= facts


@pytest.mark.parametrize("seed", range(96))
def test_shaped_domains_match_brute_force(seed: int) -> None:
    rng = random.Random(seed)
    shape, pattern = SHAPES[seed % 5], PATTERNS[seed % 8]
    spec = shaped_domain(rng.randint(3, 7), shape, pattern, rng)
    domain = Domain.from_dict(spec)
    model = parse(spec["model"]) if "model" in spec else domain.model
    names = sorted(spec["actions"])
    valid = {
        p for p in itertools.permutations(names) if model.accepts(p) and valid_by_hand(spec, p)
    }
    assert domain.count() == len(valid)
    plans = list(domain.plans())
    assert len(plans) == len(valid) and set(plans) == valid
    for p in itertools.permutations(names):
        assert domain.accepts(p) == (p in valid)
    for prefix in {p[:i] for p in valid for i in range(len(p))} | {()}:
        expected = {p[len(prefix)] for p in valid if p[: len(prefix)] == prefix}
        planner = domain.planner(prefix)
        assert set(planner.valid_next()) == expected, prefix
        assert {a for a in names if planner.is_valid(a)} == expected
    if not valid:
        with pytest.raises(TemplanError, match="no valid plan"):
            domain.sample(random.Random(seed))
        return
    draws = 60 * len(valid)
    counts = dict.fromkeys(valid, 0)
    r = random.Random(seed)
    for _ in range(draws):
        counts[domain.sample(r)] += 1
    df = len(valid) - 1
    chi = sum((c - draws / len(valid)) ** 2 / (draws / len(valid)) for c in counts.values())
    assert chi <= df + 5 * math.sqrt(2 * df) + 10  # a loose bound: a biased draw fails it
