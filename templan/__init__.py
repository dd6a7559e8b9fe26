"""templan: learn hierarchical task models from demonstrations, check and plan with them.

A TEM (Task Execution Model) is a tree whose leaves are actions and whose
groups say how actions may be ordered: ``<...>`` in this order, ``{...}``
in this order or its reverse, ``[...]`` in any order, every group
contiguous in every plan.

>>> import templan
>>> model = templan.learn([["pick", "place", "pour"], ["place", "pick", "pour"]])
>>> print(model)
<{pick place} pour>
>>> model.accepts(["place", "pick", "pour"])
True
"""

from __future__ import annotations

from .check import PlanCheck, Problem
from .errors import (
    BudgetExceededError,
    DemoError,
    DomainError,
    InconsistentDomainError,
    ModelFormatError,
    NotationError,
    PlanError,
    TemplanError,
    UnknownActionError,
    UnknownExampleError,
)
from .execute import Executor
from .learn import learn
from .model import TEM, Node
from .notation import parse

__version__ = "0.1.0"

#: Names provided by subpackages that load on first use, so that
#: ``import templan`` stays light (PyYAML, networkx, python-constraint and the
#: optional extras are imported only by the features that need them).
#: Each entry maps a public name to the module that defines it.
_LAZY: dict[str, str] = {
    "draw": "templan.draw",
    "load_domain": "templan.domain",
    "Domain": "templan.domain",
    "Diagnostic": "templan.domain",
    "Planner": "templan.domain",
    "Summary": "templan.summary",
    "summarise": "templan.summary",
    "combine": "templan.summary",
    "to_model": "templan.summary",
    "TeachingSession": "templan.active",
    "suggest_demos": "templan.active",
    "learn_dask": "templan.scale",
    "check_log": "templan.scale",
    "LogReport": "templan.scale",
    "learn_robust": "templan.robust",
    "diagnose_demos": "templan.robust",
    "learn_variants": "templan.robust",
    "learn_partial": "templan.robust",
    "RobustTEM": "templan.robust",
}


def __getattr__(name: str) -> object:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'templan' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "TEM",
    "Node",
    "Executor",
    "PlanCheck",
    "Problem",
    "learn",
    "parse",
    "TemplanError",
    "NotationError",
    "DemoError",
    "UnknownActionError",
    "UnknownExampleError",
    "PlanError",
    "DomainError",
    "InconsistentDomainError",
    "ModelFormatError",
    "BudgetExceededError",
    "draw",
    "load_domain",
    "Domain",
    "Diagnostic",
    "Planner",
    "Summary",
    "summarise",
    "combine",
    "to_model",
    "TeachingSession",
    "suggest_demos",
    "learn_dask",
    "check_log",
    "LogReport",
    "learn_robust",
    "diagnose_demos",
    "learn_variants",
    "learn_partial",
    "RobustTEM",
    "__version__",
]
