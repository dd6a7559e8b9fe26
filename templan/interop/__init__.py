"""Exports of models and domains to planners and toolkits.

Each submodule talks to one library and imports it only when called, so
``import templan.interop`` loads none of them:

* :mod:`templan.interop.networkx`: :func:`to_networkx` (the tree as a
  ``DiGraph``), :func:`from_networkx`, :func:`precedence_graph` (a domain's
  ``after:`` constraints).  networkx is a core dependency.
* :mod:`templan.interop.unified_planning`: :func:`to_unified_planning` (a
  domain as a planning problem whose plans are exactly its valid plans),
  :func:`plan_from_unified_planning`, :func:`to_pddl`.
* :mod:`templan.interop.py_trees`: :func:`to_py_trees` (a behaviour tree
  that runs the actions in an order the model, and the domain, allow),
  :func:`progress`.
* :mod:`templan.interop.pm4py`: :func:`to_process_tree`,
  :func:`to_petri_net` (a net that token-based replay reads exactly),
  :func:`from_event_log`, :func:`to_event_log`.
* :mod:`templan.interop.gtpyhop`: :func:`to_gtpyhop` (a domain as a GTPyhop
  HTN planning problem whose solutions are exactly its valid plans),
  :func:`plan_from_gtpyhop`.
* :mod:`templan.interop.hddl`: :func:`to_hddl` (a domain as hierarchical
  PDDL for HTN planners), :func:`plan_from_hddl`, :func:`solve_hddl` (read
  back by unified-planning and solved by Aries).

unified-planning, py_trees and pm4py come with the ``interop`` extra:
``pip install "templan[interop]"``; GTPyhop and the Aries HTN planner with
the ``htn`` extra: ``pip install "templan[htn]"``.  :func:`to_hddl` needs
neither.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "to_networkx",
    "from_networkx",
    "precedence_graph",
    "to_unified_planning",
    "plan_from_unified_planning",
    "to_pddl",
    "to_py_trees",
    "progress",
    "to_process_tree",
    "to_petri_net",
    "from_event_log",
    "to_event_log",
    "to_gtpyhop",
    "plan_from_gtpyhop",
    "to_hddl",
    "plan_from_hddl",
    "solve_hddl",
]

_WHERE = {
    "to_networkx": "networkx",
    "from_networkx": "networkx",
    "precedence_graph": "networkx",
    "to_unified_planning": "unified_planning",
    "plan_from_unified_planning": "unified_planning",
    "to_pddl": "unified_planning",
    "to_py_trees": "py_trees",
    "progress": "py_trees",
    "to_process_tree": "pm4py",
    "to_petri_net": "pm4py",
    "from_event_log": "pm4py",
    "to_event_log": "pm4py",
    "to_gtpyhop": "gtpyhop",
    "plan_from_gtpyhop": "gtpyhop",
    "to_hddl": "hddl",
    "plan_from_hddl": "hddl",
    "solve_hddl": "hddl",
}


def __getattr__(name: str) -> object:
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module 'templan.interop' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(f"templan.interop.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_WHERE))


def _require(module: str, feature: str, extra: str = "interop") -> object:
    """Import an optional library, or explain how to install it."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as err:
        raise ImportError(
            f"{feature} needs the {module!r} package, which is not installed: "
            f'pip install "templan[{extra}]"'
        ) from err


class _Source:
    """What an export reads from a domain, or from a bare model (no preconditions)."""

    __slots__ = ("actions", "facts", "goal", "initial", "name", "tree")

    def __init__(self, source: object):
        from ..domain import Action, Domain
        from ..model import TEM

        if isinstance(source, Domain):
            self.tree = source._model._require()
            self.name = source.name
            self.actions: Any = source.actions
            self.facts = source.facts
            self.initial = source.initial
            self.goal = source.goal
        elif isinstance(source, TEM):
            self.tree = source._require()
            self.name = ""
            self.actions = {a: Action(a) for a in self.tree.names}
            self.facts = self.initial = self.goal = frozenset()
        else:
            raise TypeError(f"expected a templan Domain or TEM, not {type(source).__name__}")
