"""advanrobot_common.shutdown: the event-driven spin, the signal flag and the shutdown guard, with a fake rospy.

A real SIGINT is sent to this process only inside `StopRequest` blocks, whose handlers replace pytest's for the
duration and are restored after.
"""
import os
import signal
import threading
import time
import types

import pytest

from advanrobot_common.shutdown import ShutdownGuard, StopRequest, install_signal_shutdown, spin


class FakeRospyError(Exception):
    pass


class FakeRospy:
    """The parts of rospy the helpers use: on_shutdown, core.add_shutdown_hook, is_shutdown, the registration."""

    ROSException = FakeRospyError

    def __init__(self):
        self.client_hooks, self.shutdown_hooks = [], []
        self._flag = False
        self._requested = False
        manager_type = type("RegManager", (), {})
        self.manager = manager_type()
        self.manager.cond = threading.Condition()
        listeners = types.SimpleNamespace(listeners=[self.manager])
        registration = types.SimpleNamespace(RegManager=manager_type, get_registration_listeners=lambda: listeners)
        self.impl = types.SimpleNamespace(registration=registration)
        self.core = types.SimpleNamespace(add_shutdown_hook=self.add_shutdown_hook,
                                          is_shutdown_requested=lambda: self._requested)

    def on_shutdown(self, hook):
        self.client_hooks.append(hook)

    def add_shutdown_hook(self, hook):
        if self._flag:  # as rospy: a hook added after the shutdown is called at once
            hook("already shutdown")
        else:
            self.shutdown_hooks.append(hook)

    def is_shutdown(self):
        return self._flag

    def signal_shutdown(self, reason="test"):
        """rospy's order: client hooks, (pre-shutdown: topics closed), the flag, shutdown hooks."""
        self._requested = True
        for hook in self.client_hooks:
            hook()
        self._flag = True
        for hook in self.shutdown_hooks:
            hook(reason)


def test_spin_returns_as_soon_as_rospy_shuts_down():
    rospy = FakeRospy()
    done = threading.Event()
    thread = threading.Thread(target=lambda: (spin(rospy, check_period_s=30.0), done.set()), daemon=True)
    thread.start()
    assert not done.wait(0.2), "spin returned before the shutdown"
    started = time.monotonic()
    rospy.signal_shutdown()
    assert done.wait(5.0)
    assert time.monotonic() - started < 1.0  # woken by the hook, not by the 30 s check period


def test_spin_after_the_shutdown_returns_at_once():
    rospy = FakeRospy()
    rospy.signal_shutdown()
    started = time.monotonic()
    spin(rospy, check_period_s=30.0)
    assert time.monotonic() - started < 1.0


def test_spin_wakes_rospys_registration_thread_after_the_flag():
    rospy = FakeRospy()
    waiting, seen = threading.Event(), []

    def registration_thread():  # rospy's RegManager.run: waits on its condition, looks at the flag
        with rospy.manager.cond:
            waiting.set()  # the condition's lock is released only once wait() blocks: a notify comes after it
            while not rospy.is_shutdown():
                rospy.manager.cond.wait(30.0)
        seen.append(time.monotonic())

    thread = threading.Thread(target=registration_thread, daemon=True)
    thread.start()
    assert waiting.wait(5.0)
    spinner = threading.Thread(target=spin, args=(rospy,), daemon=True)
    spinner.start()
    deadline = time.monotonic() + 5.0
    while not rospy.shutdown_hooks and time.monotonic() < deadline:  # spin's hooks registered
        time.sleep(0.01)
    started = time.monotonic()
    rospy.signal_shutdown()
    thread.join(5.0)
    assert seen and seen[0] - started < 1.0  # without the wake-up the thread sleeps its 30 s


def test_stop_request_records_the_first_signal_and_restores_the_handlers():
    before = signal.getsignal(signal.SIGINT)
    stop = StopRequest().install()
    try:
        assert not stop.requested and stop.reason == ""
        os.kill(os.getpid(), signal.SIGINT)
        os.kill(os.getpid(), signal.SIGTERM)
        deadline = time.monotonic() + 5.0
        while not stop.requested and time.monotonic() < deadline:
            time.sleep(0.01)
        assert stop.signal == signal.SIGINT and stop.reason == f"signal {int(signal.SIGINT)}"
    finally:
        stop.restore()
    assert signal.getsignal(signal.SIGINT) is before


def test_guard_drops_rospy_errors_only_once_the_shutdown_began():
    rospy = FakeRospy()
    guard = ShutdownGuard.for_node(rospy)

    @guard
    def publish(value):
        if value is None:
            raise FakeRospyError("publish() to a closed topic")
        return value

    assert publish(3) == 3
    with pytest.raises(FakeRospyError):
        publish(None)  # before the shutdown: a real error
    rospy._requested = True  # rospy's pre-shutdown hooks: topics closed, is_shutdown() still False
    assert publish(None) is None


def test_guard_lets_other_errors_through_during_the_shutdown():
    guard = ShutdownGuard(lambda: True, (FakeRospyError,))

    @guard
    def broken():
        raise KeyError("a bug")

    with pytest.raises(KeyError):
        broken()
    assert broken.__name__ == "broken"


def test_install_signal_shutdown_shuts_rospy_down_from_its_own_thread():
    rospy = FakeRospy()
    threads = []
    rospy.on_shutdown(lambda: threads.append(threading.current_thread()))
    before = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        worker = install_signal_shutdown(rospy)
        os.kill(os.getpid(), signal.SIGINT)
        worker.join(5.0)
        assert rospy.is_shutdown()
        assert threads == [worker]  # not the main thread, which the signal interrupted
    finally:
        for sig, handler in before.items():
            signal.signal(sig, handler)


class _FakeStatusTimer(threading.Thread):
    """Ticks like actionlib's status timer until shut down; records ticks after the shutdown began."""

    def __init__(self, closed):
        super().__init__(daemon=True)
        self._stop_flag = threading.Event()
        self._closed = closed
        self.late_ticks = 0

    def shutdown(self):
        self._stop_flag.set()

    def run(self):
        while not self._stop_flag.wait(0.01):
            if self._closed.is_set():
                self.late_ticks += 1


def test_action_status_timer_stops_before_the_topics_close():
    from advanrobot_common.shutdown import stop_action_status_at_shutdown

    rospy, closed = FakeRospy(), threading.Event()
    timer = _FakeStatusTimer(closed)
    simple = types.SimpleNamespace(action_server=types.SimpleNamespace(status_timer=timer))
    timer.start()
    stop_action_status_at_shutdown(rospy, simple)
    time.sleep(0.05)
    for hook in rospy.client_hooks:   # rospy's on_shutdown hooks run before its pre-shutdown hook closes the topics
        hook()
    closed.set()
    time.sleep(0.05)
    assert not timer.is_alive() and timer.late_ticks == 0


def test_action_status_helper_accepts_a_server_without_timer():
    from advanrobot_common.shutdown import stop_action_status_at_shutdown

    rospy = FakeRospy()
    stop_action_status_at_shutdown(rospy, types.SimpleNamespace(status_timer=None))
    for hook in rospy.client_hooks:
        hook()
