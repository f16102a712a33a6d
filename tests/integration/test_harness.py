"""The harness works: messages go through intact, actions round trip, nothing is left running."""
import os
import pathlib
import subprocess
import sys
import threading

import pytest

from tests.harness.master import PrivateMaster, processes_using_master
from tests.harness.plugin import wait_for


def _sample_reads():
    import rospy

    from advanrobot_msgs.msg import TagRead, TagReadArray

    reads = [TagRead(stamp=rospy.Time(100, 250_000_000 + i), epc=f"3034257BF7194E4000001A{i:02X}",
                     reader="reader_1", antenna=1 + i % 4, antenna_frame=f"antenna_1_{1 + i % 4}",
                     rssi=-55.5 - i, phase=0.25 * i, frequency=865700 + 600 * (i % 4))
             for i in range(40)]
    msg = TagReadArray(reads=reads)
    msg.header.stamp = rospy.Time(101, 0)
    return msg


def test_tag_read_array_received_intact(ros_client):
    from advanrobot_msgs.msg import TagReadArray

    got = []
    done = threading.Event()

    def on_reads(msg):
        got.append(msg)
        done.set()

    sub = ros_client.Subscriber("/harness/reads", TagReadArray, on_reads)
    pub = ros_client.Publisher("/harness/reads", TagReadArray, queue_size=1, latch=True)
    sent = _sample_reads()
    wait_for(lambda: pub.get_num_connections() > 0, 10, what="subscriber connection")
    pub.publish(sent)
    assert done.wait(10), "no TagReadArray received"
    received = got[0]
    assert received.header.stamp == sent.header.stamp
    assert len(received.reads) == len(sent.reads)
    for a, b in zip(sent.reads, received.reads):
        assert (a.stamp, a.epc, a.reader, a.antenna, a.antenna_frame, a.frequency) == \
               (b.stamp, b.epc, b.reader, b.antenna, b.antenna_frame, b.frequency)
        assert b.rssi == pytest.approx(a.rssi) and b.phase == pytest.approx(a.phase)
    sub.unregister()
    pub.unregister()


def test_action_round_trip_through_a_spawned_node(ros_client, spawn):
    import actionlib
    from geometry_msgs.msg import PoseStamped

    from advanrobot_msgs.msg import DispatchWaypointsAction, DispatchWaypointsActionFeedback, DispatchWaypointsGoal

    server = spawn([sys.executable, "-m", "tests.harness.echo_dispatch_server"], name="echo_server")
    client = actionlib.SimpleActionClient("goal_dispatcher", DispatchWaypointsAction)
    # The feedback is watched on its topic: feedback and result travel on different topics, and actionlib's
    # client drops a feedback it handles after the result (CommStateMachine.update_feedback), which a loaded
    # machine makes happen now and then. The topic shows what the spawned node sent, in order.
    feedback = []
    sub = ros_client.Subscriber("goal_dispatcher/feedback", DispatchWaypointsActionFeedback, feedback.append)
    assert client.wait_for_server(ros_client.Duration(20)), f"server did not come up:\n{server.log_tail()}"
    goal = DispatchWaypointsGoal(zone="zone_a", waypoints=[PoseStamped() for _ in range(3)])
    client.send_goal(goal)
    assert client.wait_for_result(ros_client.Duration(20))
    result = client.get_result()
    assert client.get_state() == actionlib.GoalStatus.SUCCEEDED
    assert (result.total, result.reached, result.message) == (3, 3, "echo: zone_a")
    wait_for(lambda: len(feedback) >= 3, 10, what=lambda: f"three feedback messages, got {len(feedback)}")
    assert [f.feedback.index for f in feedback] == [0, 1, 2]
    assert len({f.status.goal_id.id for f in feedback}) == 1  # all of the one goal
    sub.unregister()
    server.stop()
    assert not server.running()


def test_a_second_private_master_starts_and_stops_without_leftovers(ros_master, tmp_path):
    other = PrivateMaster(str(tmp_path)).start()
    try:
        assert other.port != ros_master.port
        assert other.alive()
        assert processes_using_master(other.uri), "rosmaster process not found by its environment"
    finally:
        other.stop()
    assert not other.alive()
    wait_for(lambda: not processes_using_master(other.uri), 5, what="master processes to end")


def test_parameters_set_by_a_test_are_reset_afterwards(ros_client, spawn, request):
    ros_client.set_param("/harness_leak/value", 3)
    ros_client.set_param("/use_sim_time", False)
    assert ros_client.get_param("/harness_leak/value") == 3


def test_previous_test_left_no_parameters(ros_client):
    # runs after the test above (file order): its parameters must be gone
    assert not ros_client.has_param("/harness_leak")
    assert not ros_client.has_param("/use_sim_time")


def _inner_pytest(tmp_path):
    """pytest with the harness plugin on the test_inner.py written into tmp_path, the workspace's packages too."""
    root = pathlib.Path(__file__).resolve().parents[2]
    python_path = os.pathsep.join(filter(None, (str(root), os.environ.get("PYTHONPATH"))))
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "tests.harness.plugin", "-p", "no:cacheprovider",
                           "test_inner.py"], cwd=tmp_path, capture_output=True, text=True, timeout=120,
                          env={**os.environ, "PYTHONPATH": python_path})


def test_a_failing_test_reports_the_output_of_its_processes(tmp_path):
    """The CI output of a failed test shows what its nodes printed and whether they still ran."""
    (tmp_path / "pytest.ini").write_text("[pytest]\n")
    (tmp_path / "test_inner.py").write_text(
        "import sys\n"
        "from tests.harness.plugin import wait_for\n"
        "def test_fails(spawn):\n"
        "    child = spawn([sys.executable, '-c', 'print(\"child says why\"); raise SystemExit(3)'], name='child')\n"
        "    wait_for(lambda: not child.running(), 30, what='the child to exit')\n"
        "    assert False, 'inner failure'\n")
    run = _inner_pytest(tmp_path)
    assert run.returncode == 1 and "1 failed" in run.stdout, run.stdout + run.stderr
    assert "log of child (exited with 3)" in run.stdout and "child says why" in run.stdout, run.stdout


def test_the_session_lists_the_subscription_repairs_its_processes_logged(tmp_path):
    """How often rospy's registration race strikes is on record: every repair a spawned node logged is listed."""
    from advanrobot_common.subscriptions import RACE_MARK

    (tmp_path / "pytest.ini").write_text("[pytest]\n")
    child_code = f"print({'/n: /t had no connection (' + RACE_MARK + '); reconnecting'!r})"
    (tmp_path / "test_inner.py").write_text(
        "import sys\n"
        "from tests.harness.plugin import wait_for\n"
        "def test_passes(spawn):\n"
        f"    child = spawn([sys.executable, '-c', {child_code!r}], name='child')\n"
        "    wait_for(lambda: not child.running(), 30, what='the child to exit')\n")
    run = _inner_pytest(tmp_path)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "harness: 1 subscription(s) repaired" in run.stdout, run.stdout
    assert "test_inner.py::test_passes [child]: /n: /t had no connection" in run.stdout, run.stdout
