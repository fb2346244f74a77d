"""``projrender serve``: the page, its WebSocket, the config watched.

Starlette serves one page and one WebSocket on uvicorn; the renders run on
a worker thread (they release the GIL in their kernels), the watcher
(watchfiles) on the event loop.

The protocol. The page sends JSON text messages: ``{"type": "render",
"id": N, "state": {"u": {...}, "set": {...}}, "draft": bool}``. The server
answers each with a binary message: 4 bytes (big-endian length of the
header), the header (JSON: ``type: "picture"``, the id, width, height,
the panels' boxes, the cameras' poses, and for an exact picture the
state's config and its overrides as YAML), then the pixels as raw sRGB
bytes, row-major (lossless). Each connection renders one state at a time
and only the newest it was sent (a state superseded while another renders
is dropped); a draft with nothing newer behind it is followed by the exact
picture of the same state. A bad message or state is answered with
``{"type": "error", "id": N, "lines": [...]}`` and the connection stays
open. ``{"type": "save_sweep", "id": N, "keyframes": [state, ...]}`` and
``{"type": "save_figure", "id": N, "state": state}`` write into the live
folder (``live.saving``) and are answered with ``{"type": "saved", "id":
N, "kind": "sweep" | "figure", ...}``: the paths written. When the config (or a mesh) is saved, every page gets ``{"type":
"config", ...}`` and its state rendered again; a config that fails
validation gets ``{"type": "config_error", "lines": ["error: ..."]}``
and the last good config stays loaded.

Security, as Jupyter does it: the server binds 127.0.0.1 unless told
otherwise; every request needs the random token printed in the URL; a
WebSocket from another origin is refused; nothing a client sends names a
file; a state is validated as a config is, with the config's limits.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import logging
import secrets
import socket
import struct
from pathlib import Path

import anyio
from starlette.applications import Starlette
from starlette.requests import Request
from starlette.responses import HTMLResponse, PlainTextResponse
from starlette.routing import Route, WebSocketRoute
from starlette.websockets import WebSocket, WebSocketDisconnect

from ..errors import ConfigError, error_lines
from ..output.jsonfile import dumps
from . import saving
from .session import Session

log = logging.getLogger("projrender")

ASSETS = Path(__file__).with_name("assets")
#: What a page may send: a state to render, its keyframes to save as a sweep, its state to save as a figure.
MESSAGES = ("render", "save_sweep", "save_figure")
#: Largest message a page may send (a state is a few kilobytes).
MAX_MESSAGE_BYTES = 1 << 20
#: Seconds uvicorn waits for open connections when it stops.
GRACEFUL_SHUTDOWN_S = 2.0
#: How long the watcher gathers changes before it reloads (an editor's save is several writes), and how
#: often it looks for more: milliseconds.
WATCH_DEBOUNCE_MS, WATCH_STEP_MS = 40, 10


class Hub:
    """What every connection shares: the loaded session (replaced when the
    config is saved and still valid), the last load error, the connections."""

    def __init__(self, config: Path, threads: int | None, token: str, origins: set[str]):
        self.config, self.threads, self.token, self.origins = Path(config), threads, token, origins
        self.session = Session(self.config, threads)  # ConfigError: the CLI's error lines, before serving
        self.error: list[str] | None = None
        self.clients: set[Client] = set()

    async def reload(self) -> None:
        """Load the config again; on success every page gets the new one and its
        state rendered again, else the error lines (the old one stays)."""
        try:
            session = await anyio.to_thread.run_sync(Session, self.config, self.threads)
        except ConfigError as exc:
            self.error = error_lines(exc)
            for client in list(self.clients):
                await client.send_json({"type": "config_error", "lines": self.error})
            return
        self.session, self.error = session, None
        for client in list(self.clients):
            await client.send_json({"type": "config", **session.describe()})
            client.again()

    async def watch(self, stop: anyio.Event) -> None:
        """Reload when the config or a mesh it reads changes (their folders are
        watched: editors replace files on save)."""
        import watchfiles

        while not stop.is_set():
            files = {p.resolve() for p in self.session.files}
            folders = sorted({str(p.parent) for p in files})
            async for changes in watchfiles.awatch(*folders, stop_event=stop, debounce=WATCH_DEBOUNCE_MS,
                                                   step=WATCH_STEP_MS, recursive=False):
                if any(Path(path).resolve() in files for _, path in changes):
                    await self.reload()
                    break  # the files may have changed (a new mesh): watch them afresh


class Client:
    """One page's connection: the newest state it asked for, rendered one at a time."""

    def __init__(self, hub: Hub, ws: WebSocket):
        self.hub, self.ws = hub, ws
        self.latest: dict | None = None  # the newest render request not yet rendered
        self.shown: dict | None = None  # the last request rendered (to render again on reload)
        self.wake = asyncio.Event()
        self.saves: set[asyncio.Task] = set()  # saves under way (held: a task nobody holds may be collected)

    def again(self) -> None:
        """Render the last state again, exactly (the config changed)."""
        if self.latest is None and self.shown is not None:
            self.latest = {**self.shown, "draft": False}
        self.wake.set()

    async def send_json(self, data: dict) -> None:
        with contextlib.suppress(Exception):  # a page that left: nothing to tell
            await self.ws.send_text(json.dumps(data))

    async def receive(self) -> None:
        while True:
            text = await self.ws.receive_text()
            try:
                message = json.loads(text)
                if not isinstance(message, dict) or message.get("type") not in MESSAGES:
                    raise ValueError(f"a message is {{\"type\": one of {', '.join(MESSAGES)}, \"id\": N, ...}}")
                if not isinstance(message.get("id"), int) or isinstance(message.get("id"), bool):
                    raise ValueError("message.id: a whole number")
            except ValueError as exc:  # JSONDecodeError too
                await self.send_json({"type": "error", "id": None, "lines": [f"error: message: {exc}"]})
                continue
            if message["type"] == "render":
                self.latest = {"id": message["id"], "state": message.get("state"),
                               "draft": bool(message.get("draft"))}
                self.wake.set()
            else:  # a save: beside the renders, answered when written
                self.saves.add(asyncio.create_task(self.save(message)))

    async def save(self, message: dict) -> None:
        session = self.hub.session
        try:
            if message["type"] == "save_sweep":
                written = await anyio.to_thread.run_sync(saving.save_sweep, session, message.get("keyframes"))
            else:
                written = await anyio.to_thread.run_sync(saving.save_figure, session, message.get("state"))
        except (ConfigError, OSError) as exc:
            await self.send_json({"type": "error", "id": message["id"], "lines": error_lines(exc)})
        else:
            await self.send_json({"type": "saved", "id": message["id"], "kind": message["type"][5:], **written})
        finally:
            self.saves.discard(asyncio.current_task())

    async def render(self) -> None:
        while True:
            await self.wake.wait()
            self.wake.clear()
            request, self.latest = self.latest, None
            if request is None:
                continue
            session = self.hub.session
            try:
                picture = await anyio.to_thread.run_sync(session.render, request["state"], request["draft"])
            except ConfigError as exc:
                await self.send_json({"type": "error", "id": request["id"], "lines": error_lines(exc)})
                continue
            self.shown = request
            header = dumps({"type": "picture", "id": request["id"], **picture.meta}).encode()
            await self.ws.send_bytes(struct.pack(">I", len(header)) + header + picture.pixels.tobytes())
            if request["draft"] and self.latest is None:  # nothing newer: settle on the exact picture
                self.latest = {**request, "draft": False}
                self.wake.set()


def make_app(hub: Hub) -> Starlette:
    """The page and its WebSocket, both behind the token."""

    def authorised(params) -> bool:
        return secrets.compare_digest(str(params.get("token", "")), hub.token)

    async def page(request: Request):
        if not authorised(request.query_params):
            return PlainTextResponse("403: this page needs the token printed by projrender serve", 403)
        html = (ASSETS / "live.html").read_text(encoding="utf-8")
        html = html.replace("/*LIVE_CSS*/", (ASSETS / "live.css").read_text(encoding="utf-8"))
        html = html.replace("/*LIVE_JS*/", (ASSETS / "live.js").read_text(encoding="utf-8"))
        return HTMLResponse(html, headers={"Cache-Control": "no-store", "X-Frame-Options": "DENY",
                                           "Content-Security-Policy": "default-src 'self'; "
                                           "script-src 'unsafe-inline'; style-src 'unsafe-inline'; "
                                           "connect-src 'self'; img-src 'self' data:"})

    async def socket_route(ws: WebSocket):
        origin = ws.headers.get("origin")
        if not authorised(ws.query_params) or (origin is not None and origin not in hub.origins):
            await ws.close(code=1008)  # before accepting: the handshake is refused (HTTP 403)
            return
        await ws.accept()
        client = Client(hub, ws)
        hub.clients.add(client)
        await client.send_json({"type": "config", **hub.session.describe()})
        if hub.error:
            await client.send_json({"type": "config_error", "lines": hub.error})
        renderer = asyncio.create_task(client.render())
        try:
            await client.receive()  # until the page leaves
        except WebSocketDisconnect:
            pass
        finally:
            hub.clients.discard(client)
            renderer.cancel()  # a render under way finishes on its thread; nothing is sent
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await renderer

    @contextlib.asynccontextmanager
    async def lifespan(app):
        stop = anyio.Event()
        async with anyio.create_task_group() as tasks:
            tasks.start_soon(hub.watch, stop)
            yield
            stop.set()
            tasks.cancel_scope.cancel()

    return Starlette(routes=[Route("/", page), WebSocketRoute("/ws", socket_route)], lifespan=lifespan)


def bind(host: str, port: int) -> socket.socket:
    """A listening socket on (host, port) (port 0: any free one); OSError
    (EADDRINUSE: the port is in use) for the CLI to report."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host, port))
    except OSError:
        sock.close()
        raise
    sock.listen(64)
    return sock


def origins_of(host: str, port: int) -> set[str]:
    """The origins a page of this server has (the loopback names are one machine)."""
    names = {host, f"[{host}]"} if ":" in host else {host}
    if host in ("127.0.0.1", "localhost", "::1"):
        names |= {"127.0.0.1", "localhost", "[::1]"}
    return {f"http://{name}:{port}" for name in names}


def serve(config: Path, host: str, port: int, threads: int | None, announce) -> None:
    """Serve ``config`` until interrupted (KeyboardInterrupt, after a clean
    shutdown). ``announce(url)`` is called once the socket listens.
    ConfigError for a bad config, OSError for a port that cannot be bound."""
    import uvicorn

    sock = bind(host, port)
    port = sock.getsockname()[1]
    token = secrets.token_urlsafe(24)
    try:
        hub = Hub(config, threads, token, origins_of(host, port))
    except BaseException:
        sock.close()
        raise
    shown = f"[{host}]" if ":" in host else host
    server = uvicorn.Server(uvicorn.Config(make_app(hub), log_level="warning", ws="websockets-sansio",
                                           ws_max_size=MAX_MESSAGE_BYTES, lifespan="on",
                                           timeout_graceful_shutdown=GRACEFUL_SHUTDOWN_S))
    announce(f"http://{shown}:{port}/?token={token}")
    server.run(sockets=[sock])
    # Once started, uvicorn stops only on SIGINT or SIGTERM, and re-raises the signal as it returns;
    # but asyncio's runner can take a SIGINT raised as its task ends for a cancel of a task already
    # done, and return normally (a rare exit status 0 for Ctrl-C). Say it ourselves.
    if server.started:
        raise KeyboardInterrupt
