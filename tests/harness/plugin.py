"""pytest plugin of the harness (enabled in pytest.ini with `-p tests.harness.plugin`).

Fixtures:
- `ros_master`: a private master for the session; this process's environment points at it.
- `ros_client`: rospy initialised once in this process against that master, on wall time.
- `spawn`: start nodes or roslaunch against the master; all stopped at the end of the test, and the
  parameters set since the session started are deleted, so tests cannot leak state into each other.
- `sim_time`: sets /use_sim_time and runs a /clock helper, for nodes started after it.

A failing test's report gets the last lines of the output of every process it spawned, and whether it is
still running: a node that died or hung says why in the CI output (roslaunch shows its nodes' screen output).

A test that uses `ros_master` (directly or through another fixture) is marked `integration`.
At the end of the session the master is stopped and any process still using it is killed and
reported as a failure of the suite: a leak in a test is a bug in that test.
"""
import contextlib
import os
import signal
import time

import pytest

from tests.harness.clock import ClockHelper
from tests.harness.master import PrivateMaster, processes_using_master

_MASTER_KEY = pytest.StashKey[PrivateMaster]()
_BASELINE_KEY = pytest.StashKey[frozenset]()
_SPAWNED_KEY = pytest.StashKey[list]()
_REPAIRS_KEY = pytest.StashKey[list]()   # (test id, process name, log line) of each subscription repair seen
_REPAIR_KEY = pytest.StashKey[object]()  # the test process's SubscriptionRepair
FAILURE_LOG_LINES = 25


def wait_for(predicate, timeout_s, period_s=0.05, what="condition"):
    """Poll `predicate` on wall time until it is true; raise AssertionError naming `what` otherwise.

    `what` may be a callable returning the text: it is evaluated at the failure, so a log tail or a
    record of what was seen describes the moment of the timeout rather than the start of the wait.
    """
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(period_s)
    raise AssertionError(f"timed out after {timeout_s} s waiting for {what() if callable(what) else what}")


def pytest_collection_modifyitems(config, items):
    for item in items:
        if "ros_master" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.integration)


@pytest.fixture(scope="session")
def ros_master(request, tmp_path_factory):
    master = PrivateMaster(str(tmp_path_factory.mktemp("ros")))
    master.start()
    request.config.stash[_MASTER_KEY] = master
    saved = {k: os.environ.get(k) for k in ("ROS_MASTER_URI", "ROS_HOSTNAME", "ROS_IP", "ROS_LOG_DIR", "ROS_HOME")}
    os.environ.update({k: v for k, v in master.env().items() if k in saved})
    os.environ.pop("ROS_IP", None)
    yield master
    for k, v in saved.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


def _top_level_params(rospy):
    return {"/" + name.strip("/").split("/", 1)[0] for name in rospy.get_param_names()}


@pytest.fixture(scope="session")
def ros_client(request, ros_master):
    import rospy

    from advanrobot_common.subscriptions import SubscriptionRepair

    rospy.init_node("harness_client", anonymous=True, disable_signals=True)
    repairs = request.config.stash.setdefault(_REPAIRS_KEY, [])

    def on_repair(line):
        rospy.logwarn(line)
        repairs.append(("(the test process)", "harness_client", line))

    # The test process subscribes while the nodes it spawned register: rospy's race applies to it too, at any
    # time of the session, so it is checked every 2 s (a node checks often only after its start).
    repair = SubscriptionRepair.for_node(rospy, log_warning=on_repair, max_period_s=2.0).start()
    request.config.stash[_REPAIR_KEY] = repair
    request.config.stash[_BASELINE_KEY] = frozenset(_top_level_params(rospy))  # params before any test
    yield rospy
    repair.stop()
    rospy.signal_shutdown("test session over")


@pytest.fixture
def client_subscription_repair(request, ros_client):
    """The test process's SubscriptionRepair (e.g. to pause it while a test breaks a subscription on purpose)."""
    return request.config.stash[_REPAIR_KEY]


def _reset_params(rospy, config):
    """Delete parameters that tests or their nodes set (roslaunch leaves /use_sim_time and node params)."""
    for name in _top_level_params(rospy) - config.stash[_BASELINE_KEY]:
        with contextlib.suppress(KeyError):
            rospy.delete_param(name)


@pytest.fixture
def spawn(request, ros_client, ros_master):
    """Start nodes against the session master; at the end of the test stop them and reset the parameters."""
    started = []
    request.node.stash[_SPAWNED_KEY] = started

    def _spawn(argv, name=None, env_extra=None):
        proc = ros_master.spawn(argv, name=name, env_extra=env_extra)
        started.append(proc)
        return proc

    yield _spawn
    for proc in reversed(started):
        proc.stop()
    _reset_params(ros_client, request.config)
    from advanrobot_common.subscriptions import RACE_MARK

    repairs = request.config.stash.setdefault(_REPAIRS_KEY, [])
    for proc in started:
        repairs.extend((request.node.nodeid, proc.name, line.strip()) for line in proc.log_lines()
                       if RACE_MARK in line)


@pytest.fixture
def sim_time(request, ros_client):
    """Sim time for nodes started after this fixture; the in-process client stays on wall time."""
    ros_client.set_param("/use_sim_time", True)
    clock = ClockHelper(rtf=10.0).start()
    yield clock
    clock.stop()
    _reset_params(ros_client, request.config)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """Attach the log tails of the test's processes to a failed setup or call (read before teardown stops them)."""
    outcome = yield
    report = outcome.get_result()
    if not report.failed or call.when == "teardown":
        return
    for proc in item.stash.get(_SPAWNED_KEY, ()):
        state = "running" if proc.running() else f"exited with {proc.returncode()}"
        report.sections.append((f"log of {proc.name} ({state}), last {FAILURE_LOG_LINES} lines",
                                proc.log_tail(FAILURE_LOG_LINES) or "(empty)\n"))


def pytest_sessionfinish(session, exitstatus):
    repairs = session.config.stash.get(_REPAIRS_KEY, [])
    reporter = session.config.pluginmanager.get_plugin("terminalreporter")
    if repairs and reporter:
        # not a failure: the repair worked. Listed so that how often rospy's race strikes is on record.
        reporter.write_line(f"harness: {len(repairs)} subscription(s) repaired after rospy's registration race:",
                            yellow=True)
        for test, name, line in repairs:
            reporter.write_line(f"  {test} [{name}]: {line}", yellow=True)
    master = session.config.stash.get(_MASTER_KEY, None)
    if master is None:
        return
    master.stop()
    time.sleep(0.2)
    leaked = processes_using_master(master.uri)
    if leaked:
        details = []
        for pid in leaked:
            try:
                with open(f"/proc/{pid}/cmdline", "rb") as f:
                    cmdline = f.read().replace(b"\0", b" ").decode(errors="replace")
                details.append(f"{pid}: {cmdline}")
            except OSError:
                details.append(str(pid))
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        reporter = session.config.pluginmanager.get_plugin("terminalreporter")
        text = "harness: processes left running after the suite (killed now):\n  " + "\n  ".join(details)
        if reporter:
            reporter.write_line(text, red=True)
        session.exitstatus = pytest.ExitCode.TESTS_FAILED
