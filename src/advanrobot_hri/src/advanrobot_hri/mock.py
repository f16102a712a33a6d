"""In-memory stand-ins of the ROS side (no master), for unit tests and for trying the page without ROS:
FakeBackend (topics and services, bridge.py's backend interface) and FakeRosState (site, diagnostics)."""
import threading

from advanrobot_hri import bridge, conversions, rostypes


def message_class(type_name):
    """The genpy class of `pkg/Type`, or BackendError."""
    try:
        return rostypes.message_class(type_name)
    except rostypes.UnknownTypeError as exc:
        raise bridge.BackendError(str(exc)) from None


def service_class(type_name):
    try:
        return rostypes.service_class(type_name)
    except rostypes.UnknownTypeError as exc:
        raise bridge.BackendError(str(exc)) from None


class FakeBackend:
    """Topics and services in memory. `types` maps topic -> type name (for subscribe without a type);
    `services` maps service -> (type name, handler(request) -> response)."""

    def __init__(self, types=None, services=None):
        self.types = dict(types or {})
        self.services = dict(services or {})
        self.published = []   # (topic, genpy message)
        self._subscribers = {}
        self._lock = threading.Lock()

    def message_class(self, type_name):
        return message_class(type_name)

    def subscribe(self, topic, type_name, callback):
        type_name = type_name or self.types.get(topic)
        if type_name is None:
            raise bridge.BackendError(f"{topic}: no type given and the topic is not published; give 'type'")
        message_class(type_name)
        with self._lock:
            self.types[topic] = type_name
            self._subscribers.setdefault(topic, []).append(callback)
        return (topic, callback)

    def unsubscribe(self, handle):
        topic, callback = handle
        with self._lock:
            self._subscribers.get(topic, []).remove(callback)

    def subscriber_count(self, topic):
        with self._lock:
            return len(self._subscribers.get(topic, []))

    def inject(self, topic, msg, latched=False):
        """A message arriving on `topic` from ROS."""
        with self._lock:
            callbacks = list(self._subscribers.get(topic, []))
        for callback in callbacks:
            callback(msg, latched)

    def advertise(self, topic, type_name, latch, queue_size):
        del latch, queue_size
        return (topic, message_class(type_name))

    def unadvertise(self, handle):
        del handle

    def publish(self, handle, msg_dict):
        topic, cls = handle
        msg = conversions.dict_to_message(cls, msg_dict, message_class)
        with self._lock:
            self.published.append((topic, msg))
        self.inject(topic, msg)

    def call_service(self, service, type_name, args, timeout_s):
        del timeout_s
        if service not in self.services:
            raise bridge.BackendError(f"service {service} is not available")
        known_type, handler = self.services[service]
        if type_name and type_name != known_type:
            raise bridge.BackendError(f"service {service} is {known_type}, not {type_name}")
        srv = service_class(known_type)
        request = rostypes.args_to_request(srv._request_class, args)
        return conversions.response_to_dict(handler(request))


class FakeRosState:
    def __init__(self, site=None, diagnostics=None):
        self.site_data = site
        self.diagnostics_data = dict(diagnostics or {})
        self.applied = []

    def site(self):
        return self.site_data

    def diagnostics(self):
        return dict(self.diagnostics_data)

    def apply_operation(self, operation):
        self.applied.append(dict(operation))
        return False, "stored; no ROS in this stand-in"


def make_services(work_dir, backend=None, ros=None, clock=None, access_gate=None, **config):
    """HriServices over files in `work_dir` (demo users, an empty settings file, task DB `tasks.sqlite`) and the
    fakes above; `config` overrides HriConfig fields (allowed_origins defaults to Starlette's TestClient,
    http://testserver). The websocket's access list is `access_gate`, else the file of `access_file` (the
    package's by default)."""
    import os
    import time

    from advanrobot_hri import access, server, sessions, settings, taskdb, users
    from advanrobot_hri.config import HriConfig

    values = {"users_file": os.path.join(work_dir, "users.yaml"), "db_path": os.path.join(work_dir, "tasks.sqlite"),
              "settings_file": os.path.join(work_dir, "settings.yaml"), "web_dir": os.path.join(work_dir, "web")}
    values["allowed_origins"] = ["http://testserver"]
    values.update(config)
    cfg = HriConfig.from_mapping(values)
    if not os.path.exists(cfg.users_file):
        users.write_demo_users(cfg.users_file)
    wall = clock or time.time
    if access_gate is None:
        access_gate = access.AccessGate(access.AccessPolicy.load(cfg.access_file), clock=wall)
    return server.HriServices(
        config=cfg, users=users.UserStore.load(cfg.users_file), sessions=sessions.SessionStore(cfg.session_ttl_s, wall),
        limiter=sessions.LoginLimiter(cfg.login_max_failures, cfg.login_window_s, wall, cfg.login_peer_max_failures,
                                      cfg.login_max_backoff_s),
        reports=taskdb.TaskReports(cfg.db_path), settings=settings.SettingsStore(cfg.settings_file),
        backend=backend or FakeBackend(), ros=ros or FakeRosState(), clock=time.monotonic, access=access_gate)
