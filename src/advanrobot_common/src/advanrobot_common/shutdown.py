"""Clean, prompt shutdown of a rospy node on SIGINT (roslaunch's Ctrl-C) or SIGTERM.

Three things go wrong with rospy's defaults, and each has a helper here:

- `rospy.spin()` looks at the shutdown flag every 0.5 s of wall time, so a node exits up to half a second after
  its signal. `spin(rospy)` blocks on a pipe that a shutdown hook writes to: it returns as soon as rospy has shut
  down (signal, `rosnode kill`, `rospy.signal_shutdown`).
- rospy's signal handler runs the whole shutdown (closing every connection) inside the signal handler, on the main
  thread, wherever that thread was interrupted. A node that publishes from its main thread (the simulator's paced
  loop) can be interrupted inside a publisher connection's write, holding that connection's lock; closing the
  connection then waits for that lock forever and the node ignores SIGINT and SIGTERM until roslaunch's SIGKILL.
  `StopRequest` replaces the handlers with ones that only note the request; the loop checks `requested` and
  shuts rospy down itself, outside any publish.
- The same handler, when the main thread is in an XML-RPC call to the master (a node's setup), waits for the
  lock of that call's proxy, held by the interrupted call: the node hangs. `install_signal_shutdown(rospy)` (with
  `rospy.init_node(..., disable_signals=True)`) runs the shutdown in a thread of its own instead.
- rospy's shutdown waits (up to 5 s) for its registration thread, which looks at the shutdown flag only every
  0.5 s: rospy wakes it before it raises the flag, so it sleeps another half second. `spin(rospy)` wakes it again
  once the flag is up (`wake_registration_at_shutdown`), and the whole shutdown takes ~0.1 s instead of ~0.6 s.
- rospy closes the node's topics in a pre-shutdown hook, before `rospy.is_shutdown()` turns true, while timer and
  subscriber callbacks still run in their threads: their `publish()` raises "publish() to a closed topic", which
  rospy prints as a traceback. `ShutdownGuard` wraps such callbacks and drops a `rospy.ROSException` raised once
  the shutdown has begun (and only then: at any other time it is a real error and propagates).

rospy is passed in (`for_node(rospy)`, `spin(rospy)`), so this module never imports it.
"""
from __future__ import annotations

import contextlib
import functools
import os
import select
import signal
import threading


def spin(rospy, check_period_s=1.0):
    """Block until rospy has shut down; like `rospy.spin()` but woken at once by the shutdown.

    The wake-up is a byte written to a pipe by a shutdown hook that runs after rospy's own (the node's servers are
    closed by then): no lock is taken in the hook, which may run inside a signal handler on this very thread (a
    `threading.Event` could deadlock there). `check_period_s` [s] bounds each wait, in case the hook never runs.
    """
    read_fd, write_fd = os.pipe()

    def wake(_reason=None):
        with contextlib.suppress(OSError):
            os.write(write_fd, b"x")

    wake_registration_at_shutdown(rospy)
    rospy.core.add_shutdown_hook(wake)
    try:
        while True:
            readable, _, _ = select.select([read_fd], [], [], check_period_s)
            if readable or rospy.is_shutdown():
                return
    finally:
        os.close(read_fd)
        os.close(write_fd)


def install_signal_shutdown(rospy):
    """SIGINT and SIGTERM shut rospy down from a thread of its own; call right after
    `rospy.init_node(..., disable_signals=True)` in the main thread.

    rospy's own handler runs the whole shutdown inside the signal handler, on whatever the main thread was doing:
    in the middle of an XML-RPC call to the master (a node's setup: parameters, registrations, a
    dynamic_reconfigure server) it waits for that call's proxy lock, which the interrupted call holds, forever.
    Here the handler only writes a byte to a pipe; a daemon thread blocked on the pipe calls
    `rospy.signal_shutdown`, and the interrupted code goes on and releases what it holds. Waits in the node's
    setup that check `rospy.is_shutdown()` end as with rospy's handler. Returns the thread.
    """
    read_fd, write_fd = os.pipe()
    received = []

    def handle(signum, _frame):
        received.append(signum)
        with contextlib.suppress(OSError):
            os.write(write_fd, b"x")

    def shut_down():
        os.read(read_fd, 1)
        rospy.signal_shutdown(f"signal {received[0] if received else '?'}")

    thread = threading.Thread(target=shut_down, name="signal_shutdown", daemon=True)
    thread.start()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, handle)
    return thread


def wake_registration_at_shutdown(rospy):
    """Notify rospy's registration thread once the shutdown flag is up, so rospy's join of it returns at once.

    rospy (registration.RegManager.run) waits on its condition for 0.5 s between looks at the flag; its
    pre-shutdown hook notifies it before the flag is raised. A client hook (first of all hooks, before rospy's
    cleanup forgets its listeners) finds the manager; a shutdown hook (after the flag, before the join) notifies
    it. Uses rospy internals of Noetic (RegistrationListeners.listeners, RegManager.cond): where they differ,
    nothing is done and the shutdown is only slower.
    """
    registration = rospy.impl.registration
    conds = []

    def collect():
        listeners = getattr(registration.get_registration_listeners(), "listeners", [])
        conds.extend(m.cond for m in list(listeners) if isinstance(m, registration.RegManager) and hasattr(m, "cond"))

    def notify(_reason):
        for cond in conds:
            with cond:
                cond.notify_all()

    rospy.on_shutdown(collect)
    rospy.core.add_shutdown_hook(notify)


class StopRequest:
    """SIGINT and SIGTERM handlers that only record the request, for a node whose main thread publishes.

    Use with `rospy.init_node(..., disable_signals=True)`; the node's loop checks `requested` and, once out of
    the loop, calls `rospy.signal_shutdown(reason)` from its own thread. Setting an attribute takes no lock, so
    the handler cannot deadlock whatever the interrupted code holds.
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self):
        self.signal = None  # the number of the first signal received, None before
        self._previous = {}

    @property
    def requested(self):
        return self.signal is not None

    @property
    def reason(self):
        return f"signal {self.signal}" if self.signal is not None else ""

    def install(self):
        """Install the handlers (main thread only, as for any signal handler); returns self."""
        for sig in self.SIGNALS:
            self._previous[sig] = signal.signal(sig, self._handle)
        return self

    def restore(self):
        """Put the previous handlers back."""
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous.clear()

    def _handle(self, signum, _frame):
        if self.signal is None:
            self.signal = signum


class ShutdownGuard:
    """Wraps callbacks so that the errors rospy raises while it shuts down are dropped, not printed.

    Args:
        shutting_down: returns True once the shutdown has begun.
        errors: the exception types to drop then (rospy.ROSException: "publish() to a closed topic", and its
            subclass ROSInterruptException from a sleep).
    """

    def __init__(self, shutting_down, errors):
        self._shutting_down = shutting_down
        self._errors = tuple(errors)

    @classmethod
    def for_node(cls, rospy):
        """The guard of the node rospy runs: the shutdown has begun from rospy's pre-shutdown hooks on."""
        return cls(lambda: rospy.core.is_shutdown_requested() or rospy.is_shutdown(), (rospy.ROSException,))

    def shutting_down(self):
        return bool(self._shutting_down())

    def __call__(self, callback):
        """The callback, dropping the guarded errors once the shutdown has begun (returns None then)."""
        @functools.wraps(callback)
        def guarded(*args, **kwargs):
            try:
                return callback(*args, **kwargs)
            except self._errors:
                if self.shutting_down():
                    return None
                raise
        return guarded


def stop_action_status_at_shutdown(rospy, server, join_timeout_s=0.5):
    """Stop an actionlib server's status timer when rospy starts to shut down, before rospy closes the topics.

    actionlib's ActionServer publishes its status from a rospy.Timer with no guard: a tick that lands after rospy's
    pre-shutdown hook closed the topics prints "publish() to a closed topic" as a traceback (seen on the move_base
    stand-in and the mission manager under load). rospy runs `on_shutdown` hooks before its pre-shutdown hooks, so
    the timer stopped and joined there ticks no more. `server`: an actionlib ActionServer or SimpleActionServer.
    The join waits at most `join_timeout_s` [s, wall] (the timer sleeps up to one status period, or until the
    shutdown on a stopped sim clock).
    """
    def stop():
        action_server = getattr(server, "action_server", server)  # a SimpleActionServer wraps an ActionServer
        timer = getattr(action_server, "status_timer", None)
        if timer is None:
            return
        timer.shutdown()
        if timer is not threading.current_thread():
            timer.join(join_timeout_s)

    rospy.on_shutdown(stop)
