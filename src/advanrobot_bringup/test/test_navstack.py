"""The choice of navigation nodes (`make demo NAV=real`) and the localisation error of a run (issue 21)."""
import math

import pytest

from advanrobot_bringup import navstack, navtrace


def test_launch_sim_arg_is_the_only_switch():
    assert navstack.launch_sim_arg("standins") == "true"
    assert navstack.launch_sim_arg("real") == "false"
    with pytest.raises(navstack.NavChoiceError, match="NAV must be one of standins, real"):
        navstack.launch_sim_arg("gazebo")


def test_nothing_missing_when_every_real_node_is_found():
    assert navstack.missing_real_nodes(lambda pkg: True, lambda pkg, exe: True) == []
    navstack.check_real_nodes(lambda pkg: True, lambda pkg, exe: True)


def test_missing_packages_are_named_once_with_what_to_install():
    present = {"map_server", "costmap_2d", "clear_costmap_recovery", "rotate_recovery"}
    asked = []

    def has_exe(pkg, exe):
        asked.append((pkg, exe))
        return exe != "map_saver"

    missing = navstack.missing_real_nodes(lambda pkg: pkg in present, has_exe)
    assert [m[:2] for m in missing] == [("gmapping", "slam_gmapping"), ("map_server", "map_saver"),
                                        ("amcl", "amcl"), ("move_base", "move_base"),
                                        ("global_planner", None), ("dwa_local_planner", None)]
    assert asked == [("map_server", "map_server"), ("map_server", "map_saver")]   # never for a missing package
    with pytest.raises(navstack.NavChoiceError) as err:
        navstack.check_real_nodes(lambda pkg: pkg in present, has_exe)
    text = str(err.value)
    assert "gmapping (slam_gmapping)" in text and "map_server (map_saver)" in text
    assert "sudo apt install ros-noetic-navigation ros-noetic-slam-gmapping" in text
    assert "ros-noetic-gmapping ros-noetic-map-server ros-noetic-amcl" in text


def test_map_origin_and_errors_in_the_world():
    # gmapping: the map frame starts at the robot's start pose (2, 1, 90 deg) in the world
    start = (2.0, 1.0, math.pi / 2)
    origin = navtrace.map_in_world(start, (0.0, 0.0, 0.0))
    assert origin == pytest.approx(start)
    # one metre ahead of the start in the map is (2, 2) in the world
    assert navtrace.compose(origin, (1.0, 0.0, 0.0)) == pytest.approx((2.0, 2.0, math.pi / 2))
    assert navtrace.compose(origin, navtrace.inverse(origin)) == pytest.approx((0.0, 0.0, 0.0))
    rows = [{"t": float(i), "amcl_x": 1.0, "amcl_y": 0.0, "amcl_yaw": 0.0,
             "truth_x": 2.0 + 0.1 * (i % 2), "truth_y": 2.0, "truth_yaw": math.pi / 2 + 0.05} for i in range(10)]
    stats = navtrace.error_stats(rows, origin)
    assert stats["n"] == 10
    assert stats["mean_m"] == pytest.approx(0.05)
    assert stats["p95_m"] == pytest.approx(0.1)
    assert stats["yaw_p95_rad"] == pytest.approx(0.05)
    # the same trace read against the world frame (a stand-in mapping in world coordinates) is off by the start
    assert navtrace.error_stats(rows, (0.0, 0.0, 0.0))["mean_m"] > 1.0
    assert navtrace.error_stats([], origin)["n"] == 0


def test_percentile_matches_linear_interpolation():
    assert navtrace.percentile([0.0, 1.0, 2.0, 3.0, 4.0], 95) == pytest.approx(3.8)
    assert math.isnan(navtrace.percentile([], 50))


def test_truth_buffer_nearest_stamp_within_tolerance():
    buf = navtrace.TruthBuffer(keep=3)
    for t in (1.0, 1.05, 1.10, 1.15):
        buf.add(t, (t, 0.0, 0.0))
    assert buf.nearest(1.12, 0.05)[0] == pytest.approx(1.10)
    assert buf.nearest(1.0, 0.03) is None          # dropped: only the latest three are kept
    assert buf.nearest(2.0, 0.1) is None
    buf.add(0.5, (0.5, 0.0, 0.0))                  # the clock went back: the old samples are gone
    assert buf.latest() == (0.5, (0.5, 0.0, 0.0))
    with pytest.raises(ValueError, match="keep"):
        navtrace.TruthBuffer(keep=1)


def test_trace_round_trip(tmp_path):
    rows = [{"t": 1.0, "amcl_x": 0.5, "amcl_y": -0.25, "amcl_yaw": 0.1, "truth_x": 0.5, "truth_y": -0.2,
             "truth_yaw": 0.12}]
    navtrace.write_trace(tmp_path / "nav_trace.csv", rows)
    assert navtrace.read_trace(tmp_path / "nav_trace.csv") == [pytest.approx(r) for r in rows]
