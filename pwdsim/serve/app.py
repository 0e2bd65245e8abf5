"""The page's web application (Starlette): the routes, and the checks every request passes.

Security, as Jupyter's: the server listens on 127.0.0.1 only; every request must carry the
random token of the address printed at start (``?token=`` on the page, the ``X-Pwdsim-Token``
header on the API), compared in constant time; and its ``Host`` header must name the loopback
address, so that a web page whose domain is made to resolve to 127.0.0.1 (DNS rebinding)
cannot read it. Bodies over ``MAX_BODY`` bytes are refused (413) before they are parsed, and
no path outside the served folder can be read or written (``pwdsim.serve.api.resolve``).

A second line of defence, for a token that leaked: a request that changes or computes
something (every ``POST``) must be JSON (``Content-Type: application/json``, which a form of
another site cannot send without the browser asking this server first, and this server never
answers that question) and, when it says where it comes from (``Origin``), come from the page
itself. Every answer carries ``SECURITY_HEADERS``: the browser must not guess a type
(``nosniff``), the page loads nothing from anywhere else and cannot be framed (the
Content-Security-Policy), and nothing of the API is cached (``no-store``).
"""

from __future__ import annotations

import hmac
import json
import threading
import uuid
from pathlib import Path
from typing import Any

from pwdsim.errors import PwdsimError, ResultsError
from pwdsim.profiles.inputs import MAX_JSON_DEPTH, json_depth
from pwdsim.profiles.yamlio import MAX_BYTES
from pwdsim.serve import api

#: The largest request body read: a profile's largest text (``MAX_BYTES``) and its edits.
MAX_BODY = MAX_BYTES + (64 << 10)
#: ``Host`` header names accepted: the loopback address the server listens on.
LOOPBACK_HOSTS = frozenset({"127.0.0.1", "localhost"})
#: Where the page's files are, shipped inside the package.
STATIC = Path(__file__).resolve().parent / "static"
TOKEN_HEADER = "x-pwdsim-token"
#: The Content-Security-Policy of every answer: the page's own files only, no frames of it.
CSP = ("default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self' data:; "
       "connect-src 'self'; object-src 'none'; base-uri 'none'; form-action 'self'; "
       "frame-ancestors 'none'")
SECURITY_HEADERS = ((b"x-content-type-options", b"nosniff"),
                    (b"content-security-policy", CSP.encode()),
                    (b"x-frame-options", b"DENY"),
                    (b"referrer-policy", b"no-referrer"))
#: Methods that only read: any other must be JSON from the page's own origin.
SAFE_METHODS = frozenset({"GET", "HEAD"})

_STATUS = {api.BadRequest: 400, api.NotFound: 404, api.Conflict: 409, ResultsError: 507}


class _TooLarge(Exception):
    pass


def create_app(folder: Path, token: str, *, initial: str | None = None,
               train_settings: Any = None) -> Any:
    """The Starlette app serving the profiles of ``folder`` to holders of ``token``.

    ``initial``: the profile file the page opens first (``pwdsim serve PROFILE``);
    ``train_settings``: the settings of the Train button (default: the paper's, 100 replicas).
    """
    from starlette.applications import Starlette
    from starlette.concurrency import run_in_threadpool
    from starlette.middleware import Middleware
    from starlette.requests import Request
    from starlette.responses import HTMLResponse, Response
    from starlette.responses import JSONResponse as _JSONResponse
    from starlette.routing import Mount, Route
    from starlette.staticfiles import StaticFiles

    class JSONResponse(_JSONResponse):
        """JSON with every non-ASCII character escaped: a lone surrogate a request sent (which
        the checker reports as not UTF-8) is echoed back instead of failing to encode."""

        def render(self, content: Any) -> bytes:
            return json.dumps(content, allow_nan=False, separators=(",", ":")).encode("ascii")

    folder = Path(folder).resolve()
    jobs: dict[str, api.TrainJob] = {}
    lock = threading.Lock()

    def settings() -> Any:
        if train_settings is not None:
            return train_settings
        from pwdsim.sim.settings_file import load_settings

        return load_settings(None)

    async def page(request: Request) -> Response:
        html = (STATIC / "index.html").read_text(encoding="utf-8")
        config = {"token": token, "initial": initial}
        html = html.replace("{{CONFIG}}", json.dumps(config).replace("<", "\\u003c"))
        html = html.replace("{{TOKEN}}", token)
        return HTMLResponse(html, headers={"Cache-Control": "no-store",
                                           "Referrer-Policy": "no-referrer"})

    async def body_of(request: Request) -> Any:
        length = request.headers.get("content-length")
        if length is not None and (not length.isdigit() or int(length) > MAX_BODY):
            raise _TooLarge
        chunks, size = [], 0
        async for chunk in request.stream():
            size += len(chunk)
            if size > MAX_BODY:
                raise _TooLarge
            chunks.append(chunk)
        raw = b"".join(chunks)
        if json_depth(raw) > MAX_JSON_DEPTH:
            raise api.BadRequest(f"the request nests deeper than {MAX_JSON_DEPTH} levels; "
                                 "the page never sends that")
        try:
            return json.loads(raw.decode("utf-8"))
        except (UnicodeDecodeError, ValueError, RecursionError):
            raise api.BadRequest("the request body is not JSON") from None

    def answer(function: Any, *args: Any) -> Any:
        async def endpoint(request: Request) -> Response:
            try:
                body = await body_of(request) if request.method == "POST" else None
                result = await run_in_threadpool(function, folder, *args, *(
                    [body] if request.method == "POST" else []))
            except _TooLarge:
                return JSONResponse({"error": f"the request is larger than {MAX_BODY:,} bytes"},
                                    status_code=413)
            except PwdsimError as exc:
                status = next((s for kind, s in _STATUS.items() if isinstance(exc, kind)), 400)
                return JSONResponse({"error": str(exc), "conflict": status == 409},
                                    status_code=status)
            return JSONResponse(result)
        return endpoint

    def start_training(folder: Path, body: Any) -> dict[str, Any]:
        with lock:
            if any(j.state == "running" for j in jobs.values()):
                raise api.Conflict("a training is running; wait for it to finish")
            job, run = api.train_job(folder, body, settings())
            key = uuid.uuid4().hex
            jobs[key] = job
            started = {"job": key, **job.as_dict()}  # before the thread: a small training
            # can finish before this line would run, and the answer is "it started"
        threading.Thread(target=run, name=f"pwdsim-train-{key[:8]}", daemon=True).start()
        return started

    async def training(request: Request) -> Response:
        job = jobs.get(request.path_params["job"])
        if job is None:
            return JSONResponse({"error": "no such training job"}, status_code=404)
        return JSONResponse(job.as_dict())

    routes = [
        Route("/", page),
        Route("/api/profiles", answer(api.listing)),
        Route("/api/open", answer(api.open_profile), methods=["POST"]),
        Route("/api/check", answer(api.check), methods=["POST"]),
        Route("/api/recommend", answer(api.recommendation), methods=["POST"]),
        Route("/api/save", answer(api.save), methods=["POST"]),
        Route("/api/new", answer(api.new_profile), methods=["POST"]),
        Route("/api/paste", answer(api.paste), methods=["POST"]),
        Route("/api/report", answer(api.care_plan_page), methods=["POST"]),
        Route("/api/train", answer(start_training), methods=["POST"]),
        Route("/api/train/{job}", training),
        Mount("/static", StaticFiles(directory=STATIC)),
    ]
    return Starlette(routes=routes, middleware=[Middleware(_Guard, token=token)])


def origin_refusal(method: str, headers: Any) -> str | None:
    """Why a request that changes something is refused, or None: not JSON, or sent from a page
    of another origin than the server's own (``http://`` and its ``Host``)."""
    if method in SAFE_METHODS:
        return None
    kind = headers.get("content-type", "").split(";")[0].strip().lower()
    if kind != "application/json":
        return "refused: the request must be JSON (Content-Type: application/json), as the page sends"
    origin = headers.get("origin")
    if origin is not None and origin != f"http://{headers.get('host', '')}":
        return "refused: the request came from another page than pwdsim serve's own"
    return None


class _Guard:
    """ASGI middleware: refuse (403) a request whose ``Host`` is not the loopback address, or
    that lacks the token (in ``?token=`` or the ``X-Pwdsim-Token`` header), or that changes
    something without being JSON from the page's own origin (``origin_refusal``); and add
    ``SECURITY_HEADERS`` to every answer, and ``Cache-Control: no-store`` to the API's."""

    def __init__(self, app: Any, token: str) -> None:
        self.app = app
        self.token = token.encode()

    async def __call__(self, scope: Any, receive: Any, send: Any) -> None:
        from starlette.datastructures import Headers, QueryParams
        from starlette.responses import PlainTextResponse

        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        no_store = scope.get("path", "").startswith("/api/")

        async def send_with_headers(message: Any) -> None:
            if message["type"] == "http.response.start":
                extra = [*SECURITY_HEADERS, *([(b"cache-control", b"no-store")] if no_store
                                              else [])]
                names = {name for name, _ in extra}
                message = {**message, "headers": [
                    *[(k, v) for k, v in message.get("headers", []) if k.lower() not in names],
                    *extra]}
            await send(message)

        headers = Headers(scope=scope)
        if host_name(headers.get("host", "")) not in LOOPBACK_HOSTS:
            refusal = ("refused: this server answers only at http://127.0.0.1 (the Host header "
                       "named another address)")
        else:
            given = headers.get(TOKEN_HEADER) or QueryParams(scope.get("query_string", b"")).get(
                "token") or ""
            if not hmac.compare_digest(given.encode("utf-8", "replace"), self.token):
                refusal = ("refused: open the address pwdsim serve printed, with its token "
                           "(?token=...)")
            else:
                refusal = origin_refusal(scope.get("method", "GET"), headers)
                if refusal is None:
                    return await self.app(scope, receive, send_with_headers)
        await PlainTextResponse(refusal, status_code=403)(scope, receive, send_with_headers)


def host_name(host: str) -> str:
    """``127.0.0.1`` of a ``Host`` header ``127.0.0.1:8765``; ``[::1]`` kept whole."""
    if host.startswith("["):
        return host[: host.find("]") + 1]
    return host.rsplit(":", 1)[0] if host.count(":") == 1 else host
