"""map_saver stand-in on its own (the mapping run through sim.launch is in test_sim_launch_nav.py)."""
from tests.harness.plugin import wait_for


def test_map_saver_times_out_with_a_clear_error(ros_client, spawn, tmp_path):
    saver = spawn(["rosrun", "advanrobot_sim", "map_saver", "-f", str(tmp_path / "none"), "--timeout", "2"],
                  name="map_saver_timeout")
    wait_for(lambda: not saver.running(), 30, what="map_saver to give up")
    assert saver.returncode() == 1
    assert "no map on /map within 2.0 s" in saver.log_tail()
    assert not (tmp_path / "none.yaml").exists()
