"""The subset of the rosbridge v2 protocol the page uses: parsing and validating each incoming op, the per-client
bounded outgoing queue, the subscription throttle and rosbridge's "png" compression.

Protocol reference: rosbridge v2 (github.com/RobotWebTools/rosbridge_suite, ROSBRIDGE_PROTOCOL.md); the page's
client is roslibjs. No ROS or asyncio here: the bridge and the server pass time and threads in.
"""
import base64
import collections
import io
import json
import math
import re
import threading

from PIL import Image

OPS = ("auth", "advertise", "unadvertise", "publish", "subscribe", "unsubscribe", "call_service")
COMPRESSIONS = ("none", "png")
_GRAPH_NAME = re.compile(r"^/?[A-Za-z][A-Za-z0-9_]*(/[A-Za-z][A-Za-z0-9_]*)*$")
_TYPE_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*/(msg/|srv/)?[A-Za-z][A-Za-z0-9_]*$")
MAX_QUEUE_LENGTH = 1000
MAX_THROTTLE_MS = 3600 * 1000


class ProtocolError(ValueError):
    """An incoming message that breaks the protocol; `op` and `id` echo the request, for the status reply."""

    def __init__(self, message, op=None, request_id=None):
        super().__init__(message)
        self.op = op
        self.request_id = request_id


def resolve_name(name):
    """Graph names from the page are global (the server has no namespace to resolve them in)."""
    return name if name.startswith("/") else "/" + name


def _string(raw, field, op, request_id, pattern=None, what=None, required=True):
    value = raw.get(field)
    if value is None and not required:
        return None
    if not isinstance(value, str) or not value:
        raise ProtocolError(f"{op}: '{field}' must be a non-empty string", op, request_id)
    if pattern is not None and not pattern.match(value):
        raise ProtocolError(f"{op}: '{field}' {value!r} is not {what}", op, request_id)
    return value


def _int(raw, field, op, request_id, low, high, default):
    value = raw.get(field, default)
    if value is None:
        value = default
    if isinstance(value, float) and value.is_integer():
        value = int(value)
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ProtocolError(f"{op}: '{field}' must be an integer in [{low}, {high}], got {value!r}", op, request_id)
    return value


def parse_message(text, max_bytes):
    """One incoming websocket text message as a normalised dict; ProtocolError for anything malformed."""
    if isinstance(text, (bytes, bytearray)):
        raise ProtocolError("binary messages are not supported (use JSON text; no cbor/bson)")
    if len(text) > max_bytes:
        raise ProtocolError(f"message of {len(text)} bytes exceeds the limit of {max_bytes} bytes")
    try:
        raw = json.loads(text)
    except ValueError as exc:
        raise ProtocolError(f"message is not valid JSON: {exc}") from None
    if not isinstance(raw, dict):
        raise ProtocolError("message must be a JSON object with an 'op' field")
    op = raw.get("op")
    request_id = raw.get("id")
    if request_id is not None and not isinstance(request_id, (str, int)):
        raise ProtocolError("'id' must be a string or an integer", op)
    if op not in OPS:
        raise ProtocolError(f"unsupported op {op!r}; this server speaks {', '.join(OPS)} "
                            "(a rosbridge v2 subset, see the advanrobot_hri README)", op, request_id)
    out = {"op": op, "id": request_id}
    graph = (_GRAPH_NAME, "a ROS graph name such as /cmd_vel")
    type_name = (_TYPE_NAME, "a ROS type name such as geometry_msgs/Twist")
    if op == "auth":
        out["mac"] = _string(raw, "mac", op, request_id)
    elif op in ("advertise", "unadvertise", "publish", "subscribe", "unsubscribe"):
        out["topic"] = resolve_name(_string(raw, "topic", op, request_id, *graph))
    if op == "advertise":
        out["type"] = _string(raw, "type", op, request_id, *type_name)
        out["latch"] = bool(raw.get("latch", False))
        out["queue_size"] = _int(raw, "queue_size", op, request_id, 0, MAX_QUEUE_LENGTH, 100)
    elif op == "publish":
        msg = raw.get("msg", {})
        if not isinstance(msg, dict):
            raise ProtocolError("publish: 'msg' must be a JSON object", op, request_id)
        out["msg"] = msg
    elif op == "subscribe":
        out["type"] = _string(raw, "type", op, request_id, *type_name, required=False)
        out["throttle_rate"] = _int(raw, "throttle_rate", op, request_id, 0, MAX_THROTTLE_MS, 0)
        out["queue_length"] = _int(raw, "queue_length", op, request_id, 0, MAX_QUEUE_LENGTH, 0)
        compression = raw.get("compression", "none") or "none"
        if compression not in COMPRESSIONS:
            raise ProtocolError(f"subscribe: compression {compression!r} is not supported; use one of "
                                f"{', '.join(COMPRESSIONS)}", op, request_id)
        out["compression"] = compression
    elif op == "call_service":
        out["service"] = resolve_name(_string(raw, "service", op, request_id, *graph))
        out["type"] = _string(raw, "type", op, request_id, *type_name, required=False)
        args = raw.get("args", {})
        if args is None:
            args = {}
        if not isinstance(args, (dict, list)):
            raise ProtocolError("call_service: 'args' must be an object (or a list in field order)", op, request_id)
        out["args"] = args
    return out


# ---- replies
def status_frame(level, msg, request_id=None, op=None):
    frame = {"op": "status", "level": level, "msg": msg}
    if request_id is not None:
        frame["id"] = request_id
    if op is not None:
        frame["failed_op"] = op
    return json.dumps(frame)


def service_response_frame(service, request_id, result, values):
    frame = {"op": "service_response", "service": service, "result": bool(result), "values": values}
    if request_id is not None:
        frame["id"] = request_id
    return json.dumps(frame, allow_nan=False)


def publish_frame(topic, msg_dict):
    return json.dumps({"op": "publish", "topic": topic, "msg": msg_dict}, separators=(",", ":"), allow_nan=False)


# ---- png compression, as rosbridge does it
def png_compress(text):
    """rosbridge's "png" compression: the UTF-8 bytes of the JSON text laid out as the RGB pixels of a near-square
    image (width = floor(sqrt(n / 3)), padded with '\\n', which JSON ignores), PNG-encoded (deflate) and base64'd.
    roslibjs draws it on a canvas (or pngparse in node), reads the RGB bytes back and JSON.parse()s them."""
    data = text.encode("utf-8")
    width = max(1, int(math.floor(math.sqrt(len(data) / 3.0))))
    height = max(1, int(math.ceil(len(data) / 3.0 / width)))
    padded = data + b"\n" * (width * height * 3 - len(data))
    buffer = io.BytesIO()
    Image.frombytes("RGB", (width, height), padded).save(buffer, format="PNG")
    return base64.b64encode(buffer.getvalue()).decode("ascii")


def png_decompress(b64):
    """The inverse (what roslibjs does), for tests and the bench's clients."""
    image = Image.open(io.BytesIO(base64.b64decode(b64))).convert("RGB")
    return image.tobytes().decode("utf-8").rstrip("\n")


def png_frame(publish_text):
    return json.dumps({"op": "png", "data": png_compress(publish_text)})


# ---- throttle
class Throttle:
    """rosbridge's throttle_rate: at most one message per `rate_ms` (0 = every message). Messages arriving sooner
    are skipped (and counted), so a slow rate never builds a backlog."""

    def __init__(self, rate_ms):
        self.rate_s = rate_ms / 1000.0
        self._last_s = None
        self.skipped = 0

    def admit(self, now_s):
        if self.rate_s <= 0 or self._last_s is None or now_s - self._last_s >= self.rate_s or now_s < self._last_s:
            self._last_s = now_s
            return True
        self.skipped += 1
        return False


# ---- per-client outgoing queue
CONTROL = "\0control"   # key of status and service replies (kept apart from topic data)


class OutgoingQueue:
    """The bounded outgoing queue of one websocket client.

    Frames are kept per key (a subscribed topic, or CONTROL for replies), each key bounded by its own length
    (the subscription's queue_length), and all of them by `max_messages` and `max_bytes`: when a bound is hit the
    oldest frame goes (of that key, or the oldest of all for the global bounds) and is counted in `dropped`.
    `pop()` serves the keys round-robin, so one large OccupancyGrid never holds back the small status topics
    queued behind it. Thread-safe: ROS callbacks put, the server's sender pops; `notify` is called after a put
    into an empty queue (the server wakes its sender with it).
    """

    def __init__(self, max_messages, max_bytes, notify=None, default_key_length=20):
        self.max_messages = int(max_messages)
        self.max_bytes = int(max_bytes)
        self.default_key_length = default_key_length
        self._notify = notify
        self._lock = threading.Lock()
        self._frames = collections.OrderedDict()   # key -> deque[(seq, text)]
        self._limits = {CONTROL: max(1, min(100, self.max_messages))}
        self._seq = 0
        self._count = 0
        self._bytes = 0
        self.dropped = collections.Counter()   # key -> frames dropped
        self.sent = collections.Counter()      # key -> frames handed to the sender
        self.peak_bytes = 0

    def set_limit(self, key, length):
        with self._lock:
            self._limits[key] = max(1, int(length)) if length else self.default_key_length

    def forget(self, key):
        with self._lock:
            frames = self._frames.pop(key, None)
            if frames:
                self._count -= len(frames)
                self._bytes -= sum(len(t) for _s, t in frames)
            self._limits.pop(key, None)

    def put(self, key, text):
        with self._lock:
            was_empty = self._count == 0
            frames = self._frames.get(key)
            if frames is None:
                frames = self._frames[key] = collections.deque()
            self._seq += 1
            frames.append((self._seq, text))
            self._count += 1
            self._bytes += len(text)
            limit = self._limits.get(key, self.default_key_length)
            while len(frames) > limit:
                self._drop_from(key)
            while (self._count > self.max_messages or self._bytes > self.max_bytes) and self._count > 1:
                self._drop_oldest()
            self.peak_bytes = max(self.peak_bytes, self._bytes)
        # the sender drains the queue before it waits: only a put into an empty queue needs to wake it (one
        # wake-up per burst instead of one per message and client, which costs the event loop a syscall each)
        if was_empty and self._notify is not None:
            self._notify()

    def _drop_from(self, key):
        _seq, text = self._frames[key].popleft()
        self._count -= 1
        self._bytes -= len(text)
        self.dropped[key] += 1

    def _drop_oldest(self):
        candidates = [(frames[0][0], key) for key, frames in self._frames.items() if frames and key != CONTROL]
        if not candidates:
            candidates = [(frames[0][0], key) for key, frames in self._frames.items() if frames]
        _seq, key = min(candidates)
        self._drop_from(key)

    def pop(self):
        """The next frame text (round-robin over keys), or None when empty."""
        with self._lock:
            for _ in range(len(self._frames)):
                key, frames = next(iter(self._frames.items()))
                self._frames.move_to_end(key)
                if frames:
                    _seq, text = frames.popleft()
                    self._count -= 1
                    self._bytes -= len(text)
                    self.sent[key] += 1
                    return text
            return None

    def __len__(self):
        with self._lock:
            return self._count

    @property
    def queued_bytes(self):
        with self._lock:
            return self._bytes

    def total_dropped(self):
        with self._lock:
            return sum(self.dropped.values())
