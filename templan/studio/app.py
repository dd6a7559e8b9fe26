"""The studio's web server: a Starlette app with a small JSON API.

The page (``static/index.html`` with plain JavaScript and CSS, no build
step) talks to the API below; ``docs/studio.md`` documents every endpoint.
All state lives in one :class:`~templan.studio.state.Studio` kept on the
app (``app.state.studio``), none in module globals.

Safety
------
* Only the file the studio was started from is read (once); nothing is
  written.  Downloads are built in memory.
* Request bodies are JSON objects of at most `max_body` bytes (413
  otherwise), sent as ``application/json`` (415 otherwise, which also
  stops other web sites from posting forms to the studio); every key is
  checked (400 with the key's name).  No code is evaluated: bodies are
  read with :func:`json.loads` and domain files with the safe YAML loader.
* Bad input gets the core's own error message as JSON: a
  :class:`~templan.errors.TemplanError` is a 422, a request that does not
  fit the state a 409 (also a change made on an older version of the
  state, :class:`~templan.studio.state.StaleError`), a search that runs
  out of its budget a 503; anything unexpected is a JSON 500, never a page
  of text.
* The event loop never waits on a search: every request is worked on in a
  daemon thread of its own, and searches have budgets, so other requests
  are answered meanwhile and Ctrl+C stops the server at once.
* The ``Host`` header must name one of the allowed hosts (the loopback
  names and the interface listened on, plus any added), or be the address
  the connection arrived at: against DNS rebinding, in every mode.
* A request that changes anything (any method but GET and HEAD) must come
  from the studio's own page: a browser's ``Origin`` must be the studio's
  own and ``Sec-Fetch-Site`` ``same-origin`` (403 otherwise), so another
  web site open in the same browser cannot record or delete demos.
"""

from __future__ import annotations

import asyncio
import ipaddress
import json
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

try:
    from starlette.applications import Starlette
    from starlette.exceptions import HTTPException
    from starlette.middleware import Middleware
    from starlette.requests import ClientDisconnect, Request
    from starlette.responses import FileResponse, JSONResponse, Response
    from starlette.routing import Mount, Route
    from starlette.staticfiles import StaticFiles
except ImportError as _err:  # pragma: no cover - exercised without the extra
    raise ImportError(
        'the teaching studio needs Starlette and uvicorn: pip install "templan[studio]"'
    ) from _err

from ..errors import BudgetExceededError, DemoError, PlanError, TemplanError, UnknownActionError
from .state import DuplicateDemoError, StaleError, StateError, Studio

__all__ = ["create_app", "MAX_BODY", "LOCAL_HOSTS", "WORKERS", "ApiError"]

T = TypeVar("T")

#: Requests worked on at once, each in a thread of its own (the others wait).
WORKERS = 8

#: Largest request body accepted, in bytes (a demo of about 50,000 actions).
MAX_BODY = 1 << 20

#: ``Host`` header values accepted by default: the loopback interface.
LOCAL_HOSTS = ("127.0.0.1", "localhost", "::1")

STATIC = Path(__file__).resolve().parent / "static"

_SECURITY_HEADERS = {
    "Content-Security-Policy": (
        "default-src 'self'; script-src 'self'; style-src 'self' 'unsafe-inline'; "
        "img-src 'self' data:; connect-src 'self'; frame-ancestors 'none'; "
        "base-uri 'none'; form-action 'none'"
    ),
    "X-Content-Type-Options": "nosniff",
    "Referrer-Policy": "no-referrer",
    "Cache-Control": "no-store",
}


class ApiError(Exception):
    """A request the API refuses: an HTTP status and a message (sent as JSON)."""

    def __init__(self, status: int, message: str, kind: str = "RequestError"):
        super().__init__(message)
        self.status = status
        self.message = message
        self.kind = kind


def _error_body(kind: str, message: str, **fields: Any) -> dict[str, Any]:
    return {"error": {"type": kind, "message": message, **fields}}


def _templan_error(err: TemplanError) -> JSONResponse:
    """A core error as JSON: 409 for the state, 422 for the input."""
    fields: dict[str, Any] = {}
    action = getattr(err, "action", None)
    if action is not None and not isinstance(action, str):
        action = repr(action)
    if isinstance(err, DemoError):
        fields = {"demo": err.demo, "position": err.position, "action": action}
    elif isinstance(err, PlanError):
        fields = {"position": err.position, "action": action, "valid_next": list(err.valid)}
    elif isinstance(err, UnknownActionError):
        fields = {"action": action, "suggestions": list(err.suggestions)}
    elif isinstance(err, StaleError):
        fields = {"version": err.version, "expected": err.expected}
    elif isinstance(err, DuplicateDemoError):
        fields = {"index": err.index, "id": err.demo_id}
    elif isinstance(err, BudgetExceededError):
        fields = {"operation": err.operation, "states": err.states, "seconds": err.seconds}
    if isinstance(err, StateError):
        status = 409
    elif isinstance(err, BudgetExceededError):
        status = 503  # not the input's fault: the search is too large for its budget
    else:
        status = 422
    return JSONResponse(_error_body(type(err).__name__, str(err), **fields), status_code=status)


#: The optional key of every body that changes the state: the version it was made on.
_VERSION = {"version": "int"}


async def _read_json(
    request: Request, keys: dict[str, str], optional: dict[str, str] | None = None
) -> dict[str, Any]:
    """The request's JSON object, checked: size, content type, keys and their types.

    `keys` maps each required key to ``"names"`` (a list of strings),
    ``"int"`` or ``"bool"``; `optional` the keys that may be left out.
    """
    optional = optional or {}
    limit: int = request.app.state.max_body
    ctype = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if ctype != "application/json":
        raise ApiError(415, "send the request body as JSON (Content-Type: application/json)")
    declared = request.headers.get("content-length")
    if declared is not None and declared.isdigit() and int(declared) > limit:
        raise ApiError(413, f"request body too large: at most {limit} bytes")
    chunks: list[bytes] = []
    size = 0
    try:
        async for chunk in request.stream():
            size += len(chunk)
            if size > limit:
                raise ApiError(413, f"request body too large: at most {limit} bytes")
            chunks.append(chunk)
    except ClientDisconnect:
        # The page went away before sending its whole body (a closed tab, a
        # dropped connection): nothing was changed and nobody reads the
        # answer, so this is not an error for the server's terminal.
        raise ApiError(400, "the client disconnected before sending the whole body") from None
    try:
        body = json.loads(b"".join(chunks).decode("utf-8"))
    except (UnicodeDecodeError, ValueError) as err:
        raise ApiError(400, f"the request body is not valid JSON: {err}") from None
    except RecursionError:
        raise ApiError(
            400, "the request body is nested too deeply: send a flat JSON object"
        ) from None
    if not isinstance(body, dict):
        raise ApiError(400, f"the request body must be a JSON object with {_key_list(keys)}")
    expected = {**keys, **optional}
    unknown = sorted(set(body) - set(expected))
    if unknown:
        key = unknown[0] if len(unknown[0]) <= 40 else unknown[0][:37] + "..."
        raise ApiError(400, f"unknown key {key!r}: expected {_key_list(expected)}")
    for key, kind in expected.items():
        if key not in body:
            if key in optional:
                continue
            raise ApiError(400, f"missing key {key!r}: expected {_key_list(keys)}")
        value = body[key]
        if kind == "names":
            if isinstance(value, str):
                raise ApiError(
                    400,
                    f"{key!r} must be a list of action names, not a string "
                    f'(write ["a", "b"], not "a b")',
                )
            if not isinstance(value, list):
                raise ApiError(400, f"{key!r} must be a list of action names")
            for p, item in enumerate(value):
                if not isinstance(item, str):
                    raise ApiError(
                        400,
                        f"{key!r}[{p}] must be an action name (a string), not {_short(item)}",
                    )
                try:
                    item.encode("utf-8")
                except UnicodeEncodeError:
                    raise ApiError(
                        400,
                        f"{key!r}[{p}] is not valid Unicode text (a lone surrogate "
                        f"in {_short(item)})",
                    ) from None
        elif kind == "int":
            if isinstance(value, bool) or not isinstance(value, int):
                raise ApiError(400, f"{key!r} must be an integer")
        elif kind == "bool":
            if not isinstance(value, bool):
                raise ApiError(400, f"{key!r} must be true or false")
    return body


def _key_list(keys: dict[str, str]) -> str:
    return ", ".join(repr(k) for k in keys)


def _short(value: Any) -> str:
    """`value` as JSON (ASCII), at most about 40 characters, for a message."""
    try:
        text = json.dumps(value)
    except (ValueError, RecursionError):  # pragma: no cover - bodies come from json.loads
        text = type(value).__name__
    return text if len(text) <= 40 else text[:37] + "..."


def _studio(request: Request) -> Studio:
    return request.app.state.studio  # type: ignore[no-any-return]


def _encode(data: Any) -> bytes:
    """JSON as :class:`~starlette.responses.JSONResponse` writes it."""
    return json.dumps(
        data, ensure_ascii=False, allow_nan=False, indent=None, separators=(",", ":")
    ).encode("utf-8")


async def _off_loop(request: Request, work: Callable[[], T], limit: float | None = None) -> T:
    """``work()`` in a thread of its own, so that the event loop answers other requests.

    The thread is a daemon: a search still running when the server stops
    (Ctrl+C) never keeps the process alive.  At most `WORKERS` run at
    once; more wait their turn in their own threads.  With a `limit`, the
    request is answered with a :class:`~templan.errors.BudgetExceededError`
    after that many seconds even if `work` is still running (a search
    that does not keep to its budget): the page never waits for ever.
    """
    loop = asyncio.get_running_loop()
    future: asyncio.Future[T] = loop.create_future()
    slots: threading.BoundedSemaphore = request.app.state.workers

    def settle(error: BaseException | None, value: Any) -> None:
        if future.done():  # the request was cancelled (the server is stopping)
            return
        if error is not None:
            future.set_exception(error)
        else:
            future.set_result(value)

    def run() -> None:
        error: BaseException | None = None
        value: Any = None
        with slots:
            try:
                value = work()
            except BaseException as err:  # handed to the request, which answers with it
                error = err
        try:
            loop.call_soon_threadsafe(settle, error, value)
        except RuntimeError:  # the loop is closed: nobody waits for the answer
            pass

    threading.Thread(target=run, name="templan-studio-request", daemon=True).start()
    if limit is None:
        return await future
    try:
        return await asyncio.wait_for(future, limit)
    except asyncio.TimeoutError:
        raise BudgetExceededError(
            "search",
            seconds=limit,
            max_seconds=limit,
            hint="the search did not stop in time and goes on in the background; ask again later",
        ) from None


def _search_limit(request: Request) -> float:
    """Seconds a request that searches may take at most: its budget, then some."""
    return 3 * _studio(request).question_seconds + 2.0


async def _answer(
    request: Request, work: Callable[[], Any], limit: float | None = None
) -> Response:
    """Run `work` off the event loop and answer with its result as JSON."""
    content = await _off_loop(request, lambda: _encode(work()), limit)
    return Response(content, media_type="application/json")


# -- endpoints ------------------------------------------------------------------
async def index(request: Request) -> Response:
    """The page."""
    return FileResponse(STATIC / "index.html", media_type="text/html")


async def get_state(request: Request) -> Response:
    """``GET /api/state``: everything the page shows."""
    return await _answer(request, _studio(request).state)


async def post_actions(request: Request) -> Response:
    """``POST /api/actions`` ``{"actions": [...]}``: name the actions of a new task."""
    body = await _read_json(request, {"actions": "names"}, _VERSION)
    studio = _studio(request)
    return await _answer(
        request, lambda: studio.set_actions(body["actions"], version=body.get("version"))
    )


async def post_demo(request: Request) -> Response:
    """``POST /api/demos`` ``{"demo": [...]}``: record a demonstration."""
    body = await _read_json(request, {"demo": "names"}, _VERSION)
    studio = _studio(request)
    return await _answer(
        request, lambda: studio.add_demo(body["demo"], version=body.get("version"))
    )


async def delete_demo(request: Request) -> Response:
    """``DELETE /api/demos/{id}?version=N``: forget a demonstration."""
    version = None
    text = request.query_params.get("version")
    if text is not None:
        if not text.isascii() or not text.isdigit() or len(text) > 18:
            raise ApiError(400, f"'version' must be an integer, not {_short(text)}")
        version = int(text)
    studio, demo_id = _studio(request), request.path_params["id"]
    return await _answer(request, lambda: studio.remove_demo(demo_id, version=version))


async def post_next(request: Request) -> Response:
    """``POST /api/next`` ``{"prefix": [...]}``: the valid next actions."""
    body = await _read_json(request, {"prefix": "names"})
    studio = _studio(request)
    return await _answer(
        request, lambda: studio.next_actions(body["prefix"]), _search_limit(request)
    )


async def post_check(request: Request) -> Response:
    """``POST /api/check`` ``{"plan": [...]}``: check a plan, find its first violation."""
    body = await _read_json(request, {"plan": "names"})
    studio = _studio(request)
    return await _answer(request, lambda: studio.check(body["plan"]), _search_limit(request))


async def post_answer(request: Request) -> Response:
    """``POST /api/answer`` ``{"number": n, "valid": bool}``: answer a teaching question."""
    body = await _read_json(request, {"number": "int", "valid": "bool"}, _VERSION)
    studio = _studio(request)
    return await _answer(
        request,
        lambda: studio.answer(body["number"], body["valid"], version=body.get("version")),
    )


def _filename(request: Request, suffix: str) -> str:
    name = _studio(request).name
    safe = "".join(c if c.isalnum() or c in "-_" else "_" for c in name) or "task"
    return safe + suffix


async def get_model_json(request: Request) -> Response:
    """``GET /api/model.json``: download the model."""
    text = await _off_loop(request, _studio(request).model_json)
    return Response(
        text,
        media_type="application/json",
        headers={"Content-Disposition": f'attachment; filename="{_filename(request, ".json")}"'},
    )


async def get_domain_yaml(request: Request) -> Response:
    """``GET /api/domain.yaml``: download a domain file with every demo."""
    text = await _off_loop(request, _studio(request).domain_yaml)
    return Response(
        text,
        media_type="application/yaml",
        headers={"Content-Disposition": f'attachment; filename="{_filename(request, ".yaml")}"'},
    )


# -- errors and headers ---------------------------------------------------------
async def _on_api_error(request: Request, exc: Exception) -> Response:
    assert isinstance(exc, ApiError)
    return JSONResponse(_error_body(exc.kind, exc.message), status_code=exc.status)


async def _on_templan_error(request: Request, exc: Exception) -> Response:
    assert isinstance(exc, TemplanError)
    return _templan_error(exc)


async def _on_unexpected(request: Request, exc: Exception) -> Response:
    """A bug: a JSON 500 for the page (the traceback goes to the server's log)."""
    return JSONResponse(
        _error_body(
            "InternalError",
            f"internal error ({type(exc).__name__}); the server's terminal has the details",
        ),
        status_code=500,
    )


async def _on_http_error(request: Request, exc: Exception) -> Response:
    assert isinstance(exc, HTTPException)
    return JSONResponse(
        _error_body("HTTPError", str(exc.detail)),
        status_code=exc.status_code,
        headers=getattr(exc, "headers", None),
    )


def _host_name(header: str) -> str:
    """The host part of a ``Host`` header (``[::1]:8000`` -> ``::1``), lower case."""
    header = header.strip().lower()
    if header.startswith("["):
        return header[1 : header.find("]")] if "]" in header else header
    return header.rsplit(":", 1)[0] if header.count(":") == 1 else header


def _is_ip(name: str) -> bool:
    try:
        ipaddress.ip_address(name)
    except ValueError:
        return False
    return True


def _netloc(text: str, scheme: str) -> tuple[str, str, int | None]:
    """``(scheme, host, port)`` of an origin or a Host header; the default port filled in."""
    text = text.strip().lower()
    if "://" in text:
        scheme, text = text.split("://", 1)
    text = text.split("/", 1)[0]
    host = _host_name(text)
    rest = text[len(host) + 2 :] if text.startswith("[") else text[len(host) :]
    port: int | None = None
    if rest.startswith(":") and rest[1:].isdigit():
        port = int(rest[1:])
    elif rest:
        return scheme, host, -1  # garbage after the host: matches nothing
    if port is None:
        port = {"http": 80, "https": 443}.get(scheme)
    return scheme, host, port


_SAFE_METHODS = frozenset({"GET", "HEAD"})


class _Guard:
    """ASGI middleware: refuse foreign hosts and foreign origins, add security headers.

    `hosts` is the set of accepted host names (None accepts any).  A
    ``Host`` that is an IP address is also accepted when it is the address
    the connection arrived at (the studio's own, whatever the interface).
    """

    def __init__(self, app: Any, hosts: frozenset[str] | None):
        self.app = app
        self.hosts = hosts

    async def _refuse(
        self, scope: Any, receive: Any, send: Any, status: int, kind: str, message: str
    ) -> None:
        response = JSONResponse(_error_body(kind, message), status_code=status)
        await response(scope, receive, send)

    async def __call__(self, scope: Any, receive: Any, send: Any) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        headers: dict[bytes, str] = {}
        for key, value in scope.get("headers", []):
            headers.setdefault(key.lower(), value.decode("latin-1"))
        host = headers.get(b"host", "")
        name = _host_name(host)
        if self.hosts is not None and name not in self.hosts:
            server = scope.get("server") or ("", None)
            own = _is_ip(name) and _is_ip(str(server[0])) and name == str(server[0])
            if not own:
                shown = sorted(self.hosts)
                await self._refuse(
                    scope,
                    receive,
                    send,
                    400,
                    "HostError",
                    f"the studio answers only to {', '.join(shown)} and the address it is "
                    f"reached at, not to {_short(name)} "
                    "(start it with --allow-host NAME to add a host name)",
                )
                return
        if scope.get("method", "GET") not in _SAFE_METHODS:
            site = headers.get(b"sec-fetch-site")
            origin = headers.get(b"origin")
            scheme = scope.get("scheme", "http")
            own_origin = f"{scheme}://{host}"
            if site is not None and site.strip().lower() not in ("same-origin", "none"):
                await self._refuse(
                    scope,
                    receive,
                    send,
                    403,
                    "OriginError",
                    f"refused a change requested by another web site (Sec-Fetch-Site: "
                    f"{_short(site)}): the studio takes changes only from its own page, "
                    f"{own_origin}",
                )
                return
            if origin is not None and _netloc(origin, scheme) != _netloc(host, scheme):
                await self._refuse(
                    scope,
                    receive,
                    send,
                    403,
                    "OriginError",
                    f"refused a change requested by {_short(origin)}: the studio takes "
                    f"changes only from its own page, {own_origin}",
                )
                return

        async def send_with_headers(message: Any) -> None:
            if message["type"] == "http.response.start":
                headers = list(message.get("headers", []))
                present = {k.lower() for k, _ in headers}
                for key, value in _SECURITY_HEADERS.items():
                    if key.lower().encode() not in present:
                        headers.append((key.lower().encode(), value.encode()))
                message = {**message, "headers": headers}
            await send(message)

        await self.app(scope, receive, send_with_headers)


def create_app(
    source: Any = None,
    *,
    actions: Any = None,
    model: Any = None,
    save: Any = None,
    max_body: int = MAX_BODY,
    allowed_hosts: Any = LOCAL_HOSTS,
) -> Starlette:
    """Build the studio's ASGI app (see :func:`templan.studio.create_app`)."""
    if isinstance(source, Studio):
        studio = source
    else:
        studio = Studio(source, actions=actions, model=model, save=save)
    if isinstance(max_body, bool) or not isinstance(max_body, int) or max_body < 1:
        raise ValueError(f"max_body must be a positive int, not {max_body!r}")
    hosts = None
    if allowed_hosts is not None:
        if isinstance(allowed_hosts, str):
            allowed_hosts = [allowed_hosts]
        hosts = frozenset(_host_name(h) if h.startswith("[") else h.lower() for h in allowed_hosts)
    routes = [
        Route("/", index, methods=["GET"]),
        Route("/api/state", get_state, methods=["GET"]),
        Route("/api/actions", post_actions, methods=["POST"]),
        Route("/api/demos", post_demo, methods=["POST"]),
        Route("/api/demos/{id:int}", delete_demo, methods=["DELETE"]),
        Route("/api/next", post_next, methods=["POST"]),
        Route("/api/check", post_check, methods=["POST"]),
        Route("/api/answer", post_answer, methods=["POST"]),
        Route("/api/model.json", get_model_json, methods=["GET"]),
        Route("/api/domain.yaml", get_domain_yaml, methods=["GET"]),
        Mount("/static", app=StaticFiles(directory=STATIC), name="static"),
    ]
    app = Starlette(
        routes=routes,
        middleware=[Middleware(_Guard, hosts=hosts)],
        exception_handlers={
            ApiError: _on_api_error,
            TemplanError: _on_templan_error,
            HTTPException: _on_http_error,
            Exception: _on_unexpected,
        },
    )
    app.state.studio = studio
    app.state.max_body = max_body
    app.state.workers = threading.BoundedSemaphore(WORKERS)
    return app
