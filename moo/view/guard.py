"""Only the page cedo printed may drive a viewer: same-origin WebSockets with a session token.

A viewer (``cedo view``) or a design session (``cedo design``) listens on 127.0.0.1, but any web
page the user has open may try to open a WebSocket to it (browsers do not apply the same-origin
policy to WebSockets), and a DNS-rebinding page may reach it under another host name. So every
request must name the server by ``Host`` (``127.0.0.1:PORT`` or ``localhost:PORT``), and a
WebSocket is accepted only with an ``Origin`` of that same server (or none: not a browser) and
the session's token: the printed URL carries it (``?cedo_token=...``); the page's answer sets it
as a cookie (``HttpOnly; SameSite=Strict``), which the browser sends with the viewer's
WebSocket, whose URL drops the query.

viser (1.1) has no hook on its handshake: it calls ``websockets.asyncio.server.serve`` with its
own ``process_request``. :func:`guarded` wraps that function while the server starts (viser's
constructor waits until it is serving), putting the check above in front of viser's own.
"""

from __future__ import annotations

import contextlib
import hmac
import http
import secrets
import threading
from collections.abc import Iterator, Mapping
from http.cookies import SimpleCookie
from urllib.parse import parse_qs, urlsplit

TOKEN = "cedo_token"          # the URL's query parameter, and the cookie's name (with the port)
_patching = threading.Lock()


def new_token() -> str:
    return secrets.token_urlsafe(24)


def _same(a: str | None, b: str) -> bool:
    return a is not None and hmac.compare_digest(a.encode(), b.encode())


def refusal(headers: Mapping[str, str], path: str, port: int, token: str) -> tuple[int, str] | None:
    """(status, reason) for a request that may not reach the server, else None."""
    hosts = {f"127.0.0.1:{port}", f"localhost:{port}"}
    if headers.get("Host") not in hosts:
        return http.HTTPStatus.FORBIDDEN, "unknown Host: this viewer answers only to 127.0.0.1"
    if headers.get("Upgrade", "").lower() != "websocket":
        return None
    origin = headers.get("Origin")
    if origin is not None and origin not in {f"http://{h}" for h in hosts}:
        return http.HTTPStatus.FORBIDDEN, "cross-origin WebSocket refused"
    given = parse_qs(urlsplit(path).query).get(TOKEN, [None])[0]
    if given is None:
        cookie = SimpleCookie()
        with contextlib.suppress(Exception):
            cookie.load(headers.get("Cookie", ""))
        morsel = cookie.get(f"{TOKEN}_{port}")
        given = morsel.value if morsel is not None else None
    if not _same(given, token):
        return http.HTTPStatus.FORBIDDEN, "no session token: open the URL cedo printed"
    return None


def _wrap(original, token: str):
    def serve(handler, host, port, *args, process_request=None, **kwargs):
        def check(connection, request):
            from websockets.datastructures import Headers
            from websockets.http11 import Response

            refused = refusal(request.headers, request.path, int(port), token)
            if refused is not None:
                status, reason = refused
                body = reason.encode()
                return Response(int(status), http.HTTPStatus(status).phrase,
                                Headers({"Content-Type": "text/plain", "Content-Length": str(len(body))}), body)
            response = process_request(connection, request) if process_request is not None else None
            given = parse_qs(urlsplit(request.path).query).get(TOKEN, [None])[0]
            if response is not None and _same(given, token):
                response.headers["Set-Cookie"] = (f"{TOKEN}_{port}={token}; Path=/; HttpOnly; SameSite=Strict")
            return response

        return original(handler, host, port, *args, process_request=check, **kwargs)

    return serve


@contextlib.contextmanager
def guarded(token: str) -> Iterator[None]:
    """While the block runs (viser's server starting), every ``serve`` checks :func:`refusal`."""
    import websockets.asyncio.server as ws_server

    with _patching:
        original = ws_server.serve
        ws_server.serve = _wrap(original, token)
        try:
            yield
        finally:
            ws_server.serve = original
