"""The course server's ASGI application (Starlette): pages, the JSON API, and the grading
workers started with it. :func:`create_app` builds it for one course directory.

Every response carries the security headers of :data:`SECURITY_HEADERS` (a CSP that allows
only the server's own scripts and styles); pages that show what a student's notebook produced
(feedback, a release's 3D scene) are served under :data:`SANDBOXED_CSP` instead: a sandbox
with no origin, so nothing in them can read the session or call the API.
"""

from __future__ import annotations

import contextlib
from collections.abc import AsyncIterator
from dataclasses import dataclass
from pathlib import Path

from jinja2 import Environment, FileSystemLoader, select_autoescape
from starlette.applications import Starlette
from starlette.datastructures import MutableHeaders
from starlette.exceptions import HTTPException
from starlette.middleware import Middleware
from starlette.middleware.sessions import SessionMiddleware
from starlette.requests import Request
from starlette.responses import HTMLResponse, JSONResponse, Response
from starlette.routing import Mount
from starlette.staticfiles import StaticFiles
from starlette.templating import Jinja2Templates

from ..course import Course
from ..execution import Limits
from ..identity import derived_key
from ..settings import MAX_SUBMISSION_BYTES, SESSION_SECONDS
from .workers import Workers

HERE = Path(__file__).parent
#: A hand-in's request body: the notebook (at most MAX_SUBMISSION_BYTES) and the form's
#: few small fields.
MAX_BODY_BYTES = MAX_SUBMISSION_BYTES + 64 * 1024
SECURITY_HEADERS = {
    "content-security-policy": "default-src 'none'; script-src 'self'; style-src 'self'; "
                               "img-src 'self' data:; form-action 'self'; "
                               "frame-ancestors 'none'; base-uri 'none'",
    "x-content-type-options": "nosniff",
    "referrer-policy": "no-referrer",  # a login link's token never leaves in a Referer
    "x-frame-options": "DENY",
    "cross-origin-opener-policy": "same-origin",
}
#: Feedback pages and release files: their inline scripts run (the 3D viewer), in a sandbox
#: without an origin, with no network.
SANDBOXED_CSP = ("sandbox allow-scripts; default-src 'none'; script-src 'unsafe-inline'; "
                 "style-src 'unsafe-inline'; img-src data: blob:; font-src data:; "
                 "frame-src 'self'; child-src 'self'; frame-ancestors 'none'")


class Problem(HTTPException):
    """A request refused with one sentence (shown on the page, or as ``{"error": ...}``)."""

    def __init__(self, status: int, sentence: str, headers: dict | None = None) -> None:
        super().__init__(status_code=status, detail=sentence, headers=headers)


@dataclass
class Server:
    """What the routes share (``request.app.state.server``)."""

    course: Course
    workers: Workers
    templates: Jinja2Templates
    base_url: str
    draining: bool = False


def server(request: Request) -> Server:
    return request.app.state.server


def wants_json(request: Request) -> bool:
    return request.url.path.startswith("/api/")


async def _problem(request: Request, exc: Exception) -> Response:
    status = getattr(exc, "status_code", 500)
    sentence = str(getattr(exc, "detail", "")) or "Something went wrong."
    if status == 413 and sentence == "Content Too Large":
        sentence = f"The upload is larger than {MAX_SUBMISSION_BYTES // 1024**2} MB."
    headers = getattr(exc, "headers", None) or {}
    if wants_json(request):
        return JSONResponse({"error": sentence}, status_code=status, headers=headers)
    return server(request).templates.TemplateResponse(
        request, "problem.html", {"status": status, "sentence": sentence},
        status_code=status, headers=headers)


class SecurityHeaders:
    """Adds :data:`SECURITY_HEADERS` to every response (a response that set its own CSP keeps
    it), and answers a declared body over :data:`MAX_BODY_BYTES` with 413 before any of it is
    read (a body without a length is cut off by Starlette's own limit on the upload routes)."""

    def __init__(self, app) -> None:
        self.app = app

    async def __call__(self, scope, receive, send) -> None:
        if scope["type"] != "http":
            return await self.app(scope, receive, send)

        async def with_headers(message) -> None:
            if message["type"] == "http.response.start":
                headers = MutableHeaders(scope=message)
                for name, value in SECURITY_HEADERS.items():
                    if name not in headers:
                        headers[name] = value
            await send(message)

        length = dict(scope.get("headers") or []).get(b"content-length", b"")
        if length.isdigit() and int(length) > MAX_BODY_BYTES:
            sentence = (f"The upload is larger than {MAX_SUBMISSION_BYTES // 1024**2} MB: "
                        "nothing was stored.")
            if scope["path"].startswith("/api/"):
                response = JSONResponse({"error": sentence}, status_code=413)
            else:
                response = HTMLResponse(f"<!doctype html><title>413</title><p>{sentence}</p>",
                                        status_code=413)
            response.headers["connection"] = "close"
            return await response(scope, receive, with_headers)
        await self.app(scope, receive, with_headers)


def _templates() -> Jinja2Templates:
    env = Environment(loader=FileSystemLoader(HERE / "templates"),
                      autoescape=select_autoescape(["html"], default=True))
    from ..deadlines import duration

    env.filters["duration"] = lambda s: duration(float(s or 0))
    env.filters["points"] = lambda x: "" if x is None else f"{float(x):g}"
    return Jinja2Templates(env=env)


def create_app(course: Course, *, workers: int = 2, sandbox: bool = True,
               base_url: str = "http://127.0.0.1:8000", limits: Limits | None = None,
               poll: float = 1.0, drain_seconds: float = 60.0) -> Starlette:
    """The course server of ``course`` (its ``workers`` grading threads start with it)."""
    from . import api, instructor, lti, student

    pool = Workers(course, workers, sandbox=sandbox, limits=limits, poll=poll)
    poster = lti.ScorePoster(course, poll=2.0)
    state = Server(course, pool, _templates(), base_url.rstrip("/"))

    @contextlib.asynccontextmanager
    async def lifespan(app: Starlette) -> AsyncIterator[None]:
        from ..registry import names

        for name in names():  # nbgrader's master release, once, before workers race to it
            if course.roster(name):
                course.ensure_master(name)
        pool.start()
        poster.start()
        yield
        state.draining = True
        pool.drain(drain_seconds)
        poster.stop()

    secret = derived_key(course.seed, "session").hex()
    app = Starlette(
        routes=[*student.routes(), *instructor.routes(), *api.routes(), *lti.routes(),
                Mount("/static", StaticFiles(directory=HERE / "static"), name="static")],
        middleware=[Middleware(SecurityHeaders),
                    Middleware(SessionMiddleware, secret_key=secret, session_cookie="session",
                               same_site="lax", https_only=base_url.startswith("https://"),
                               max_age=SESSION_SECONDS)],
        exception_handlers={HTTPException: _problem, Exception: _problem},
        lifespan=lifespan,
    )
    app.state.server = state
    return app
