"""The HTTP + websocket server (FastAPI on uvicorn): login, the REST endpoints of reports and settings (OpenAPI at
/openapi.json), the page's static files and the rosbridge websocket at /rosbridge. No rospy here: the ROS side is
reached through `HriServices.backend` (topics, services) and `HriServices.ros` (site, diagnostics, settings)."""
import asyncio
import concurrent.futures
import contextlib
import dataclasses
import math
import os
import typing
from typing import Dict, List, Optional

import fastapi
import pydantic
from fastapi import Depends, Request, WebSocket, WebSocketDisconnect
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, JSONResponse, Response
from starlette.exceptions import HTTPException as StarletteHTTPException
from typing_extensions import Annotated

from advanrobot_hri import bridge, guidelines, httpguard, protocol, settings, taskdb

COOKIE = "advanrobot_session"
CLOSE_UNAUTHORIZED = 4401
CLOSE_UNSUPPORTED = 1003   # RFC 6455: a binary frame (rosbridge's JSON comes as text)
# the page's files (relative to web_dir) that are served: its HTML, styles and modules; never node_modules,
# package.json, READMEs or tests. roslibjs is served only at /vendor/roslib.min.js.
SERVED_DIRS = ("css", "js")
ROSLIB = os.path.join("node_modules", "roslib", "build", "roslib.min.js")
AUTH_WAIT_S = 10.0
SESSION_CHECK_S = 1.0


class RosState(typing.Protocol):
    """What the REST side needs from ROS (node.RosState on the robot, mock.FakeRosState in tests)."""

    def site(self): ...                              # latest mission_manager/site as a dict, or None
    def diagnostics(self): ...                       # {name: {"level", "message", "hardware_id", "values"}}
    def apply_operation(self, operation): ...        # -> (applied: bool, note: str)


@dataclasses.dataclass
class HriServices:
    config: typing.Any        # config.HriConfig
    users: typing.Any         # users.UserStore
    sessions: typing.Any      # sessions.SessionStore
    limiter: typing.Any       # sessions.LoginLimiter
    reports: taskdb.TaskReports
    settings: settings.SettingsStore
    backend: typing.Any       # see bridge.py
    ros: typing.Any           # RosState
    clock: typing.Callable[[], float]   # monotonic seconds, for throttles
    clients: set = dataclasses.field(default_factory=set)
    dropped_closed: int = 0   # frames dropped by clients that have gone
    hub: typing.Any = None
    executor: typing.Any = None      # call_service jobs (they may wait service_timeout_s)
    op_executor: typing.Any = None   # the other ops (quick, but they may talk to the master)
    access: typing.Any = None        # access.AccessGate: the websocket's per-role allow-list (None refuses all)

    def __post_init__(self):
        self.hub = self.hub or bridge.TopicHub(self.backend, self.clock)
        self.executor = self.executor or concurrent.futures.ThreadPoolExecutor(8, thread_name_prefix="hri-service")
        self.op_executor = self.op_executor or concurrent.futures.ThreadPoolExecutor(4, thread_name_prefix="hri-op")

    def stats(self):
        clients = list(self.clients)
        per_client = [{"peer": c.peer, "username": c.session.username, "sent": sum(c.queue.sent.values()),
                       "dropped": c.queue.total_dropped(), "queued": len(c.queue), "queued_bytes": c.queue.queued_bytes}
                      for c in clients]
        return {"clients": len(clients), "sessions": len(self.sessions),
                "dropped": self.dropped_closed + sum(c["dropped"] for c in per_client),
                "queued_bytes": sum(c["queued_bytes"] for c in per_client), "topics": self.hub.topics(),
                "per_client": sorted(per_client, key=lambda c: c["peer"])}


# ---- request and response bodies (the OpenAPI schema is generated from them)
class _Strict(pydantic.BaseModel):
    model_config = pydantic.ConfigDict(extra="forbid")


class LoginRequest(_Strict):
    username: str = pydantic.Field(max_length=64)
    password: str = pydantic.Field(max_length=256)


class SessionInfo(pydantic.BaseModel):
    username: str
    role: str
    expires_at: float


class LoginResponse(SessionInfo):
    token: str


class Task(pydantic.BaseModel):
    id: int
    type: str
    start_zone: Optional[str] = None
    zones: List[str]
    requested_by: Optional[str] = None
    start: Optional[float] = None
    end: Optional[float] = None
    status: str
    result: Optional[str] = None
    duration: Optional[float] = None
    distance: Optional[float] = None
    items: Optional[int] = None
    wall_start: Optional[float] = pydantic.Field(None, description="wall-clock time at start [s, UTC epoch]")
    started_at: Optional[str] = pydantic.Field(None, description="wall-clock start, ISO 8601 UTC")
    ended_at: Optional[str] = pydantic.Field(None, description="wall-clock end, ISO 8601 UTC")


class ZoneResult(pydantic.BaseModel):
    """What one zone of the task found (inventory_assessment.zone_result, the rule of every tool)."""

    zone: str
    selected: bool
    filter: str = pydantic.Field(description="products, expected or none (none: raw items are not the zone's stock)")
    items_raw: int = pydantic.Field(description="distinct items read while in the zone")
    items_own: Optional[int] = pydantic.Field(None, description="of them, the zone's own by its site filter")
    items_other: Optional[int] = pydantic.Field(None, description="of them, items of other zones seen from here")
    expected: Optional[int] = pydantic.Field(None, description="items of the zone's expected list")
    found: Optional[int] = None
    missing: Optional[int] = None
    accuracy_pct: Optional[float] = pydantic.Field(None, description="100 found / expected [%]")
    note: str = ""


class TaskDetail(Task):
    items_by_zone: Dict[str, int]
    zone_results: List[ZoneResult] = pydantic.Field(default_factory=list)
    curve: List[List[float]]


class ScheduleIn(_Strict):
    weekday: int = pydantic.Field(ge=0, le=6, description="0 = Monday")
    time: str = pydantic.Field(pattern=r"^([01]\d|2[0-3]):([0-5]\d)$", description="HH:MM, 24 h")
    start_zone: Optional[str] = pydantic.Field(None, max_length=64)
    zones: List[str] = pydantic.Field(min_length=1, max_length=100)
    enabled: bool = True


class Schedule(pydantic.BaseModel):
    id: int
    weekday: int
    time: str
    start_zone: Optional[str] = None
    zones: List[str]
    enabled: bool
    source: Optional[str] = None


class OperationSettings(_Strict):
    configuration: typing.Literal["A", "B", "C"]
    th_twist: float = pydantic.Field(description="[items/s]")
    th_journey: float = pydantic.Field(description="[items/s], < th_twist")
    low_battery_fraction: float = pydantic.Field(description="0..0.99")


class OperationResult(pydantic.BaseModel):
    configuration: str
    th_twist: float
    th_journey: float
    low_battery_fraction: float
    applied: bool
    note: str


class WifiIn(_Strict):
    ssid: str = pydantic.Field(max_length=64)
    security: typing.Literal["wpa2", "open"] = "wpa2"
    password: Optional[str] = pydantic.Field(None, max_length=128)


class WifiOut(pydantic.BaseModel):
    ssid: str
    security: str
    has_password: bool


class Step(pydantic.BaseModel):
    title: str
    text: str


class Guideline(pydantic.BaseModel):
    id: str
    title: str
    view: str
    steps: List[Step]


class Detail(pydantic.BaseModel):
    detail: str


_ERRORS = {code: {"model": Detail} for code in (400, 401, 403, 404, 422, 429)}


def _error(status, detail, headers=None):
    return fastapi.HTTPException(status_code=status, detail=detail, headers=headers)


def _token_from(headers, cookies):
    """The bearer token or the session cookie. Never the URL: a token there lands in logs, history and Referer."""
    auth = headers.get("authorization", "")
    if auth.lower().startswith("bearer "):
        return auth[7:].strip()
    return cookies.get(COOKIE)


def served_files(web_dir):
    """{URL path below /static/: absolute path} of the page's files, listed once at start (an allow-list: a URL
    is looked up, never joined to a file system path)."""
    files = {}
    for sub in SERVED_DIRS:
        top = os.path.join(web_dir, sub)
        for root, dirs, names in os.walk(top):
            dirs[:] = sorted(d for d in dirs if not d.startswith(".") and d != "node_modules")
            for name in names:
                path = os.path.join(root, name)
                if name.startswith(".") or not os.path.isfile(path):
                    continue
                real = os.path.realpath(path)
                if real.startswith(web_dir + os.sep):
                    files[os.path.relpath(path, web_dir).replace(os.sep, "/")] = real
    return files


def uvicorn_config(app, cfg, **extra):
    """The uvicorn settings the node serves with (tests start the same): the websocket message limit, proxy
    headers only from ~trusted_proxies (uvicorn would otherwise believe X-Forwarded-For from 127.0.0.1), TLS."""
    import uvicorn

    tls = {"ssl_certfile": cfg.tls_cert_file, "ssl_keyfile": cfg.tls_key_file} if cfg.tls else {}
    return uvicorn.Config(app, log_level="warning", ws_max_size=cfg.max_incoming_bytes, lifespan="off",
                          access_log=False, proxy_headers=bool(cfg.trusted_proxies),
                          forwarded_allow_ips=",".join(cfg.trusted_proxies) or "", server_header=False,
                          **tls, **extra)


def create_app(services):
    cfg = services.config
    app = fastapi.FastAPI(title="advanrobot HRI", version="0.1.0", docs_url=None, redoc_url=None,
                          description="Reports, settings and login of the advanrobot web interface (thesis 4.4). "
                                      "The robot itself is reached through the rosbridge websocket at /rosbridge.")
    web_dir = os.path.realpath(cfg.web_dir)
    files = served_files(web_dir)
    app.add_middleware(httpguard.HttpGuard, allowed_origins=cfg.allowed_origins, allowed_hosts=cfg.allowed_hosts,
                       max_body_bytes=cfg.max_incoming_bytes)

    @app.exception_handler(RequestValidationError)
    async def _invalid(_request, exc):
        parts = []
        for err in exc.errors():
            where = ".".join(str(p) for p in err.get("loc", ()) if p != "body")
            parts.append(f"{where or 'body'}: {err.get('msg')}")
        return JSONResponse({"detail": "invalid request: " + "; ".join(parts)}, status_code=422)

    @app.exception_handler(StarletteHTTPException)
    async def _http(_request, exc):
        detail = exc.detail if isinstance(exc.detail, str) else str(exc.detail)
        return JSONResponse({"detail": detail}, status_code=exc.status_code, headers=getattr(exc, "headers", None))

    def session_of(request: Request):
        session = services.sessions.lookup(_token_from(request.headers, request.cookies))
        if session is None:
            raise _error(401, "not logged in or the session has expired; POST /api/login first",
                         {"WWW-Authenticate": "Bearer"})
        return session

    SessionDep = Annotated[typing.Any, Depends(session_of)]

    def admin_of(session: SessionDep):
        if not session.is_admin:
            raise _error(403, f"this needs the admin role; {session.username} is an {session.role}")
        return session

    AdminDep = Annotated[typing.Any, Depends(admin_of)]

    # ---- login
    @app.post("/api/login", response_model=LoginResponse, responses=_ERRORS, tags=["session"])
    def login(body: LoginRequest, request: Request, response: Response):
        # the socket's peer; uvicorn replaces it by X-Forwarded-For only from ~trusted_proxies
        address = request.client.host if request.client else "unknown"
        wait_s = services.limiter.retry_after(body.username, address)
        if wait_s > 0:
            raise _error(429, f"too many failed logins from {address}; try again in {math.ceil(wait_s)} s",
                         {"Retry-After": str(math.ceil(wait_s))})
        user = services.users.authenticate(body.username, body.password)
        if user is None:
            services.limiter.failed(body.username, address)
            raise _error(401, "wrong username or password")
        services.limiter.succeeded(body.username, address)
        session = services.sessions.create(user)
        response.set_cookie(COOKIE, session.token, max_age=int(cfg.session_ttl_s), httponly=True, samesite="strict",
                            path="/", secure=cfg.tls)
        return {"token": session.token, **session.public()}

    @app.post("/api/logout", status_code=204, responses=_ERRORS, tags=["session"])
    def logout(request: Request, session: SessionDep):
        services.sessions.revoke(session.token)
        response = Response(status_code=204)
        response.delete_cookie(COOKIE, path="/", secure=cfg.tls, httponly=True, samesite="strict")
        return response

    @app.get("/api/session", response_model=SessionInfo, responses=_ERRORS, tags=["session"])
    def get_session(session: SessionDep):
        return session.public()

    # ---- reports (thesis 4.4.2)
    @app.get("/api/tasks", response_model=List[Task], responses=_ERRORS, tags=["reports"])
    def tasks(_session: SessionDep, limit: Annotated[int, fastapi.Query(ge=1, le=1000)] = 50,
              offset: Annotated[int, fastapi.Query(ge=0, le=10 ** 9)] = 0):
        return services.reports.tasks(limit, offset)

    @app.get("/api/tasks/{task_id}", response_model=TaskDetail, responses=_ERRORS, tags=["reports"])
    def task(task_id: Annotated[int, fastapi.Path(ge=0, le=2 ** 63 - 1)], _session: SessionDep):
        found = services.reports.task(task_id)
        if found is None:
            raise _error(404, f"no task {task_id} in the history")
        return found

    # the store's exports of a task (inventory_assessment.store_report): GET only, any logged-in role, like the
    # other reports; the page's task report links them
    def _store_report(task_id):
        report = services.reports.store_report(task_id)
        if report is None:
            raise _error(404, f"no task {task_id} in the history")
        return report

    @app.get("/api/tasks/{task_id}/export/{name}.csv", responses=_ERRORS, tags=["reports"],
             response_class=Response)
    def task_export(task_id: Annotated[int, fastapi.Path(ge=0, le=2 ** 63 - 1)],
                    name: Annotated[str, fastapi.Path(pattern=r"^(items|missing|wrong_zone)$")], _session: SessionDep):
        text = _store_report(task_id).csv(name)
        return Response(text.encode("utf-8"), media_type="text/csv; charset=utf-8",
                        headers={"Content-Disposition": f'attachment; filename="task_{task_id}_{name}.csv"'})

    @app.get("/api/tasks/{task_id}/report.html", responses=_ERRORS, tags=["reports"], response_class=Response)
    def task_report_html(task_id: Annotated[int, fastapi.Path(ge=0, le=2 ** 63 - 1)], _session: SessionDep):
        links = {name: f"/api/tasks/{task_id}/export/{name}.csv" for name in ("items", "missing", "wrong_zone")}
        page = _store_report(task_id).html(links)
        return Response(page.encode("utf-8"), media_type="text/html; charset=utf-8",
                        headers={"Content-Security-Policy": "default-src 'none'; style-src 'unsafe-inline'; "
                                 "img-src 'self'; frame-ancestors 'none'"})

    @app.get("/api/site", responses=_ERRORS, tags=["reports"])
    def site(_session: SessionDep) -> Dict[str, typing.Any]:
        found = services.ros.site()
        if found is None:
            raise _error(404, "no site published yet on mission_manager/site; is mission_manager running?")
        return found

    @app.get("/api/guidelines", response_model=List[Guideline], responses=_ERRORS, tags=["guidelines"])
    def get_guidelines(_session: SessionDep):
        return guidelines.guidelines()

    # ---- administration (thesis 4.4.3)
    @app.get("/api/schedules", response_model=List[Schedule], responses=_ERRORS, tags=["administration"])
    def schedules(_session: SessionDep):
        return services.reports.schedules()

    @app.post("/api/schedules", status_code=201, response_model=Schedule, responses=_ERRORS,
              tags=["administration"])
    def add_schedule(body: ScheduleIn, _session: AdminDep):
        try:
            return services.reports.add_schedule(body.model_dump())
        except taskdb.ScheduleInputError as exc:
            raise _error(422, str(exc)) from None

    @app.delete("/api/schedules/{schedule_id}", status_code=204, responses=_ERRORS, tags=["administration"])
    def delete_schedule(schedule_id: Annotated[int, fastapi.Path(ge=0, le=2 ** 63 - 1)], _session: AdminDep):
        try:
            deleted = services.reports.delete_schedule(schedule_id)
        except taskdb.ScheduleNotOwnedError as exc:
            raise _error(403, str(exc)) from None
        if not deleted:
            raise _error(404, f"no schedule {schedule_id}")
        return Response(status_code=204)

    @app.get("/api/settings/operation", response_model=OperationSettings, responses=_ERRORS,
             tags=["administration"])
    def get_operation(_session: SessionDep):
        return services.settings.operation()

    @app.put("/api/settings/operation", response_model=OperationResult, responses=_ERRORS,
             tags=["administration"])
    def put_operation(body: OperationSettings, _session: AdminDep):
        try:
            value = services.settings.set_operation(body.model_dump())
        except settings.SettingsError as exc:
            raise _error(422, str(exc)) from None
        applied, note = services.ros.apply_operation(value)
        return {**value, "applied": applied, "note": note}

    @app.get("/api/settings/wifi", response_model=WifiOut, responses=_ERRORS, tags=["administration"])
    def get_wifi(_session: AdminDep):
        return services.settings.wifi_public()

    @app.put("/api/settings/wifi", response_model=WifiOut, responses=_ERRORS, tags=["administration"])
    def put_wifi(body: WifiIn, _session: AdminDep):
        try:
            return services.settings.set_wifi(body.model_dump())
        except settings.SettingsError as exc:
            raise _error(422, str(exc)) from None

    @app.get("/api/diagnostics", responses=_ERRORS, tags=["administration"])
    def diagnostics(_session: AdminDep) -> Dict[str, typing.Any]:
        return {"server": services.stats(), "status": services.ros.diagnostics()}

    # ---- the page's files: an allow-list (served_files), looked up, never joined to a path
    def _file(path):
        if path is None or not os.path.isfile(path):
            raise _error(404, "no such file of the page")
        return FileResponse(path)

    @app.get("/", include_in_schema=False)
    def index():
        return _file(os.path.join(web_dir, "index.html"))

    @app.get("/static/{path:path}", include_in_schema=False)
    def static(path: str):
        return _file(files.get(path))

    @app.get("/vendor/roslib.min.js", include_in_schema=False)
    def roslib_js():
        return _file(os.path.realpath(os.path.join(web_dir, ROSLIB)))

    # ---- rosbridge
    @app.websocket("/rosbridge")
    async def rosbridge(ws: WebSocket):
        await serve_rosbridge(ws, services)

    return app


class BinaryFrameError(Exception):
    """The client sent a binary frame; it gets close code 1003."""


async def _receive_text(ws):
    """The next text message; WebSocketDisconnect when the client left, BinaryFrameError on a binary frame."""
    message = await ws.receive()
    if message["type"] == "websocket.disconnect":
        raise WebSocketDisconnect(message.get("code", 1000), message.get("reason"))
    if message.get("text") is not None:
        return message["text"]
    raise BinaryFrameError()


async def _close_binary(ws):
    with contextlib.suppress(WebSocketDisconnect, RuntimeError):
        await ws.send_text(protocol.status_frame("error", "binary frames are not supported: send rosbridge JSON "
                                                          "as text frames"))
        await ws.close(code=CLOSE_UNSUPPORTED, reason="binary frames are not supported")


async def _authenticate(ws, services):
    """The session from the cookie (or an Authorization header), or a first {"op": "auth", "mac": token} message;
    None otherwise (after telling the client why). A ?token= in the URL is not accepted."""
    token = _token_from(ws.headers, ws.cookies)
    session = services.sessions.lookup(token)
    if session is not None:
        return session
    try:
        text = await asyncio.wait_for(_receive_text(ws), AUTH_WAIT_S)
        op = protocol.parse_message(text, services.config.max_incoming_bytes)
    except asyncio.TimeoutError:   # not the builtin before Python 3.11
        op = {"op": None}
    except protocol.ProtocolError:
        op = {"op": None}
    if op["op"] == "auth":
        session = services.sessions.lookup(op["mac"])
        if session is not None:
            return session
        reason = "auth: the token is unknown or expired; log in again (POST /api/login)"
    else:
        reason = "not authenticated: log in (POST /api/login), then connect with the session cookie " \
                 "or send {\"op\": \"auth\", \"mac\": \"<token>\"} first (a token in the URL is not accepted)"
    await ws.send_text(protocol.status_frame("error", reason))
    await ws.close(code=CLOSE_UNAUTHORIZED, reason="not authenticated")
    return None


async def serve_rosbridge(ws, services):
    await ws.accept()
    try:
        session = await _authenticate(ws, services)
    except WebSocketDisconnect:
        return
    except BinaryFrameError:
        await _close_binary(ws)
        return
    if session is None:
        return
    loop = asyncio.get_running_loop()
    wake = asyncio.Event()

    def notify():
        with contextlib.suppress(RuntimeError):   # the loop has closed (shutdown)
            loop.call_soon_threadsafe(wake.set)

    cfg = services.config
    queue = protocol.OutgoingQueue(cfg.client_queue_messages, cfg.client_queue_bytes, notify)
    client = bridge.ClientBridge(session, services.sessions, services.backend, services.hub, queue, services.clock,
                                 cfg.service_timeout_s, services.access)
    client.peer = f"{ws.client.host}:{ws.client.port}" if ws.client else "unknown"
    services.clients.add(client)
    sender = asyncio.create_task(_send_loop(ws, client, wake))
    try:
        while True:
            text = await _receive_text(ws)
            try:
                op = protocol.parse_message(text, cfg.max_incoming_bytes)
            except protocol.ProtocolError as exc:
                client.reply_error(str(exc), exc.request_id, exc.op)
                continue
            # ops may call the master (rospy.Subscriber, Publisher): off the event loop, one at a time per client
            job = await loop.run_in_executor(services.op_executor, client.handle, op)
            if job is not None:
                loop.run_in_executor(services.executor, job)
    except bridge.SessionExpiredError as exc:
        await _close_expired(ws, str(exc))
    except BinaryFrameError:
        await _close_binary(ws)
    except (WebSocketDisconnect, RuntimeError):
        pass
    finally:
        client.closed = True   # no more replies queued; the unsubscribes talk to the master, off the loop
        try:
            closing = services.op_executor.submit(client.close)
        except RuntimeError:   # the executor is shut down (server stopping)
            closing = None
            client.close()
        if closing is not None:
            # the release must happen even when this task is being cancelled (a server shutting down, or a
            # test client leaving, cancels it at every await): submitted, not awaited cancellably
            with contextlib.suppress(asyncio.CancelledError):
                await asyncio.shield(asyncio.wrap_future(closing))
        services.clients.discard(client)
        services.dropped_closed += queue.total_dropped()
        sender.cancel()
        with contextlib.suppress(asyncio.CancelledError, WebSocketDisconnect, RuntimeError):
            await sender


async def _close_expired(ws, reason):
    try:
        await ws.send_text(protocol.status_frame("error", reason))
        await ws.close(code=CLOSE_UNAUTHORIZED, reason="session expired")
    except (WebSocketDisconnect, RuntimeError):
        pass


async def _send_loop(ws, client, wake):
    """Sends the client's queue in order of its round-robin; closes the socket when the session ends."""
    while True:
        try:
            client.check_session()
        except bridge.SessionExpiredError as exc:
            await _close_expired(ws, str(exc))
            return
        text = client.queue.pop()
        if text is None:
            with contextlib.suppress(asyncio.TimeoutError):
                await asyncio.wait_for(wake.wait(), SESSION_CHECK_S)
            wake.clear()
            continue
        await ws.send_text(text)
