"""Who is asking: a bearer token (the API) or the signed session cookie its link set (the
pages), and the CSRF token of the session's forms.

The session is Starlette's ``SessionMiddleware`` (itsdangerous-signed, HttpOnly, SameSite=Lax,
Secure behind HTTPS); it holds the identity's kind, student and token generation, so rotating a
token (``links --rotate``) ends every session opened with it. Forms carry the session's CSRF
token; a POST with the cookie and without that token is refused (403). A bearer request carries
no cookie, so it needs none.
"""

from __future__ import annotations

import hmac
import secrets

from starlette.requests import Request

from ..identity import Identity, resolve, still_valid
from ..store import Store

SESSION_KEY = "who"


def bearer(request: Request) -> str | None:
    header = request.headers.get("authorization", "")
    scheme, _, token = header.partition(" ")
    return token.strip() if scheme.lower() == "bearer" and token.strip() else None


def identity(request: Request, store: Store) -> Identity | None:
    """The identity of the request's bearer token, else of its session; None if neither is
    valid (unknown, revoked, or a session of a rotated token)."""
    token = bearer(request)
    if token is not None:
        return resolve(store, token)
    data = request.session.get(SESSION_KEY)
    if not isinstance(data, dict):
        return None
    try:
        who = Identity(str(data["kind"]), str(data["student"]), int(data["generation"]))
    except (KeyError, TypeError, ValueError):
        return None
    return who if still_valid(store, who) else None


def log_in(request: Request, who: Identity) -> None:
    request.session.clear()
    request.session[SESSION_KEY] = {"kind": who.kind, "student": who.student,
                                    "generation": who.generation}
    request.session["csrf"] = secrets.token_urlsafe(24)


def csrf_token(request: Request) -> str:
    token = request.session.get("csrf")
    if not isinstance(token, str):
        token = secrets.token_urlsafe(24)
        request.session["csrf"] = token
    return token


def csrf_ok(request: Request, sent: str | None) -> bool:
    """A bearer request needs no CSRF token; a session's must send the session's own."""
    if bearer(request) is not None:
        return True
    expected = request.session.get("csrf")
    return isinstance(expected, str) and isinstance(sent, str) and hmac.compare_digest(
        expected, sent)


async def checked_form(request: Request) -> dict[str, str]:
    """A small form's text fields, once its CSRF token is checked (403 otherwise)."""
    from .app import Problem

    form = await request.form(max_files=0, max_fields=8)
    if not csrf_ok(request, form.get("csrf")):
        raise Problem(403, "This form has expired: reload the page and try again.")
    return {k: v for k, v in form.items() if isinstance(v, str)}
