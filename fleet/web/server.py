"""The web view's HTTP server (aiohttp), in a thread of its own.

    server = WebServer(view, ("127.0.0.1", 8765), token=token, command=queue.put)
    url = server.start()          # http://127.0.0.1:8765/ (port 0: a free one)
    ...
    server.stop()

Routes: `GET /` the page (its script and styles are package data, `fleet/web/static/`);
`GET /api/state[?t=SECONDS]`; `GET /api/timeline[?since=N]` (the frames, for replays);
`GET /api/events`, Server-Sent Events: `state` (the state document, at `refresh_s`),
`note` (each new entry of the event list) and `frames` (the frame count, as it grows);
`GET /api/journal` and `GET /api/plan`, downloads of OUTDIR's run.jsonl (its complete lines)
and plan.json; `POST /api/command` with `{"command": "pause" | "resume" | "abort" |
"release DRONE"}` (the console's commands), the token in the `X-Labyrinth-Token` header.

Reads need no token (the page shows what they give). Commands are refused with 403, and
change nothing, without the right token, from another origin (`Origin` or `Sec-Fetch-Site`
say so), or when there is no live run to command. When it listens on a loopback address,
only requests naming a loopback host are served, reads as commands (a page elsewhere cannot
reach it by a name of its own that resolves to 127.0.0.1).
"""

from __future__ import annotations

import asyncio
import hmac
import ipaddress
import json
import threading
from collections.abc import Callable
from importlib import resources

from aiohttp import web

from fleet.console import parse_command
from fleet.errors import FleetInputError
from fleet.manager.events import Operator
from fleet.web.view import RunView
from missions.outdir import JOURNAL_FILE, PLAN_FILE, Outdir

TOKEN_HEADER = "X-Labyrinth-Token"
STATIC = resources.files("fleet.web") / "static"
_TYPES = {"app.js": "text/javascript", "style.css": "text/css"}
_LOOPBACK_NAMES = {"localhost", "127.0.0.1", "::1"}


def _loopback(host: str) -> bool:
    try:
        return host == "localhost" or ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def _sse(event: str, data: object) -> bytes:
    return f"event: {event}\ndata: {json.dumps(data, separators=(',', ':'))}\n\n".encode()


def _read(path) -> bytes:
    try:
        return path.read_bytes()
    except OSError as exc:
        raise web.HTTPNotFound(text=f"{path.name}: {exc.strerror}") from None


def _download(data: bytes, filename: str, content_type: str) -> web.Response:
    disposition = f'attachment; filename="{filename}"'
    return web.Response(
        body=data, content_type=content_type, headers={"Content-Disposition": disposition, "Cache-Control": "no-cache"}
    )


class WebServer:
    def __init__(
        self,
        view: RunView,
        address: tuple[str, int],
        *,
        token: str | None = None,
        command: Callable[[Operator], None] | None = None,
        refresh_s: float = 0.1,
    ):
        self.view = view
        self.host, self.port = address
        self.token = token
        self.command = command
        self.refresh_s = refresh_s
        self.live = command is not None and token is not None
        self._loop = asyncio.new_event_loop()
        self._thread: threading.Thread | None = None
        self._runner: web.AppRunner | None = None
        self._subscribers: set[asyncio.Queue[bytes]] = set()
        self._sent_events = 0
        self._sent_frames = 0
        self._last_state = b""

    # --- lifecycle ------------------------------------------------------------------------------

    def start(self) -> str:
        """Listens and serves in a thread; the page's URL. FleetInputError if it cannot listen."""
        ready = threading.Event()
        failure: list[BaseException] = []

        def serve() -> None:
            asyncio.set_event_loop(self._loop)
            try:
                self._loop.run_until_complete(self._listen())
            except OSError as exc:
                failure.append(exc)
                ready.set()
                return
            ready.set()
            self._loop.create_task(self._refresh_forever())
            self._loop.run_forever()

        self._thread = threading.Thread(target=serve, name="web-view", daemon=True)
        self._thread.start()
        ready.wait()
        if failure:
            raise FleetInputError(f"web view: cannot listen on {self.host}:{self.port}: {failure[0]}")
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{host}:{self.port}/"

    async def _listen(self) -> None:
        app = web.Application(middlewares=[self._only_loopback_names] if _loopback(self.host) else [])
        app.router.add_get("/", self._page)
        app.router.add_get("/static/{name}", self._static)
        app.router.add_get("/api/state", self._state)
        app.router.add_get("/api/timeline", self._timeline)
        app.router.add_get("/api/events", self._events)
        app.router.add_get("/api/journal", self._journal)
        app.router.add_get("/api/plan", self._plan)
        app.router.add_post("/api/command", self._command)
        self._runner = web.AppRunner(app, handle_signals=False, access_log=None, shutdown_timeout=0.5)
        await self._runner.setup()
        site = web.TCPSite(self._runner, self.host, self.port)
        await site.start()
        self.port = self._runner.addresses[0][1]

    def stop(self) -> None:
        if self._thread is None or not self._loop.is_running():
            return
        runner = self._runner
        if runner is not None:
            asyncio.run_coroutine_threadsafe(runner.cleanup(), self._loop).result(timeout=5)
        self._loop.call_soon_threadsafe(self._loop.stop)
        self._thread.join(timeout=5)

    # --- the state, pushed -----------------------------------------------------------------------

    async def _refresh_forever(self) -> None:
        while True:
            try:
                self._refresh()
            except FleetInputError as exc:  # a broken journal: say so once, keep serving what was read
                self._push(_sse("note", {"n": -1, "kind": "trouble", "what": "journal", "detail": str(exc)}))
                return
            await asyncio.sleep(self.refresh_s)

    def _refresh(self) -> None:
        view = self.view
        view.refresh()
        events = view.tracker.events
        for ev in events[self._sent_events :]:  # (a client connecting gets the earlier ones)
            self._push(_sse("note", ev))
        self._sent_events = len(events)
        if not self._subscribers:
            return
        if len(view.frames) != self._sent_frames:
            self._sent_frames = len(view.frames)
            self._push(_sse("frames", {"count": self._sent_frames, "finished": view.finished}))
        state = _sse("state", self._document())
        if state != self._last_state:
            self._last_state = state
            self._push(state)

    def _push(self, message: bytes) -> None:
        for queue in self._subscribers:
            if queue.qsize() > 50:  # a client that does not read: it misses states, not the stream
                continue
            queue.put_nowait(message)

    def _document(self, t_s: float | None = None) -> dict:
        doc = dict(self.view.state(t_s))
        doc["mode"] = "live" if self.live and not self.view.finished else "replay"
        doc["finished"] = self.view.finished
        doc["portals"] = self.view.portals
        return doc

    # --- handlers --------------------------------------------------------------------------------

    @web.middleware
    async def _only_loopback_names(self, request: web.Request, handler):
        name = (request.host or "").rsplit(":", 1)[0].strip("[]") if request.host else ""
        if name not in _LOOPBACK_NAMES and not _loopback(name):
            return web.json_response({"error": f"unknown host {request.host!r}"}, status=403)
        return await handler(request)

    async def _page(self, request: web.Request) -> web.Response:
        html = (STATIC / "index.html").read_text(encoding="utf-8")
        return web.Response(text=html, content_type="text/html", headers={"Cache-Control": "no-cache"})

    async def _static(self, request: web.Request) -> web.Response:
        name = request.match_info["name"]
        if name not in _TYPES:
            raise web.HTTPNotFound()
        text = (STATIC / name).read_text(encoding="utf-8")
        return web.Response(text=text, content_type=_TYPES[name], headers={"Cache-Control": "no-cache"})

    async def _state(self, request: web.Request) -> web.Response:
        t = request.query.get("t")
        try:
            t_s = None if t is None else float(t)
            return web.json_response(self._document(t_s))
        except ValueError:
            return web.json_response({"error": f"t={t!r}: expected seconds after the run's start"}, status=400)

    async def _timeline(self, request: web.Request) -> web.Response:
        try:
            since = max(0, int(request.query.get("since", "0")))
        except ValueError:
            return web.json_response({"error": "since: expected a frame number"}, status=400)
        return web.json_response(self.view.timeline(since), dumps=lambda d: json.dumps(d, separators=(",", ":")))

    async def _journal(self, request: web.Request) -> web.Response:
        data = _read(Outdir(self.view.outdir).journal)
        return _download(data[: data.rfind(b"\n") + 1], JOURNAL_FILE, "application/x-ndjson")  # no torn last line

    async def _plan(self, request: web.Request) -> web.Response:
        return _download(_read(Outdir(self.view.outdir).plan), PLAN_FILE, "application/json")

    async def _events(self, request: web.Request) -> web.StreamResponse:
        resp = web.StreamResponse(headers={"Content-Type": "text/event-stream", "Cache-Control": "no-cache"})
        await resp.prepare(request)
        queue: asyncio.Queue[bytes] = asyncio.Queue()
        await resp.write(_sse("state", self._document()))
        for ev in self.view.tracker.events[-100:]:
            await resp.write(_sse("note", ev))
        self._subscribers.add(queue)
        try:
            while True:
                try:
                    message = await asyncio.wait_for(queue.get(), timeout=10.0)
                except TimeoutError:
                    message = b": still here\n\n"
                await resp.write(message)
        except (ConnectionResetError, asyncio.CancelledError):
            pass
        finally:
            self._subscribers.discard(queue)
        return resp

    async def _command(self, request: web.Request) -> web.Response:
        def refuse(why: str) -> web.Response:
            return web.json_response({"error": why}, status=403)

        origin = request.headers.get("Origin")
        if origin is not None and origin != f"{request.scheme}://{request.host}":
            return refuse(f"cross-origin request from {origin} refused")
        if request.headers.get("Sec-Fetch-Site", "same-origin") not in ("same-origin", "none"):
            return refuse("cross-site request refused")
        if not self.live or self.view.finished:
            return refuse("no live run to command here")
        given = request.headers.get(TOKEN_HEADER, "")
        assert self.token is not None and self.command is not None
        if not hmac.compare_digest(given.encode(), self.token.encode()):
            return refuse(f"bad or missing token (header {TOKEN_HEADER})")
        try:
            body = await request.json()
            op = parse_command(str(body["command"]))
        except FleetInputError as exc:
            return web.json_response({"error": str(exc)}, status=400)
        except (ValueError, KeyError, TypeError):
            return web.json_response({"error": 'expected JSON {"command": "pause"}'}, status=400)
        self.command(op)
        return web.json_response({"accepted": f"{op.action.value}" + (f" {op.drone}" if op.drone else "")})
