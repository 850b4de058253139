"""Requests the annotation server refuses (403) before any route sees them: a Host that is not
loopback (DNS rebinding: a web page's own name pointed at 127.0.0.1), and a POST that is not
JSON from the page's own origin (a cross-site form or fetch from another page in the browser).
"""

from starlette.datastructures import Headers
from starlette.responses import JSONResponse

LOOPBACK_HOSTS = ("127.0.0.1", "localhost", "::1")


def host_name(host: str) -> str:
    """The name part of a Host header: '127.0.0.1:8000' -> '127.0.0.1', '[::1]:80' -> '::1'."""
    if host.startswith("["):
        return host[1:host.find("]")] if "]" in host else host
    return host.rsplit(":", 1)[0] if host.count(":") == 1 else host


def refusal(method: str, headers: Headers) -> str | None:
    """Why a request must be refused, or None to serve it."""
    host = headers.get("host", "")
    if host_name(host) not in LOOPBACK_HOSTS:
        return f"Host {host!r} is not this machine's loopback address"
    if method != "POST":
        return None
    if headers.get("content-type", "").split(";")[0].strip() != "application/json":
        return "a POST must carry a JSON body (Content-Type: application/json)"
    origin = headers.get("origin")
    if origin != f"http://{host}":
        return f"a POST must come from this page (Origin {origin!r}, expected 'http://{host}')"
    return None


class LoopbackGuard:
    """ASGI middleware: answers 403 with the reason, and writes nothing, for refused requests."""

    def __init__(self, app):
        self.app = app

    async def __call__(self, scope, receive, send):
        if scope["type"] == "http":
            reason = refusal(scope["method"], Headers(scope=scope))
            if reason is not None:
                await JSONResponse({"error": reason}, status_code=403)(scope, receive, send)
                return
        await self.app(scope, receive, send)
