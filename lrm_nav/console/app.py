"""The dispatch console's web side: the page, its JSON API (docs/INTERFACES.md, "Dispatch console") and the
live websocket, on FastAPI. ``create_app`` takes the stack through a ``link`` (ros_link.StackLink on a running
stack: ``live()``, ``estop()``, ``reset()``, ``latched()``, ``where()``), so the same app serves a test.

Every request that moves the chair (a transport, a cancel) or clears a stop needs the token
(``Authorization: Bearer <token>``); a stop needs none: anyone may stop the chair. Bad input gets a 4xx with
the reason and changes nothing: malformed JSON or fields (422), unknown places (400), a body over
MAX_BODY (413), more than the rate allows from one client (429), a full queue (409)."""

from __future__ import annotations

import asyncio
import hmac
import math
import time
from collections import defaultdict, deque
from pathlib import Path

from fastapi import Depends, FastAPI, HTTPException, Path as PathParam, Request, WebSocket
from fastapi.responses import FileResponse, JSONResponse, PlainTextResponse, Response
from fastapi.staticfiles import StaticFiles
from pydantic import BaseModel, ConfigDict, Field, StrictInt
from starlette.middleware.trustedhost import TrustedHostMiddleware

from lrm_nav.console.store import MAX_PRIORITY, QueueFull, TransportStore

STATIC = Path(__file__).parent / "static"
MAX_BODY = 4096  # bytes: a transport request is under 200
MAX_QUEUE = 50  # queued transports at most
RATE = (20, 10.0)  # at most 20 changing requests (POST, DELETE) per client in 10 s
MAX_SOCKETS = 32  # live pages at once
LIVE_RATE_HZ = 5.0  # full state to each page this often
POSE_PERIOD_S = 0.05  # and each new pose within this


class TransportRequest(BaseModel):
    """``POST /api/transports``: from and to are the site's place names (``GET /api/places``)."""

    model_config = ConfigDict(extra="forbid", populate_by_name=True)
    origin: str = Field(alias="from", min_length=1, max_length=64)
    destination: str = Field(alias="to", min_length=1, max_length=64)
    priority: StrictInt = Field(0, ge=0, le=MAX_PRIORITY, description="0 routine .. 9; higher goes first")
    patient: str = Field("", max_length=64, description="a patient reference (optional)")


class Limits:
    """Per-client sliding window over changing requests."""

    def __init__(self, count: int, window: float):
        self.count, self.window = count, window
        self.seen: dict[str, deque] = defaultdict(deque)

    def allow(self, client: str) -> bool:
        now = time.monotonic()
        if len(self.seen) > 1024:  # forget the clients that have gone quiet
            for quiet in [c for c, q in self.seen.items() if not q or now - q[-1] > self.window]:
                del self.seen[quiet]
        seen = self.seen[client]
        while seen and now - seen[0] > self.window:
            seen.popleft()
        if len(seen) >= self.count:
            return False
        seen.append(now)
        return True


class BodyLimit:
    """ASGI middleware: a request body over ``limit`` bytes is answered 413 before any route sees it (by its
    Content-Length, or, where none is given, as it arrives: the body is read here, then handed on)."""

    def __init__(self, app, limit: int):
        self.app, self.limit = app, limit

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        length = dict(scope["headers"]).get(b"content-length")
        if length is not None and (not length.isdigit() or int(length) > self.limit):
            return await self._refuse(send)
        if scope["method"] not in ("POST", "PUT", "PATCH", "DELETE"):
            return await self.app(scope, receive, send)
        body = b""
        while True:
            message = await receive()
            if message["type"] != "http.request":
                return  # the client went away
            body += message.get("body", b"")
            if len(body) > self.limit:
                return await self._refuse(send)
            if not message.get("more_body", False):
                break
        handed = False

        async def replay():
            nonlocal handed
            if handed:
                return await receive()
            handed = True
            return {"type": "http.request", "body": body, "more_body": False}

        await self.app(scope, replay, send)

    async def _refuse(self, send):
        body = f'{{"detail": "request body over {self.limit} bytes"}}'.encode()
        await send({"type": "http.response.start", "status": 413,
                    "headers": [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode())]})
        await send({"type": "http.response.body", "body": body})


def eta_seconds(link, dispatcher, transport, speed: float) -> float | None:
    """The time left of the transport under way (s): the controller's estimate for the goal under way, the
    straight-line rest of its goals at ``speed``, and the boarding still to come."""
    if transport is None or dispatcher is None:
        return None
    live = link.live()
    goals = list(dispatcher.current_goals)
    status, feedback = live.get("mission_status") or {}, live.get("feedback") or {}
    current = status.get("goal")
    index = 0
    if current is not None:
        points = [dispatcher.site.point(g) for g in goals]
        near = [i for i, p in enumerate(points) if math.hypot(p[0] - current[0], p[1] - current[1]) < 1e-3]
        index = near[0] if near else 0
    here = link.where()
    if feedback.get("time_remaining") is not None and goals:
        left = feedback["time_remaining"]
        rest = dispatcher.site.length(None, goals[index:])
    else:
        left, rest = 0.0, dispatcher.site.length(here, goals[index:]) if goals else 0.0
    if transport.leg == "to pickup":
        left += dispatcher.settings.board_s
    boarding = dispatcher.boarding_until
    if boarding is not None:
        left += max(0.0, boarding - time.monotonic())
    return round(left + rest / speed, 1)


def finite(value):
    """``value`` with every float that is not finite as None (JSON has no NaN): what a stray NaN in a
    message must not do is break the page's state."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite(v) for v in value]
    return value


def masked(transport: dict, signed_in: bool) -> dict:
    """A transport as shown to whoever asks: the patient reference only to staff with the token."""
    if not signed_in and transport.get("patient"):
        return {**transport, "patient": "(sign in to see)"}
    return transport


def create_app(store: TransportStore, site, link, token: str, dispatcher=None, speed: float = 0.5,
               live_rate_hz: float = LIVE_RATE_HZ, allowed_hosts: list | None = None) -> FastAPI:
    """The app; ``allowed_hosts``: the Host headers it answers (a loopback console answers only its own
    names: a page elsewhere that rebinds a DNS name to 127.0.0.1 gets nothing), None for any."""
    app = FastAPI(title="lrm_nav dispatch console", version="1.0",
                  description="Transport requests, the chair's live state and its stop (docs/INTERFACES.md).")
    limits = Limits(*RATE)

    @app.middleware("http")
    async def rate(request: Request, call_next):
        # A stop is never refused for the rate: a flood must not lock STOP out.
        if request.method in ("POST", "DELETE", "PUT", "PATCH") and request.url.path != "/api/estop":
            client = request.client.host if request.client else "?"
            if not limits.allow(client):
                return JSONResponse({"detail": f"too many requests: at most {RATE[0]} in {RATE[1]:g} s"},
                                    status_code=429)
        return await call_next(request)

    app.add_middleware(BodyLimit, limit=MAX_BODY)
    if allowed_hosts is not None:
        app.add_middleware(TrustedHostMiddleware, allowed_hosts=list(allowed_hosts))
    sockets = {"open": 0}

    def has_token(given: str) -> bool:
        return hmac.compare_digest(given.strip().encode(), token.encode())

    def is_staff(request: Request) -> bool:
        scheme, _, value = request.headers.get("authorization", "").partition(" ")
        return scheme.lower() == "bearer" and has_token(value)

    def signed_in(request: Request) -> None:
        if not is_staff(request):
            raise HTTPException(401, "this needs the console's token (Authorization: Bearer <token>)",
                                headers={"WWW-Authenticate": "Bearer"})

    def known(name: str, role: str) -> None:
        if name not in site.places:
            raise HTTPException(400, f"unknown place {name!r} for {role!r} (one of {', '.join(site.places)})")

    def found(transport_id: int):
        transport = store.get(transport_id)
        if transport is None:
            raise HTTPException(404, f"no transport {transport_id}")
        return transport

    @app.get("/", include_in_schema=False)
    def page():
        return FileResponse(STATIC / "index.html")

    @app.get("/favicon.ico", include_in_schema=False)
    def favicon():
        return Response(status_code=204)

    app.mount("/static", StaticFiles(directory=STATIC), name="static")

    @app.get("/api/places")
    def places():
        from lrm_nav.console.site import place_json

        return [place_json(p) for p in site.places.values()]

    @app.get("/api/map")
    def site_map():
        return site.map_json()

    def state(staff: bool) -> dict:
        active = store.active()
        live = link.live()
        mission = None
        if active is not None:
            mission = {**masked(active.as_json(), staff), "status": live.get("mission_status"),
                       "eta_s": eta_seconds(link, dispatcher, active, speed)}
        return finite({"time": time.time(), **live, "mission": mission,
                       "queue": [masked(t.as_json(), staff) for t in store.queue()]})

    @app.get("/api/state")
    def get_state(request: Request):
        return state(is_staff(request))

    @app.get("/api/auth", dependencies=[Depends(signed_in)])
    def check_token():
        return {"signed_in": True}

    @app.post("/api/transports", status_code=201, dependencies=[Depends(signed_in)])
    def request_transport(request: TransportRequest):
        known(request.origin, "from")
        known(request.destination, "to")
        if request.origin == request.destination:
            raise HTTPException(400, f"from and to are the same place ({request.origin})")
        try:
            transport = store.add(request.origin, request.destination, request.priority, request.patient,
                                  max_queued=MAX_QUEUE)
        except QueueFull as err:
            raise HTTPException(409, str(err)) from None
        return {"id": transport.id}

    @app.get("/api/transports")
    def history(request: Request, limit: int = 200):
        staff = is_staff(request)
        return [masked(t.as_json(), staff) for t in store.history(max(1, min(int(limit), 10000)))]

    @app.get("/api/transports.csv", response_class=PlainTextResponse, dependencies=[Depends(signed_in)])
    def history_csv():
        return PlainTextResponse(store.csv(), media_type="text/csv",
                                 headers={"Content-Disposition": 'attachment; filename="transports.csv"'})

    TransportId = PathParam(ge=1, le=2**62, description="a transport's id")  # noqa: N806

    @app.get("/api/transports/{transport_id}")
    def transport(request: Request, transport_id: int = TransportId):
        return masked(found(transport_id).as_json(), is_staff(request))

    @app.delete("/api/transports/{transport_id}", dependencies=[Depends(signed_in)])
    def cancel(transport_id: int = TransportId):
        transport = found(transport_id)
        ended = dispatcher.cancel(transport_id) if dispatcher is not None else store.finish(
            transport_id, "cancelled", "cancelled by staff")
        if not ended:
            raise HTTPException(409, f"transport {transport_id} has already ended ({transport.state})")
        return store.get(transport_id).as_json()

    @app.post("/api/estop")
    def estop():
        heard = link.estop()
        if not heard:
            raise HTTPException(503, "the stop went out on /lrm/estop but no node hears it: use the chair's own "
                                     "stop button")
        return {"estop": True, "heard_by": heard}

    @app.post("/api/estop/reset", dependencies=[Depends(signed_in)])
    def reset():
        cleared, message = link.reset()
        if not cleared:
            raise HTTPException(409, f"the emergency stop was not cleared: {message}")
        return {"estop": False, "message": message}

    @app.websocket("/ws")
    async def live(socket: WebSocket):
        if sockets["open"] >= MAX_SOCKETS:
            await socket.close(code=1013, reason=f"at most {MAX_SOCKETS} live pages")
            return
        staff = has_token(socket.query_params.get("token", ""))
        await socket.accept()
        sockets["open"] += 1
        period = 1.0 / live_rate_hz
        try:
            await socket.send_json({"type": "map", "map": site.map_json()})
            sent_pose, next_state = -1, time.monotonic()
            while True:
                now = time.monotonic()
                if now >= next_state:
                    await socket.send_json({"type": "state", "state": await asyncio.to_thread(state, staff)})
                    next_state = max(next_state + period, now)  # on the rate's own beat, not after each send
                    sent_pose = link.pose_seq
                elif link.pose_seq != sent_pose and link.pose is not None:
                    sent_pose = link.pose_seq
                    await socket.send_json({"type": "pose", "pose": finite(link.pose), "time": time.time()})
                await asyncio.sleep(max(0.005, min(POSE_PERIOD_S, next_state - time.monotonic())))
        except Exception:  # noqa: BLE001: a page gone away (however its server says so) ends its socket alone
            return
        finally:
            sockets["open"] -= 1

    return app
