"""The studio's web app: a small Starlette (ASGI) app served by uvicorn, plots drawn by uPlot.

Routes: ``/`` the page; ``/static/…`` its script and style, and uPlot's
(``static/vendor/``, uPlot 1.6.32, MIT; nothing is loaded from another host).
``POST /api/form``, ``/api/simulate``, ``/api/scenario.toml`` (the first
controller's file), ``/api/scenarios.zip`` (every controller's),
``/api/trajectory.csv`` and ``/api/monte-carlo`` take the page state (see
:mod:`prescribed.studio.documents`) as JSON.

Only the page the studio served may call the API (:mod:`.guard`: token,
``Host``, ``Origin``, JSON only). A request may name only the laws, signal
classes and files the studio found itself (:mod:`.catalogue`); nothing is
imported because of a request. Every request is bounded: the body at
:data:`MAX_BODY_BYTES`, sent within :data:`BODY_TIMEOUT`, nested at most
:data:`MAX_JSON_DEPTH` deep; the upload at 1 MiB, a simulated run at 120 s
and 120,000 control periods, at most four controllers, a Monte-Carlo at 500
runs; simulations run one at a time in a worker process (:mod:`.worker`),
stopped at :data:`TIME_LIMIT` (:data:`MONTE_CARLO_LIMIT` for a Monte-Carlo)
wall-clock seconds (HTTP 504). Invalid input gets HTTP 422 with ``{"error":
{"field", "message", "controller"}}``, ``message`` being the one line the
command line prints after ``prescribed: error:``; an unexpected failure gets
500 with its message, and the server keeps serving.
"""

from __future__ import annotations

import json
import re
import threading
import time
import traceback
from pathlib import Path

import anyio
from starlette.applications import Starlette
from starlette.concurrency import run_in_threadpool
from starlette.requests import Request
from starlette.responses import HTMLResponse, JSONResponse, Response
from starlette.routing import Mount, Route
from starlette.staticfiles import StaticFiles

from ..errors import ScenarioError
from . import catalogue, documents, runs
from .guard import Guard, new_token
from .worker import (
    POLL,
    JobFailedError,
    OverMemoryError,
    StoppedError,
    TimedOutError,
    Worker,
)

STATIC = Path(__file__).with_name("static")
#: Largest request body, bytes (a 1 MiB upload and the rest of the state).
MAX_BODY_BYTES = 2 * (1 << 20) + 65_536
#: How long a request waits for the simulator before it is told the server is busy, s.
BUSY_WAIT = 60.0
#: Wall-clock limits of a run (a first one compiles the loop and law) and of a Monte-Carlo, s.
TIME_LIMIT, MONTE_CARLO_LIMIT = 180.0, 60.0
#: Wall-clock limit of the warm-up run at start (a fresh clone compiles everything), s.
WARM_LIMIT = 600.0
#: How long a client may take to send a request's body, s.
BODY_TIMEOUT = 10.0
#: Deepest nesting of arrays and objects in a request.
MAX_JSON_DEPTH = 32

_JSON_TOKENS = re.compile(rb'"(?:[^"\\]|\\.)*"|[\[\]{}]')


class _RefusedError(Exception):
    def __init__(self, status: int, field: str, message: str):
        super().__init__(message)
        self.status, self.field, self.message = status, field, message


def json_depth(body: bytes) -> int:
    """The deepest nesting of arrays and objects in a JSON text (strings skipped)."""
    depth = deepest = 0
    for match in _JSON_TOKENS.finditer(body):
        token = match.group()
        if token in (b"[", b"{"):
            depth += 1
            deepest = max(deepest, depth)
        elif token in (b"]", b"}"):
            depth -= 1
    return deepest


async def _body(request: Request) -> bytes:
    length = request.headers.get("content-length")
    if length is not None and (not length.isdigit() or int(length) > MAX_BODY_BYTES):
        raise _RefusedError(413, "upload", f"the request is larger than {MAX_BODY_BYTES} bytes")
    body = bytearray()
    async for chunk in request.stream():
        body += chunk
        if len(body) > MAX_BODY_BYTES:
            raise _RefusedError(413, "upload", f"the request is larger than {MAX_BODY_BYTES} bytes")
    return bytes(body)


async def _state(request: Request, body_timeout: float = BODY_TIMEOUT) -> dict:
    try:
        with anyio.fail_after(body_timeout):
            body = await _body(request)
    except TimeoutError:
        raise _RefusedError(
            408, "", f"the request's body did not arrive within {body_timeout:g} s"
        ) from None
    if json_depth(body) > MAX_JSON_DEPTH:
        raise _RefusedError(400, "", f"the request nests deeper than {MAX_JSON_DEPTH} levels")
    try:
        state = json.loads(body or b"{}")
    except (ValueError, UnicodeDecodeError) as exc:
        raise _RefusedError(400, "", f"the request is not JSON: {exc}") from None
    if not isinstance(state, dict):
        raise _RefusedError(400, "", "the request must be a JSON object")
    return state


def _error(status: int, field: str, message: str, controller=None) -> JSONResponse:
    return JSONResponse(
        {"error": {"field": field, "message": message, "controller": controller}},
        status_code=status,
    )


def create_app(
    served: dict[str, documents.Base],
    initial: str,
    folder: Path | None = None,
    warm: bool = False,
    token: str | None = None,
    bound: str = "127.0.0.1",
    time_limit: float = TIME_LIMIT,
    monte_carlo_limit: float = MONTE_CARLO_LIMIT,
    body_timeout: float = BODY_TIMEOUT,
) -> Guard:
    """The studio's app serving ``served`` (name → :class:`~.documents.Base`), ``initial`` first.

    Parameters
    ----------
    folder : path, optional
        The served folder: searched for ``module:Class`` laws (found when the
        app starts, found again when its ``.py`` files change) and holding the
        files an uploaded scenario may name.
    warm : bool
        Compile (or load) the first scenario's loop and law at once, before the page asks.
    token : str, optional
        The launch's secret (a fresh one by default; the app's ``token``).
    bound : str
        The address the server listens on (see :func:`.guard.host_allowed`).
    time_limit, monte_carlo_limit : float
        Wall-clock limits of a run and of a Monte-Carlo request, s.
    body_timeout : float
        How long a client may take to send a request's body, s.

    Returns
    -------
    Guard
        The ASGI app; ``close()`` stops its simulations (the server calls it on SIGTERM).
    """
    lock = threading.Lock()
    searched = [p for p in {b.folder for b in served.values()} | {folder} if p is not None]
    worker = Worker(served, folder)
    found = {"signature": None, "catalogue": None}

    def current() -> tuple:
        """The catalogue of laws, found again when a ``.py`` file of the folders changed."""
        now = catalogue.signature(searched)
        if now != found["signature"] or found["catalogue"] is None:
            found["catalogue"] = catalogue.find(searched, served)
            found["signature"] = now
        return found["catalogue"], now

    def check(state: dict) -> tuple:
        docs, base = documents.documents(state, served, folder)
        offered, generation = current()
        catalogue.check_documents(docs, base, offered, folder)
        return generation

    def locked(name: str, state: dict, limit: float):
        waited = time.monotonic() + BUSY_WAIT
        while not lock.acquire(timeout=POLL):
            if worker.stopping.is_set() or time.monotonic() > waited:
                raise _RefusedError(503, "", "the simulator is busy; try again")
        try:
            generation = check(state)
            return worker.call(name, state, limit, generation)
        except TimedOutError:
            raise _RefusedError(
                504,
                "",
                f"the simulation did not finish within {limit:g} s and was stopped (timed out)",
            ) from None
        except OverMemoryError as exc:
            raise _RefusedError(503, "", f"the simulation was {exc}") from None
        except StoppedError as exc:
            raise _RefusedError(503, "", str(exc)) from None
        finally:
            lock.release()

    def endpoint(name: str, answer, limit: float = time_limit):
        async def handle(request: Request) -> Response:
            try:
                state = await _state(request, body_timeout)
                return answer(await run_in_threadpool(locked, name, state, limit))
            except _RefusedError as exc:
                return _error(exc.status, exc.field, exc.message)
            except documents.PageError as exc:
                return _error(422, exc.field, str(exc), exc.controller)
            except ScenarioError as exc:
                return _error(422, exc.field, str(exc))
            except JobFailedError as exc:  # a law that raised, a bug: reported, and serving goes on
                print(f"prescribed studio: {exc}", flush=True)
                return _error(500, "", str(exc))
            except Exception as exc:
                traceback.print_exc()
                return _error(500, "", f"{type(exc).__name__}: {exc}")

        return handle

    def toml_answer(text: str) -> Response:
        return Response(
            text,
            media_type="application/toml",
            headers={"content-disposition": 'attachment; filename="scenario.toml"'},
        )

    def zip_answer(data: bytes) -> Response:
        return Response(
            data,
            media_type="application/zip",
            headers={"content-disposition": 'attachment; filename="scenarios.zip"'},
        )

    def csv_answer(data: bytes) -> Response:
        return Response(
            data,
            media_type="text/csv",
            headers={"content-disposition": 'attachment; filename="trajectory.csv"'},
        )

    async def index(request: Request) -> Response:
        return HTMLResponse(
            (STATIC / "index.html").read_text(encoding="utf-8"),
            headers={"cache-control": "no-store"},
        )

    async def options(request: Request) -> Response:
        offered = (await run_in_threadpool(current))[0]
        return JSONResponse(
            {
                "scenarios": list(served),
                "initial": initial,
                "kinds": list(offered.offered),
                "limits": {
                    "duration": documents.MAX_DURATION,
                    "controllers": documents.MAX_CONTROLLERS,
                    "upload": documents.MAX_UPLOAD_BYTES,
                    "monte_carlo": runs.MAX_MONTE_CARLO_RUNS,
                    "points": runs.MAX_POINTS,
                    "seconds": time_limit,
                    "monte_carlo_seconds": monte_carlo_limit,
                },
            },
            headers={"cache-control": "no-store"},
        )

    def warm_up():
        try:
            locked("warm", {"base": {"scenario": initial}}, WARM_LIMIT)
        except Exception as exc:  # the page reports it when it asks; this is only a head start
            print(f"prescribed studio: warming up: {getattr(exc, 'message', exc)}", flush=True)

    if warm:
        threading.Thread(target=warm_up, daemon=True).start()
    routes = [
        Route("/", index),
        Route("/api/options", options),
        Route("/api/form", endpoint("form", JSONResponse), methods=["POST"]),
        Route("/api/simulate", endpoint("simulate", JSONResponse), methods=["POST"]),
        Route("/api/scenario.toml", endpoint("scenario_toml", toml_answer), methods=["POST"]),
        Route("/api/scenarios.zip", endpoint("scenarios_zip", zip_answer), methods=["POST"]),
        Route("/api/trajectory.csv", endpoint("trajectory", csv_answer), methods=["POST"]),
        Route(
            "/api/monte-carlo",
            endpoint("monte_carlo", JSONResponse, monte_carlo_limit),
            methods=["POST"],
        ),
        Mount("/static", StaticFiles(directory=STATIC), name="static"),
    ]
    app = Guard(Starlette(routes=routes), token or new_token(), bound)
    app.close = worker.close
    return app
