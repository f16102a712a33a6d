"""A /clock publisher for tests that need sim time but no simulator."""
import threading
import time


class ClockHelper:
    """Publishes rosgraph_msgs/Clock at `rate_hz` wall rate, advancing `rtf` times faster than wall time.

    rospy must already be initialised in this process. Nodes started after /use_sim_time is set
    follow this clock.
    """

    def __init__(self, rtf=10.0, rate_hz=100.0, start_s=1.0):
        if rtf <= 0 or rate_hz <= 0:
            raise ValueError("rtf and rate_hz must be positive")
        self.rtf = rtf
        self.rate_hz = rate_hz
        self.now_s = start_s
        self._stop = threading.Event()
        self._thread = None
        self._pub = None

    def start(self):
        import rospy
        from rosgraph_msgs.msg import Clock

        self._pub = rospy.Publisher("/clock", Clock, queue_size=10)
        self._clock_type = Clock
        self._thread = threading.Thread(target=self._run, name="clock-helper", daemon=True)
        self._thread.start()
        return self

    def _run(self):
        import rospy

        period = 1.0 / self.rate_hz
        last = time.monotonic()
        while not self._stop.is_set():
            now = time.monotonic()
            self.now_s += (now - last) * self.rtf
            last = now
            self._pub.publish(self._clock_type(clock=rospy.Time.from_sec(self.now_s)))
            self._stop.wait(period)

    def stop(self):
        self._stop.set()
        if self._thread:
            self._thread.join(2.0)
        if self._pub:
            self._pub.unregister()
