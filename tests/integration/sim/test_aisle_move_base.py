"""Issue 3 rostest: through library_aisle with the move_base stand-in, cruising vs stopping and twisting.

Thesis §4.3.2 and Table 5.4: at cruise speed without stops a single pass misses part of a densely
shelved aisle; stopping and twisting where new tags appear recovers most of them. Here the same seed
drives the base through the 5 m aisle twice, once with one goal at cruise speed and once with stops
and twists every metre, and the distinct EPCs read are compared against the world's ground truth
(World.items of the zone `aisle`). A goal inside a shelf ends ABORTED.
"""
import math

import pytest

from tests.harness.plugin import wait_for

WORLD = "library_aisle"
AISLE_END_X = 5.8                    # the zone's end pose (x, 0, 0)


@pytest.fixture(scope="module")
def aisle_epcs():
    from advanrobot_sim.world import load_world

    world = load_world(WORLD)
    return {i.epc for i in world.items if i.zone == "aisle"}


class Inventory:
    """Distinct EPCs seen on /rfid/reads."""

    def __init__(self, rospy):
        from advanrobot_msgs.msg import TagReadArray

        self.epcs = set()
        self._sub = rospy.Subscriber("/rfid/reads", TagReadArray, self._on, queue_size=200)

    def _on(self, msg):
        self.epcs.update(r.epc for r in msg.reads)

    def close(self):
        self._sub.unregister()


def _goal(x, y, yaw):
    from move_base_msgs.msg import MoveBaseGoal

    g = MoveBaseGoal()
    g.target_pose.header.frame_id = "map"
    g.target_pose.pose.position.x, g.target_pose.pose.position.y = x, y
    g.target_pose.pose.orientation.z, g.target_pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    return g


def _start_nav(ros_client, sim_launch):
    import actionlib
    from move_base_msgs.msg import MoveBaseAction

    proc, clock = sim_launch(world=WORLD, nav="amcl", camera_rate=0, seed=3)
    client = actionlib.SimpleActionClient("move_base", MoveBaseAction)
    assert client.wait_for_server(ros_client.Duration(60)), f"move_base stand-in did not come up:\n{proc.log_tail()}"
    return proc, client, clock


def _go(ros_client, client, x, y, yaw, timeout_s=120):
    from actionlib_msgs.msg import GoalStatus

    client.send_goal(_goal(x, y, yaw))
    assert client.wait_for_result(ros_client.Duration(timeout_s)), f"no result for the goal ({x}, {y}, {yaw})"
    return client.get_state(), GoalStatus


def _wait_sim(clock, seconds):
    t0 = clock.last.clock.to_sec()
    wait_for(lambda: clock.last.clock.to_sec() - t0 >= seconds, 60, what=f"{seconds} s of sim time")


@pytest.mark.slow
def test_stops_and_twists_read_more_tags_than_cruising(ros_client, sim_launch, aisle_epcs):
    # Run A: one goal to the end of the aisle at cruise speed.
    proc, client, clock = _start_nav(ros_client, sim_launch)
    inv = Inventory(ros_client)
    state, status = _go(ros_client, client, AISLE_END_X, 0.0, 0.0)
    assert state == status.SUCCEEDED
    cruise = inv.epcs & aisle_epcs
    inv.close()
    cruise_sim_s = clock.last.clock.to_sec()
    assert len(cruise) > 0.2 * len(aisle_epcs), f"cruise read only {len(cruise)} of {len(aisle_epcs)}"
    client.cancel_all_goals()
    proc.stop()                      # the second run starts from a fresh simulator (same seed)
    # and a fresh robot: amcl (as the stand-in) saves its pose on the parameter server (~initial_pose_*, every
    # 1/save_pose_rate s) and starts from it at the next launch; here the robot is back at the start, not there
    for name in ("initial_pose_x", "initial_pose_y", "initial_pose_a"):
        if ros_client.has_param(f"/amcl/{name}"):
            ros_client.delete_param(f"/amcl/{name}")

    # Run B: the same aisle, stopping every metre and twisting +-0.5 rad on the spot.
    _proc, client, clock = _start_nav(ros_client, sim_launch)
    inv = Inventory(ros_client)
    # Drive to each stop already turned +0.5 rad, stay a second, twist to -0.5 rad, go on.
    for x in (0.5, 1.5, 2.5, 3.5, 4.5):
        for yaw in (0.5, -0.5):
            state, status = _go(ros_client, client, x, 0.0, yaw)
            assert state == status.SUCCEEDED, f"goal ({x}, 0, {yaw}) ended in state {state}"
            _wait_sim(clock, 1.0)
    state, status = _go(ros_client, client, AISLE_END_X, 0.0, 0.0)
    assert state == status.SUCCEEDED
    stop_twist = inv.epcs & aisle_epcs
    inv.close()
    print(f"library_aisle: cruise {len(cruise)} / {len(aisle_epcs)} aisle tags in {cruise_sim_s:.0f} s sim; "
          f"stops and twists {len(stop_twist)} in {clock.last.clock.to_sec():.0f} s sim; only by stops and twists "
          f"{len(stop_twist - cruise)}, only by the cruise {len(cruise - stop_twist)}")
    # Stops and twists read more of the aisle, and find more tags the cruise missed than the other way round.
    assert len(stop_twist) > len(cruise)
    assert len(stop_twist - cruise) > len(cruise - stop_twist)

    # A goal inside the rack L01 (its centre) cannot be reached.
    state, status = _go(ros_client, client, 2.5, -0.8625, 0.0, timeout_s=60)
    assert state == status.ABORTED
