"""Robust learning from messy demonstrations.

Real demonstration logs are not clean: an action that can happen at any time
(answer the phone, wash hands) breaks every group it lands in; one demo has a
mistake; some demos use other actions (another way to do the task, an
optional step); a demo stopped half way.  This package keeps a model useful
through all of that and says what it set aside and why:

* **floating actions**: :func:`learn_robust` (also ``templan.learn(demos,
  floating="auto")``) finds actions whose removal restores structure beyond
  chance, learns the model of the rest and lets each floating action go
  anywhere inside the smallest group that always contains it, and wherever
  the plain model lets it go; the result, a
  :class:`RobustTEM`, answers ``accepts``, ``check``, ``executor``,
  ``count``, ``plans`` and ``sample`` with the floating actions honoured;
* **mistaken demos**: :func:`diagnose_demos` (and ``learn(demos,
  outliers=k)``) names the demos that break groups every other demo keeps,
  with the groups they break and the single edit that would fix them, and
  offers the model without them;
* **variants and optional actions**: :func:`learn_variants` learns one model
  per action set (optional actions allowed) and checks a plan against all of
  them;
* **partial demos**: :func:`check_prefix` (``TEM.check_prefix``) says whether
  a prefix can still become a valid plan and where it leaves the model, and
  :func:`learn_partial` learns from unfinished demos where that is well
  defined.

The semantics are in ``docs/robust.md``.
"""

from __future__ import annotations

from ._diagnose import DemoDiagnosis, DemoVerdict, diagnose_demos
from ._free import RobustExecutor, RobustTEM
from ._learn import FloatingReport, RobustReport, learn_robust, report_dict, report_text
from ._partial import PrefixCheck, check_prefix, learn_partial
from ._variants import Variant, VariantCheck, Variants, learn_variants

__all__ = [
    "learn_robust",
    "RobustTEM",
    "RobustExecutor",
    "RobustReport",
    "FloatingReport",
    "report_text",
    "report_dict",
    "diagnose_demos",
    "DemoDiagnosis",
    "DemoVerdict",
    "check_prefix",
    "PrefixCheck",
    "learn_partial",
    "learn_variants",
    "Variants",
    "Variant",
    "VariantCheck",
]
