"""ROS wrapper of the twist_mux stand-in: the stock node's parameters, topics and diagnostics.

`~topics` and `~locks` are read once and validated (twist_mux.MuxConfig); each Twist input is forwarded on
`cmd_vel_out` (remapped to /cmd_vel by the launch files) from its own callback when it wins, as the real node
does; a timer publishes the diagnostics every second. The selection itself is in twist_mux.TwistMux.
"""
from __future__ import annotations

import threading

import rospy
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import Twist
from std_msgs.msg import Bool

from advanrobot_common.shutdown import ShutdownGuard, install_signal_shutdown, spin
from advanrobot_common.subscriptions import SubscriptionRepair
from advanrobot_sim.twist_mux import MuxConfig, MuxConfigError, TwistMux

DIAGNOSTICS_PERIOD_S = 1.0  # the real node's DIAGNOSTICS_PERIOD [s, ROS time]


class TwistMuxNode:
    """Subscribes every input of the config, forwards the winner's messages, reports on /diagnostics."""

    def __init__(self, config: MuxConfig):
        self.mux = TwistMux(config)
        self._lock = threading.Lock()
        self._closed = False
        self._subscribers = []
        self._timer = None
        self._updater = None
        self._pub = None
        self._guard = None

    def start(self):
        import diagnostic_updater

        # rospy closes the topics before is_shutdown() turns true: the guard tells that race from a real error
        self._guard = ShutdownGuard.for_node(rospy)
        self._pub = rospy.Publisher("cmd_vel_out", Twist, queue_size=1)
        self._updater = diagnostic_updater.Updater()
        self._updater.setHardwareID("none")
        self._updater.add("Twist mux status", self._diagnose)
        for topic in self.mux.config.topics:
            self._subscribe("topic", topic, Twist, self._on_twist)
            if topic.priority == 0:
                rospy.logwarn("twist_mux: topic '%s' has priority 0 and can never win (as in the stock node)",
                              topic.name)
        for lock in self.mux.config.locks:
            self._subscribe("lock", lock, Bool, self._on_lock)
        if not self.mux.config.topics:
            rospy.logwarn("twist_mux: '~topics' is empty: nothing will ever be published on cmd_vel_out")
        self._timer = rospy.Timer(rospy.Duration(DIAGNOSTICS_PERIOD_S), self._on_diagnostics)
        rospy.on_shutdown(self.close)

    def _subscribe(self, kind, handle, msg_type, callback):
        """One input of the config (a topic or a lock), logged as the stock node does."""
        self._subscribers.append(rospy.Subscriber(handle.topic, msg_type, callback, callback_args=handle.name,
                                                  queue_size=1))
        rospy.loginfo("twist_mux: %s handler '%s' subscribed to '%s': timeout = %s, priority = %d", kind,
                      handle.name, rospy.resolve_name(handle.topic),
                      f"{handle.timeout_s:g}s" if handle.timeout_s else "None", handle.priority)

    def close(self):
        """At shutdown: no more publishing, timer stopped (a callback may still be running: it sees _closed)."""
        with self._lock:
            self._closed = True
        if self._timer is not None:
            self._timer.shutdown()

    def _on_twist(self, msg, name):
        with self._lock:
            if self._closed:
                return
            if self.mux.on_twist(name, rospy.get_time()):
                self._publish(msg)

    def _publish(self, msg):
        try:
            self._pub.publish(msg)
        except rospy.ROSException:
            if not self._guard.shutting_down():
                raise  # only the shutdown race (a topic closed under the callback) is expected

    def _on_lock(self, msg, name):
        with self._lock:
            self.mux.on_lock(name, msg.data, rospy.get_time())

    def _on_diagnostics(self, _event):
        with self._lock:
            if self._closed:
                return
            try:
                self._updater.force_update()
            except rospy.ROSException:
                if not self._guard.shutting_down():
                    raise

    def _diagnose(self, stat):
        """The real node's report: always 'ok' (its loop time and data age are never measured, hence 0)."""
        priority, rows = self.mux.status(rospy.get_time())
        stat.summary(DiagnosticStatus.OK, "ok")
        for row in rows:
            stat.add(f"{row.kind} {row.input.name}",
                     f" {row.state} (listening to {row.input.topic} @ {row.input.timeout_s:f}s "
                     f"with priority #{row.input.priority})")
        stat.add("current priority", str(priority))
        stat.add("loop time in [sec]", "0")
        stat.add("data age in [sec]", "0")
        return stat


def main():
    rospy.init_node("twist_mux", disable_signals=True)
    install_signal_shutdown(rospy)  # Ctrl-C: the shutdown runs in its own thread (advanrobot_common.shutdown)
    try:
        config = MuxConfig.from_params(rospy.get_param("~topics", None), rospy.get_param("~locks", None),
                                       where=rospy.get_name() + "/")
    except MuxConfigError as e:
        rospy.logfatal(f"twist_mux stand-in: {e}")
        return 1
    SubscriptionRepair.for_node(rospy).start()
    TwistMuxNode(config).start()
    spin(rospy)
    return 0
