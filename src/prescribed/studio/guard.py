"""Who may talk to the studio: the page it served, on this machine, with this launch's token.

:class:`Guard` wraps the app (ASGI) and refuses, before any route runs:

- a ``Host`` header other than ``localhost``, a loopback address or (when the
  studio listens beyond loopback) an address literal, with the studio's own
  port (HTTP 403): a DNS-rebound name cannot reach it;
- an ``Origin`` other than the studio's own, or ``Sec-Fetch-Site`` other than
  ``same-origin`` or ``none`` (403): another page cannot send it requests;
- ``/api/…`` without the launch's token (403), given in the cookie that
  ``/?token=…`` sets (``HttpOnly``, ``SameSite=Strict``) or in the
  ``X-Studio-Token`` header;
- a ``POST`` whose ``Content-Type`` is not ``application/json`` (415), so a
  browser must ask first (a preflight) and the studio grants none.

Every answer says ``nosniff``, may not be framed, and takes scripts only from
the studio itself.
"""

from __future__ import annotations

import hmac
import ipaddress
import secrets
from urllib.parse import parse_qs

from starlette.datastructures import Headers
from starlette.responses import HTMLResponse, JSONResponse, RedirectResponse

#: Request header that may carry the token (for scripts; the page uses the cookie).
TOKEN_HEADER = "x-studio-token"
#: The only media type the API takes.
JSON_TYPE = "application/json"
#: Headers on every answer.
SECURITY_HEADERS = {
    "x-content-type-options": "nosniff",
    "x-frame-options": "DENY",
    "referrer-policy": "no-referrer",
    "cross-origin-resource-policy": "same-origin",
    "content-security-policy": (
        "default-src 'self'; script-src 'self'; style-src 'self'; "
        "img-src 'self' data: blob:; "
        "connect-src 'self'; frame-ancestors 'none'; base-uri 'none'; "
        "form-action 'none'"
    ),
}


def new_token() -> str:
    """A fresh secret for one launch (256 bits, URL-safe)."""
    return secrets.token_urlsafe(32)


def cookie_name(port: int) -> str:
    """The token cookie's name: per port, since cookies are shared by every port of a host."""
    return f"prescribed-studio-{port}"


def _address(name: str):
    try:
        return ipaddress.ip_address(name.strip("[]"))
    except ValueError:
        return None


def split_host(value: str) -> tuple[str, int | None]:
    """``(name, port)`` of a ``Host`` header (port None when absent or not a number)."""
    name, port = value, None
    if value.startswith("["):
        end = value.find("]")
        name, rest = value[: end + 1], value[end + 1 :]
        if rest.startswith(":") and rest[1:].isdigit():
            port = int(rest[1:])
        elif rest:
            return "", None
    elif value.count(":") == 1:
        name, _, digits = value.partition(":")
        port = int(digits) if digits.isdigit() else None
    return name.lower(), port


def host_allowed(value: str, port: int, bound: str = "127.0.0.1") -> bool:
    """Whether a ``Host`` header names this studio: its port, and ``localhost`` or a loopback
    address, or, bound beyond loopback, that address (any address literal if bound to all)."""
    name, given = split_host(value)
    if given != port or not name:
        return False
    if name == "localhost":
        return True
    address = _address(name)
    if address is None:
        return False
    if address.is_loopback:
        return True
    listening = _address(bound)
    if listening is None or listening.is_loopback:
        return False
    return listening.is_unspecified or address == listening


class Guard:
    """ASGI middleware refusing what :mod:`prescribed.studio.guard` says, then passing on."""

    def __init__(self, app, token: str, bound: str = "127.0.0.1"):
        self.app, self.token, self.bound = app, token, bound

    def _token_ok(self, given: str | None) -> bool:
        return given is not None and hmac.compare_digest(given.encode(), self.token.encode())

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)

        async def send_secured(message):
            if message["type"] == "http.response.start":
                headers = list(message.get("headers", []))
                have = {k.lower() for k, _ in headers}
                headers += [
                    (k.encode(), v.encode())
                    for k, v in SECURITY_HEADERS.items()
                    if k.encode() not in have
                ]
                message = {**message, "headers": headers}
            await send(message)

        refusal = self.refusal(scope)
        if refusal is not None:
            return await refusal(scope, receive, send_secured)
        await self.app(scope, receive, send_secured)

    def refusal(self, scope):
        """The answer refusing the request, or None to let it through."""
        headers = Headers(scope=scope)
        port = (scope.get("server") or ("", 0))[1]
        host = headers.get("host", "")
        if not host_allowed(host, port, self.bound):
            return _refuse(403, "host", f"Host {host[:80]!r} is not this studio's address")
        origin = headers.get("origin")
        if origin is not None and origin != f"{scope.get('scheme', 'http')}://{host}":
            return _refuse(403, "origin", f"requests from {origin[:80]!r} are refused")
        site = headers.get("sec-fetch-site")
        if site is not None and site not in ("same-origin", "none"):
            return _refuse(403, "origin", f"{site} requests are refused")
        path = scope["path"]
        cookie = _cookie(headers.get("cookie", ""), cookie_name(port))
        if path == "/":
            query = parse_qs(scope.get("query_string", b"").decode("latin-1"))
            given = (query.get("token") or [None])[0]
            if self._token_ok(given):
                answer = RedirectResponse("/", status_code=303)
                answer.set_cookie(
                    cookie_name(port), self.token, httponly=True, samesite="strict", path="/"
                )
                return answer
            if not self._token_ok(cookie):
                return HTMLResponse(
                    "<!doctype html><title>prescribed studio</title><p>Open the address that "
                    "<code>prescribed studio</code> printed: it carries this launch's "
                    "<code>?token=</code>.</p>",
                    status_code=403,
                )
            return None
        if not path.startswith("/api/"):
            return None
        if not (self._token_ok(cookie) or self._token_ok(headers.get(TOKEN_HEADER))):
            return _refuse(
                403, "token", "missing or wrong token: open the address `prescribed studio` printed"
            )
        if scope["method"] == "POST":
            media = headers.get("content-type", "").split(";")[0].strip().lower()
            if media != JSON_TYPE:
                return _refuse(
                    415, "content-type", f"the API takes {JSON_TYPE} only, got {media[:60]!r}"
                )
        return None


def _cookie(header: str, name: str) -> str | None:
    for part in header.split(";"):
        key, _, value = part.strip().partition("=")
        if key == name:
            return value
    return None


def _refuse(status: int, field: str, message: str):
    return JSONResponse(
        {"error": {"field": field, "message": message, "controller": None}},
        status_code=status,
        headers={"cache-control": "no-store"},
    )
