"""The annotation page's HTTP server: Starlette routes over an AnnotationSession.

Only the page's own files and the API below are served; nothing takes a filesystem path from a
request, so no request can reach a file outside the dataset (StaticFiles refuses `..`). Only
loopback Hosts are served, and POSTs only as JSON from the page's own origin (guard.py).
"""

from __future__ import annotations

import dataclasses
import json
import logging
from pathlib import Path

from starlette.applications import Starlette
from starlette.concurrency import run_in_threadpool
from starlette.middleware import Middleware
from starlette.requests import Request
from starlette.responses import FileResponse, JSONResponse, Response
from starlette.routing import Mount, Route
from starlette.staticfiles import StaticFiles

from pacts_core.data.lerobot import LeRobotFormatError
from pacts_core.toolkit.annotate.frames import FrameSheets
from pacts_core.toolkit.annotate.guard import LoopbackGuard
from pacts_core.toolkit.annotate.session import AnnotationSession
from pacts_core.toolkit.annotation import AnnotationError

STATIC = Path(__file__).parent / "static"
log = logging.getLogger("pacts.annotate")

REQUEST_ERRORS = (AnnotationError, LeRobotFormatError, ValueError, KeyError, IndexError)


class BadRequest(ValueError):
    """A request the page should not have sent (missing field, body not JSON)."""


def _error(request: Request, status: int, message: str) -> JSONResponse:
    log.warning("%s %s: %s", request.method, request.url.path, message)
    return JSONResponse({"error": message}, status_code=status)


async def _body(request: Request, *fields: str) -> dict:
    try:
        body = await request.json()
    except (json.JSONDecodeError, UnicodeDecodeError):
        raise BadRequest("request body is not JSON") from None
    if not isinstance(body, dict):
        raise BadRequest("request body must be a JSON object")
    missing = [f for f in fields if f not in body]
    if missing:
        raise BadRequest(f"request body lacks {missing}")
    return body


def create_app(session: AnnotationSession | None, startup_error: str | None = None) -> Starlette:
    """The app over a session; with `startup_error` instead, every API call returns that error,
    so the page shows what is wrong with the dataset or keyframe file."""
    sheets = FrameSheets(session.ds) if session is not None else None

    def call(function):
        async def endpoint(request: Request) -> Response:
            if session is None:
                return _error(request, 409, startup_error or "no session")
            try:
                return await function(request)
            except REQUEST_ERRORS as exc:
                message = exc.args[0] if isinstance(exc, KeyError) and exc.args else str(exc)
                return _error(request, 400, str(message))
            except OSError as exc:  # the keyframes file could not be written: say so, keep state
                return _error(request, 500, f"could not save: {exc}")

        return endpoint

    def episode(request: Request) -> int:
        return int(request.path_params["episode"])

    async def summary(request: Request) -> Response:
        return JSONResponse(await run_in_threadpool(session.summary))

    async def view(request: Request) -> Response:
        return JSONResponse(await run_in_threadpool(session.episode_view, episode(request)))

    async def channels(request: Request) -> Response:
        return JSONResponse(await run_in_threadpool(session.channels, episode(request)))

    async def video(request: Request) -> Response:
        session.episode_length(episode(request))
        layout = await run_in_threadpool(
            sheets.layout, episode(request), request.path_params["key"]
        )
        return JSONResponse(layout.as_dict())

    async def sheet(request: Request) -> Response:
        session.episode_length(episode(request))
        data = await run_in_threadpool(
            sheets.sheet, episode(request), request.path_params["key"], request.path_params["index"]
        )
        return Response(data, media_type="image/jpeg", headers={"Cache-Control": "max-age=3600"})

    async def set_atom(request: Request) -> Response:
        body = await _body(request, "frame", "atom", "value")
        result = await run_in_threadpool(
            session.set_atom, episode(request), body["frame"], body["atom"], body["value"]
        )
        return JSONResponse(result)

    async def take_oracle(request: Request) -> Response:
        return JSONResponse(await run_in_threadpool(session.take_oracle, episode(request)))

    async def set_checked(request: Request) -> Response:
        body = await _body(request, "checked")
        if not isinstance(body["checked"], bool):
            raise BadRequest("'checked' must be true or false")
        result = await run_in_threadpool(session.set_checked, episode(request), body["checked"])
        return JSONResponse(result)

    async def undo(request: Request) -> Response:
        changed = await run_in_threadpool(session.undo)
        if changed is None:
            return JSONResponse({"episode": None})
        view = await run_in_threadpool(session.episode_view, changed)
        return JSONResponse({"episode": changed, "view": view})

    async def export(request: Request) -> Response:
        if request.method == "POST":
            await run_in_threadpool(session.start_export)
        return JSONResponse(dataclasses.asdict(session.export_progress))

    async def index(request: Request) -> Response:
        return FileResponse(STATIC / "index.html", headers={"Cache-Control": "no-cache"})

    e = "/api/episodes/{episode:int}"
    routes = [
        Route("/", index),
        Route("/api/session", call(summary)),
        Route(e, call(view)),
        Route(e + "/channels", call(channels)),
        Route(e + "/video/{key:str}", call(video)),
        Route(e + "/video/{key:str}/sheet/{index:int}.jpg", call(sheet)),
        Route(e + "/atoms", call(set_atom), methods=["POST"]),
        Route(e + "/oracle", call(take_oracle), methods=["POST"]),
        Route(e + "/checked", call(set_checked), methods=["POST"]),
        Route("/api/undo", call(undo), methods=["POST"]),
        Route("/api/export", call(export), methods=["GET", "POST"]),
        Mount("/static", StaticFiles(directory=STATIC), name="static"),
    ]
    return Starlette(routes=routes, middleware=[Middleware(LoopbackGuard)])
