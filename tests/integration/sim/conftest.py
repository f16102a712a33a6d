"""Fixtures of the simulator integration tests: `roslaunch advanrobot_sim sim.launch` on the private master.

`sim_launch(world=..., rtf=..., **args)` starts the launch file through the harness `spawn` (always torn
down) and waits until /clock runs. `Topic` keeps the messages of a topic. The test process stays on
wall time (harness `ros_client`); every message carries its sim-time stamp.
"""
import math
import threading

import pytest

from tests.harness.plugin import wait_for

RTF = 10.0


class Topic:
    """Subscribes to a topic and keeps its latest messages (thread-safe), for polling with wait_for."""

    def __init__(self, rospy, name, msg_type, keep=200):
        self._lock = threading.Lock()
        self._msgs = []
        self.count = 0
        self._keep = keep
        self._sub = rospy.Subscriber(name, msg_type, self._on, queue_size=50)

    def _on(self, msg):
        with self._lock:
            self._msgs.append(msg)
            self._msgs = self._msgs[-self._keep:]
            self.count += 1

    @property
    def last(self):
        with self._lock:
            return self._msgs[-1] if self._msgs else None

    def messages(self):
        with self._lock:
            return list(self._msgs)

    def clear(self):
        with self._lock:
            self._msgs = []

    def close(self):
        self._sub.unregister()


def yaw_of(q):
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))


@pytest.fixture
def sim_launch(ros_client, spawn):
    """Start sim.launch with the given args; returns (process, clock Topic) once /clock advances."""
    from rosgraph_msgs.msg import Clock

    topics = []

    def _start(world="demo_store", rtf=RTF, seed=0, **args):
        argv = ["roslaunch", "advanrobot_sim", "sim.launch", f"world:={world}", f"rtf:={rtf}",
                f"seed:={seed}", *(f"{k}:={v}" for k, v in args.items())]
        proc = spawn(argv, name=f"sim_{world}")
        clock = Topic(ros_client, "/clock", Clock, keep=5)
        topics.append(clock)
        wait_for(lambda: clock.count > 3 or not proc.running(), 60, what="/clock from the simulator")
        assert proc.running(), f"sim.launch exited:\n{proc.log_tail(40)}"
        return proc, clock

    yield _start
    for t in topics:
        t.close()
