"""Mapping run with the gmapping and move_base stand-ins, then map_saver: the saved map matches the world."""
import math

import numpy as np

from tests.harness.plugin import wait_for


def test_mapping_run_and_map_saver_agree_with_the_world(ros_client, nav_stack, nav_tools, spawn, tmp_path):
    import actionlib
    from nav_msgs.srv import GetMap

    from advanrobot_sim.map_io import load_map, map_from_world
    from advanrobot_sim.mock import rack_room_world

    gt, started = nav_stack("mapping")
    ros_client.wait_for_service("/dynamic_map", 30)
    wait_for(lambda: ros_client.ServiceProxy("/dynamic_map", GetMap)().map.info.width > 0, 20,
             what=f"a first map from slam_gmapping\n{started['slam'].log_tail()}")
    client = nav_tools.client(ros_client, started)
    client.send_goal(nav_tools.goal(7.0, 2.2, -math.pi / 2))
    assert client.wait_for_result(ros_client.Duration(90)), f"no result:\n{started['move_base'].log_tail()}"
    assert client.get_state() == actionlib.GoalStatus.SUCCEEDED, client.get_goal_status_text()
    stamp = gt.stamp_s
    wait_for(lambda: gt.stamp_s > stamp + 1.5, 10, what="one map_update_interval of sim time")

    basename = str(tmp_path / "mapped")
    saver = spawn(["rosrun", "advanrobot_sim", "map_saver", "-f", basename], name="map_saver")
    wait_for(lambda: not saver.running(), 30, what="map_saver to finish")
    assert saver.returncode() == 0, saver.log_tail()
    built = load_map(basename + ".yaml")
    truth = map_from_world(rack_room_world())
    # compare cell by cell at the world grid's cell centres
    rows, cols = np.mgrid[0:truth.height, 0:truth.width]
    x, y = truth.cell_to_world(rows, cols)
    r, c = built.world_to_cell(x, y)
    inside = (r >= 0) & (r < built.height) & (c >= 0) & (c < built.width)
    seen = np.zeros(truth.grid.shape, dtype=bool)
    values = np.full(truth.grid.shape, -1)
    values[inside] = built.grid[r[inside], c[inside]]
    seen = values >= 0
    floor = truth.grid == 0
    assert seen[floor].mean() > 0.6, f"only {seen[floor].mean():.0%} of the floor was mapped"
    agree = ((values[seen] >= 50) == (truth.grid[seen] >= 50)).mean()
    print(f"mapped {seen[floor].mean():.1%} of the floor; {agree:.1%} of the mapped cells agree with the world")
    assert agree > 0.95, f"mapped cells agree with the world for only {agree:.1%}"


def test_map_saver_times_out_with_a_clear_error(ros_client, spawn, tmp_path):
    saver = spawn(["rosrun", "advanrobot_sim", "map_saver", "-f", str(tmp_path / "none"), "--timeout", "2"],
                  name="map_saver_timeout")
    wait_for(lambda: not saver.running(), 30, what="map_saver to give up")
    assert saver.returncode() == 1
    assert "no map on /map within 2.0 s" in saver.log_tail()
    assert not (tmp_path / "none.yaml").exists()
