"""Domains for benchmarks and tests of counting with preconditions.

* ``pick_place_domain(k)``: k independent pick/place pairs sharing one
  gripper (``pick_i`` requires ``gripper_empty``, deletes it, adds
  ``holding_i``; ``place_i`` requires ``holding_i``, deletes it, adds
  ``gripper_empty``), no demonstrations: exactly ``k!`` valid plans.
* ``kitting_without_demos()``: the shipped robot_kitting domain with its
  demonstrations removed (so its model is one u-group of 31 actions).
* ``random_state_domain(n, rng)``: a random model of n actions
  (``random_tem``) with random STRIPS preconditions and ``after:``
  precedences, all consistent with one random plan of the model (so the
  domain has valid plans): each action requires one currently true fact
  with probability 1/2, adds one fact with probability 1/2, deletes one
  with probability 0.4 (out of `n_facts`, half of them initially true),
  and n / 6 random precedences ``b after a`` with a before b in the plan.
  With ``model=False`` the domain has no model (every order of the
  actions), which is exponential for any exact counter: see the docs.
"""

from __future__ import annotations

import random
from pathlib import Path
from typing import Any

import yaml

from templan.domain import Domain

from random_models import random_tem

__all__ = [
    "add_witness_precedences",
    "kitting_without_demos",
    "pick_place_domain",
    "random_state_domain",
]

ROOT = Path(__file__).resolve().parent.parent


def pick_place_spec(k: int) -> dict[str, Any]:
    actions: dict[str, dict[str, list[str]]] = {}
    for i in range(k):
        actions[f"pick_{i}"] = {
            "requires": ["gripper_empty"],
            "deletes": ["gripper_empty"],
            "adds": [f"holding_{i}"],
        }
        actions[f"place_{i}"] = {
            "requires": [f"holding_{i}"],
            "deletes": [f"holding_{i}"],
            "adds": ["gripper_empty"],
        }
    return {"name": f"pick_place_{k}", "initial": ["gripper_empty"], "actions": actions}


def pick_place_domain(k: int) -> Domain:
    return Domain.from_dict(pick_place_spec(k))


def kitting_spec() -> dict[str, Any]:
    path = ROOT / "domains" / "robot_kitting" / "domain.yaml"
    spec = yaml.safe_load(path.read_text())
    spec.pop("demonstrations", None)
    spec.pop("model", None)
    return spec


def kitting_without_demos() -> Domain:
    return Domain.from_dict(kitting_spec())


def random_state_spec(
    n: int,
    rng: random.Random,
    *,
    n_facts: int = 8,
    n_prec: int | None = None,
    model: bool = True,
) -> dict[str, Any]:
    tem = random_tem(n, rng=rng)
    witness = tem.sample(rng)
    facts = [f"f{i}" for i in range(n_facts)]
    initial = rng.sample(facts, n_facts // 2)
    current = set(initial)
    actions: dict[str, dict[str, list[str]]] = {}
    for a in witness:
        entry: dict[str, list[str]] = {}
        if current and rng.random() < 0.5:
            entry["requires"] = rng.sample(sorted(current), 1)
        if rng.random() < 0.5:
            entry["adds"] = rng.sample(facts, 1)
        if rng.random() < 0.4:
            entry["deletes"] = rng.sample(facts, 1)
        current = (current - set(entry.get("deletes", ()))) | set(entry.get("adds", ()))
        actions[a] = entry
    k = n // 6 if n_prec is None else n_prec
    add_witness_precedences(actions, witness, k, rng)
    spec: dict[str, Any] = {"name": f"random_{n}", "initial": initial, "actions": actions}
    if model:
        spec["model"] = str(tem)
    return spec


def random_state_domain(n: int, rng: random.Random, **options: Any) -> Domain:
    return Domain.from_dict(random_state_spec(n, rng, **options))


def add_witness_precedences(
    actions: dict[str, dict[str, Any]], witness: list[str], k: int, rng: random.Random
) -> None:
    """Add k distinct random precedences ``b after a`` with a before b in `witness`.

    The plan `witness` keeps them all, so they never leave the domain
    without a valid plan.  Needs ``k <= n (n - 1) / 2`` for n actions.
    """
    n = len(witness)
    added = 0
    while added < k:
        i, j = sorted(rng.sample(range(n), 2))
        after = actions[witness[j]].setdefault("after", [])
        if witness[i] not in after:
            after.append(witness[i])
            added += 1
