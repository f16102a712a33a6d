"""Logic of the twist_mux stand-in: which velocity source reaches the base, and when.

The stock twist_mux (ros-teleop/twist_mux, noetic-devel) is the one arbiter of /cmd_vel on a robot. This
module reproduces what its users can observe, so that our nodes are tested against the same rules in
simulation (see docs/navigation.md, "twist_mux stand-in"):

- `topics`: Twist inputs {name, topic, timeout [s], priority}. A message is forwarded unchanged, at once,
  when its topic is the winner at that moment: the highest-priority topic that is not masked. Masked means
  expired (timeout > 0 and the last message is more than `timeout` old; a topic never heard from counts
  from time 0, as the real node's stamps start at 0) or below the lock priority. On equal priorities the
  topic listed first wins; a topic of priority 0 never wins (the real node's search starts at 0 and wants
  strictly more).
- `locks`: Bool inputs {name, topic, timeout, priority}. A lock is engaged while its last message was true,
  or while it is expired (timeout > 0). The lock priority is the highest priority among engaged locks (0
  when none); it masks every topic whose priority is strictly lower.
- Nothing else is ever published: no zero when a lock engages or a source times out, no republishing.
  The base stops by its own command timeout.

No rospy: times [s] and parameter values (as rospy.get_param returns them) are passed in.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass

PRIORITY_MIN, PRIORITY_MAX = 0, 255
MEMBERS = ("name", "topic", "timeout", "priority")
# A ROS graph resource name (relative, private or global); the real node aborts on an invalid one.
_GRAPH_NAME = re.compile(r"^[~/]?[A-Za-z][A-Za-z0-9_]*(/[A-Za-z][A-Za-z0-9_]*)*$")


class MuxConfigError(ValueError):
    """A `topics` or `locks` parameter the stand-in refuses; the message names the entry and the member."""


@dataclass(frozen=True)
class MuxInput:
    """One entry of `topics` or `locks`."""

    name: str
    topic: str
    timeout_s: float  # 0: never expires
    priority: int     # 0..255


@dataclass(frozen=True)
class MuxConfig:
    topics: tuple  # of MuxInput
    locks: tuple   # of MuxInput

    @classmethod
    def from_params(cls, topics, locks, where="~"):
        """Validate the raw values of `~topics` and `~locks`; None means the parameter is not set."""
        return cls(_inputs(topics, f"{where}topics"), _inputs(locks, f"{where}locks"))


def _inputs(value, param):
    if value is None:
        raise MuxConfigError(f"parameter '{param}' is not set (twist_mux needs a list of "
                             "{name, topic, timeout, priority}, possibly empty)")
    if not isinstance(value, (list, tuple)):
        raise MuxConfigError(f"parameter '{param}' must be a list of {{name, topic, timeout, priority}}, "
                             f"got {value!r}")
    out = []
    names = set()
    for i, item in enumerate(value):
        where = f"{param}[{i}]"
        if not isinstance(item, dict):
            raise MuxConfigError(f"parameter '{where}' must be a dict {{name, topic, timeout, priority}}, "
                                 f"got {item!r}")
        missing = [m for m in MEMBERS if m not in item]
        if missing:
            raise MuxConfigError(f"parameter '{where}' lacks {', '.join(missing)}")
        unknown = sorted(str(k) for k in item if k not in MEMBERS)
        if unknown:
            raise MuxConfigError(f"parameter '{where}' has unknown members {', '.join(unknown)} "
                                 f"(expected {', '.join(MEMBERS)})")
        name, topic, timeout, priority = (item[m] for m in MEMBERS)
        if not isinstance(name, str) or not name:
            raise MuxConfigError(f"parameter '{where}.name' must be a non-empty string, got {name!r}")
        if name in names:
            raise MuxConfigError(f"parameter '{where}.name': '{name}' is used twice in '{param}'")
        names.add(name)
        if not isinstance(topic, str) or not _GRAPH_NAME.match(topic):
            raise MuxConfigError(f"parameter '{where}.topic' must be a ROS topic name, got {topic!r}")
        # The real node reads timeout as an XmlRpc double and priority as an int: any other type aborts it.
        if not isinstance(timeout, float):
            raise MuxConfigError(f"parameter '{where}.timeout' must be a float [s] (write 1.0, not 1: the stock "
                                 f"twist_mux aborts on another type), got {timeout!r}")
        if not math.isfinite(timeout) or timeout < 0.0:
            raise MuxConfigError(f"parameter '{where}.timeout' must be finite and >= 0 [s] (0: never expires), "
                                 f"got {timeout!r}")
        if not isinstance(priority, int) or isinstance(priority, bool):
            raise MuxConfigError(f"parameter '{where}.priority' must be an int (the stock twist_mux aborts on "
                                 f"another type), got {priority!r}")
        if not PRIORITY_MIN <= priority <= PRIORITY_MAX:
            raise MuxConfigError(f"parameter '{where}.priority' must be in [{PRIORITY_MIN}, {PRIORITY_MAX}] "
                                 f"(the stock twist_mux would clamp it silently), got {priority}")
        out.append(MuxInput(name, topic, timeout, priority))
    return tuple(out)


@dataclass(frozen=True)
class InputStatus:
    """One line of the diagnostics: an input, its state ('masked'/'unmasked' or 'locked'/'free')."""

    kind: str  # "velocity" or "lock"
    input: MuxInput
    state: str


class TwistMux:
    """The selection: stamps of the last messages, the lock values, and who wins at a given time."""

    def __init__(self, config: MuxConfig):
        self.config = config
        self._topic_stamps = [0.0] * len(config.topics)
        self._lock_stamps = [0.0] * len(config.locks)
        self._lock_values = [False] * len(config.locks)
        self._topic_index = {t.name: i for i, t in enumerate(config.topics)}
        self._lock_index = {t.name: i for i, t in enumerate(config.locks)}

    @staticmethod
    def _expired(handle: MuxInput, stamp_s: float, now_s: float) -> bool:
        return handle.timeout_s > 0.0 and (now_s - stamp_s) > handle.timeout_s

    def lock_engaged(self, index: int, now_s: float) -> bool:
        lock = self.config.locks[index]
        return self._expired(lock, self._lock_stamps[index], now_s) or self._lock_values[index]

    def lock_priority(self, now_s: float) -> int:
        """The highest priority among engaged locks, 0 when none is."""
        engaged = [lock.priority for i, lock in enumerate(self.config.locks) if self.lock_engaged(i, now_s)]
        return max(engaged, default=0)

    def masked(self, index: int, now_s: float, lock_priority=None) -> bool:
        topic = self.config.topics[index]
        if lock_priority is None:
            lock_priority = self.lock_priority(now_s)
        return self._expired(topic, self._topic_stamps[index], now_s) or topic.priority < lock_priority

    def selected(self, now_s: float):
        """Name of the topic whose messages are forwarded now, None when none is (all masked, or priority 0)."""
        lock_priority = self.lock_priority(now_s)
        best, name = 0, None
        for i, topic in enumerate(self.config.topics):
            if not self.masked(i, now_s, lock_priority) and topic.priority > best:
                best, name = topic.priority, topic.name
        return name

    def on_twist(self, name: str, now_s: float) -> bool:
        """A Twist arrived on topic `name` at now_s: records it; True if it is to be forwarded to the output."""
        self._topic_stamps[self._topic_index[name]] = now_s
        return self.selected(now_s) == name

    def on_lock(self, name: str, value: bool, now_s: float) -> None:
        """A Bool arrived on lock `name`."""
        i = self._lock_index[name]
        self._lock_stamps[i] = now_s
        self._lock_values[i] = bool(value)

    def status(self, now_s: float):
        """(current lock priority, every input with its state), what the real node's diagnostics report."""
        lock_priority = self.lock_priority(now_s)
        rows = [InputStatus("velocity", t, "masked" if self.masked(i, now_s, lock_priority) else "unmasked")
                for i, t in enumerate(self.config.topics)]
        rows += [InputStatus("lock", lock, "locked" if self.lock_engaged(i, now_s) else "free")
                 for i, lock in enumerate(self.config.locks)]
        return lock_priority, rows
