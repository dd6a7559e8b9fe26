"""The example domains and demo files shipped with templan, by name.

The wheel carries the repository's ``domains/`` folder as
``templan/data/domains`` and the demo files of ``templan/data``, so that
every example works after ``pip install`` from any directory:
``load_domain("tea")``, ``templan domain count tea``, ``templan learn
series1``, ``templan studio tea``.  ``templan examples`` lists them and
``templan examples --copy DIR`` copies them out to edit.

A name is looked up only when no file of that name exists, so a file or
folder ``tea`` in the current directory always wins over the shipped
example.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from .errors import UnknownExampleError

__all__ = ["Example", "list_examples", "example_path", "resolve", "hint", "copy_examples"]

_HERE = Path(__file__).resolve().parent

#: The demo files of ``templan/data``: name -> (file, what it is).
_DEMOS = {
    "series1": (
        "series1_demos.txt",
        "Series 1 of the thesis (Chapter 3): 3 demos of the actions a..l",
    ),
    "tester": (
        "tester_demos.txt",
        "TESTER, the target of the thesis' Chapter 5 experiment: 3 demos of 125 actions",
    ),
}


@dataclass(frozen=True)
class Example:
    """One shipped example.

    Attributes
    ----------
    name : str
        What to call it by: ``"tea"``, ``"series1"``.
    kind : str
        ``"domain"`` (a folder with ``domain.yaml`` and a README) or
        ``"demos"`` (a text file, one demo a line).
    path : pathlib.Path
        The installed file: the ``domain.yaml``, or the demo file.
    description : str
        One line on what it is.
    """

    name: str
    kind: str
    path: Path
    description: str


def _domains_dir() -> Path:
    """Where the example domains are: in the package (a wheel), else the checkout."""
    installed = _HERE / "data" / "domains"
    if installed.is_dir():
        return installed
    return _HERE.parent / "domains"  # an editable install or a checkout on the path


def _description(path: Path) -> str:
    """The top-level ``description:`` of a domain file (no YAML parser needed)."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError:  # pragma: no cover - a broken installation
        return ""
    for line in text.splitlines():
        if line.startswith("description:"):
            return line.split(":", 1)[1].strip().strip("'\"")
    return ""


def list_examples() -> list[Example]:
    """The shipped examples: the domains, then the demo files, each sorted by name.

    Returns
    -------
    list of Example

    Notes
    -----
    Reads the first lines of each domain file; no YAML parsing.

    Examples
    --------
    >>> from templan.examples import list_examples
    >>> [(e.name, e.kind) for e in list_examples()][:2]
    [('bookshelf_assembly', 'domain'), ('pcr_setup', 'domain')]
    >>> [e.name for e in list_examples() if e.kind == "demos"]
    ['series1', 'tester']
    """
    found: list[Example] = []
    root = _domains_dir()
    if root.is_dir():
        for folder in sorted(root.iterdir()):
            path = folder / "domain.yaml"
            if path.is_file():
                found.append(Example(folder.name, "domain", path, _description(path)))
    for name, (file, what) in sorted(_DEMOS.items()):
        found.append(Example(name, "demos", _HERE / "data" / file, what))
    return found


def example_path(name: str) -> Path:
    """The installed file of the shipped example `name`.

    Parameters
    ----------
    name : str
        A name from :func:`list_examples`.

    Returns
    -------
    pathlib.Path
        The example's ``domain.yaml``, or its demo file.

    Raises
    ------
    UnknownExampleError
        If no example has that name; the message lists close names.

    Examples
    --------
    >>> from templan.examples import example_path
    >>> example_path("tea").name
    'domain.yaml'
    >>> example_path("series1").name
    'series1_demos.txt'
    >>> example_path("tae")
    Traceback (most recent call last):
    ...
    templan.errors.UnknownExampleError: no shipped example 'tae' (did you mean 'tea'?)
    """
    examples = list_examples()
    for example in examples:
        if example.name == name:
            return example.path
    raise UnknownExampleError(name, [e.name for e in examples])


def resolve(spec: str) -> str:
    """`spec` as a file name: itself if it exists, else a shipped example's file.

    Parameters
    ----------
    spec : str
        A file name, a folder holding ``domain.yaml``, or the name of a
        shipped example.

    Returns
    -------
    str
        ``spec`` when it names an existing file (or is ``-``, or a path
        with a folder in it);
        ``spec/domain.yaml`` for a folder holding one; the installed file
        of the example called `spec`; else `spec` unchanged, for the
        caller to report as missing (with :func:`hint`).

    Examples
    --------
    >>> from templan.examples import resolve
    >>> resolve("tea").endswith(os.path.join("tea", "domain.yaml"))
    True
    >>> resolve("no such file.txt")
    'no such file.txt'
    """
    if os.path.isdir(spec):
        inside = os.path.join(spec, "domain.yaml")
        return inside if os.path.isfile(inside) else spec
    if spec == "-" or os.path.exists(spec) or os.sep in spec or (os.altsep and os.altsep in spec):
        return spec
    for example in list_examples():
        if example.name == spec:
            return str(example.path)
    return spec


def hint(spec: str, kind: str | None = None) -> str:
    """For a file `spec` that does not exist: the shipped example it may mean.

    Parameters
    ----------
    spec : str
    kind : {"domain", "demos"}, optional
        Consider only examples of this kind.

    Returns
    -------
    str
        ``"did you mean the shipped example 'tea'?"``, or ``""`` when no
        example name is close.

    Examples
    --------
    >>> from templan.examples import hint
    >>> hint("tee", "domain")
    "did you mean the shipped example 'tea'?"
    >>> hint("my_domain.yaml")
    ''

    A path from a checkout (``domains/tea/domain.yaml``, as in the
    repository's docs) names its example by its folder:

    >>> hint("domains/tea/domain.yaml")
    "did you mean the shipped example 'tea'?"
    """
    from .errors import close_matches

    parts = [p for p in spec.replace("\\", "/").split("/") if p]
    base = parts[-1] if parts else ""
    stem = base.split(".", 1)[0]
    if stem == "domain" and len(parts) > 1:  # DIR/domain.yaml: the folder names it
        stem = parts[-2]
    names = [e.name for e in list_examples() if kind is None or e.kind == kind]
    close = close_matches(stem, names, n=1) if stem and stem != "domain" else []
    if not close:
        return ""
    return f"did you mean the shipped example {close[0]!r}?"


def copy_examples(
    directory: str | os.PathLike[str],
    names: Iterable[str] | None = None,
    *,
    overwrite: bool = False,
) -> list[Path]:
    """Copy shipped examples into `directory`, to read and edit them.

    A domain becomes ``directory/NAME/`` (``domain.yaml`` and
    ``README.md``), a demo file ``directory/FILE`` (``series1_demos.txt``).

    Parameters
    ----------
    directory : str or path-like
        Created if needed.
    names : iterable of str, optional
        Which examples; all by default.
    overwrite : bool, default False
        Replace files that exist.  Without it an existing file is an error
        and nothing is copied.

    Returns
    -------
    list of pathlib.Path
        The files written, in order.

    Raises
    ------
    UnknownExampleError
        For a name that is not a shipped example (nothing is copied).
    FileExistsError
        If a file to write exists and `overwrite` is false (nothing is copied).

    Examples
    --------
    >>> import tempfile
    >>> from templan.examples import copy_examples
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     [p.relative_to(tmp).as_posix() for p in copy_examples(tmp, ["tea", "series1"])]
    ['tea/domain.yaml', 'tea/README.md', 'series1_demos.txt']
    """
    examples = {e.name: e for e in list_examples()}
    chosen = list(examples) if names is None else list(dict.fromkeys(names))
    for name in chosen:
        if name not in examples:
            raise UnknownExampleError(name, list(examples))
    target = Path(directory)
    pairs: list[tuple[Path, Path]] = []
    for name in chosen:
        example = examples[name]
        if example.kind == "domain":
            for file in ("domain.yaml", "README.md"):
                source = example.path.parent / file
                if source.is_file():
                    pairs.append((source, target / name / file))
        else:
            pairs.append((example.path, target / example.path.name))
    if not overwrite:
        for _, destination in pairs:
            if destination.exists():
                raise FileExistsError(17, "exists (overwrite it with --force)", str(destination))
    written = []
    for source, destination in pairs:
        destination.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(source, destination)
        written.append(destination)
    return written
