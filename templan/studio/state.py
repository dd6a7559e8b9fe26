"""The state of one teaching studio, with no web server: :class:`Studio`.

A studio holds the actions of one task, the demonstrations recorded so far,
the model learned from them (and the one before the last change), the
domain's preconditions when it was started from a domain file, and an
active-teaching session.  Every question the web page asks is a method
here that returns plain JSON-ready data, so the HTTP layer
(:mod:`templan.studio.app`) only parses requests and writes responses.

The file the studio is started from is read once, when it starts, and never
written.  With a session file (`save`), every change is written to it and
it is read back on the next start (:mod:`templan.studio.session`).

Nothing here waits on an unbounded search: the domain's plans are counted
in a background thread with a time budget (the state says ``counting`` or
``at least N`` meanwhile), and the planner behind the valid next actions
and the plan checker answers each question within a budget too.
"""

from __future__ import annotations

import contextlib
import errno
import os
import threading
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import BudgetExceededError, DemoError, PlanError, TemplanError
from .counting import Count, Counter, count_fields

if TYPE_CHECKING:  # pragma: no cover
    from ..active import Question, TeachingSession
    from ..domain import Domain
    from ..model import TEM

__all__ = [
    "Studio",
    "StateError",
    "StaleError",
    "DuplicateDemoError",
    "DOMAIN_SUFFIXES",
    "PICTURE_LIMIT",
    "COUNT_SECONDS",
    "COUNT_WAIT",
    "QUESTION_SECONDS",
]

#: File suffixes read as a domain; anything else is read as demonstrations.
DOMAIN_SUFFIXES = (".yaml", ".yml")

#: Models with more actions are sent without their picture and explanation
#: (``svg`` and ``explain`` are null): the page would not show them usefully.
PICTURE_LIMIT = 2000

#: Seconds the background count of a domain's valid plans may take before the
#: studio settles for a lower bound ("at least N valid plans").
COUNT_SECONDS = 30.0

#: Seconds the planner may search to answer one question of the page (the
#: valid next actions, a plan's first dead end) before it says it cannot tell.
QUESTION_SECONDS = 2.0

#: Seconds :meth:`Studio.state` waits for a count it has just started before it
#: answers ``counting`` (a small domain is counted well within it).
COUNT_WAIT = 0.5

#: Font size of the model's picture, in pixels.
_FONT = 14


class StateError(TemplanError):
    """A request that does not fit the studio's state (HTTP 409).

    For instance checking a plan before any model exists, naming the actions
    after demonstrations were recorded, or answering a question that is no
    longer open.
    """


class StaleError(StateError):
    """A change sent for an older version of the studio (HTTP 409).

    Two pages (tabs, windows, people) may show one studio; a change that
    says which version it was made on is refused when the studio has moved
    on since, so that nothing is done to a demonstration the sender never
    saw.

    Attributes
    ----------
    expected : int
        The version the request was made on.
    version : int
        The studio's version now.
    """

    def __init__(self, expected: int, version: int):
        self.expected = expected
        self.version = version
        super().__init__(
            f"the page is out of date: it showed version {expected} of the studio, "
            f"which is at version {version} now (changed from another tab or window); "
            "nothing was changed"
        )


class DuplicateDemoError(StateError):
    """A demonstration that is recorded already (HTTP 409); nothing changes.

    Attributes
    ----------
    index : int
        Its position in the list of demonstrations, from 0.
    demo_id : int
        Its stable id (see ``demo_ids`` in :meth:`Studio.state`).
    """

    def __init__(self, index: int, demo_id: int):
        self.index = index
        self.demo_id = demo_id
        super().__init__(
            f"this demonstration is recorded already, as demonstration {index + 1}: nothing changed"
        )


def _number_text(count: int) -> str:
    """``144`` or ``about 3.0 × 10^47``: a count for people, without its noun."""  # noqa: RUF002
    from ..explain import plan_count_text

    text = plan_count_text(count)
    for noun in (" valid plans", " valid plan"):
        if text.endswith(noun):
            return text[: -len(noun)]
    return text  # pragma: no cover - plan_count_text always ends so


def _svg_body(svg: str) -> str:
    """The SVG document without its XML declaration, ready to put inside HTML."""
    if svg.startswith("<?xml"):
        return svg[svg.index("?>") + 2 :].lstrip()
    return svg


class Studio:
    """One task being taught: actions, demos, the learned model, questions.

    Parameters
    ----------
    source : str or path-like, optional
        A domain file (``.yaml`` or ``.yml``: its actions, preconditions and
        any demonstrations or model) or a demonstrations file (text, CSV or
        XES, as :func:`templan.readers.read_demos` reads them), or the name
        of a shipped example (``"tea"``, ``"series1"``).  Read once,
        here; never written.  Without a source, name the actions with
        :meth:`set_actions` (or `actions`).
    actions : sequence of str, optional
        The actions of a new task, when there is no `source`.
    model : TEM, optional
        A model to start from instead (copied), when there is no `source`:
        its actions, in canonical order, are the cards, and demos
        generalise it.
    save : str or path-like, optional
        A session file (:mod:`templan.studio.session`): read now if it
        exists (its demonstrations and answers replace the source's), and
        rewritten after every change.  None: nothing is written.
    count_seconds : float
        Seconds the background count of the domain's valid plans may take
        (:data:`COUNT_SECONDS`).
    question_seconds : float
        Seconds the planner may search for one answer
        (:data:`QUESTION_SECONDS`).
    count_wait : float
        Seconds :meth:`state` waits for a count it has just started
        (:data:`COUNT_WAIT`): a small domain is counted by then, so the
        first answer has its exact count; a large one says ``counting``.

    Raises
    ------
    DomainError
        If the domain file is malformed (the message has file:line:column).
    DemoError
        If the demonstrations file is empty or its demos do not fit together
        (the message has file:line).
    SessionError
        If the session file is not a session, or does not fit the task (its
        actions differ, a demonstration is not one of the task); nothing
        is written then.
    OSError
        If a file cannot be read.
    ValueError
        If more than one of `source`, `actions` and `model` is given, or a
        budget is not a positive number.

    Notes
    -----
    Every method takes an internal lock, so one studio may serve several
    requests at once; searches (counting, the planner) run outside it.
    Recording a demo costs one O(n) learning step, rebuilding the domain,
    and writing the session file.  Counting a domain's plans is
    exponential in the worst case for state preconditions
    (:meth:`templan.domain.Domain.count`): it runs in a background thread
    with a budget of `count_seconds`, and :meth:`state` says
    ``"counting"`` meanwhile; :meth:`settle` waits for it.

    Examples
    --------
    >>> from templan.studio import Studio
    >>> studio = Studio(actions=["pick", "place", "pour"])
    >>> studio.add_demo(["pick", "place", "pour"])["changed"]
    True
    >>> studio.add_demo(["place", "pick", "pour"])["state"]["model"]["notation"]
    '<{pick place} pour>'
    >>> studio.next_actions(["place"])["valid_next"]
    ['pick']
    >>> studio.check(["pick", "pour", "place"])["first"]["position"]
    1
    """

    def __init__(
        self,
        source: str | os.PathLike[str] | None = None,
        *,
        actions: Sequence[str] | None = None,
        model: TEM | None = None,
        save: str | os.PathLike[str] | None = None,
        count_seconds: float = COUNT_SECONDS,
        question_seconds: float = QUESTION_SECONDS,
        count_wait: float = COUNT_WAIT,
    ):
        if sum(x is not None for x in (source, actions, model)) > 1:
            raise ValueError("give one of a source file, the actions or a model")
        for name, value in (
            ("count_seconds", count_seconds),
            ("question_seconds", question_seconds),
            ("count_wait", count_wait),
        ):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not value >= 0:
                raise ValueError(f"{name} must be a number of seconds, not {value!r}")
        self._lock = threading.RLock()
        self._search = threading.Lock()  # one planner search at a time on self._domain
        self._count_seconds = float(count_seconds)
        self._question_seconds = float(question_seconds)
        self._path: str | None = None
        self._kind: str | None = None
        self._name = "task"
        self._actions: tuple[str, ...] = ()
        self._info: dict[str, dict[str, Any]] = {}
        self._base: dict[str, Any] | None = None  # the domain file, without demos and model
        self._written: TEM | None = None  # the domain file's own model, if it has one
        self._demos: list[tuple[str, ...]] = []
        self._ids: list[int] = []  # a stable id per demo, never reused
        self._next_id = 1
        self._model: TEM | None = None
        self._previous: TEM | None = None
        self._changed = False
        self._domain: Domain | None = None
        self._domain_data: dict[str, Any] | None = None  # what self._domain was built from
        self._diagnostics: list[str] = []
        self._session: TeachingSession | None = None
        self._session_from = 0  # demos the teaching session started from
        self._answers: list[dict[str, Any]] = []  # answers since then, for the session file
        self._version = 0
        self._counter = Counter(self._count_seconds)
        self._count_wait = float(count_wait)
        self._rendered: tuple[int, dict[str, Any] | None, str | None] | None = None
        self._save_path: str | None = None if save is None else os.fspath(save)
        self._save_error: str | None = None
        self._unsaved = False
        self._restored: dict[str, Any] | None = None
        if source is not None:
            self._load(source)
        elif actions is not None:
            self._name_actions(actions)
        elif model is not None:
            self._kind = "model"
            self._written = model.copy()
            self._actions = tuple(model._require().names)
            self._rebuild(previous=None)
            self._new_session()
        if self._save_path is not None:
            self._restore(self._save_path)

    # -- loading ---------------------------------------------------------------
    def _load(self, source: str | os.PathLike[str]) -> None:
        from ..examples import hint, resolve

        given = os.fspath(source)
        path = resolve(given)  # a shipped example by name, as load_domain("tea")
        if not os.path.exists(path) and not path.lower().endswith(DOMAIN_SUFFIXES):
            suggestion = hint(given)  # (a domain file's DomainError names it and hints)
            raise FileNotFoundError(
                errno.ENOENT, "no such file" + (f" ({suggestion})" if suggestion else ""), given
            )
        self._path = path
        self._name = Path(path).name.split(".")[0] or "task"
        if path.lower().endswith(DOMAIN_SUFFIXES):
            self._load_domain(path)
        else:
            self._load_demos(path)
        self._rebuild(previous=None)
        self._new_session()

    def _load_domain(self, path: str) -> None:
        import yaml

        from ..domain import load_domain

        domain = load_domain(Path(path))
        raw = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
        self._kind = "domain"
        self._name = domain.name
        data = domain.to_dict()
        data.pop("demonstrations", None)
        data.pop("model", None)
        self._base = data
        self._actions = tuple(domain.actions)
        self._info = {name: a.to_dict() for name, a in domain.actions.items()}
        self._set_demos([tuple(d) for d in domain.demonstrations])
        if isinstance(raw, dict) and raw.get("model") is not None:
            self._written = domain.model

    def _load_demos(self, path: str) -> None:
        from ..learn import learn
        from ..readers import read_demos

        source = read_demos(path)
        if not source.demos:
            raise DemoError(f"{source.path}: no demonstrations in the file")
        try:
            learn(source)
        except DemoError as err:
            raise DemoError(source.describe(err)) from None
        self._kind = "demos"
        self._actions = tuple(source.demos[0])
        self._set_demos([tuple(d) for d in source.demos])

    def _set_demos(self, demos: list[tuple[str, ...]]) -> None:
        self._demos = demos
        self._ids = list(range(self._next_id, self._next_id + len(demos)))
        self._next_id += len(demos)

    def _append_demo(self, demo: tuple[str, ...]) -> None:
        self._demos.append(demo)
        self._ids.append(self._next_id)
        self._next_id += 1

    def _check_version(self, version: int | None) -> None:
        """Refuse a change made on another version than the current one."""
        if version is not None and version != self._version:
            raise StaleError(version, self._version)

    # -- the session file ------------------------------------------------------------
    def _restore(self, path: str) -> None:
        """Read the session file at `path`, if there is one, and take its work."""
        from . import session as files

        directory = os.path.dirname(os.path.abspath(path)) or "."
        if self._path is not None and _same_file(path, self._path):
            raise files.SessionError(
                path, f"is the file the studio reads ({self._path}): give another --save file"
            )
        if os.path.isdir(path):
            raise files.SessionError(path, "is a folder: give a file for the session")
        if not os.path.isdir(directory):
            raise files.SessionError(path, f"cannot save the session there: no folder {directory}")
        if not os.access(directory, os.W_OK) and not os.access(path, os.W_OK):
            raise files.SessionError(
                path, f"cannot save the session there: {directory} is not writable"
            )
        data = files.read(path)
        if data is None:
            return
        if not self._actions and self._kind is None and data["actions"]:
            try:
                self._name_actions(data["actions"])
            except TemplanError as err:
                raise files.SessionError(path, f"its actions: {err}") from None
        if list(self._actions) != data["actions"]:
            raise files.SessionError(
                path,
                f"its actions are not those of {self._path or 'the task'} "
                f"({len(data['actions'])} against {len(self._actions)}); it is the session "
                "of another task: rename or delete it, or start with another --save file",
            )
        demos: list[tuple[str, ...]] = []
        for k, demo in enumerate(data["demonstrations"]):
            try:
                seq = self._check_demo(demo)
            except DemoError as err:
                raise files.SessionError(path, f"demonstration {k + 1}: {err.reason}") from None
            demos.append(seq)
        self._next_id = 1
        self._set_demos(demos)
        self._rebuild(previous=None)
        replayed = self._replay(data["teaching"]["from"], data["teaching"]["answers"])
        self._restored = {
            "path": path,
            "demos": len(demos),
            "answers": replayed,
            "dropped": len(data["teaching"]["answers"]) - replayed,
        }
        self._unsaved = False

    def _replay(self, start: int, answers: Sequence[dict[str, Any]]) -> int:
        """Rebuild the teaching session from demos[:start] and `answers`; how many were replayed.

        The learner asks the same questions again, in the same order, so each
        answer goes to the question it answered.  If a question differs (the
        session was written by another version of templan, say), every
        answer is dropped and the learner starts afresh from all the
        demonstrations.
        """
        from ..active import TeachingSession

        demos = self._demos
        base = self._fold(demos[:start])
        if base is None:
            self._new_session()
            return 0
        session = TeachingSession(base, domain=self._session_domain(base), verify=False)
        j = start
        given = 0
        try:
            for item in answers:
                while j < item["demos_before"]:
                    session.add_demo(demos[j])
                    j += 1
                question = session.propose()
                if question is None or list(question.plan) != item["plan"]:
                    break
                if item["valid"] and (j >= len(demos) or list(demos[j]) != item["plan"]):
                    break
                session.answer(item["valid"])
                given += 1
                if item["valid"]:
                    j += 1
            if given == len(answers):
                while j < len(demos):
                    session.add_demo(demos[j])
                    j += 1
        except TemplanError:
            given = -1
        if given != len(answers):
            self._new_session()
            return 0
        self._session = session
        self._session_from = start
        self._answers = [dict(a) for a in answers]
        return given

    def _autosave(self) -> None:
        """Write the session file after a change (inside the lock); never raises."""
        self._unsaved = True
        if self._save_path is None:
            return
        from . import session as files

        text = files.encode(
            source=self._path,
            actions=self._actions,
            demos=self._demos,
            teaching_from=self._session_from,
            answers=self._answers,
        )
        try:
            files.write(self._save_path, text)
        except OSError as err:
            reason = err.strerror or str(err)
            self._save_error = f"could not save the session to {self._save_path}: {reason}"
        else:
            self._save_error = None
            self._unsaved = False

    # -- derived state -----------------------------------------------------------
    def _fold(self, demos: Sequence[Sequence[str]]) -> TEM | None:
        """The model of the written model (if any) and `demos`."""
        from ..learn import learn

        if self._written is not None:
            model = self._written.copy()
            for demo in demos:
                model.add(demo)
            return model
        if not demos:
            return None
        return learn(demos)

    def _derive(
        self, demos: Sequence[Sequence[str]], model: TEM | None
    ) -> tuple[TEM | None, Domain | None, list[str], dict[str, Any] | None]:
        """The model, the domain, its findings and its data for `demos`; changes nothing."""
        if model is None:
            model = self._fold(demos)
        if self._base is None:
            return model, None, [], None
        from ..domain import Domain

        data = dict(self._base)
        if demos:
            data["demonstrations"] = [list(d) for d in demos]
        if model is not None:
            data["model"] = str(model)
        domain = Domain.from_dict(data)
        findings = [
            f"{d.severity}: {d.message}"
            for d in domain.diagnose()
            if d.severity in ("error", "warning")
        ]
        return model, domain, findings, data

    def _rebuild(
        self,
        previous: TEM | None,
        model: TEM | None = None,
        derived: tuple[TEM | None, Domain | None, list[str], dict[str, Any] | None] | None = None,
    ) -> None:
        """Recompute the model and the domain from the demos (or take `derived`)."""
        if derived is None:
            derived = self._derive(self._demos, model)
        self._model, self._domain, self._diagnostics, self._domain_data = derived
        self._counter.want(None if self._domain is None else self._count_key())
        self._search = threading.Lock()  # searches on the old domain no longer hold up the new
        self._previous = previous
        self._changed = previous is not None and self._model is not None and previous != self._model
        self._version += 1

    def _new_session(self) -> None:
        from ..active import TeachingSession

        self._session = (
            None
            if self._model is None
            else TeachingSession(
                self._model, domain=self._session_domain(self._model), verify=False
            )
        )
        self._session_from = len(self._demos)
        self._answers = []

    def _session_domain(self, model: TEM) -> Domain | None:
        """The domain's preconditions for a teaching session from `model` (None without one).

        The session then proposes only plans that keep the preconditions and
        never asks about an order they already decide.  It does not confirm
        its model at the end (``verify=False``): the page shows the model and
        every answer, and a wrong one is undone by deleting its demonstration.
        """
        del model  # the session uses the preconditions only, over its own model
        return self._domain

    def _check_demo(self, demo: Sequence[str]) -> tuple[str, ...]:
        """`demo` as a tuple, or a DemoError naming the position and the action."""
        from ..learn import check_sequence, positions

        number = len(self._demos)
        seq = tuple(check_sequence(demo, number))
        for p, a in enumerate(seq):
            if not isinstance(a, str):
                raise DemoError(
                    f"action names must be strings, not {type(a).__name__}",
                    demo=number,
                    position=p,
                    action=a,
                )
        index = {a: i for i, a in enumerate(self._actions)}
        positions(seq, index, self._actions, number)
        return seq  # type: ignore[return-value]

    # -- changes -------------------------------------------------------------------
    def _name_actions(self, actions: Sequence[str]) -> None:
        from ..learn import check_sequence, validate_names

        names = validate_names(check_sequence(actions, None, "list of actions"), None)
        self._actions = names
        self._info = {}
        self._rebuild(previous=None)

    def set_actions(self, actions: Sequence[str], *, version: int | None = None) -> dict[str, Any]:
        """Name the actions of a new task (only before any demo, without a source).

        Parameters
        ----------
        actions : sequence of str
            The names, each once.
        version : int, optional
            The :attr:`version` the change was made on; a
            :class:`StaleError` if the studio is at another one.

        Raises
        ------
        DemoError
            If a name is empty, has whitespace or one of ``<>{}[],``, or is
            repeated (the message gives its position).
        StateError
            If the studio was started from a file or has demos.
        StaleError
            If `version` is not the current version.
        """
        with self._lock:
            self._check_version(version)
            if self._kind is not None:
                raise StateError(f"the actions come from {self._path or 'the model'}")
            if self._demos:
                raise StateError("the actions are fixed once a demo is recorded")
            self._name_actions(actions)
            self._autosave()
        return {"state": self.state()}

    def add_demo(self, demo: Sequence[str], *, version: int | None = None) -> dict[str, Any]:
        """Record a demonstration; the model learns from it.

        Parameters
        ----------
        demo : sequence of str
            Every action once.
        version : int, optional
            The :attr:`version` the change was made on; a
            :class:`StaleError` if the studio is at another one.

        Returns
        -------
        dict
            ``changed`` (the model changed), ``warnings`` (preconditions of
            the domain that the demo breaks: it is recorded all the same,
            as a domain file's demonstrations are) and ``state``.

        Raises
        ------
        DemoError
            If the demo lacks, repeats or adds an action (the message names
            the demo, the position and the action), or contradicts a plan
            answered invalid in the teaching session.  Nothing changes then.
        DuplicateDemoError
            If the same demonstration is recorded already (it would teach
            nothing); nothing changes.
        StateError
            If the actions are not named yet.
        StaleError
            If `version` is not the current version.
        """
        with self._lock:
            self._check_version(version)
            if not self._actions:
                raise StateError("name the actions first")
            seq = self._check_demo(demo)
            if seq in self._demos:
                index = self._demos.index(seq)
                raise DuplicateDemoError(index, self._ids[index])
            previous = self._model
            if previous is None:
                model = self._fold([*self._demos, seq])
            else:
                model = previous.copy()
                model.add(seq)
            derived = self._derive([*self._demos, seq], model)
            if self._session is not None:
                self._session.add_demo(seq)  # may refuse: contradicts an earlier answer
            # Nothing has changed until here.
            self._append_demo(seq)
            self._rebuild(previous, derived=derived)
            if self._session is None:
                self._new_session()
            self._autosave()
            warnings: list[str] = []
            if self._domain is not None:
                verdict = self._domain.validate(seq)
                warnings = [str(p) for p in verdict.problems]
            changed = previous is None or self._changed
        return {"changed": changed, "warnings": warnings, "state": self.state()}

    def remove_demo(self, demo_id: int, *, version: int | None = None) -> dict[str, Any]:
        """Forget the demonstration with id `demo_id`; the model is relearned.

        Demos are addressed by their stable id (``demo_ids`` in
        :meth:`state`), not by position, so that a page showing an older
        list never deletes another demo than the one it shows.  The
        teaching session starts again from the new model (earlier answers
        are forgotten).

        Parameters
        ----------
        demo_id : int
            The demo's id.
        version : int, optional
            The :attr:`version` the change was made on; a
            :class:`StaleError` if the studio is at another one.

        Raises
        ------
        StateError
            If no demo has that id (it was deleted already).
        StaleError
            If `version` is not the current version.
        """
        with self._lock:
            self._check_version(version)
            if demo_id not in self._ids:
                raise StateError(
                    f"there is no demonstration with id {demo_id} (deleted already?); "
                    f"the ids are {', '.join(map(str, self._ids)) or 'none'}"
                )
            index = self._ids.index(demo_id)
            previous = self._model
            del self._demos[index]
            del self._ids[index]
            self._rebuild(previous)
            self._new_session()
            self._autosave()
        return {"state": self.state()}

    def answer(self, number: int, valid: bool, *, version: int | None = None) -> dict[str, Any]:
        """Answer teaching question `number`: is its plan a valid way to do the task?

        A valid plan is recorded as a demo.

        Parameters
        ----------
        number : int
            The question's number (``question.number`` of :meth:`state`).
        valid : bool
            The answer.
        version : int, optional
            The :attr:`version` the change was made on; a
            :class:`StaleError` if the studio is at another one.

        Raises
        ------
        StateError
            If question `number` is not the open one (answered already, or
            the model changed since it was asked).
        StaleError
            If `version` is not the current version.
        """
        with self._lock:
            self._check_version(version)
            question = self._question()
            if question is None or question.number != number:
                open_ = (
                    "no question is open"
                    if question is None
                    else (f"the open question is number {question.number}")
                )
                raise StateError(f"question {number} is not open: {open_}")
            assert self._session is not None and self._model is not None
            previous = self._model
            record = {"plan": list(question.plan), "valid": bool(valid)}
            record["demos_before"] = len(self._demos)
            if valid:
                plan = tuple(question.plan)
                model = previous.copy()
                model.add(plan)
                derived = self._derive([*self._demos, plan], model)
                self._session.answer(True)
                self._append_demo(plan)
                self._rebuild(previous, derived=derived)
            else:
                self._session.answer(False)
                self._version += 1
            self._answers.append(record)
            self._autosave()
            changed = bool(valid and self._changed)
        return {"changed": changed, "state": self.state()}

    # -- questions -----------------------------------------------------------------
    @contextlib.contextmanager
    def _searching(self, lock: threading.Lock, operation: str, started: float) -> Iterator[None]:
        """Hold the planner's search lock, waiting for it no longer than the question budget."""
        if not lock.acquire(timeout=self._question_seconds):
            raise BudgetExceededError(
                operation,
                seconds=time.monotonic() - started,
                max_seconds=self._question_seconds,
                hint="another question to the planner is still being answered; ask again",
            )
        try:
            yield
        finally:
            lock.release()

    def _deadline_error(self, operation: str, started: float) -> BudgetExceededError:
        return BudgetExceededError(
            operation,
            seconds=time.monotonic() - started,
            max_seconds=self._question_seconds,
            hint="start the studio with a larger question budget",
        )

    def next_actions(self, prefix: Sequence[str]) -> dict[str, Any]:
        """The actions that may come after `prefix`, and never into a dead end.

        With a domain these are its planner's (preconditions included),
        else the model's executor's; before any model, every action not
        yet in `prefix`.

        Returns
        -------
        dict
            ``prefix``, ``valid_next`` (canonical order), ``done`` and
            ``facts`` (the true facts after `prefix`, for a domain, else None).

        Raises
        ------
        PlanError
            If `prefix` is not the start of a valid plan; the message names
            the position, the action and why.
        UnknownActionError
            For an action the task does not have.
        BudgetExceededError
            If the domain's planner cannot tell within the question budget
            (`question_seconds`) which actions avoid a dead end.

        Notes
        -----
        The planner's search runs outside the studio's lock, one search at
        a time, so other requests are answered meanwhile.
        """
        seq = tuple(prefix)
        with self._lock:
            domain, model, actions = self._domain, self._model, self._actions
            search = self._search
        if domain is not None:
            started = time.monotonic()
            with self._searching(search, "next", started):
                planner = domain.planner(max_seconds=self._question_seconds)
                for a in seq:
                    if time.monotonic() - started > self._question_seconds:
                        raise self._deadline_error("next", started)
                    planner.step(a)
                return {
                    "prefix": list(seq),
                    "valid_next": list(planner.valid_next()),
                    "done": planner.done,
                    "facts": sorted(planner.facts),
                }
        if model is not None:
            ex = model.executor()
            for a in seq:
                ex.step(a)
            return {
                "prefix": list(seq),
                "valid_next": list(ex.valid_next()),
                "done": ex.done,
                "facts": None,
            }
        known = set(actions)
        seen: set[str] = set()
        for p, a in enumerate(seq):
            if a not in known:
                from ..errors import UnknownActionError

                raise UnknownActionError(a, actions)
            if a in seen:
                raise PlanError(a, p, "it was already executed")
            seen.add(a)
        rest = [a for a in actions if a not in seen]
        return {"prefix": list(seq), "valid_next": rest, "done": not rest, "facts": None}

    def check(self, plan: Sequence[str]) -> dict[str, Any]:
        """Check a plan (or the start of one) and find its first violation.

        Returns
        -------
        dict
            ``ok`` (a complete, valid plan), ``complete`` (every action
            once), ``first`` (None, or the first position where the plan
            leaves the valid plans: ``position``, ``action``, ``reason``,
            ``message``, ``expected``), ``problems`` (the core's verdict on the whole
            plan, :meth:`templan.PlanCheck.to_dict`: the model's and, for a
            domain, every broken precondition), ``undecided`` (None, or where
            the planner ran out of its budget looking for dead ends:
            ``position`` and ``message``) and ``plan``.

        Raises
        ------
        StateError
            Before any model exists (without a domain).

        Notes
        -----
        ``first`` comes from stepping a planner along the plan, so it also
        catches a start that is fine so far but cannot be completed (a dead
        end); it is never after the first position in ``problems``.  With a
        domain whose search is too large for the question budget, the
        planner stops at ``undecided``; ``problems`` is exact all the same.
        """
        seq = tuple(plan)
        with self._lock:
            domain, model, actions = self._domain, self._model, self._actions
            search = self._search
        if domain is None and model is None:
            raise StateError("there is no model yet: record a demonstration first")
        first: dict[str, Any] | None = None
        undecided: dict[str, Any] | None = None
        started = time.monotonic()
        with (
            self._searching(search, "check", started)
            if domain is not None
            else contextlib.nullcontext()
        ):
            ex: Any = (
                domain.planner(max_seconds=self._question_seconds)
                if domain is not None
                else model.executor()  # type: ignore[union-attr]
            )
            for p, a in enumerate(seq):
                try:
                    if domain is not None and time.monotonic() - started > self._question_seconds:
                        raise self._deadline_error("check", started)
                    ex.step(a)
                except PlanError as err:
                    first = {
                        "position": p,
                        "action": a,
                        "reason": err.reason,
                        "message": str(err),
                        "expected": list(err.valid),
                    }
                    break
                except BudgetExceededError as err:
                    undecided = {"position": p, "message": str(err)}
                    break
                except TemplanError as err:  # an unknown action
                    first = {
                        "position": p,
                        "action": a,
                        "reason": str(err),
                        "message": f"position {p}: {err}",
                        "expected": [],
                    }
                    break
        verdict = domain.validate(seq) if domain is not None else model.check(seq)  # type: ignore[union-attr]
        if undecided is not None and first is None:
            bad = [q.position for q in verdict.problems if q.position is not None]
            if bad and min(bad) <= undecided["position"]:
                undecided = None  # the verdict already shows where it goes wrong
        complete = len(seq) == len(actions) and set(seq) == set(actions)
        return {
            "ok": bool(verdict),
            "complete": complete,
            "first": first,
            "problems": verdict.to_dict()["problems"],
            "undecided": undecided,
            "plan": list(seq),
        }

    def _question(self) -> Question | None:
        from ..active import DemoRequest

        if self._session is None:
            return None
        item = self._session.propose()
        if isinstance(item, DemoRequest):  # pragma: no cover - the studio's sessions ask none
            return None
        return item

    def _question_dict(self) -> dict[str, Any] | None:
        question = self._question()
        if question is None:
            return None
        out: dict[str, Any] = {
            "number": question.number,
            "plan": list(question.plan),
            "kind": question.kind,
            "group": question.group,
            "parts": list(question.parts),
            "explanation": question.explanation,
            "span": list(question.span),
            "domain_problems": [],
        }
        if self._domain is not None:
            verdict = self._domain.validate(question.plan)
            out["domain_problems"] = [str(p) for p in verdict.problems]
        return out

    # -- counting, off the caller's thread ---------------------------------------------
    def _count_key(self) -> str:
        return "" if self._model is None else str(self._model)

    def _count_entry(self) -> Count | None:
        """The count of the current domain's valid plans (lock held): known, or under way."""
        if self._domain is None or self._domain_data is None:
            return None
        from ..domain import Domain

        data = self._domain_data
        return self._counter.get(self._count_key(), lambda: Domain.from_dict(data))

    def settle(self, timeout: float | None = None) -> bool:
        """Wait until the background count of the current model is over.

        For scripts and tests that want the exact count (or its lower bound)
        before they read :meth:`state`.

        Parameters
        ----------
        timeout : float, optional
            Seconds to wait at most; None waits for the count budget.

        Returns
        -------
        bool
            True if nothing is being counted any more.
        """
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            with self._lock:
                entry = self._count_entry()
            if entry is None or entry.status != "counting":
                return True
            wait = None if deadline is None else deadline - time.monotonic()
            if wait is not None and wait <= 0:
                return False
            entry.wait(wait)

    def close(self) -> None:
        """Stop background work (a count under way stops at its next attempt)."""
        self._counter.close()

    # -- output --------------------------------------------------------------------
    @property
    def version(self) -> int:
        """Goes up by one with every change (a demo, an answer, the actions)."""
        return self._version

    @property
    def question_seconds(self) -> float:
        """Seconds the planner may search to answer one question of the page."""
        return self._question_seconds

    @property
    def name(self) -> str:
        """The task's name: the domain's, or the source file's without its suffix, or ``task``."""
        return self._name

    @property
    def model(self) -> TEM | None:
        """The model learned so far (a copy), or None before the first demo."""
        with self._lock:
            return None if self._model is None else self._model.copy()

    @property
    def domain(self) -> Domain | None:
        """The domain with the demos recorded so far, or None without a domain file."""
        return self._domain

    @property
    def restored(self) -> dict[str, Any] | None:
        """What was read back from the session file: ``path``, ``demos``, ``answers``, ``dropped``.

        None when there was no session file to read.
        """
        return None if self._restored is None else dict(self._restored)

    def _render(self) -> tuple[dict[str, Any] | None, str | None]:
        """The model's part of the state and the domain's picture, drawn once per version."""
        if self._rendered is not None and self._rendered[0] == self._version:
            return self._rendered[1], self._rendered[2]
        from ..draw import draw
        from ..explain import diff

        small = len(self._actions) <= PICTURE_LIMIT
        subject: Any = self._domain if self._domain is not None else self._model
        model_out: dict[str, Any] | None = None
        domain_svg: str | None = None
        if self._model is not None:
            change = None
            if self._previous is not None and self._changed:
                change = diff(self._previous, self._model)
            svg = None
            if small:
                svg = draw(subject, None, format="svg", highlight=change, font_size=_FONT)
            model_out = {
                "notation": str(self._model),
                **count_fields(self._model.count()),
                "svg": None if svg is None else _svg_body(svg),
                "explain": self._model.explain() if small else None,
                "diff": None if change is None else change.text(),
                "changed": self._changed,
                "demos": self._model.n_demos,
            }
        elif self._domain is not None and small:
            # the domain's own model (any order), with its preconditions
            domain_svg = _svg_body(draw(self._domain, None, format="svg", font_size=_FONT) or "")
        self._rendered = (self._version, model_out, domain_svg)
        return model_out, domain_svg

    def state(self) -> dict[str, Any]:
        """Everything the page shows, JSON-ready (see ``docs/studio.md``).

        Never waits for a count: a domain whose valid plans take long to
        count says ``"status": "counting"`` (with a lower bound once one is
        known) until the background count is done, then ``"exact"``, or
        ``"at_least"`` if the count budget ran out.
        """
        with self._lock:
            entry = self._count_entry()
        if entry is not None and entry.status == "counting":
            # a count just started: a small one is done in a moment, so that the first
            # answer has its number; once it has run that long, answer "counting" at once
            left = entry.started + self._count_wait - time.monotonic()
            if left > 0:
                entry.wait(left)
        with self._lock:
            actions = []
            for name in self._actions:
                info = self._info.get(name, {})
                actions.append(
                    {
                        "name": name,
                        "description": info.get("description", ""),
                        "requires": info.get("requires", []),
                        "adds": info.get("adds", []),
                        "deletes": info.get("deletes", []),
                        "after": info.get("after", []),
                    }
                )
            rendered, domain_svg = self._render()
            model_out = None if rendered is None else dict(rendered)
            plans: dict[str, Any] | None = None
            domain_out: dict[str, Any] | None = None
            if self._domain is not None:
                entry = self._count_entry()
                assert entry is not None
                counted = entry.fields()
                domain_out = {
                    "name": self._domain.name,
                    **counted,
                    "precedences": [list(p) for p in self._domain.precedences],
                    "has_state": self._domain.has_state,
                    "diagnostics": list(self._diagnostics),
                }
                if domain_svg is not None:
                    domain_out["svg"] = domain_svg
                plans = dict(counted)
                if self._model is not None and model_out is not None and model_out["explain"]:
                    model_out["explain"] = _explain_with_domain(
                        model_out["explain"], self._model, counted
                    )
            elif model_out is not None:
                plans = {k: model_out[k] for k in ("count", "count_text", "status", "lower_bound")}
            session = self._session
            return {
                "version": self._version,
                "source": {"kind": self._kind, "path": self._path, "name": self._name},
                "actions": actions,
                "can_set_actions": self._kind is None and not self._demos,
                "demos": [list(d) for d in self._demos],
                "demo_ids": list(self._ids),
                "model": model_out,
                "domain": domain_out,
                "valid_plans": plans,
                "question": self._question_dict(),
                "teaching": None
                if session is None
                else {
                    "asked": session.questions_asked,
                    "valid": sum(1 for _, ok in session.history if ok),
                },
                "save": {
                    "path": self._save_path,
                    "saved": not self._unsaved,
                    "error": self._save_error,
                    "restored": self.restored,
                },
            }

    def model_json(self) -> str:
        """The model as TEM JSON (what ``templan learn -o`` writes).

        Raises
        ------
        StateError
            Before the first demo.
        """
        with self._lock:
            if self._model is None:
                raise StateError("there is no model yet: record a demonstration first")
            return self._model.to_json(ensure_ascii=False, indent=2) + "\n"

    def domain_yaml(self) -> str:
        """A domain file with the actions, any preconditions and every demo.

        It reads back with :func:`templan.domain.load_domain`.  Without a
        domain file the actions have no preconditions.

        Raises
        ------
        StateError
            Before the actions are named.
        """
        import yaml

        with self._lock:
            if not self._actions:
                raise StateError("name the actions first")
            if self._domain is not None:
                data = self._domain.to_dict()
            else:
                data = {"name": self._name, "actions": {a: {} for a in self._actions}}
                if self._demos:
                    data["demonstrations"] = [list(d) for d in self._demos]
                if self._model is not None:
                    data["model"] = str(self._model)
            if not self._demos:
                data.pop("demonstrations", None)
            if self._written is None:
                data.pop("model", None)  # learned from the demonstrations when loaded
            where = f" from {self._path}" if self._path else ""
            header = f"# Written by templan studio{where}.\n"
            return header + yaml.safe_dump(
                data, sort_keys=False, allow_unicode=True, default_flow_style=None, width=100
            )


def _same_file(a: str, b: str) -> bool:
    """Are `a` and `b` one file (the same path, a symbolic or a hard link)?"""
    if os.path.realpath(a) == os.path.realpath(b):
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:  # one of them does not exist
        return False


def _explain_with_domain(text: str, model: TEM, counted: dict[str, Any]) -> str:
    """`model.explain()` whose first line counts as the page's header does, for a domain.

    The model alone allows more plans than the domain's preconditions keep:
    say both, the domain's first, so that *In words* and the header agree.
    """
    first, newline, rest = text.partition("\n")
    own = _number_text(model.count())
    summary = (
        f"with the domain's preconditions, {counted['count_text']} (the model alone allows {own})"
    )
    head, sep, _ = first.rpartition("; ")
    first = f"{head}; {summary}." if sep else f"{first} {summary}."
    return first + newline + rest
