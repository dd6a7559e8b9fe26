"""The teaching studio: a local web page to teach a task by demonstration.

Click action cards to record demonstrations, watch the learned model being
redrawn (what changed highlighted), let the page guide you through the
valid next actions, check a plan and see its first violation, answer the
learner's questions, and download the model or a domain file.

>>> from templan.studio import Studio
>>> studio = Studio(actions=["boil", "cup", "pour"])
>>> _ = studio.add_demo(["boil", "cup", "pour"])
>>> _ = studio.add_demo(["cup", "boil", "pour"])
>>> print(studio.model)
<{boil cup} pour>

The web server needs the ``studio`` extra (``pip install "templan[studio]"``,
for Starlette and uvicorn); :class:`Studio` itself does not.
``docs/studio.md`` is the user guide and documents the JSON API.
"""

from __future__ import annotations

import contextlib
import ipaddress
import os
import signal
import socket
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING, Any

from .session import SessionError, default_path
from .state import DOMAIN_SUFFIXES, DuplicateDemoError, StaleError, StateError, Studio

if TYPE_CHECKING:  # pragma: no cover
    from starlette.applications import Starlette

    from ..model import TEM

__all__ = [
    "Studio",
    "StateError",
    "StaleError",
    "DuplicateDemoError",
    "SessionError",
    "default_path",
    "create_app",
    "serve",
    "running",
    "Running",
    "is_loopback",
    "host_names",
    "require_extra",
    "DEFAULT_HOST",
    "DEFAULT_PORT",
    "DOMAIN_SUFFIXES",
]

#: The interface the studio listens on unless told otherwise: this machine only.
DEFAULT_HOST = "127.0.0.1"
#: The default port of ``templan studio``.
DEFAULT_PORT = 8765

_EXTRA_HINT = 'the teaching studio needs Starlette and uvicorn: pip install "templan[studio]"'


def require_extra() -> None:
    """Check that the ``studio`` extra (Starlette and uvicorn) is installed.

    Raises
    ------
    ImportError
        If it is not; the message says ``pip install "templan[studio]"``.
    """
    _app_module()
    _uvicorn()


def _app_module() -> Any:
    try:
        from . import app
    except ImportError as err:
        raise ImportError(_EXTRA_HINT) from err
    return app


def _uvicorn() -> Any:
    try:
        import uvicorn
    except ImportError as err:
        raise ImportError(_EXTRA_HINT) from err
    return uvicorn


def create_app(
    source: str | os.PathLike[str] | Studio | None = None,
    *,
    actions: Sequence[str] | None = None,
    model: TEM | None = None,
    save: str | os.PathLike[str] | None = None,
    max_body: int | None = None,
    allowed_hosts: Sequence[str] | None = ("127.0.0.1", "localhost", "::1"),
) -> Starlette:
    """Build the studio's web app (an ASGI app, for uvicorn or any ASGI server).

    Parameters
    ----------
    source : str, path-like or Studio, optional
        A domain file (``.yaml``/``.yml``) or a demonstrations file (text,
        CSV or XES), read now and never written; or a :class:`Studio` to
        serve.  Without one, the page first asks for the action names.
    actions : sequence of str, optional
        The actions of a new task (instead of `source`).
    model : TEM, optional
        A model to start from (instead of `source`); demos generalise it.
    save : str or path-like, optional
        A session file, read back if it exists and rewritten after every
        change (see :class:`Studio`); None writes nothing.
    max_body : int, optional
        Largest request body in bytes (default :data:`templan.studio.app.MAX_BODY`,
        1 MiB); larger ones get status 413.
    allowed_hosts : sequence of str or None
        Host names the ``Host`` header may give (default: the loopback
        names; :func:`host_names` gives the list for an interface), against
        DNS rebinding; an IP address is also accepted when it is the one the
        connection arrived at.  None accepts any name (only behind a proxy
        that checks ``Host`` itself).

    Returns
    -------
    starlette.applications.Starlette
        The app; its :class:`Studio` is ``app.state.studio``.

    Raises
    ------
    ImportError
        If Starlette is not installed (the message names the extra).
    DomainError, DemoError, OSError
        If the source file cannot be read or is malformed.
    SessionError
        If the session file is not a session of this task.

    Examples
    --------
    >>> from starlette.testclient import TestClient
    >>> from templan.studio import create_app
    >>> app = create_app(actions=["a", "b", "c"])
    >>> with TestClient(app, base_url="http://127.0.0.1") as client:
    ...     reply = client.post("/api/demos", json={"demo": ["b", "a", "c"]})
    ...     reply.json()["state"]["model"]["notation"]
    '<b a c>'
    """
    module = _app_module()
    options: dict[str, Any] = {
        "actions": actions,
        "model": model,
        "save": save,
        "allowed_hosts": allowed_hosts,
    }
    if max_body is not None:
        options["max_body"] = max_body
    return module.create_app(source, **options)  # type: ignore[no-any-return]


def is_loopback(host: str) -> bool:
    """Does `host` name this machine only (``127.0.0.1``, ``::1``, ``localhost``)?

    Examples
    --------
    >>> is_loopback("127.0.0.1"), is_loopback("localhost"), is_loopback("0.0.0.0")
    (True, True, False)
    """
    name = host.strip("[]").lower()
    if name == "localhost":
        return True
    try:
        return ipaddress.ip_address(name).is_loopback
    except ValueError:
        return False


_LOCAL_NAMES = ("127.0.0.1", "localhost", "::1")
_HOST_CHARS = frozenset("abcdefghijklmnopqrstuvwxyz0123456789.-_:")


def _is_wildcard(host: str) -> bool:
    """Does `host` mean every interface (``0.0.0.0``, ``::``, empty)?"""
    name = host.strip("[]")
    if not name:
        return True
    try:
        return ipaddress.ip_address(name).is_unspecified
    except ValueError:
        return False


def host_names(host: str = DEFAULT_HOST, extra: Sequence[str] = ()) -> tuple[str, ...]:
    """The host names a studio listening on `host` answers to.

    Always the loopback names, plus `host` itself, plus `extra`; for every
    interface (``0.0.0.0``, ``::``) also this machine's host name and fully
    qualified name.  Whatever the interface, a request naming another host
    is refused, which defeats DNS rebinding (a web page that renames its
    own server to this machine's address).  An IP address the studio is
    reached at is accepted too (see :func:`create_app`).

    Parameters
    ----------
    host : str
        The interface listened on.
    extra : sequence of str
        More names to accept (``--allow-host``), e.g. a name in
        ``/etc/hosts`` or a proxy's.

    Returns
    -------
    tuple of str
        Lower-case names, each once, without brackets.

    Raises
    ------
    ValueError
        If a name in `extra` is empty or not a host name (it has a scheme,
        a path, a space...).

    Examples
    --------
    >>> host_names("127.0.0.2")
    ('127.0.0.1', 'localhost', '::1', '127.0.0.2')
    >>> host_names(extra=["Studio.Lab"])
    ('127.0.0.1', 'localhost', '::1', 'studio.lab')
    """
    names = list(_LOCAL_NAMES)
    found: list[str] = []
    if _is_wildcard(host):
        for name in (socket.gethostname(), socket.getfqdn()):
            if name:
                found.append(name.lower())
    else:
        found.append(host.strip("[]").lower())
    for raw in extra:
        name = raw.strip().lower()
        if name.startswith("[") and name.endswith("]"):
            name = name[1:-1]
        if not name or not set(name) <= _HOST_CHARS:
            raise ValueError(
                f"not a host name: {raw!r} (give a name or an address, such as "
                "studio.lab or 192.168.1.20, without http:// or a port)"
            )
        found.append(name)
    for name in found:
        if name not in names:
            names.append(name)
    return tuple(names)


def _bind(host: str, port: int) -> socket.socket:
    """A listening TCP socket on `host`:`port` (port 0: a free one)."""
    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise ValueError(f"port must be an int from 0 to 65535, not {port!r}")
    infos = socket.getaddrinfo(
        host.strip("[]"), port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE
    )
    family, kind, proto, _, address = infos[0]
    sock = socket.socket(family, kind, proto)
    try:
        if os.name != "nt":
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind(address)
        sock.listen(128)
    except BaseException:
        sock.close()
        raise
    sock.set_inheritable(True)
    return sock


def _url(host: str, port: int) -> str:
    name = host.strip("[]")
    if _is_wildcard(name):  # every interface: this machine's own address works
        name = "::1" if ":" in name else "127.0.0.1"
    if ":" in name:
        name = f"[{name}]"
    return f"http://{name}:{port}/"


#: Seconds the server waits for requests still being answered when it stops.
_SHUTDOWN_SECONDS = 0.2


def _server(app: Any) -> Any:
    uvicorn = _uvicorn()
    config = uvicorn.Config(
        app,
        log_level="warning",
        access_log=False,
        lifespan="off",
        # Ctrl+C: requests still running are dropped after this (their searches
        # run in daemon threads, which never keep the process alive)
        timeout_graceful_shutdown=_SHUTDOWN_SECONDS,
    )
    return uvicorn.Server(config)


def serve(
    source: str | os.PathLike[str] | None = None,
    *,
    host: str = DEFAULT_HOST,
    port: int = DEFAULT_PORT,
    open_browser: bool = False,
    save: str | os.PathLike[str] | None = None,
    max_body: int | None = None,
    allow_hosts: Sequence[str] = (),
    echo: Callable[[str], None] | None = None,
    warn: Callable[[str], None] | None = None,
) -> None:
    """Run the studio until interrupted (what ``templan studio`` calls).

    The file is read first, then the port is bound, then the URL is
    printed, so a bad file or a busy port fails before anything listens.

    Parameters
    ----------
    source : str or path-like, optional
        A domain file or a demonstrations file (see :func:`create_app`).
    host : str
        Interface to listen on: ``127.0.0.1`` (this machine only) unless
        you say otherwise.  For any address that is not loopback `warn`
        says that anyone who can reach it can see and change the recorded
        demonstrations.  Requests must name one of :func:`host_names`
        (or the address they arrived at) in every case.
    port : int
        TCP port; 0 picks a free one.
    open_browser : bool
        Also open the page in the default web browser.
    save : str or path-like, optional
        The session file (``templan studio`` passes ``--save FILE``, or by
        default :func:`default_path` of the source): read back now if it
        exists, rewritten after every change.  None writes nothing.
    max_body : int, optional
        Largest request body in bytes.
    allow_hosts : sequence of str
        More host names to answer to (see :func:`host_names`).
    echo, warn : callable, optional
        Where the URL line and warnings go (default: stdout and stderr).

    Raises
    ------
    ImportError
        Without the ``studio`` extra.
    DomainError, DemoError, OSError
        For a bad source file; ``OSError`` also when the port is taken.
    SessionError
        For a session file that is not a session of this task, or that
        cannot be written where it is.
    ValueError
        For a bad port or a bad name in `allow_hosts`.
    """
    echo = echo or (lambda line: print(line, flush=True))
    warn = warn or (lambda line: print(line, file=sys.stderr, flush=True))
    names = host_names(host, allow_hosts)
    app = create_app(source, save=save, max_body=max_body, allowed_hosts=names)
    studio: Studio = app.state.studio
    server = _server(app)
    sock = _bind(host, port)
    bound = sock.getsockname()[1]
    url = _url(host, bound)
    echo(f"templan studio: {url}  (press Ctrl+C to stop)")
    restored = studio.restored
    if save is None:
        warn("templan studio: the session is not saved to a file (give --save FILE to keep it)")
    elif restored is not None:
        answers = f" and {restored['answers']} answers" if restored["answers"] else ""
        echo(
            f"templan studio: restored {restored['demos']} demonstrations{answers} "
            f"from {os.fspath(save)}; saving there"
        )
        if restored["dropped"]:
            warn(
                f"templan studio: {restored['dropped']} answers of {os.fspath(save)} did not "
                "fit the learner's questions any more; it asks again"
            )
    else:
        echo(f"templan studio: saving the session to {os.fspath(save)}")
    if not is_loopback(host):
        where = f"all interfaces ({host or '0.0.0.0'})" if _is_wildcard(host) else host
        warn(
            f"templan studio: listening on {where}: anyone who can reach this machine "
            "can see the recorded demonstrations and change them (there is no login). "
            f"It answers to {', '.join(names)} and the address it is reached at; "
            "add names with --allow-host."
        )
    if open_browser:
        import webbrowser

        webbrowser.open(url)
    try:
        _run_until_interrupted(server, sock)
    finally:
        sock.close()
        studio.close()


def _run_until_interrupted(server: Any, sock: socket.socket) -> None:
    """``server.run()``, with Ctrl+C held back until the event loop handles it.

    Ctrl+C just after the URL is printed could come while ``asyncio.run`` was
    still setting up: uvicorn's ``Server.serve()`` coroutine was dropped
    unawaited, or its task destroyed while pending, and Python printed a
    warning about it (3 times in 10 tries).  SIGINT is blocked from here until
    the coroutine runs, by which time ``asyncio.run`` handles it (it cancels
    the task and raises KeyboardInterrupt); a Ctrl+C in between is delivered
    then.  (Where signals cannot be blocked, as on Windows, the server just runs.)
    """
    block = getattr(signal, "pthread_sigmask", None)
    serve = getattr(server, "serve", None)
    if block is None or serve is None or threading.current_thread() is not threading.main_thread():
        server.run(sockets=[sock])
        return

    async def serve_unblocked(sockets: Any = None) -> None:
        block(signal.SIG_UNBLOCK, {signal.SIGINT})
        await serve(sockets=sockets)

    server.serve = serve_unblocked  # what server.run() awaits, on any uvicorn version
    previous = block(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        server.run(sockets=[sock])
    finally:
        block(signal.SIG_SETMASK, previous)


class Running:
    """A studio served in a background thread; see :func:`running`.

    Attributes
    ----------
    url : str
        The page's address, ``http://127.0.0.1:PORT/``.
    app : starlette.applications.Starlette
        The app; ``app.state.studio`` is its :class:`Studio`.
    """

    def __init__(self, app: Any, host: str, port: int, timeout: float = 10.0):
        self.app = app
        self._server = _server(app)
        self._sock = _bind(host, port)
        self.url = _url(host, self._sock.getsockname()[1])
        self._thread = threading.Thread(
            target=self._server.run, kwargs={"sockets": [self._sock]}, daemon=True
        )
        self._thread.start()
        deadline = time.monotonic() + timeout
        while not self._server.started:
            if not self._thread.is_alive() or time.monotonic() > deadline:
                self.stop()
                raise RuntimeError("the studio server did not start")
            time.sleep(0.01)

    @property
    def studio(self) -> Studio:
        """The :class:`Studio` being served."""
        return self.app.state.studio  # type: ignore[no-any-return]

    def stop(self) -> None:
        """Stop the server and wait for its thread (at most 10 seconds)."""
        self._server.should_exit = True
        self._thread.join(10)
        self._sock.close()
        self.studio.close()


@contextlib.contextmanager
def running(
    source: str | os.PathLike[str] | Studio | None = None,
    *,
    actions: Sequence[str] | None = None,
    model: TEM | None = None,
    host: str = DEFAULT_HOST,
    port: int = 0,
    allow_hosts: Sequence[str] = (),
    save: str | os.PathLike[str] | None = None,
) -> Iterator[Running]:
    """Serve a studio in a background thread while the ``with`` block runs.

    For notebooks and tests: the server listens on `host` (this machine
    only by default) at a free port unless `port` is given.  `source`,
    `actions`, `model` and `save` are as for :func:`create_app`,
    `allow_hosts` as for :func:`serve`.

    Yields
    ------
    Running
        With the page's ``url`` and the ``studio``.

    Examples
    --------
    >>> import json, urllib.request
    >>> from templan.studio import running
    >>> direct = urllib.request.build_opener(urllib.request.ProxyHandler({}))  # no proxy
    >>> with running(actions=["a", "b"]) as server:
    ...     with direct.open(server.url + "api/state") as reply:
    ...         [a["name"] for a in json.load(reply)["actions"]]
    ['a', 'b']
    """
    app = create_app(
        source, actions=actions, model=model, save=save, allowed_hosts=host_names(host, allow_hosts)
    )
    server = Running(app, host, port)
    try:
        yield server
    finally:
        server.stop()
