"""Domains: a task model plus action preconditions, read from YAML.

A domain file names the actions, what each requires, adds and deletes
(facts, STRIPS-style), which actions each must come after, and the task
model (learned from demonstrations, or written in notation).  The
:class:`Domain` validates plans, counts and enumerates the valid ones, and
offers a :class:`Planner` whose next actions never lead to a dead end.

>>> from templan.domain import load_domain
>>> domain = load_domain('''
... name: tea
... actions:
...   boil: {}
...   cup: {}
...   pour: {after: [boil, cup]}
... ''')
>>> domain.model.count(), domain.count()
(6, 2)

The file format is described in ``docs/domains.md``.
"""

from __future__ import annotations

from .core import Action, Diagnostic, Domain
from .costs import CostedPlan
from .csp import plan_from_solution
from .load import load_domain
from .planner import Planner
from .teach import DomainTeachingSet, Unshown

__all__ = [
    "load_domain",
    "Domain",
    "Action",
    "Diagnostic",
    "Planner",
    "plan_from_solution",
    "DomainTeachingSet",
    "Unshown",
    "CostedPlan",
]
