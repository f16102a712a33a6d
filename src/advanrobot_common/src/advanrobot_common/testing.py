"""Helpers of the rostest test nodes (each package's test/*.py) and of users' own rostests.

A rostest test node runs on /use_sim_time beside a simulator that runs faster than real time, so its waits are
on the wall clock (a sim-time timeout would shrink by the real-time factor) and wait for a condition, never for
a fixed time. No rospy import here: `Recorder` is handed the rospy module by its caller.
"""
import threading
import time


def wait_for(predicate, timeout_s, period_s=0.05, what="condition"):
    """Poll `predicate` on wall time until it returns a true value, and return that value.

    Raises AssertionError naming `what` (a string, or a callable evaluated at the failure so that it can describe
    what was seen by then) when `timeout_s` [s, wall] passes first; a unittest test reports it as a failure.
    """
    deadline = time.monotonic() + timeout_s
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() >= deadline:
            raise AssertionError(f"timed out after {timeout_s} s waiting for {what() if callable(what) else what}")
        time.sleep(period_s)


class Recorder:
    """Keeps the last `keep` messages of a topic (thread-safe) and counts them all, for polling with wait_for."""

    def __init__(self, rospy, topic, msg_type, keep=1000, queue_size=100):
        self._lock = threading.Lock()
        self._msgs = []
        self._keep = keep
        self.count = 0
        self._sub = rospy.Subscriber(topic, msg_type, self._on, queue_size=queue_size)

    def _on(self, msg):
        with self._lock:
            self._msgs.append(msg)
            del self._msgs[:-self._keep]
            self.count += 1

    def messages(self):
        with self._lock:
            return list(self._msgs)

    @property
    def last(self):
        with self._lock:
            return self._msgs[-1] if self._msgs else None

    def close(self):
        self._sub.unregister()
