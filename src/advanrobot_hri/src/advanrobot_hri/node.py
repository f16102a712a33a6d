"""hri_server: the thin ROS wrapper of the web interface's server (thesis 4.4).

rospy runs in the background (its callbacks on its own threads); the asyncio HTTP + websocket server (server.py,
uvicorn) runs in the main thread. ROS work for the websocket clients goes through RosBackend (dynamic topics and
services by type name), the REST side reads RosState (site, diagnostics) and applies operation settings to
rfid_driven_nav through dynamic_reconfigure. Health on /diagnostics: clients, sessions, dropped messages.
"""
import concurrent.futures
import json
import os
import socket
import sys
import threading
import time
import urllib.parse

import diagnostic_updater
import dynamic_reconfigure
import dynamic_reconfigure.client
import rosgraph
import rospy
import rosservice
import uvicorn
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from std_msgs.msg import String
from std_srvs.srv import SetBool

from advanrobot_common.shutdown import ShutdownGuard, StopRequest, wake_registration_at_shutdown
from advanrobot_common.subscriptions import SubscriptionRepair
from advanrobot_hri import access, bridge, conversions, rostypes, server, sessions, settings, taskdb, tls, users
from advanrobot_hri.config import ConfigError, HriConfig, is_loopback_address

SUBSCRIBER_QUEUE = 10
SUBSCRIBER_BUFFER = 2 ** 24   # bytes; camera images are ~1 MB
LEVELS = {DiagnosticStatus.OK: "OK", DiagnosticStatus.WARN: "WARN", DiagnosticStatus.ERROR: "ERROR",
          DiagnosticStatus.STALE: "STALE"}


def _server_socket(family):
    """The listening socket's constructor, one place (tests replace it, not the process-wide socket.socket)."""
    return socket.socket(family, socket.SOCK_STREAM)


def read_config():
    """Every HriConfig parameter from the private namespace (defaults where unset), validated."""
    values = {name: rospy.get_param("~" + name) for name in HriConfig.names() if rospy.has_param("~" + name)}
    return HriConfig.from_mapping(values)


def _message_class(type_name):
    try:
        return rostypes.message_class(type_name)
    except rostypes.UnknownTypeError as exc:
        raise bridge.BackendError(str(exc)) from None


class RosBackend:
    """bridge.py's backend on rospy: topics and services by type name, looked up at run time."""

    # topics whose publisher the server keeps registered after the last client unadvertised (bounded: a client
    # advertising ever new topic names cannot grow it without limit)
    MAX_KEPT_PUBLISHERS = 32

    def __init__(self, service_workers=8, subscription_repair=None):
        self._calls = concurrent.futures.ThreadPoolExecutor(service_workers, thread_name_prefix="hri-call")
        self._master = rosgraph.Master(rospy.get_name())
        self._kept_lock = threading.Lock()
        self._kept = {}   # topic -> a Publisher the server holds, so the topic stays registered between clients
        self._subscription_repair = subscription_repair  # advanrobot_common SubscriptionRepair, or None

    def _topic_type(self, topic):
        try:
            types = dict(self._master.getTopicTypes())
        except (OSError, rosgraph.MasterException) as exc:
            raise bridge.BackendError(f"cannot ask the master for the type of {topic}: {exc}") from None
        if topic not in types:
            raise bridge.BackendError(f"{topic} is not published yet and no type was given; give 'type'")
        return types[topic]

    def subscribe(self, topic, type_name, callback):
        cls = _message_class(type_name or self._topic_type(topic))

        def on_message(msg):
            header = getattr(msg, "_connection_header", None) or {}
            callback(msg, header.get("latching") == "1")

        sub = rospy.Subscriber(topic, cls, on_message, queue_size=SUBSCRIBER_QUEUE, buff_size=SUBSCRIBER_BUFFER)
        if self._subscription_repair is not None:
            self._subscription_repair.kick()  # a page subscribes at any time: check this one soon
        return sub

    def unsubscribe(self, handle):
        handle.unregister()

    def advertise(self, topic, type_name, latch, queue_size):
        """A Publisher for one client. rospy shares one registration per topic among a process's Publishers;
        the server keeps one of its own per topic, so that when a page reconnects (Wi-Fi) the topic never goes
        unregistered in between: otherwise subscribers (task_manager's goal and cancel) are told the topic is
        gone, then back, and reconnect only after their retry backoff, 10-30 s in which the page's goals and
        cancels are lost."""
        cls = _message_class(type_name)
        try:
            publisher = rospy.Publisher(topic, cls, latch=latch, queue_size=queue_size or 10)
        except rospy.ROSException as exc:   # another type already advertised on this topic
            raise bridge.BackendError(f"cannot advertise {topic} as {type_name}: {exc}") from None
        with self._kept_lock:
            if topic not in self._kept and len(self._kept) < self.MAX_KEPT_PUBLISHERS:
                self._kept[topic] = rospy.Publisher(topic, cls, latch=latch, queue_size=queue_size or 10)
        return publisher, cls

    def unadvertise(self, handle):
        handle[0].unregister()

    def publish(self, handle, msg_dict):
        publisher, cls = handle
        msg = conversions.dict_to_message(cls, msg_dict, _message_class)
        try:
            publisher.publish(msg)
        except rospy.ROSException as exc:
            raise bridge.BackendError(f"cannot publish on {publisher.name}: {exc}") from None

    def call_service(self, service, type_name, args, timeout_s):
        """Waits for the service and the reply at most timeout_s in total (the call runs in a worker thread, since
        rospy's ServiceProxy has no call timeout of its own)."""
        deadline = time.monotonic() + timeout_s
        try:
            rospy.wait_for_service(service, timeout=timeout_s)
            known = rosservice.get_service_type(service)
        except (rospy.ROSException, rosservice.ROSServiceIOException) as exc:
            raise bridge.BackendError(f"service {service} is not available ({exc}); is its node running?") from None
        if type_name and known and type_name.replace("/srv/", "/") != known:
            raise bridge.BackendError(f"service {service} is {known}, not {type_name}")
        try:
            srv = rostypes.service_class(type_name or known)
        except rostypes.UnknownTypeError as exc:
            raise bridge.BackendError(str(exc)) from None
        request = rostypes.args_to_request(srv._request_class, args)
        proxy = rospy.ServiceProxy(service, srv)
        future = self._calls.submit(proxy.call, request)
        try:
            response = future.result(timeout=max(0.0, deadline - time.monotonic()))
        except concurrent.futures.TimeoutError:
            raise bridge.BackendError(f"service {service} did not answer within {timeout_s} s") from None
        except (rospy.ServiceException, rospy.ROSException, TypeError, ValueError) as exc:
            raise bridge.BackendError(f"service {service} failed: {exc}") from None
        finally:
            proxy.close()
        return conversions.response_to_dict(response)


class RosState:
    """What the REST side reads from ROS: the latest site and /diagnostics; and the operation settings pushed to
    rfid_driven_nav (dynamic_reconfigure) and task_manager (its parameter, read at its next start)."""

    def __init__(self, nav_node):
        self._nav_node = nav_node if nav_node.startswith("/") else "/" + nav_node
        self._lock = threading.Lock()
        self._site = None
        self._diagnostics = {}
        rospy.Subscriber("mission_manager/site", String, self._on_site, queue_size=1)
        rospy.Subscriber("/diagnostics", DiagnosticArray, self._on_diagnostics, queue_size=20)

    def _on_site(self, msg):
        try:
            site = json.loads(msg.data)
        except ValueError:
            rospy.logwarn_throttle(60.0, "hri_server: mission_manager/site is not JSON; ignored")
            return
        with self._lock:
            self._site = site

    def _on_diagnostics(self, msg):
        stamp = msg.header.stamp.to_sec()
        with self._lock:
            for status in msg.status:
                self._diagnostics[status.name] = {
                    "level": LEVELS.get(status.level, str(status.level)), "message": status.message,
                    "hardware_id": status.hardware_id, "stamp": stamp,
                    "values": {kv.key: kv.value for kv in status.values}}

    def site(self):
        with self._lock:
            return self._site

    def diagnostics(self):
        with self._lock:
            return dict(self._diagnostics)

    def apply_operation(self, operation):
        notes = []
        applied = True
        try:
            client = dynamic_reconfigure.client.Client(self._nav_node, timeout=2.0)
            client.update_configuration({"th_twist": operation["th_twist"], "th_journey": operation["th_journey"],
                                         "twist_enabled": operation["configuration"] == "C"})
            client.close()
            enable = rospy.ServiceProxy(self._nav_node + "/enable", SetBool)
            enable.wait_for_service(timeout=2.0)
            enable(operation["configuration"] != "A")   # Table 5.3: A navigates without RFID-driven control
            notes.append(f"applied to {self._nav_node}")
        except (rospy.ROSException, rospy.ServiceException, dynamic_reconfigure.DynamicReconfigureParameterException
                ) as exc:
            applied = False
            notes.append(f"stored; {self._nav_node} not reachable now ({exc}); it takes effect when it is")
        try:
            rospy.set_param("/task_manager/low_battery_fraction", operation["low_battery_fraction"])
            notes.append("low_battery_fraction set for task_manager's next start")
        except (OSError, rospy.ROSException) as exc:
            notes.append(f"low_battery_fraction not set on the parameter server ({exc})")
        return applied, "; ".join(notes)


class HriNode:
    def __init__(self, config, subscription_repair=None):
        self.config = config
        self._subscription_repair = subscription_repair
        self.services = None
        self._server = None
        self._socket = None
        self._diagnostics = None
        self._last_dropped = 0

    def setup(self, timeout_s=5.0):
        """Loads users and settings, binds the port; False (after saying why) on failure."""
        cfg = self.config
        if cfg.create_demo_users and not os.path.exists(cfg.users_file):
            users.write_demo_users(cfg.users_file)
            rospy.logwarn(f"hri_server: wrote the DEMO users (operator/operator-demo, admin/admin-demo) to "
                          f"{cfg.users_file}; ~create_demo_users is for simulation only")
        try:
            user_store = users.UserStore.load(cfg.users_file)
            settings_store = settings.SettingsStore(cfg.settings_file)
        except (users.UsersError, settings.SettingsError) as exc:
            rospy.logfatal(f"hri_server: {exc}")
            return False
        try:   # the websocket's allow-list: a bad file stops the node (the message names the rule)
            policy = access.AccessPolicy.load(cfg.access_file)
            policy.check_types(rostypes.message_class, rostypes.service_class)
        except access.AccessError as exc:
            rospy.logfatal(f"hri_server: ~access_file: {exc}")
            return False
        if cfg.tls:
            try:
                names = [urllib.parse.urlsplit(o).hostname for o in cfg.allowed_origins]
                if tls.ensure_certificate(cfg.tls_cert_file, cfg.tls_key_file, cfg.tls_self_signed,
                                          [*names, cfg.bind_address]):
                    rospy.logwarn(f"hri_server: generated a self-signed TLS certificate {cfg.tls_cert_file}; "
                                  "browsers warn once, then remember it")
            except tls.TlsError as exc:
                rospy.logfatal(f"hri_server: {exc}")
                return False
        demo_left = [] if is_loopback_address(cfg.bind_address) else users.demo_password_users(user_store)
        if demo_left:
            rospy.logfatal(f"hri_server: {cfg.users_file} still has the demo password of "
                           f"{demo_left}, which the README prints: refusing to serve "
                           f"{cfg.bind_address}; set another with 'rosrun advanrobot_hri set_password NAME --file "
                           f"{cfg.users_file}' (demo users are for a loopback demo only)")
            return False
        if not len(user_store):
            rospy.logfatal(f"hri_server: {cfg.users_file} has no users; add one with "
                           f"'python -m advanrobot_hri.users add NAME --role admin --file {cfg.users_file}'")
            return False
        try:
            family = socket.AF_INET6 if ":" in cfg.bind_address else socket.AF_INET
            self._socket = _server_socket(family)
            self._socket.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            if cfg.socket_send_buffer_bytes:   # inherited by the accepted client sockets
                self._socket.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, cfg.socket_send_buffer_bytes)
            self._socket.settimeout(timeout_s)
            self._socket.bind((cfg.bind_address, cfg.port))
            self._socket.listen(128)
            self._socket.setblocking(False)
        except OSError as exc:
            rospy.logfatal(f"hri_server: cannot listen on {cfg.bind_address}:{cfg.port} ({exc}); is another server "
                           "on that port? set ~port or ~bind_address")
            return False
        self.services = server.HriServices(
            config=cfg, users=user_store, sessions=sessions.SessionStore(cfg.session_ttl_s, time.time),
            limiter=sessions.LoginLimiter(cfg.login_max_failures, cfg.login_window_s, time.time,
                                          cfg.login_peer_max_failures, cfg.login_max_backoff_s),
            reports=taskdb.TaskReports(cfg.db_path), settings=settings_store,
            backend=RosBackend(subscription_repair=self._subscription_repair),
            ros=RosState(cfg.nav_node), clock=time.monotonic,
            access=access.AccessGate(policy, log=rospy.logwarn, clock=time.monotonic))
        self._diagnostics = diagnostic_updater.Updater()
        self._diagnostics.setHardwareID("hri_server")
        self._diagnostics.add("HRI server", self._diagnose)
        rospy.Timer(rospy.Duration(1.0), ShutdownGuard.for_node(rospy)(lambda _event: self._diagnostics.update()))
        app = server.create_app(self.services)
        self._server = uvicorn.Server(server.uvicorn_config(app, cfg))
        rospy.on_shutdown(self._stop)
        rospy.loginfo(f"hri_server: {'https' if cfg.tls else 'http'}://{cfg.bind_address}:{cfg.port}/ (websocket "
                      f"/rosbridge), pages of {', '.join(cfg.allowed_origins)}, "
                      f"{len(user_store)} users, task DB {cfg.db_path}, access list {cfg.access_file}")
        return True

    def _diagnose(self, stat):
        stats = self.services.stats()
        dropped_now = stats["dropped"] - self._last_dropped
        self._last_dropped = stats["dropped"]
        if dropped_now:
            stat.summary(DiagnosticStatus.WARN, f"{dropped_now} messages dropped for slow clients since last report")
        else:
            stat.summary(DiagnosticStatus.OK, f"{stats['clients']} websocket clients")
        stat.add("websocket clients", str(stats["clients"]))
        stat.add("sessions", str(stats["sessions"]))
        stat.add("dropped messages (total)", str(stats["dropped"]))
        stat.add("queued bytes", str(stats["queued_bytes"]))
        stat.add("topics", ", ".join(f"{t} ({n})" for t, n in sorted(stats["topics"].items())))
        return stat

    def _stop(self):
        if self._server is not None:
            self._server.should_exit = True

    def spin(self):
        """Serves until SIGINT/SIGTERM (uvicorn's handlers) or a ROS shutdown.

        uvicorn re-raises the signal it handled once it has stopped, to the handler that was there before it:
        with Python's default, asyncio turns that into a KeyboardInterrupt traceback and the process dies of
        SIGINT. The StopRequest's handlers take it instead, so Ctrl-C ends the server with exit status 0.
        """
        stop = StopRequest().install()
        try:
            self._server.run(sockets=[self._socket])
        finally:
            stop.restore()
            rospy.signal_shutdown("hri_server stopped")
            self.services.executor.shutdown(wait=False, cancel_futures=True)
            self.services.op_executor.shutdown(wait=False, cancel_futures=True)


def main():
    rospy.init_node("hri_server", disable_signals=True)
    wake_registration_at_shutdown(rospy)
    repair = SubscriptionRepair.for_node(rospy).start()
    try:
        config = read_config()
    except ConfigError as exc:
        rospy.logfatal(f"hri_server: {exc}")
        rospy.signal_shutdown("bad parameter")
        return 1
    node = HriNode(config, subscription_repair=repair)
    if not node.setup():
        rospy.signal_shutdown("setup failed")
        return 1
    node.spin()
    return 0


if __name__ == "__main__":
    sys.exit(main())
