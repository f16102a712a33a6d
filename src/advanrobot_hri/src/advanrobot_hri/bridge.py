"""The rosbridge side of one websocket client, and the fan-out of ROS topics to all clients.

No rospy here: a `backend` object does the ROS work (node.RosBackend on the robot, mock.FakeBackend in tests):
    subscribe(topic, type_name, callback) -> handle     callback(msg, latched) on any thread; type_name may be None
    unsubscribe(handle)
    advertise(topic, type_name, latch, queue_size) -> handle
    unadvertise(handle)
    publish(handle, msg_dict)                            ConversionError for a bad message
    call_service(service, type_name, args, timeout_s) -> values dict   (blocking; raises BackendError)
    message_class(type_name)                             the genpy class, or BackendError
Each ROS message is converted and serialised once per topic (and png-compressed once), whatever the number of
clients; each client gets the same text in its own bounded queue.
"""
import threading

from advanrobot_hri import access, conversions, protocol


class BackendError(RuntimeError):
    """ROS refused or failed an operation (unknown type, service unavailable, timeout); the text says which."""


class SessionExpiredError(Exception):
    """The client's session ended (expired or logged out): the server closes the socket with 4401."""


class Encoded:
    """One ROS message, converted and serialised lazily and at most once per form."""

    def __init__(self, topic, msg):
        self.topic = topic
        self._msg = msg
        self._text = None
        self._png = None
        self._lock = threading.Lock()

    @property
    def text(self):
        with self._lock:
            if self._text is None:
                self._text = protocol.publish_frame(self.topic, conversions.message_to_dict(self._msg))
            return self._text

    @property
    def png(self):
        text = self.text
        with self._lock:
            if self._png is None:
                self._png = protocol.png_frame(text)
            return self._png


class TopicHub:
    """One backend subscription per topic, shared by every client subscribed to it; the last message of a
    latched topic is kept and handed to clients that subscribe later (rosbridge does the same)."""

    def __init__(self, backend, clock):
        self._backend = backend
        self._clock = clock
        # re-entrant: rospy.Subscriber() hands a latched topic's last message to the new callback at once, in the
        # calling thread, so _on_message runs inside add() while it holds the lock (a plain Lock deadlocked the
        # whole server when a client subscribed to mission_manager/site)
        self._lock = threading.RLock()
        self._topics = {}   # topic -> {"type", "handle", "listeners": set, "latched": Encoded | None}
        self.received = 0

    def add(self, topic, type_name, listener):
        with self._lock:
            entry = self._topics.get(topic)
            if entry is not None:
                if type_name and entry["type"] and type_name != entry["type"]:
                    raise BackendError(f"{topic} is subscribed as {entry['type']}, not {type_name}")
                entry["listeners"].add(listener)
                latched = entry["latched"]
            else:
                entry = {"type": type_name, "handle": None, "listeners": {listener}, "latched": None}
                self._topics[topic] = entry
                latched = None
                try:
                    entry["handle"] = self._backend.subscribe(topic, type_name,
                                                              lambda msg, latch: self._on_message(topic, msg, latch))
                except BackendError:
                    del self._topics[topic]
                    raise
        if latched is not None:
            listener.offer(latched, self._clock())

    def replay(self, topic, listener):
        """Hands a latched topic's last message to `listener` again (a client subscribing a second time)."""
        with self._lock:
            entry = self._topics.get(topic)
            latched = entry["latched"] if entry is not None else None
        if latched is not None:
            listener.offer(latched, self._clock())

    def remove(self, topic, listener):
        with self._lock:
            entry = self._topics.get(topic)
            if entry is None:
                return
            entry["listeners"].discard(listener)
            if entry["listeners"]:
                return
            del self._topics[topic]
            handle = entry["handle"]
        if handle is not None:
            self._backend.unsubscribe(handle)

    def _on_message(self, topic, msg, latched):
        encoded = Encoded(topic, msg)
        with self._lock:
            entry = self._topics.get(topic)
            if entry is None:
                return
            if latched:
                entry["latched"] = encoded
            listeners = list(entry["listeners"])
            self.received += 1
        now = self._clock()
        for listener in listeners:
            listener.offer(encoded, now)

    def topics(self):
        with self._lock:
            return {topic: len(entry["listeners"]) for topic, entry in self._topics.items()}


class Subscription:
    """One client's subscription to a topic: throttle, compression and the queue key of the topic."""

    def __init__(self, queue, topic, throttle_rate_ms, compression):
        self.queue = queue
        self.topic = topic
        self.throttle = protocol.Throttle(throttle_rate_ms)
        self.compression = compression

    def offer(self, encoded, now_s):
        if not self.throttle.admit(now_s):
            return
        try:
            text = encoded.png if self.compression == "png" else encoded.text
        except (ValueError, TypeError) as exc:   # a message that cannot be encoded (should not happen)
            self.queue.put(protocol.CONTROL, protocol.status_frame("error", f"{self.topic}: cannot encode: {exc}"))
            return
        self.queue.put(self.topic, text)


class ClientBridge:
    """The ops of one authenticated websocket client. `handle(op)` does the quick ops at once and returns a
    callable for call_service (the server runs it in a worker thread; it puts the reply in the queue).

    Every op that touches ROS is checked against the session's role first (`access_gate`, an access.AccessGate; none
    = nothing allowed): a refused op gets a status error with its id and never reaches the backend."""

    # ops that reach ROS, each checked by its handler through the gate; the harmless ones only undo or repeat
    CHECKED_OPS = ("subscribe", "advertise", "publish", "call_service")
    HARMLESS_OPS = ("auth", "unsubscribe", "unadvertise")

    def __init__(self, session, sessions, backend, hub, queue, clock, service_timeout_s, access_gate=None):
        self.session = session
        self._access = access_gate if access_gate is not None else access.deny_all()
        self._sessions = sessions
        self._backend = backend
        self._hub = hub
        self.queue = queue
        self._clock = clock
        self._service_timeout_s = service_timeout_s
        self._subscriptions = {}   # topic -> {sub id: (throttle_ms, queue_length, compression)}, Subscription
        self._listeners = {}
        self._advertised = {}      # topic -> (type, handle)
        self.closed = False
        # handle() and close() run in worker threads; an op still running when the socket goes (the server's
        # task can be cancelled while it waits for the op) must not add a subscription after close() released all
        self._ops_lock = threading.Lock()
        self.peer = ""             # "host:port" of the websocket peer (set by the server, for diagnostics)

    def check_session(self):
        if self.closed or not self._sessions.valid(self.session):
            raise SessionExpiredError("the session has expired or was logged out; log in again")

    def reply_error(self, message, request_id=None, op=None):
        self.queue.put(protocol.CONTROL, protocol.status_frame("error", message, request_id, op))

    def handle(self, op):
        """Runs one parsed op (protocol.parse_message); errors become status replies, never exceptions, except
        SessionExpiredError."""
        with self._ops_lock:
            self.check_session()
            try:
                if op["op"] not in self.CHECKED_OPS + self.HARMLESS_OPS:   # deny by default, also for new ops
                    raise access.AccessDeniedError(f"{op['op']} is not allowed through this bridge")
                handler = getattr(self, "_op_" + op["op"])
                return handler(op)
            except access.AccessDeniedError as exc:
                self._refused(op, exc)
                return None
            except (BackendError, conversions.ConversionError, protocol.ProtocolError) as exc:
                self.reply_error(f"{op['op']}: {exc}", op.get("id"), op["op"])
                return None

    def _refused(self, op, exc):
        """A status error (id echoed), and for a service call also a failed service_response, so that a client
        waiting for its reply (roslibjs, roslibpy) fails at once instead of timing out; logged with the user."""
        name = op.get("topic") or op.get("service") or ""
        self.reply_error(f"{op['op']}: refused: {exc}", op.get("id"), op["op"])
        if op["op"] == "call_service":
            self.queue.put(protocol.CONTROL, protocol.service_response_frame(
                name, op.get("id"), False, f"refused: {exc}"))
        self._access.note_refusal(self.session, op["op"], name, str(exc), self.peer)

    def _op_auth(self, op):
        del op   # already authenticated: a repeated auth op is harmless

    def _op_subscribe(self, op):
        topic = op["topic"]
        op = {**op, "type": self._access.subscribe(self.session, topic, op["type"])}
        specs = self._subscriptions.setdefault(topic, {})
        had = bool(specs)
        specs[op["id"]] = (op["throttle_rate"], op["queue_length"], op["compression"], op["type"])
        self._apply(topic, had)

    def _apply(self, topic, had):
        """Several subscriptions of one client to one topic share one stream: the fastest throttle, the longest
        queue, png only when every subscription asked for it (roslibjs decodes both)."""
        specs = self._subscriptions[topic]
        throttle = min(s[0] for s in specs.values())
        queue_length = max(s[1] for s in specs.values())
        compression = "png" if all(s[2] == "png" for s in specs.values()) else "none"
        type_name = next((s[3] for s in specs.values() if s[3]), None)
        self.queue.set_limit(topic, queue_length)
        old = self._listeners.get(topic)
        listener = Subscription(self.queue, topic, throttle, compression)
        if old is not None and (old.throttle.rate_s, old.compression) == (listener.throttle.rate_s, compression):
            self._hub.replay(topic, Subscription(self.queue, topic, 0, compression))   # as a new subscriber would
            return
        try:
            self._hub.add(topic, type_name, listener)
        except BackendError:
            if not had:
                del self._subscriptions[topic]
            raise
        self._listeners[topic] = listener
        if old is not None:
            self._hub.remove(topic, old)

    def _op_unsubscribe(self, op):
        topic = op["topic"]
        specs = self._subscriptions.get(topic)
        if not specs:
            return
        if op["id"] is not None and op["id"] in specs and len(specs) > 1:
            del specs[op["id"]]
            self._apply(topic, True)
            return
        del self._subscriptions[topic]
        listener = self._listeners.pop(topic, None)
        if listener is not None:
            self._hub.remove(topic, listener)
        self.queue.forget(topic)

    def _op_advertise(self, op):
        topic = op["topic"]
        self._access.advertise(self.session, topic, op["type"])
        current = self._advertised.get(topic)
        if current is not None:
            if current[0] != op["type"]:
                raise BackendError(f"{topic} is already advertised as {current[0]}")
            return
        handle = self._backend.advertise(topic, op["type"], op["latch"], op["queue_size"])
        self._advertised[topic] = (op["type"], handle)

    def _op_unadvertise(self, op):
        current = self._advertised.pop(op["topic"], None)
        if current is not None:
            self._backend.unadvertise(current[1])

    def _op_publish(self, op):
        topic = op["topic"]
        current = self._advertised.get(topic)
        if current is None:
            raise BackendError(f"{topic} is not advertised by this client; send advertise first")
        # checked again at each publish: the bounds of what it carries, and a role changed since the advertise
        msg = self._access.publish(self.session, topic, op["msg"])
        self._backend.publish(current[1], msg)

    def _op_call_service(self, op):
        type_name = self._access.call_service(self.session, op["service"], op["type"])

        def run():
            try:
                values = self._backend.call_service(op["service"], type_name, op["args"], self._service_timeout_s)
                frame = protocol.service_response_frame(op["service"], op["id"], True, values)
            except (BackendError, conversions.ConversionError) as exc:
                frame = protocol.service_response_frame(op["service"], op["id"], False, f"{exc}")
            if not self.closed:
                self.queue.put(protocol.CONTROL, frame)
        return run

    def close(self):
        """Unsubscribes and unadvertises everything of this client (the socket closed); later ops are refused."""
        self.closed = True
        with self._ops_lock:
            for topic, listener in list(self._listeners.items()):
                self._hub.remove(topic, listener)
            self._listeners.clear()
            self._subscriptions.clear()
            for _type, handle in self._advertised.values():
                self._backend.unadvertise(handle)
            self._advertised.clear()
