"""The studio's session file: the demonstrations and answers of a day's work.

A studio started with a session file (``templan studio --save FILE``, or by
default a file next to the domain or demonstrations file) writes it after
every change and reads it back when it starts again, so nothing recorded is
lost when the server stops.  The file is JSON:

.. code-block:: json

    {"templan_studio_session": 1,
     "source": "domains/tea/domain.yaml",
     "actions": ["get_cup", "..."],
     "demonstrations": [["get_cup", "..."], ["..."]],
     "teaching": {"from": 3,
                  "answers": [{"plan": ["..."], "valid": false, "demos_before": 3}]}}

``demonstrations`` are every demonstration the studio holds (the source's
own included, so deleting one of those survives a restart too);
``teaching`` lets the learner's questions resume where they stopped: the
session of questions started from the first ``from`` demonstrations, and
``answers`` lists every answer since, each after ``demos_before``
demonstrations (a *yes* is one of the demonstrations).

Writing goes through a temporary file in the same folder, synced, then
renamed over the old file, so a crash leaves the old session or the new
one, never half of one; a symbolic link is followed and the file's
permissions are kept.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..errors import TemplanError

__all__ = ["SessionError", "FORMAT", "default_path", "read", "write", "encode"]

#: The value of the ``templan_studio_session`` key this version writes and reads.
FORMAT = 1

#: Largest session file read, in bytes.
_MAX_BYTES = 256 << 20


class SessionError(TemplanError, ValueError):
    """A session file that cannot be read or does not fit the studio's task.

    The message starts with the file's path.  The studio does not start,
    so that a session is never silently replaced: rename or delete the
    file, or start with another ``--save`` file.

    Attributes
    ----------
    path : str
        The session file.
    """

    def __init__(self, path: str | os.PathLike[str], reason: str):
        self.path = os.fspath(path)
        self.reason = reason
        super().__init__(f"{self.path}: {reason}")


def default_path(source: str | os.PathLike[str]) -> Path:
    """Where the session of a studio started from `source` is kept by default.

    Next to `source`, named after it: ``tea/domain.yaml`` ->
    ``tea/domain.studio.json``.  When that folder cannot be written, or is
    inside the installed templan package (a shipped example, started by
    its name), the file goes to the current folder instead, named after
    the example: ``tea.studio.json``.

    Examples
    --------
    >>> default_path("domains/tea/domain.yaml").as_posix()
    'domains/tea/domain.studio.json'
    >>> default_path("logs/demos.csv.gz").name
    'demos.studio.json'
    >>> import templan
    >>> from pathlib import Path
    >>> default_path(Path(templan.__file__).parent / "data" / "series1_demos.txt").as_posix()
    'series1_demos.studio.json'
    """
    path = Path(source)
    name = path.name
    if name.lower().endswith(".gz"):
        name = name[:-3]
    stem = Path(name).stem or "task"
    folder = path.parent
    package = Path(os.path.realpath(Path(__file__).resolve().parent.parent))
    inside = Path(os.path.realpath(folder)).is_relative_to(package)
    if inside or not os.access(folder if str(folder) else ".", os.W_OK):
        label = folder.name if stem == "domain" and folder.name else stem
        return Path(label + ".studio.json")
    return path.with_name(stem + ".studio.json")


def encode(
    *,
    source: str | None,
    actions: Sequence[str],
    demos: Sequence[Sequence[str]],
    teaching_from: int,
    answers: Sequence[dict[str, Any]],
) -> str:
    """The session as JSON text (what :func:`write` writes)."""
    data = {
        "templan_studio_session": FORMAT,
        "source": source,
        "actions": list(actions),
        "demonstrations": [list(d) for d in demos],
        "teaching": {"from": teaching_from, "answers": list(answers)},
    }
    return json.dumps(data, ensure_ascii=True, indent=1) + "\n"


def write(path: str | os.PathLike[str], text: str) -> None:
    """Replace the file at `path` with `text`, atomically.

    Raises
    ------
    OSError
        If the folder is not writable, the disk is full...; the old file
        is then left as it was and no temporary file remains.
    """
    target = os.path.realpath(os.fspath(path))  # through a symbolic link, to its target
    directory = os.path.dirname(target)
    try:
        mode: int | None = os.stat(target).st_mode & 0o7777
    except FileNotFoundError:
        mode = None
    fd, tmp = tempfile.mkstemp(
        prefix="." + os.path.basename(target) + ".", suffix=".tmp", dir=directory
    )
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        if mode is None:
            umask = os.umask(0)
            os.umask(umask)
            mode = 0o666 & ~umask
        os.chmod(tmp, mode)
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def read(path: str | os.PathLike[str]) -> dict[str, Any] | None:
    """The session stored at `path`, checked for shape; None if there is no file.

    Returns
    -------
    dict or None
        ``source``, ``actions``, ``demonstrations`` (lists of str),
        ``teaching`` (``from`` and ``answers``).

    Raises
    ------
    SessionError
        If the file is not a session of this format (the message says what
        is wrong and where).
    OSError
        If it exists but cannot be read.
    """
    try:
        with open(path, "rb") as handle:
            raw = handle.read(_MAX_BYTES + 1)
    except FileNotFoundError:
        return None
    if len(raw) > _MAX_BYTES:
        raise SessionError(path, f"larger than {_MAX_BYTES >> 20} MiB: not a studio session")
    try:
        data = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError) as err:
        raise SessionError(path, f"not a studio session (not valid JSON: {err})") from None
    if not isinstance(data, dict) or "templan_studio_session" not in data:
        raise SessionError(
            path, "not a studio session (no 'templan_studio_session' key); use another --save file"
        )
    if data["templan_studio_session"] != FORMAT:
        raise SessionError(
            path,
            f"session format {repr(data['templan_studio_session'])[:40]}; "
            f"this templan reads format {FORMAT}",
        )

    def names(value: Any, what: str) -> list[str]:
        if not isinstance(value, list) or not all(isinstance(a, str) for a in value):
            raise SessionError(path, f"{what} must be a list of action names")
        return value

    source = data.get("source")
    if source is not None and not isinstance(source, str):
        raise SessionError(path, "'source' must be a path or null")
    actions = names(data.get("actions", []), "'actions'")
    demos_raw = data.get("demonstrations", [])
    if not isinstance(demos_raw, list):
        raise SessionError(path, "'demonstrations' must be a list of demonstrations")
    demos = [names(d, f"demonstration {k + 1}") for k, d in enumerate(demos_raw)]
    teaching = data.get("teaching", {})
    if not isinstance(teaching, dict):
        raise SessionError(path, "'teaching' must be a mapping")
    start = teaching.get("from", len(demos))
    if isinstance(start, bool) or not isinstance(start, int) or not 0 <= start <= len(demos):
        raise SessionError(path, f"'teaching.from' must be a number from 0 to {len(demos)}")
    answers: list[dict[str, Any]] = []
    for k, item in enumerate(teaching.get("answers", [])):
        where = f"answer {k + 1}"
        if not isinstance(item, dict):
            raise SessionError(path, f"{where} must be a mapping")
        before = item.get("demos_before")
        valid = item.get("valid")
        if (
            isinstance(before, bool)
            or not isinstance(before, int)
            or not start <= before <= len(demos)
        ):
            raise SessionError(
                path, f"{where}: 'demos_before' must be a number from {start} to {len(demos)}"
            )
        if not isinstance(valid, bool):
            raise SessionError(path, f"{where}: 'valid' must be true or false")
        answers.append(
            {
                "plan": names(item.get("plan"), f"{where}: 'plan'"),
                "valid": valid,
                "demos_before": before,
            }
        )
    return {
        "source": source,
        "actions": actions,
        "demonstrations": demos,
        "teaching": {"from": start, "answers": answers},
    }
