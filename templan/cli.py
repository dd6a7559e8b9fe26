"""The ``templan`` command line (see ``docs/cli.md``).

Every command parses its arguments, calls the public API and prints the
answer: results on stdout (plain text, or JSON with ``--json``),
diagnostics on stderr, nothing random without ``--seed``.

Exit codes
----------
0
    done; the answer is yes (the plan is valid, the domain is clean).
1
    the answer is no (a plan is rejected, lint found problems).
2
    cannot answer: bad usage, or bad input (any :class:`~templan.errors.TemplanError`,
    an unreadable file); a one-line message on stderr, no traceback.
3
    internal error (a bug): the traceback is printed.

Adding a command
----------------
Write a function in this module decorated with ``@cli.command()`` (or
``@domain.command()`` for the planner), give it a docstring with an
``Examples:`` paragraph introduced by ``\\b`` (click then keeps its line
breaks), and use the shared pieces:

- ``@model_argument`` plus ``open_model(spec, compact)`` to read any model
  input (JSON, notation file or string, domain YAML, ``-``);
- ``@json_option`` and ``emit_json(data)``; ``@compact_option``;
- ``plan_words(words, compact)`` to read a plan given as arguments, and
  ``plan_text(plan, compact)`` to print one;
- ``Progress`` (a bar on a terminal for long work) and ``Busy``.

Raise any :class:`~templan.errors.TemplanError` for bad input (the group
prints it and exits with 2) and call ``ctx.exit(1)`` for a "no" answer.
Import heavy modules inside the command, so that ``templan --help`` stays fast.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import sys
import threading
import time
import traceback
from collections.abc import Callable, Iterable, Iterator, Sequence
from typing import IO, Any, TypeVar

import click

from . import __version__
from .errors import BudgetExceededError, DemoError, PlanError, TemplanError, UnknownActionError
from .readers import DemoSource, ModelSource, read_demo_lines

__all__ = ["cli", "main"]

T = TypeVar("T")

EXIT_OK, EXIT_NO, EXIT_CANNOT, EXIT_INTERNAL = 0, 1, 2, 3
#: Exit status when the reader of our output went away (``| head``), as if
#: killed by SIGPIPE, like other Unix tools.
EXIT_PIPE = 141
#: Seconds of work before a progress bar appears (short jobs show nothing).
PROGRESS_DELAY = 0.5
#: Longest line of an error message; longer ones keep their start and end.
MESSAGE_WIDTH = 1000

_SPLIT = re.compile(r"[\s,]+")
_CONTEXT = {"help_option_names": ["-h", "--help"], "max_content_width": 100}


def _stream(name: str) -> Any:
    """``sys.stdin``, ``sys.stdout`` or ``sys.stderr`` as they are now.

    (Looked up at call time: click's test runner swaps them.  Not
    ``click.get_text_stream``, which click 8.5 deprecates.)
    """
    return getattr(sys, name)


# -- errors and exit codes ------------------------------------------------------------------------
class UserError(click.ClickException):
    """Bad input: printed as ``templan: error: ...`` with exit code 2, no traceback."""

    exit_code = EXIT_CANNOT

    def show(self, file: IO[Any] | None = None) -> None:
        """Print the message on stderr, every line prefixed by ``templan: error:``."""
        from .errors import shorten

        stream = file if file is not None else _stream("stderr")
        for line in self.format_message().splitlines() or [""]:
            # A huge name (a 1 GB action, say) must not make a huge line.
            click.echo(f"templan: error: {shorten(line, MESSAGE_WIDTH)}", file=stream)


def _os_message(err: OSError) -> str:
    name = err.filename if err.filename is not None else ""
    what = err.strerror or str(err)
    return f"{name}: {what}" if name else what


def _silence_stdout() -> None:
    """After a broken pipe, point stdout at devnull so the final flush is quiet."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # not a real file (tests)
        pass


class TemplanGroup(click.Group):
    """A click group with templan's error handling and exit codes.

    Any :class:`TemplanError` or :class:`OSError` becomes a one-line message
    and exit code 2; any other exception prints its traceback and exits
    with 3; a closed output pipe exits quietly with 141.
    """

    def parse_args(self, ctx: click.Context, args: list[str]) -> list[str]:
        """A bare ``templan`` (or ``templan domain``) prints its help and exits with 0."""
        if not args and self.no_args_is_help and not ctx.resilient_parsing:
            click.echo(ctx.get_help())
            ctx.exit(EXIT_OK)
        return super().parse_args(ctx, args)

    def invoke(self, ctx: click.Context) -> Any:
        try:
            return super().invoke(ctx)
        except (click.exceptions.ClickException, click.exceptions.Exit, click.exceptions.Abort):
            raise
        except BudgetExceededError as err:
            raise UserError(str(err.with_hint(_budget_hint(err)))) from None
        except TemplanError as err:
            raise UserError(str(err)) from None
        except BrokenPipeError:
            _silence_stdout()
            raise click.exceptions.Exit(EXIT_PIPE) from None
        except OSError as err:
            raise UserError(_os_message(err)) from None
        except KeyboardInterrupt:
            click.echo("templan: interrupted", err=True)
            raise click.exceptions.Exit(130) from None
        except Exception:
            traceback.print_exc(file=_stream("stderr"))
            click.echo(
                "templan: internal error (a bug in templan); please report it with the "
                "traceback above",
                err=True,
            )
            raise click.exceptions.Exit(EXIT_INTERNAL) from None


# -- progress -------------------------------------------------------------------------------------
def _isatty(stream: Any) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


def _no_length() -> Iterator[int]:
    """An iterable without a length, for a progress bar of unknown total."""
    yield from ()


class Progress:
    """A progress bar on stderr for long work; silent when stderr is not a terminal.

    The bar appears only after :data:`PROGRESS_DELAY` seconds of work and
    is redrawn at most ten times a second, so short jobs and tight loops
    pay almost nothing.  Use as a context manager; call :meth:`update`
    with the work done, or wrap an iterable with :meth:`iterate`.
    """

    def __init__(
        self,
        label: str,
        length: int | None = None,
        *,
        stream: Any = None,
        enabled: bool = True,
    ):
        self.stream = stream if stream is not None else _stream("stderr")
        self.enabled = enabled and _isatty(self.stream)
        self.label = label
        self.length = length
        self.start = self.last = time.monotonic()
        self.pending = 0
        self.bar: Any = None

    def update(self, n: int = 1) -> None:
        """Record `n` more units of work."""
        if not self.enabled:
            return
        self.pending += n
        now = time.monotonic()
        if now - self.last < 0.1:
            return
        self.last = now
        if self.bar is None:
            if now - self.start < PROGRESS_DELAY:
                return
            if self.length is None:  # unknown total: a pulsing bar and a count
                self.bar = click.progressbar(
                    _no_length(), label=self.label, file=self.stream, show_pos=True
                )
            else:
                self.bar = click.progressbar(length=self.length, label=self.label, file=self.stream)
            self.bar.__enter__()
        self.bar.update(self.pending)
        self.pending = 0

    def iterate(self, items: Iterable[T]) -> Iterator[T]:
        """Yield from `items`, counting one unit per item."""
        update = self.update
        for item in items:
            yield item
            update(1)

    def close(self) -> None:
        """Finish the bar (if it was shown, or the work took long enough) and end its line."""
        if self.bar is None and self.enabled and self.pending:
            if time.monotonic() - self.start >= PROGRESS_DELAY:
                self.last = 0.0  # render now
                self.update(0)
        if self.bar is not None:
            self.bar.update(self.pending)
            self.pending = 0
            self.bar.__exit__(None, None, None)
            self.bar = None

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class Busy:
    """``label ... 12s`` on stderr while a single long call runs (terminal only)."""

    def __init__(self, label: str, *, stream: Any = None, delay: float | None = None):
        self.stream = stream if stream is not None else _stream("stderr")
        self.label = label
        self.delay = PROGRESS_DELAY if delay is None else delay
        self.enabled = _isatty(self.stream)
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._width = 0

    def _run(self) -> None:
        start = time.monotonic()
        if self._stop.wait(self.delay):
            return
        while True:
            text = f"{self.label} ... {time.monotonic() - start:.0f}s"
            self._width = max(self._width, len(text))
            self.stream.write("\r" + text)
            self.stream.flush()
            if self._stop.wait(0.25):
                return

    def __enter__(self) -> Busy:
        if self.enabled:
            self._thread = threading.Thread(target=self._run, daemon=True)
            self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        if self._thread is not None:
            self._stop.set()
            self._thread.join()
            if self._width:
                self.stream.write("\r" + " " * self._width + "\r")
                self.stream.flush()


# -- shared pieces --------------------------------------------------------------------------------
class InputFile(click.ParamType):
    """A file to read: a path, ``-`` for stdin, or the name of a shipped example.

    The value is the path to open (an example's installed file for its name,
    ``DIR/domain.yaml`` for a folder holding one).  A file that does not
    exist is bad input, not bad usage: one ``templan: error:`` line
    (with the example it may mean), exit code 2.
    """

    name = "file"

    def __init__(self, *, allow_dash: bool = True, kind: str | None = None):
        self.allow_dash = allow_dash
        self.kind = kind

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> str:
        from .examples import hint, resolve

        spec = os.fspath(value)
        if spec == "-" and self.allow_dash:
            return spec
        path = resolve(spec)
        if os.path.isdir(path):
            raise UserError(f"{spec}: is a directory, not a file")
        if os.path.exists(path):  # a file, or a pipe such as /dev/stdin
            return path
        message = f"{spec}: no such file"
        suggestion = hint(spec, self.kind)
        if suggestion:
            message += f" ({suggestion})"
        raise UserError(message)


class OutputFile(click.ParamType):
    """A file to write: a path, or ``-`` for stdout where `allow_dash`.

    An empty name or a directory is bad input, refused before any work is
    done with the one-line ``templan: error:`` message (click's own check
    printed three lines of usage, and ``-o ''`` said only "Is a directory").
    """

    name = "file"

    def __init__(self, *, allow_dash: bool = False):
        self.allow_dash = allow_dash

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> str:
        spec = os.fspath(value)
        option = param.opts[-1] if param is not None and param.opts else "the output"
        if spec == "-" and self.allow_dash:
            return spec
        if not spec:
            raise UserError(f"{option} '': the file name is empty")
        if os.path.isdir(spec):
            raise UserError(f"{spec}: is a directory, not a file (give {option} a file name)")
        return spec


def json_option(f: Callable[..., Any]) -> Callable[..., Any]:
    """The ``--json`` flag (parameter ``as_json``)."""
    return click.option(
        "--json", "as_json", is_flag=True, help="Print machine-readable JSON instead."
    )(f)


def compact_option(f: Callable[..., Any]) -> Callable[..., Any]:
    """The ``--compact`` flag: one character per action."""
    return click.option(
        "--compact",
        is_flag=True,
        help="One character per action, no separators (thesis style), in input and output.",
    )(f)


#: Default work budget of the domain commands: generous for 30-100-action
#: domains (which need thousands of states), bounded for the rest.
DEFAULT_MAX_STATES = 2_000_000
DEFAULT_MAX_SECONDS = 60.0


class _Seconds(click.FloatRange):
    """A number of seconds >= 0; ``nan`` is refused (it passes a plain range check)."""

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        seconds = super().convert(value, param, ctx)
        if seconds != seconds:
            self.fail(f"{value!r} is not a number of seconds.", param, ctx)
        return seconds


def budget_options(func: Callable[..., Any]) -> Callable[..., Any]:
    """Add ``--max-states`` and ``--max-seconds`` (0 means no limit)."""
    func = click.option(
        "--max-seconds",
        type=_Seconds(min=0),
        default=DEFAULT_MAX_SECONDS,
        show_default=True,
        metavar="S",
        help="Stop a search after S seconds (0: no limit).",
    )(func)
    return click.option(
        "--max-states",
        type=click.IntRange(min=0),
        default=DEFAULT_MAX_STATES,
        show_default=True,
        metavar="N",
        help="Stop a search after N states (0: no limit).",
    )(func)


def _budget(max_states: int, max_seconds: float) -> dict[str, Any]:
    """The budget options as keywords of the domain methods (0 is None: no limit)."""
    return {"max_states": max_states or None, "max_seconds": max_seconds or None}


def _budget_hint(err: BudgetExceededError) -> str:
    """How to raise the budget on the command line."""
    parts = []
    if err.max_states is not None:
        parts.append(f"--max-states {err.max_states * 10}")
    if err.max_seconds is not None:
        parts.append(f"--max-seconds {err.max_seconds * 10:g}")
    if not parts:
        return ""
    return "raise the budget with " + " or ".join(parts) + ", or 0 for no limit"


def draw_options(func: Callable[..., Any]) -> Callable[..., Any]:
    """``-n/--number`` and ``--seed`` of the commands that draw plans at random."""
    func = click.option("--seed", type=int, default=None, help="Seed for a reproducible draw.")(
        func
    )
    return click.option(
        "-n",
        "--number",
        type=click.IntRange(min=0),
        default=1,
        show_default=True,
        metavar="N",
        help="How many plans to draw.",
    )(func)


def model_argument(f: Callable[..., Any]) -> Callable[..., Any]:
    """The ``MODEL`` argument (read it with :func:`open_model`)."""
    return click.argument("model", metavar="MODEL")(f)


def emit_json(data: Any) -> None:
    """Print `data` as indented JSON (non-ASCII kept)."""
    from ._numbers import dumps_json

    click.echo(dumps_json(data, indent=2, ensure_ascii=False))  # exact counts of any size


def note(message: str) -> None:
    """A diagnostic line on stderr."""
    click.echo(f"templan: {message}", err=True)


def open_model(spec: str, compact: bool = False, *, tem_only: bool = False) -> ModelSource:
    """Read the MODEL argument; with `tem_only`, note on stderr that a domain's
    preconditions are not used."""
    from .readers import read_model

    source = read_model(spec, compact=compact)
    if compact:
        long = next((a for a in source.model.actions if len(a) != 1), None)
        if long is not None:  # its plans would print as one run of letters, unreadable
            from .errors import short_repr

            raise UserError(
                f"{source.label}: --compact needs one-character action names, and the model "
                f"has {short_repr(long)}: drop --compact"
            )
    if tem_only and source.domain is not None:
        note(
            f"{source.label} is a domain: using its task model only "
            "(`templan domain ...` adds the preconditions)"
        )
    return source


def plan_words(words: Sequence[str], compact: bool = False) -> list[str]:
    """A plan given as command-line words (names split by spaces or commas)."""
    text = " ".join(words)
    if compact:
        return [c for c in text if not c.isspace() and c != ","]
    return [a for a in _SPLIT.split(text) if a]


def plan_text(plan: Sequence[str], compact: bool = False) -> str:
    """A plan as one line of text (the demo file format)."""
    return ("" if compact else " ").join(plan)


def _echo_lines(lines: Iterable[str]) -> None:
    """Print lines as they come: the first at once, then in batches (see :func:`_chunks`)."""
    for chunk in _chunks(lines, 1000):
        click.echo("\n".join(chunk))


def _emit_json_array(items: Iterable[Any]) -> None:
    """Print a JSON array item by item (no need to hold it all)."""
    first = True
    for chunk in _chunks(items, 1000):
        text = ",\n  ".join(json.dumps(i, ensure_ascii=False) for i in chunk)
        click.echo(("[\n  " if first else ",\n  ") + text, nl=False)
        first = False
    click.echo("[]" if first else "\n]")


def _chunks(items: Iterable[T], size: int, wait: float = 0.1) -> Iterator[list[T]]:
    """`items` in lists: the first item alone, then `size` items or `wait` seconds' worth.

    So output streams (``templan sample -n 1000000 | head -2`` prints at
    once) while long runs still write in large, cheap batches.
    """
    chunk: list[T] = []
    clock = time.monotonic
    last = clock()
    started = False
    for item in items:
        chunk.append(item)
        if not started or len(chunk) >= size or clock() - last >= wait:
            yield chunk
            chunk = []
            last = clock()
            started = True
    if chunk:
        yield chunk


def _stdout_is_terminal() -> bool:
    return _isatty(_stream("stdout"))


# -- the group ------------------------------------------------------------------------------------
@click.group(cls=TemplanGroup, context_settings=_CONTEXT)
@click.version_option(__version__, "-V", "--version", prog_name="templan")
def cli() -> None:
    """Learn task models (TEMs) from demonstrations; check, execute and enumerate plans.

    A MODEL is a JSON file written by `templan learn -o`, a text file or a
    string in bracket notation ('<{a b} c>'), a domain YAML file, or - for
    standard input. A plan is given as words ('a b c' or a b c or a,b,c).

    \b
    Examples:
      templan learn demos.txt -o model.json
      templan show model.json
      templan check model.json b a c d
      templan next model.json b a
      templan plans '<{a b} c d>' --limit 10

    \b
    Exit codes:
      0  done; the answer is yes (valid plan, clean domain)
      1  the answer is no (plan rejected, lint found problems)
      2  cannot answer: bad usage or bad input (a one-line message)
      3  internal error (with a traceback; please report it)
    """


# -- learn ----------------------------------------------------------------------------------------
def _locate(err: DemoError, sources: Sequence[DemoSource], sanitize: bool) -> str:
    """Where in which file the demo `err` is about came from."""
    k = err.demo
    if k is None:
        return str(err)
    for source in sources:
        if k < len(source):
            return source.describe(_with_hint(err, k, sanitize))
        k -= len(source)
    return str(err)  # pragma: no cover - the error is always about a demo we gave


def _with_hint(err: DemoError, k: int, sanitize: bool) -> DemoError:
    """`err` about demo `k` of its file, suggesting --sanitize for bad names."""
    hint = err.hint
    if "bad action name" in err.reason and not sanitize:
        hint = (hint + "; " if hint else "") + "--sanitize replaces them by '_'"
    return DemoError(err.reason, demo=k, position=err.position, action=err.action, hint=hint)


def _write_atomic(
    path: str, text: str, inputs: Iterable[str | None] = (), option: str = ""
) -> None:
    """Write `text` to `path` safely (``templan._io``: never half a file, links and
    modes kept, FIFOs and devices written through), refusing a path that is one
    of the command's `inputs`."""
    from ._io import refuse_inputs, write_text

    refuse_inputs(path, inputs, option)
    write_text(path, text)


_OPTION_FORMATS = {
    "compact": ("text",),
    "case": ("csv", "xes"),
    "activity": ("csv", "xes"),
    "timestamp": ("csv", "xes"),
    "delimiter": ("csv",),
    "lifecycle": ("csv", "xes"),
}


def _check_options(label: str, kind: str, **given: Any) -> None:
    """Refuse an option that the format of this file does not use."""
    for name, value in given.items():
        if value not in (None, False) and kind not in _OPTION_FORMATS[name]:
            formats = " and ".join(
                f.upper() if f != "text" else "text" for f in _OPTION_FORMATS[name]
            )
            raise click.UsageError(
                f"--{name} applies to {formats} files only, and {label} is read as {kind} "
                "(see --format)"
            )


@cli.command()
@click.argument("demos", nargs=-1, required=True, type=InputFile())
@click.option(
    "--format",
    "fmt",
    type=click.Choice(["auto", "text", "csv", "xes", "domain"]),
    default="auto",
    show_default=True,
    help="Input format; auto: .csv/.tsv are CSV, .xes is XES, .yaml/.yml a domain file (its "
    "demonstrations), anything else text (.gz too).",
)
@compact_option
@click.option("--case", metavar="NAME", help="CSV column (XES trace attribute) of the case id.")
@click.option("--activity", metavar="NAME", help="CSV column (XES event attribute) of the action.")
@click.option(
    "--timestamp",
    metavar="NAME",
    help="Column (attribute) to order events by; '' for file order. "
    "Default: time:timestamp when present.",
)
@click.option("--delimiter", metavar="CHAR", help="CSV field separator (default: sniffed).")
@click.option(
    "--lifecycle",
    metavar="TRANSITION",
    help="Keep only events whose lifecycle:transition is TRANSITION (e.g. complete); "
    "events without one are kept.",
)
@click.option(
    "--sanitize",
    is_flag=True,
    help="Replace spaces, commas, brackets and invisible characters in action names by '_'.",
)
@click.option(
    "-o",
    "--output",
    type=OutputFile(allow_dash=True),
    help="Also write the model as JSON to this file (- for stdout instead of the text).",
)
@click.option(
    "--floating",
    metavar="auto|NAME,...",
    default=None,
    help="Robust learning: find actions that may happen at any time (auto), or name them.",
)
@click.option(
    "--outliers",
    type=click.IntRange(min=0),
    default=0,
    metavar="K",
    show_default=True,
    help="Robust learning: set aside up to K demos that look mistaken.",
)
@click.option(
    "--engine",
    type=click.Choice(["local", "dask"]),
    default="local",
    show_default=True,
    help='dask: learn in parallel on Dask (pip install "templan[dask]").',
)
@click.option(
    "--scheduler",
    metavar="ADDRESS",
    help="With --engine dask: tcp://host:8786, or synchronous, threads, processes.",
)
@click.option("--partitions", type=click.IntRange(min=1), metavar="N", help="With --engine dask.")
@json_option
def learn(
    demos: tuple[str, ...],
    fmt: str,
    compact: bool,
    case: str | None,
    activity: str | None,
    timestamp: str | None,
    delimiter: str | None,
    lifecycle: str | None,
    sanitize: bool,
    output: str | None,
    floating: str | None,
    outliers: int,
    engine: str,
    scheduler: str | None,
    partitions: int | None,
    as_json: bool,
) -> None:
    """Learn a model from demos (text, CSV, XES or a domain file); print its notation.

    DEMOS are text files (one demo a line, action names separated by
    spaces or commas, # comments), CSV event logs (one row per event; the
    columns default to pm4py's case:concept:name, concept:name and
    time:timestamp), XES event logs, or domain files (their
    demonstrations); - reads standard input. A case or trace is one demo,
    its events ordered by timestamp, then file order. The name of a shipped
    example (templan examples) stands for its file.

    With -o the model is also written as JSON (read back by every other
    command); nothing is written if anything fails.

    \b
    Examples:
      templan learn series1
      templan learn tea
      templan learn --compact thesis.txt
      templan learn log.csv --case case_id --activity activity -o model.json
      templan learn log.xes.gz --sanitize --lifecycle complete
      templan learn --engine dask --scheduler threads logs/*.csv
      templan learn demos.txt --floating auto --outliers 1
    """
    _stdin_once(demos)
    if output is not None:
        from ._io import refuse_inputs

        refuse_inputs(output, demos, "-o")  # before the (long) learning, not after
    robust: dict[str, Any] = {}
    if floating is not None or outliers:
        if engine == "dask":
            raise click.UsageError("--floating and --outliers need --engine local")
        names = [a for a in _SPLIT.split(floating or "") if a]
        robust = {"floating": "auto" if floating == "auto" else (names or None)}
        robust["outliers"] = outliers
    if lifecycle is not None and not lifecycle.strip():
        raise click.BadParameter("name a transition, such as complete", param_hint="--lifecycle")
    if engine == "dask":
        if lifecycle is not None:
            raise click.UsageError("--lifecycle goes with --engine local")
        model = _learn_on_dask(
            demos,
            fmt,
            compact,
            case,
            activity,
            timestamp,
            delimiter,
            sanitize,
            scheduler,
            partitions,
        )
        _print_learned(model, output, as_json, compact)
        return
    if scheduler is not None or partitions is not None:
        raise click.UsageError("--scheduler and --partitions go with --engine dask")
    if delimiter in ("\\t", "tab", "TAB"):
        delimiter = "\t"
    inputs: list[tuple[str, str]] = []  # (path, format)
    for path in demos:
        kind = _demo_format(path) if fmt == "auto" else fmt
        _check_options(
            "<stdin>" if path == "-" else path,
            kind,
            compact=compact,
            case=case,
            activity=activity,
            timestamp=timestamp,
            delimiter=delimiter,
            lifecycle=lifecycle,
        )
        inputs.append((path, kind))
    options: dict[str, Any] = {
        "compact": compact,
        "case": case,
        "activity": activity,
        "timestamp": timestamp,
        "delimiter": delimiter,
        "sanitize": sanitize,
        "lifecycle": lifecycle,
    }
    if robust:
        model = _learn_robust(inputs, options, robust, sanitize)
    else:
        model = _learn_streaming(inputs, options, sanitize)
    if robust:
        from .robust import report_dict, report_text

        _print_learned(model, output, False if as_json else as_json, compact, quiet=as_json)
        if as_json:
            emit_json({"model": json.loads(model.to_json()), "report": report_dict(model)})
        else:
            click.echo(report_text(model).rstrip("\n"), err=True)
        return
    _print_learned(model, output, as_json, compact)


def _demo_format(path: str) -> str:
    """The format ``--format auto`` reads `path` in: a domain for .yaml/.yml."""
    from .readers import guess_format

    if path.lower().endswith((".yaml", ".yml")):
        return "domain"
    return guess_format(path)


def _domain_records(path: str) -> list[Any]:
    """The demonstrations of a domain file, as records that know their lines."""
    from .readers import DemoRecord

    dom = _load_domain(path)
    if not dom.demonstrations:
        raise UserError(
            f"{'<stdin>' if path == '-' else path}: the domain has no demonstrations to learn from"
        )
    marks = dom._marks
    records = []
    for number, demo in enumerate(dom.demonstrations, 1):
        start = marks.get(("demonstration", number), (1, 1))[0]
        lines = [marks.get(("demonstration", number, p), (start, 1))[0] for p in range(len(demo))]
        records.append(DemoRecord(list(demo), start, lines))
    return records


def _iter_input(path: str, kind: str, progress: Any, options: dict[str, Any]) -> Iterator[Any]:
    """The demo records of one input of ``learn``."""
    from .readers import iter_demos

    if kind == "domain":
        return iter(_domain_records(path))
    return iter_demos(path, format=kind, progress=progress, **options)


def _file_size(path: str, kind: str) -> int | None:
    """Bytes a streaming read of `path` goes through (CSV: two passes), if known."""
    from .readers import is_regular_file

    if kind == "domain" or path.endswith(".gz") or not is_regular_file(path):
        return None
    return os.path.getsize(path) * (2 if kind == "csv" else 1)


def _learn_streaming(
    inputs: Sequence[tuple[str, str]], options: dict[str, Any], sanitize: bool
) -> Any:
    """Learn from every demo of `inputs`, reading the files as learning goes.

    Memory holds the model and the demo being read (see
    :func:`templan.readers.iter_demos`), never the whole log.
    """
    from .learn import learn as learn_model

    sizes = [_file_size(path, kind) for path, kind in inputs]
    total = None if None in sizes else sum(s or 0 for s in sizes)
    # label, record, index of the demo being learned, format of its file
    current: list[Any] = [None, None, -1, None]

    with Progress("learning", total) as bar:
        progress = bar.update if bar.enabled and total is not None else None

        def every_demo() -> Iterator[list[str]]:
            for path, kind in inputs:
                current[0] = "<stdin>" if path == "-" else path
                current[3] = kind
                for record in _iter_input(path, kind, progress, options):
                    current[1] = record
                    current[2] += 1
                    yield record.demo
                    if progress is None:
                        bar.update(1)

        try:
            return learn_model(every_demo())
        except DemoError as err:
            label, record, index, kind = current
            if err.demo is None or record is None or err.demo != index:
                raise
            local = _with_hint(err, 0, sanitize)
            if kind == "text" and _looks_like_a_model(record.demo):
                local = DemoError(
                    "this looks like a model (JSON or bracket notation), not demonstrations: "
                    f"`templan learn` reads demos, one a line; "
                    f"`templan show {'-' if label == '<stdin>' else label}` "
                    "(and count, check, next, ...) reads a model",
                    demo=0,
                )
            raise DemoError(record.source(label).describe(local)) from None


def _looks_like_a_model(demo: Sequence[str]) -> bool:
    """Whether a text file's first demo is rather the start of a model: a JSON model
    file (``{"format": ...``) or bracket notation (``<a {b c}>``) given to ``learn``."""
    return (
        bool(demo)
        and demo[0][:1] in ("<", "{", "[")
        and (
            demo[0].startswith('{"')
            or any(c in "<>{}[]" for c in "".join(demo[1:]))
            or len(demo) == 1
        )
    )


def _learn_robust(
    inputs: Sequence[tuple[str, str]],
    options: dict[str, Any],
    robust: dict[str, Any],
    sanitize: bool,
) -> Any:
    """Robust learning looks at the demos more than once: read them all first."""
    from .learn import learn as learn_model
    from .readers import read_demos

    sources: list[DemoSource] = []
    for path, kind in inputs:
        if kind == "domain":
            records = _domain_records(path)
            sources.append(
                DemoSource(
                    "<stdin>" if path == "-" else path,
                    [r.demo for r in records],
                    [r.line for r in records],
                    [r.event_lines for r in records],
                )
            )
            continue
        size = _file_size(path, "text")
        label = "<stdin>" if path == "-" else path
        with Progress(f"reading {label}", size, enabled=size is not None) as bar:
            progress = bar.update if bar.enabled else None
            sources.append(read_demos(path, format=kind, progress=progress, **options))
    try:
        return learn_model([d for source in sources for d in source.demos], **robust)
    except DemoError as err:
        raise DemoError(_locate(err, sources, sanitize)) from None


def _print_learned(
    model: Any, output: str | None, as_json: bool, compact: bool, *, quiet: bool = False
) -> None:
    data = model.to_json(ensure_ascii=False) + "\n"
    if output is not None and output != "-":
        _write_atomic(output, data)
    if quiet:
        return
    if as_json or output == "-":
        click.echo(data, nl=False)
    else:
        click.echo(model.notation(compact=compact))


def _learn_on_dask(
    demos: Sequence[str],
    fmt: str,
    compact: bool,
    case: str | None,
    activity: str | None,
    timestamp: str | None,
    delimiter: str | None,
    sanitize: bool,
    scheduler: str | None,
    partitions: int | None,
) -> Any:
    """``learn --engine dask``: read and summarise the log files on Dask."""
    from .readers import ACTIVITY, CASE, TIMESTAMP

    if "-" in demos:
        raise click.UsageError("--engine dask reads files, not standard input (-)")
    bad = [
        option
        for option, given in (
            ("--compact", compact),
            ("--delimiter", delimiter),
            ("--sanitize", sanitize),
            ("--format xes", fmt == "xes"),
        )
        if given
    ]
    if bad:
        raise click.UsageError(f"{', '.join(bad)} cannot be used with --engine dask")
    from .scale import learn_dask

    try:
        with Busy("learning on Dask"):
            return learn_dask(
                list(demos),
                scheduler=scheduler,
                partitions=partitions,
                case=case or CASE,
                activity=activity or ACTIVITY,
                timestamp=None if timestamp == "" else (timestamp or TIMESTAMP),
            )
    except ImportError as err:
        raise UserError(str(err)) from None


# -- show -----------------------------------------------------------------------------------------
_BOX = "├──│└"


def _tree_nodes(model: Any) -> list[dict[str, Any]]:
    """Preorder list of nodes with depth (the JSON form of ``show``)."""
    out: list[dict[str, Any]] = []
    stack: list[tuple[Any, int]] = [(model.root, 0)]
    while stack:
        node, depth = stack.pop()
        if node.is_leaf:
            out.append({"depth": depth, "kind": "action", "name": node.name})
        else:
            kids = node.children
            out.append(
                {"depth": depth, "kind": node.kind, "size": node.size, "children": len(kids)}
            )
            stack.extend((c, depth + 1) for c in reversed(kids))
    return out


def _can_encode(text: str) -> bool:
    encoding = getattr(_stream("stdout"), "encoding", None) or "utf-8"
    try:
        text.encode(encoding)
    except (UnicodeEncodeError, LookupError):
        return False
    return True


@cli.command()
@model_argument
@compact_option
@json_option
def show(model: str, compact: bool, as_json: bool) -> None:
    """Print MODEL as an indented tree, one group or action a line.

    Groups are spelled out: s-group (in this order), r-group (in this order
    or reversed), u-group (in any order). MODEL may also be a domain file.

    \b
    Examples:
      templan show model.json
      templan show '{<[a b c d] e f g> {h i j <k l>}}'
      templan show tea
    """
    source = open_model(model, compact)
    tem = source.model
    if as_json:
        emit_json(
            {
                "model": tem.notation(compact=compact),
                "actions": list(tem.actions),
                "count": tem.count(),
                "nodes": _tree_nodes(tem),
            }
        )
        return
    click.echo(tem.to_tree_text(ascii=not _can_encode(_BOX)), nl=False)


# -- check ----------------------------------------------------------------------------------------
def _check_stdin_use(words: tuple[str, ...], model_spec: str) -> None:
    """Refuse ``-`` among plan words, or for both the model and the plans."""
    if "-" in words:
        if len(words) != 1:
            raise click.UsageError("give a plan as words, or - alone to read plans from stdin")
        if model_spec == "-":
            raise click.UsageError("MODEL and the plans cannot both come from stdin (-)")


def _stdin_once(specs: Iterable[str]) -> None:
    """Refuse ``-`` given twice: standard input can be read only once (the second
    read would find it empty and say so, blaming the input)."""
    if list(specs).count("-") > 1:
        raise click.UsageError("standard input (-) can be read only once")


def _check_plans(
    ctx: click.Context,
    judge: Callable[[list[str]], Any],
    words: tuple[str, ...],
    compact: bool,
    as_json: bool,
) -> None:
    """Shared body of ``check`` and ``domain validate``: print verdicts, exit 0 or 1."""
    if "-" in words:
        from .readers import _text_lines

        # Decoded as `learn -` does: bytes that are not UTF-8 are bad input, not actions.
        lines = (text for _, text in _text_lines("-", None))
        plans = list(read_demo_lines(lines, compact=compact, path="<stdin>"))
        if not plans:
            raise UserError("<stdin>: no plans (one plan a line, # comments)")
        results = [(line, judge(plan)) for line, plan in plans]
        if as_json:
            emit_json([{"line": line, **r.to_dict()} for line, r in results])
        else:
            out = []
            for line, r in results:
                if r.ok:
                    out.append(f"<stdin>:{line}: OK")
                else:  # the lines of one plan's verdict, as `check MODEL PLAN` prints them
                    out.extend(f"<stdin>:{line}: {text}" for text in str(r).splitlines())
            _echo_lines(out)
        if not all(r.ok for _, r in results):
            ctx.exit(EXIT_NO)
        return
    result = judge(plan_words(words, compact))
    if as_json:
        emit_json(result.to_dict())
    else:
        click.echo(str(result))
    if not result.ok:
        ctx.exit(EXIT_NO)


@cli.command()
@model_argument
@click.argument("plan", nargs=-1, required=True)
@compact_option
@click.option(
    "--engine",
    type=click.Choice(["local", "dask"]),
    default=None,
    help="Check every trace of the log files (CSV, Parquet, demo text) given after MODEL, "
    "locally or on Dask, instead of one plan.",
)
@click.option(
    "--report",
    "report_path",
    type=OutputFile(allow_dash=True),
    help="Check log files and write the report as JSON to this file (- for stdout).",
)
@click.option(
    "--scheduler",
    metavar="ADDRESS",
    help="With --engine dask: tcp://host:8786, or synchronous, threads, processes.",
)
@click.option("--partitions", type=click.IntRange(min=1), metavar="N", help="With --engine dask.")
@click.option(
    "--examples",
    type=click.IntRange(min=0),
    default=5,
    show_default=True,
    help="With log files: examples kept per kind of violation.",
)
@click.option("--case", metavar="NAME", help="With log files: the case id column.")
@click.option("--activity", metavar="NAME", help="With log files: the action column.")
@click.option("--timestamp", metavar="NAME", help="With log files: the column to order events by.")
@json_option
@click.pass_context
def check(
    ctx: click.Context,
    model: str,
    plan: tuple[str, ...],
    compact: bool,
    engine: str | None,
    report_path: str | None,
    scheduler: str | None,
    partitions: int | None,
    examples: int,
    case: str | None,
    activity: str | None,
    timestamp: str | None,
    as_json: bool,
) -> None:
    """Check a PLAN against MODEL: print OK, or what is wrong and where.

    The plan is given as words, or - reads one plan a line from standard
    input (each verdict then starts with <stdin>:LINE:). Positions are
    0-based. Exit code 0 if every plan is valid, 1 if one is not.

    With --engine or --report, the arguments after MODEL are log files and
    every trace is checked; the report counts the violations by kind and
    keeps the first examples with their trace ids and positions.

    \b
    Examples:
      templan check model.json a b c d
      templan check '<{a b} c>' a,c,b
      templan check model.json - < plans.txt
      templan check --json model.json b a c d
      templan check --engine dask model.json logs/*.parquet --report report.json
    """
    if engine is not None or report_path is not None:
        _check_log_files(
            ctx,
            model,
            plan,
            engine or "local",
            report_path,
            scheduler,
            partitions,
            examples,
            case,
            activity,
            timestamp,
            as_json,
        )
        return
    if scheduler is not None or partitions is not None:
        raise click.UsageError("--scheduler and --partitions go with --engine")
    _check_stdin_use(plan, model)
    source = open_model(model, compact, tem_only=True)
    _check_plans(ctx, source.model.check, plan, compact, as_json)


def _check_log_files(
    ctx: click.Context,
    model: str,
    files: Sequence[str],
    engine: str,
    report_path: str | None,
    scheduler: str | None,
    partitions: int | None,
    examples: int,
    case: str | None,
    activity: str | None,
    timestamp: str | None,
    as_json: bool,
) -> None:
    """``check --engine/--report``: a report over every trace of log files."""
    from .readers import ACTIVITY, CASE, TIMESTAMP
    from .scale import check_log

    if "-" in files:
        raise click.UsageError("log checking reads files, not standard input (-)")
    files = [InputFile(allow_dash=False).convert(path, None, None) for path in files]
    if report_path is not None:
        from ._io import refuse_inputs

        refuse_inputs(report_path, [model, *files], "--report")  # before the long check
    source = open_model(model)
    target = source.domain if source.domain is not None else source.model
    try:
        with Busy("checking the log"):
            report = check_log(
                target,
                list(files),
                engine=engine,
                scheduler=scheduler,
                partitions=partitions,
                examples=examples,
                case=case or CASE,
                activity=activity or ACTIVITY,
                timestamp=None if timestamp == "" else (timestamp or TIMESTAMP),
            )
    except ImportError as err:
        raise UserError(str(err)) from None
    text = json.dumps(report.to_dict(), indent=2, ensure_ascii=False) + "\n"
    if report_path is not None and report_path != "-":
        _write_atomic(report_path, text, [model, *files], "--report")
    if as_json or report_path == "-":
        click.echo(text, nl=False)
    else:
        click.echo(str(report).rstrip("\n"))
    if not report:
        ctx.exit(EXIT_NO)


# -- next -----------------------------------------------------------------------------------------
def _walk(executor: Any, prefix: Sequence[str]) -> Any:
    """Step `executor` through `prefix`; an invalid prefix is a user error."""
    for i, action in enumerate(prefix):
        try:
            executor.step(action)
        except UnknownActionError as err:
            raise UserError(f"prefix, position {i}: {err}") from None
        except PlanError as err:
            raise UserError(f"prefix, {err}") from None
    return executor


def _print_next(executor: Any, as_json: bool, valid: list[str] | None = None) -> None:
    if valid is None:
        valid = list(executor.valid_next())
    if as_json:
        emit_json({"prefix": list(executor.prefix), "next": valid, "done": bool(executor.done)})
        return
    if executor.done:
        note("the plan is complete: nothing comes next")
    _echo_lines(valid)


@cli.command("next")
@model_argument
@click.argument("prefix", nargs=-1)
@compact_option
@json_option
def next_command(model: str, prefix: tuple[str, ...], compact: bool, as_json: bool) -> None:
    """Print the actions that may come next after PREFIX, one a line.

    Exactly the actions after which the plan can still be completed, in
    canonical order. An invalid PREFIX is an error (exit code 2) that says
    where it leaves the model. A complete plan prints nothing.

    \b
    Examples:
      templan next model.json
      templan next model.json b a
      templan next --json '<{a b} c>' b
    """
    source = open_model(model, compact, tem_only=True)
    executor = _walk(source.model.executor(), plan_words(prefix, compact))
    _print_next(executor, as_json)


# -- plans, count, sample, teach ------------------------------------------------------------------
limit_option = click.option(
    "--limit",
    type=click.IntRange(min=0),
    default=None,
    metavar="N",
    help="Print at most N plans.",
)


def _print_plans(
    plans: Iterable[Sequence[str]], compact: bool, as_json: bool, length: int | None
) -> None:
    show_bar = not _stdout_is_terminal()
    with Progress("plans", length, enabled=show_bar) as bar:
        items = bar.iterate(plans)
        if as_json:
            _emit_json_array(list(p) for p in items)
        else:
            _echo_lines(plan_text(p, compact) for p in items)


@cli.command()
@model_argument
@limit_option
@compact_option
@json_option
def plans(model: str, limit: int | None, compact: bool, as_json: bool) -> None:
    """Print every valid plan of MODEL, one a line, each once.

    The first is the canonical order; the order is always the same.

    \b
    Examples:
      templan plans '<{a b} [c d]>'
      templan plans model.json --limit 10
      templan plans --json model.json --limit 2
    """
    import itertools

    source = open_model(model, compact, tem_only=True)
    tem = source.model
    total = tem.count()
    iterator: Iterable[Sequence[str]] = tem.plans()
    if limit is not None and limit < sys.maxsize:  # a larger limit is no limit (islice refuses it)
        iterator = itertools.islice(iterator, limit)
        total = min(total, limit)
    _print_plans(iterator, compact, as_json, total if total < 2**62 else None)


@cli.command()
@model_argument
@compact_option
@json_option
def count(model: str, compact: bool, as_json: bool) -> None:
    """Print the number of valid plans of MODEL (exact).

    \b
    Examples:
      templan count model.json
      templan count '{<[a b c d] e f g> {h i j <k l>}}'
    """
    source = open_model(model, compact, tem_only=True)
    n = source.model.count()
    if as_json:
        emit_json({"count": n})
    else:
        from ._numbers import decimal_text

        click.echo(decimal_text(n))  # exact, past Python's 4,300-digit str() limit


@cli.command()
@model_argument
@draw_options
@compact_option
@json_option
def sample(model: str, number: int, seed: int | None, compact: bool, as_json: bool) -> None:
    """Draw N plans of MODEL uniformly at random.

    The draws are independent, so a plan may come more than once.

    Without --seed every run differs; with it, the same seed gives the same plans.

    \b
    Examples:
      templan sample model.json
      templan sample model.json -n 5 --seed 42
    """
    import random

    source = open_model(model, compact, tem_only=True)
    rng = random.Random(seed)
    tem = source.model
    drawn = (tem.sample(rng) for _ in range(number))  # printed as drawn: | head stops it
    if as_json:
        _emit_json_array(list(p) for p in drawn)
    else:
        _echo_lines(plan_text(p, compact) for p in drawn)


@cli.command()
@model_argument
@click.option(
    "--interactive",
    "ask",
    is_flag=True,
    help="MODEL is a demo file: ask yes/no questions about plans (answers from stdin) "
    "until the model is the task.",
)
@click.option(
    "-o",
    "--save",
    type=OutputFile(),
    help="With --interactive: save the model after every change (JSON if FILE ends in .json, "
    "else notation).",
)
@click.option(
    "--limit", type=click.IntRange(min=0), help="With --interactive: stop after N questions."
)
@budget_options
@compact_option
@json_option
def teach(
    model: str,
    ask: bool,
    save: str | None,
    limit: int | None,
    max_states: int,
    max_seconds: float,
    compact: bool,
    as_json: bool,
) -> None:
    """Print a smallest set of demos that teaches MODEL, or teach one interactively.

    One demo a line. One demo for a single s-group, else two, or three when
    needed; the output is a demo file: `templan learn` of it gives MODEL back.

    For a domain file, every demo is valid in the domain (no precondition
    broken), so `templan teach D | templan domain validate D -` passes; groups
    that no valid demo can show (the preconditions fix their order) are
    listed on stderr, and the demos teach the most specific model with the
    same valid plans. --max-states/--max-seconds bound that search.

    With --interactive, MODEL is a demo file: the learner proposes plans and
    asks whether each is valid. Questions go to stderr, answers are read from
    stdin one a line (y, n, or q to stop; they can be piped), and the final
    model goes to stdout.

    \b
    Examples:
      templan teach model.json
      templan teach '{[a b c] <d e f g> {h <j k> l}}' > demos.txt
      templan teach tea
      templan teach --interactive demos.txt -o model.json
      printf 'y\\nn\\nq\\n' | templan teach --interactive demos.txt
    """
    if ask:
        from ._io import refuse_inputs
        from .active import interactive

        if model == "-":
            raise click.UsageError(
                "with --interactive the answers come from standard input, so the demos "
                "cannot: give the demo file by name"
            )
        path = InputFile(allow_dash=False, kind="demos").convert(model, None, None)
        refuse_inputs(save, [path], "-o")
        result = interactive(
            path,
            input=_stream("stdin"),
            output=_stream("stderr"),
            save=save,
            limit=limit,
            compact=compact,
        )
        if as_json:
            emit_json({"model": result.notation(compact=compact), "n_demos": result.n_demos})
        else:
            click.echo(result.notation(compact=compact))
        return
    if save is not None or limit is not None:
        raise click.UsageError("--save and --limit go with --interactive")
    source = open_model(model, compact)
    if source.domain is not None:
        with _about(model):
            taught = source.domain.teaching_set(**_budget(max_states, max_seconds))
        if as_json:
            emit_json(
                {
                    "demos": [list(d) for d in taught],
                    "model": taught.model.notation(compact=compact),
                    "minimal": taught.minimal,
                    "unshown": [{"group": u.group, "reason": u.reason} for u in taught.unshown],
                }
            )
            return
        for u in taught.unshown:
            note(f"cannot be shown by valid demos: {u}")
        if not taught.minimal:
            note(f"{len(taught)} demos: fewer may exist (not proven minimal)")
        _echo_lines(plan_text(d, compact) for d in taught)
        return
    demos = source.model.teaching_set()
    if as_json:
        emit_json([list(d) for d in demos])
    else:
        _echo_lines(plan_text(d, compact) for d in demos)


# -- draw, explain, diff ---------------------------------------------------------------------------
@cli.command()
@model_argument
@click.option(
    "-o",
    "--output",
    type=OutputFile(),
    metavar="FILE",
    help="Write the drawing there (the suffix picks the format: .svg, .png, .pdf, .dot, .mmd, "
    ".txt).",
)
@click.option(
    "--format",
    "fmt",
    type=click.Choice(["svg", "png", "pdf", "dot", "mermaid", "tree"]),
    default=None,
    help="Output format (default: from the suffix of -o, else svg).",
)
@click.option(
    "--width",
    type=click.FloatRange(min=0),
    default=960,
    show_default=True,
    metavar="PIXELS",
    help="Fit the picture to this width: wider groups wrap onto lines. 0: one row, however wide.",
)
@click.option(
    "--facts",
    is_flag=True,
    help="For a domain: under each action, the facts it needs (needs f), adds (+) and deletes (-).",
)
@click.option(
    "--precedences/--no-precedences",
    default=True,
    show_default=True,
    help="For a domain: draw its after: precedences as arrows.",
)
@click.option(
    "--scale",
    type=click.FloatRange(min=0, min_open=True),
    default=2.0,
    show_default=True,
    help="PNG only: pixels per picture pixel.",
)
@compact_option
@json_option
def draw(
    model: str,
    output: str | None,
    fmt: str | None,
    width: float,
    facts: bool,
    precedences: bool,
    scale: float,
    compact: bool,
    as_json: bool,
) -> None:
    """Draw MODEL as an SVG picture (or PNG, PDF, Graphviz DOT, Mermaid, a text tree).

    Groups are coloured by kind (s, r, u) with a legend; groups too wide for
    --width wrap onto lines read like text. For a domain file, its
    precedences are drawn as arrows, and --facts lists the facts each action
    needs and adds. Without -o the drawing goes to stdout. PNG and PDF need
    pip install "templan[render]".

    \b
    Examples:
      templan draw model.json -o model.svg
      templan draw tea --facts -o tea.png
      templan draw robot_kitting --width 600 -o kitting.pdf
      templan draw '{<[a b c d] e f g> {h i j <k l>}}' --format mermaid
    """
    from ._io import refuse_inputs
    from .draw import BINARY_FORMATS
    from .draw import draw as draw_model

    refuse_inputs(output, [model], "-o")

    source = open_model(model, compact)
    target = source.domain if source.domain is not None else source.model
    chosen = fmt or _format_from_suffix(output) or "svg"
    options: dict[str, Any] = {}
    picture = chosen in ("svg", "png", "pdf")
    if facts and not picture:
        raise click.UsageError(f"--facts goes with svg, png or pdf, not {chosen}")
    if facts and source.domain is None:
        raise UserError(f"{model}: --facts needs a domain file (a model has no facts)")
    if picture:
        options = {"width": width or None, "show_facts": facts, "show_precedences": precedences}
        if chosen == "png":
            options["scale"] = scale
    binary = chosen in BINARY_FORMATS
    if binary and output is None and (as_json or _stream("stdout").isatty()):
        raise click.UsageError(f"{chosen.upper()} is binary: write it to a file with -o FILE")
    try:
        data = draw_model(target, None, format=chosen, **options)
    except (ValueError, ImportError) as err:
        raise UserError(str(err)) from None
    if output is not None:
        if isinstance(data, bytes):
            from ._io import write_bytes

            write_bytes(output, data)  # inputs refused above
        else:
            _write_atomic(output, data or "", [model], "-o")
    if as_json:
        drawing = None if output or isinstance(data, bytes) else data
        emit_json({"format": chosen, "path": output, "drawing": drawing})
    elif output is None:
        if isinstance(data, bytes):
            stdout = _stream("stdout")
            stdout.flush()
            stdout.buffer.write(data)
            stdout.buffer.flush()
        else:
            click.echo(data, nl=False)


def _format_from_suffix(path: str | None) -> str | None:
    if path is None:
        return None
    suffix = os.path.splitext(path)[1].lower()
    formats = {".svg": "svg", ".png": "png", ".pdf": "pdf", ".dot": "dot", ".gv": "dot"}
    formats.update({".mmd": "mermaid", ".mermaid": "mermaid", ".txt": "tree"})
    if suffix not in formats:
        raise UserError(
            f"{path}: cannot tell the format from the suffix {suffix or '(none)'!r} "
            "(use .svg, .png, .pdf, .dot, .gv, .mmd, .mermaid or .txt, or --format)"
        )
    return formats[suffix]


@cli.command()
@model_argument
@compact_option
@json_option
def explain(model: str, compact: bool, as_json: bool) -> None:
    """Explain MODEL in plain English: one line per group, and the number of plans.

    For a domain file, also each precondition and the orders it removes.

    \b
    Examples:
      templan explain model.json
      templan explain tea
    """
    from .explain import explain as explain_model

    source = open_model(model, compact)
    target = source.domain if source.domain is not None else source.model
    text = explain_model(target).rstrip("\n")
    if as_json:
        emit_json(
            {"model": source.model.notation(compact=compact), "explanation": text.splitlines()}
        )
    else:
        click.echo(text)


@cli.command()
@click.argument("before", metavar="A")
@click.argument("after", metavar="B")
@compact_option
@json_option
@click.pass_context
def diff(ctx: click.Context, before: str, after: str, compact: bool, as_json: bool) -> None:
    """Show the groups that appear, disappear or change kind from model A to model B.

    Exit code 0 when the models are equal (same plans), 1 when they differ.
    With --json, "added", "removed" and "changed" list each group's change
    ("added", "removed", "kind" or "order"), its actions, its kind and
    notation in A ("before") and in B ("after"), and the line of text.

    \b
    Examples:
      templan diff before.json after.json
      templan diff '<a b c d>' '<{a b} c d>'
    """
    from .explain import diff as diff_models

    _stdin_once([before, after])
    sources = [open_model(before, compact), open_model(after, compact)]
    domains = [s.label for s in sources if s.domain is not None]
    if domains:  # one note, however many of A and B are domains
        what = f"{domains[0]} is a domain" if len(domains) == 1 else "both are domains"
        note(f"{what}: comparing task models only (preconditions are not compared)")
    result = diff_models(sources[0].model, sources[1].model)
    if as_json:
        emit_json(
            {
                "equal": not result,
                "removed": [_change_json(x, compact) for x in result.removed],
                "added": [_change_json(x, compact) for x in result.added],
                "changed": [_change_json(x, compact) for x in result.changed],
                "text": str(result),
            }
        )
    else:
        click.echo(str(result).rstrip("\n"))
    if result:
        ctx.exit(EXIT_NO)


def _change_json(change: Any, compact: bool) -> dict[str, Any]:
    """A :class:`templan.explain.GroupChange` as JSON: what changed, the group on each side."""

    def side(node: Any) -> dict[str, Any] | None:
        if node is None:
            return None
        return {"kind": node.kind, "notation": node.notation(compact=compact)}

    return {
        "change": change.change,
        "actions": list(change.actions),
        "before": side(change.before),
        "after": side(change.after),
        "message": str(change),
    }


# -- the Chapter 5 experiment ----------------------------------------------------------------------
@cli.command()
@click.option(
    "--target",
    "target_file",
    type=InputFile(allow_dash=False, kind="demos"),
    metavar="FILE",
    help="Demonstrations, one a line, whose model is the target (default: TESTER).",
)
@click.option(
    "--runs",
    type=click.IntRange(min=1),
    default=1000,
    show_default=True,
    metavar="N",
    help="Number of experiments.",
)
@click.option(
    "--seed", type=int, default=0, show_default=True, help="The same seed gives the same counts."
)
@click.option(
    "--protocol",
    type=click.Choice(["lazy", "uniform"]),
    default="lazy",
    show_default=True,
    help="lazy: uniform among the valid next actions at every step (the thesis); "
    "uniform: uniform over all plans.",
)
@click.option(
    "--plot",
    type=OutputFile(),
    metavar="FILE",
    help='Also save a histogram picture (.png, .svg or .pdf; needs pip install "templan[viz]").',
)
@json_option
def experiment(
    target_file: str | None, runs: int, seed: int, protocol: str, plot: str | None, as_json: bool
) -> None:
    """Repeat the thesis' Chapter 5 experiment: how many demos relearn a model.

    Each experiment draws demos from the target (TESTER by default), adds them
    to a new model and stops when that model equals the target. Prints the
    figures beside the thesis' (mean 35.906, std 24.402, median 29, min 6) and
    a text histogram.

    \b
    Examples:
      templan experiment
      templan experiment --runs 100 --seed 1 --protocol uniform
      templan experiment --target demos.txt --plot hist.png --json
    """
    from ._io import refuse_inputs
    from .experiment import command

    refuse_inputs(plot, [target_file], "--plot")
    try:
        text = command(
            target_file=target_file,
            runs=runs,
            seed=seed,
            protocol=protocol,
            plot=plot,
            as_json=as_json,
        )
    except ImportError as err:  # --plot without matplotlib: bad usage, not a bug
        raise UserError(str(err)) from None
    click.echo(text)


# -- the teaching studio --------------------------------------------------------------------------
@cli.command()
@click.argument(
    "source", required=False, metavar="[DOMAIN.yaml | DEMOS]", type=InputFile(allow_dash=False)
)
@click.option(
    "--host",
    default="127.0.0.1",
    show_default=True,
    help="Interface to listen on. Anything but loopback lets other machines in (no login).",
)
@click.option(
    "--allow-host",
    "allow_hosts",
    multiple=True,
    metavar="NAME",
    help="Also answer requests for this host name (repeatable); loopback names, the "
    "--host address and the address reached are always allowed.",
)
@click.option(
    "--port",
    default=8765,
    show_default=True,
    type=click.IntRange(0, 65535),
    help="TCP port; 0 picks a free one.",
)
@click.option("--open", "open_browser", is_flag=True, help="Also open the page in a web browser.")
@click.option(
    "--save",
    "save",
    metavar="FILE",
    type=OutputFile(),
    help="Session file: read back on start, rewritten after every change "
    "[default: SOURCE's name with .studio.json, next to it].",
)
@click.option("--no-save", is_flag=True, help="Write no session file (the work is lost on exit).")
@json_option
def studio(
    source: str | None,
    host: str,
    allow_hosts: tuple[str, ...],
    port: int,
    open_browser: bool,
    save: str | None,
    no_save: bool,
    as_json: bool,
) -> None:
    """Teach a task in a web page: record demos, watch the model, check plans.

    Starts a local web server, prints its URL and serves until Ctrl+C. It
    listens on this machine only unless --host says otherwise. SOURCE is a
    domain file (.yaml, .yml) or a demos file (text, CSV or XES), read once
    and never written, or a shipped example's name (templan examples);
    without it, the page asks for the action names.
    The session (demos and answers) is saved after every change to a file
    next to SOURCE (domain.yaml: domain.studio.json) or to --save FILE,
    and read back when the studio starts again.
    With --json the URL is printed as a JSON object. Needs the studio extra:
    pip install "templan[studio]".

    \b
    Examples:
      templan studio tea
      templan studio demos.txt --port 0 --open
      templan studio --save kitchen.studio.json
    """
    from .studio import default_path, host_names, require_extra, serve

    try:
        require_extra()
    except ImportError as err:
        raise UserError(str(err)) from None
    try:
        host_names(host, allow_hosts)
    except ValueError as err:
        raise click.BadParameter(str(err), param_hint="'--allow-host'") from None
    if save is not None and no_save:
        raise click.UsageError("give --save FILE or --no-save, not both")
    session: str | None = save
    if save is None and not no_save and source is not None:
        session = str(default_path(source))

    def echo(line: str) -> None:
        if as_json and "http://" in line:
            url = line[line.index("http://") :].split()[0]
            emit_json({"url": url})
        elif not as_json:
            click.echo(line)

    serve(
        source,
        host=host,
        port=port,
        open_browser=open_browser,
        save=session,
        allow_hosts=allow_hosts,
        echo=echo,
        warn=lambda line: click.echo(line, err=True),
    )


# -- examples -------------------------------------------------------------------------------------
@cli.command("examples")
@click.argument("names", nargs=-1, metavar="[NAME]...")
@click.option(
    "--copy",
    "directory",
    metavar="DIR",
    help="Copy the examples (all, or those named) into DIR, to read and edit them.",
)
@click.option("--force", is_flag=True, help="With --copy: overwrite files that exist.")
@json_option
def examples_command(
    names: tuple[str, ...], directory: str | None, force: bool, as_json: bool
) -> None:
    """List the example domains and demo files shipped with templan, or copy them out.

    Every command takes an example's name where it reads a file: a domain's
    name as DOMAIN or MODEL, any example's as DEMOS (a file or folder of
    that name in the current directory wins). With --copy, a domain becomes
    DIR/NAME/domain.yaml (and its README), a demo file DIR/NAME_demos.txt;
    the files written are printed, one a line.

    \b
    Examples:
      templan examples
      templan examples tea --json
      templan examples --copy my-examples
      templan domain count tea
      templan learn series1
    """
    from .examples import copy_examples, example_path, list_examples

    for name in names:
        example_path(name)  # an unknown name is an error, before anything is written
    if directory is not None:
        if not directory:  # '' would copy into the current folder
            raise UserError("--copy '': the folder name is empty (--copy . copies here)")
        if os.path.exists(directory) and not os.path.isdir(directory):
            raise UserError(f"{directory}: is a file, not a folder (give --copy a folder)")
        written = copy_examples(directory, names or None, overwrite=force)
        if as_json:
            emit_json([str(p) for p in written])
        else:
            _echo_lines(str(p) for p in written)
        return
    chosen = [e for e in list_examples() if not names or e.name in names]
    if as_json:
        emit_json(
            [
                {"name": e.name, "kind": e.kind, "path": str(e.path), "description": e.description}
                for e in chosen
            ]
        )
        return
    width = max(len(e.name) for e in chosen)
    _echo_lines(f"{e.name:<{width}}  {e.kind:<6}  {e.description}" for e in chosen)


# -- domain ---------------------------------------------------------------------------------------
@cli.group("domain", cls=TemplanGroup, context_settings=_CONTEXT)
def domain() -> None:
    """Plan with a domain: a task model plus action preconditions (YAML).

    A plan is valid in a domain when the model accepts it and every
    action's preconditions hold when it runs.

    \b
    Examples:
      templan domain lint tea
      templan domain count tea
      templan domain next tea fill_kettle
      templan domain validate tea - < plans.txt
    """


def _load_domain(spec: str) -> Any:
    """Load a domain file, or a domain from stdin with ``-``."""
    from .domain import load_domain

    if spec == "-":
        import io

        from .readers import _read_all

        stream = io.StringIO(_read_all("-"))
        stream.name = "<stdin>"
        return load_domain(stream)
    return load_domain(spec)


domain_argument = click.argument("domain_file", metavar="DOMAIN")


@contextlib.contextmanager
def _about(path: str) -> Iterator[None]:
    """Name the domain file `path` in an error about the domain as a whole.

    "The domain has no valid plan" and a budget that ran out come from the
    library without a file; errors with a place of their own (a DomainError,
    a PlanError) pass through.
    """
    try:
        yield
    except BudgetExceededError as err:  # "count stopped after ...": which domain's count
        raise UserError(f"{path}: {err.with_hint(_budget_hint(err))}") from None
    except TemplanError as err:
        if type(err) is not TemplanError:
            raise
        raise UserError(f"{path}: {err}") from None


@domain.command("validate")
@domain_argument
@click.argument("plan", nargs=-1, required=True)
@json_option
@click.pass_context
def domain_validate(
    ctx: click.Context, domain_file: str, plan: tuple[str, ...], as_json: bool
) -> None:
    """Check a PLAN against DOMAIN: its model and every precondition.

    Prints OK, or each problem with its position and reason; - reads one
    plan a line from standard input. Exit code 0 valid, 1 invalid.

    \b
    Examples:
      templan domain validate domain.yaml pickup_cup place_cup pour_water
      templan domain validate --json domain.yaml - < plans.txt
    """
    _check_stdin_use(plan, domain_file)
    dom = _load_domain(domain_file)
    _check_plans(ctx, dom.validate, plan, False, as_json)


@domain.command("plans")
@domain_argument
@limit_option
@budget_options
@json_option
def domain_plans(
    domain_file: str, limit: int | None, max_states: int, max_seconds: float, as_json: bool
) -> None:
    """Print every plan valid in DOMAIN, one a line, each once.

    Plans stream as they are found (depth first, in canonical order); the
    budget bounds the search for the whole listing.

    \b
    Examples:
      templan domain plans domain.yaml --limit 20
      templan domain plans --json domain.yaml
    """
    dom = _load_domain(domain_file)
    with _about(domain_file):
        plans = dom.plans(limit=limit, **_budget(max_states, max_seconds))
        _print_plans(plans, False, as_json, limit)


@domain.command("count")
@click.argument("domain_files", nargs=-1, required=True, metavar="DOMAIN...")
@budget_options
@json_option
def domain_count(
    domain_files: tuple[str, ...], max_states: int, max_seconds: float, as_json: bool
) -> None:
    """Print the number of plans valid in DOMAIN (exact).

    With several files, one line each: FILE: COUNT.  When the budget runs
    out, the error says how far the count got and gives a proven lower
    bound (exit code 2).

    \b
    Examples:
      templan domain count tea
      templan domain count tea pcr_setup robot_kitting
      templan domain count --max-seconds 5 robot_kitting
    """
    _stdin_once(domain_files)
    results = []
    for path in domain_files:
        dom = _load_domain(path)
        with _about(path), Busy(f"counting the plans of {path}"):
            n = dom.count(**_budget(max_states, max_seconds))
        results.append((path, n))
    from ._numbers import decimal_text

    if as_json:
        if len(results) == 1:
            emit_json({"count": results[0][1]})
        else:
            emit_json([{"path": path, "count": n} for path, n in results])
    elif len(results) == 1:
        click.echo(decimal_text(results[0][1]))  # exact, past Python's 4,300-digit str() limit
    else:
        _echo_lines(f"{path}: {decimal_text(n)}" for path, n in results)


@domain.command("sample")
@domain_argument
@draw_options
@budget_options
@json_option
def domain_sample(
    domain_file: str,
    number: int,
    seed: int | None,
    max_states: int,
    max_seconds: float,
    as_json: bool,
) -> None:
    """Draw N plans valid in DOMAIN, uniformly at random, one a line.

    Every valid plan is equally likely; draws are independent, so a plan
    may come more than once.  Plans stream as they are drawn (the first
    line comes at once, and `| head` stops the draw).

    \b
    Examples:
      templan domain sample tea
      templan domain sample tea -n 5 --seed 42
    """
    import random

    dom = _load_domain(domain_file)
    rng = random.Random(seed)
    budget = _budget(max_states, max_seconds)
    drawn = (dom.sample(rng, **budget) for _ in range(number))
    with _about(domain_file):
        if as_json:
            _emit_json_array(list(p) for p in drawn)
        else:
            _echo_lines(" ".join(p) for p in drawn)


@domain.command("best")
@domain_argument
@click.option(
    "-k",
    "number",
    type=click.IntRange(min=0),
    default=1,
    show_default=True,
    metavar="K",
    help="How many plans: the K cheapest.",
)
@budget_options
@json_option
def domain_best(
    domain_file: str, number: int, max_states: int, max_seconds: float, as_json: bool
) -> None:
    """Print the K cheapest plans valid in DOMAIN, cheapest first: COST, a tab, the plan.

    A plan costs its actions' `cost:`, the travel between their `location:`s
    (`distances:`, from `start:`), and `transitions:` between actions that
    directly follow each other. Exact; plans of equal cost in lexicographic
    order of the model's actions.

    \b
    Examples:
      templan domain best warehouse_picking
      templan domain best warehouse_picking -k 5 --json
    """
    dom = _load_domain(domain_file)
    with _about(domain_file):
        found = dom.best_plans(number, **_budget(max_states, max_seconds))
    if as_json:
        emit_json([{"cost": cost, "plan": list(plan)} for cost, plan in found])
    else:
        from ._numbers import decimal_text

        def shown(cost: float) -> str:
            return decimal_text(cost) if isinstance(cost, int) else repr(cost)

        _echo_lines(f"{shown(cost)}\t{' '.join(plan)}" for cost, plan in found)


@domain.command("next")
@domain_argument
@click.argument("prefix", nargs=-1)
@budget_options
@json_option
def domain_next(
    domain_file: str, prefix: tuple[str, ...], max_states: int, max_seconds: float, as_json: bool
) -> None:
    """Print the actions that may come next in DOMAIN after PREFIX.

    Never an action that leads to a dead end: after each one printed, the
    plan can still be completed with every precondition met.

    \b
    Examples:
      templan domain next domain.yaml
      templan domain next domain.yaml pickup_cup
    """
    dom = _load_domain(domain_file)
    with _about(domain_file):
        planner = _walk(dom.planner(**_budget(max_states, max_seconds)), plan_words(prefix))
        valid = list(planner.valid_next())
    if not valid and not planner.done:
        # only with no prefix: a prefix into a dead end is refused by the walk
        raise UserError(
            f"{domain_file}: the domain has no valid plan, so no action can come next"
            " (see templan domain lint)"
        )
    _print_next(planner, as_json, valid)


def _diagnostic(path: str, diag: Any) -> dict[str, Any]:
    """A :class:`templan.domain.Diagnostic` as a JSON-ready dict."""
    return {
        "path": diag.path or path,
        "line": diag.line,
        "column": diag.column,
        "severity": diag.severity,
        "kind": diag.kind,
        "message": diag.message,
        "actions": list(diag.actions),
        "group": diag.group,
    }


def _diagnostic_text(entry: dict[str, Any]) -> str:
    where = entry["path"] if entry["line"] is None else f"{entry['path']}:{entry['line']}"
    return f"{where}: {entry['severity']}: {entry['message']}"


@domain.command("lint")
@click.argument("domain_files", nargs=-1, required=True, metavar="DOMAIN...")
@json_option
@click.pass_context
def domain_lint(ctx: click.Context, domain_files: tuple[str, ...], as_json: bool) -> None:
    """Report problems in domain files, one a line as FILE:LINE: SEVERITY: MESSAGE.

    Finds precedence cycles, preconditions that contradict the model,
    actions that can never run, facts required but never produced,
    demonstrations that break a precondition, redundant precedences and
    domains with no valid plan. Severity is error, warning or info. Exit
    code 0 if nothing worse than info is found, 1 if an error or warning
    is, 2 if a file cannot be read (its problems are listed as errors).

    \b
    Examples:
      templan domain lint tea pcr_setup robot_kitting
      templan domain lint --json domain.yaml
    """
    from .errors import DomainError

    _stdin_once(domain_files)
    entries: list[dict[str, Any]] = []
    unreadable = False
    for path in domain_files:
        try:
            dom = _load_domain(path)
        except DomainError as err:
            unreadable = True
            for problem in err.problems or [err]:
                entries.append(
                    {
                        "path": problem.path or path,
                        "line": problem.line,
                        "column": problem.column,
                        "severity": "error",
                        "kind": "unreadable",
                        "message": problem.reason,
                        "actions": [problem.action] if problem.action else [],
                        "group": None,
                    }
                )
            continue
        entries.extend(_diagnostic(path, d) for d in dom.diagnose())
    if as_json:
        emit_json(entries)
    else:
        _echo_lines(_diagnostic_text(e) for e in entries)
    if unreadable:
        ctx.exit(EXIT_CANNOT)
    if any(e["severity"] in ("error", "warning") for e in entries):
        ctx.exit(EXIT_NO)


# -- entry point ----------------------------------------------------------------------------------
def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code (the console script's entry point).

    Examples
    --------
    >>> main(["count", "<{a b} c>"])
    2
    0
    """
    try:
        code = cli.main(
            args=list(argv) if argv is not None else None,
            prog_name="templan",
            standalone_mode=False,
        )
        sys.stdout.flush()
    except click.exceptions.ClickException as err:
        err.show()
        return err.exit_code
    except click.exceptions.Abort:
        click.echo("templan: interrupted", err=True)
        return 130
    except BrokenPipeError:
        _silence_stdout()
        return EXIT_PIPE
    return code if isinstance(code, int) else EXIT_OK


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
