"""hri.launch with sim:=true starts a server that writes the demo users (in ROS_HOME, never the field users file)
and serves logins; a missing users file without demo users makes the node exit with a hint (bad parameters are
refused the same way: test_config.py)."""
import json
import os
import urllib.request

from tests.harness.master import free_port
from tests.harness.plugin import wait_for


def _login(port):
    req = urllib.request.Request(f"http://127.0.0.1:{port}/api/login", headers={"content-type": "application/json"},
                                 data=json.dumps({"username": "operator", "password": "operator-demo"}).encode())
    try:
        with urllib.request.urlopen(req, timeout=5) as response:
            return json.load(response)
    except OSError:
        return None


def test_sim_launch_serves_demo_users(spawn, tmp_path, ros_master):
    port = free_port()
    proc = spawn(["roslaunch", "advanrobot_hri", "hri.launch", "sim:=true", f"port:={port}",
                  f"db_path:={tmp_path / 'tasks.sqlite'}", f"settings_file:={tmp_path / 'settings.yaml'}"],
                 name="hri_launch")
    body = wait_for(lambda: proc.running() and _login(port), 180, period_s=0.3, what="hri.launch serving logins")
    assert body["role"] == "operator"
    demo_file = ros_master.env()["ROS_HOME"] + "/advanrobot/hri_demo_users.yaml"
    with open(demo_file) as f:
        assert "operator" in f.read()


def test_missing_users_file_exits_with_a_hint(spawn, tmp_path):
    missing = tmp_path / "nobody.yaml"
    proc = spawn(["rosrun", "advanrobot_hri", "hri_server", "__name:=hri_no_users", f"_port:={free_port()}",
                  f"_users_file:={missing}"], name="hri_no_users")
    wait_for(lambda: not proc.running(), 180, what="hri_server exiting without users")
    assert proc.returncode() != 0
    assert "python -m advanrobot_hri.users add" in proc.log_tail()


def test_field_launch_default_writes_no_demo_users_and_names_set_password(spawn, tmp_path, ros_master):
    """hri.launch's default is the field (sim:=false): at a robot's first start (no users file) no demo user is
    written, the node exits non-zero and says which one-time command sets the admin password."""
    proc = spawn(["roslaunch", "advanrobot_hri", "hri.launch", f"port:={free_port()}",
                  f"db_path:={tmp_path / 'tasks.sqlite'}", f"settings_file:={tmp_path / 'settings.yaml'}"],
                 name="hri_launch_field")
    wait_for(lambda: "rosrun advanrobot_hri set_password admin" in proc.log_tail(), 180,
             what="hri_server refusing to start without a users file")
    wait_for(lambda: not proc.running(), 180, what="hri.launch ending")
    assert "wrote the DEMO users" not in proc.log_tail()
    assert not os.path.exists(ros_master.env()["ROS_HOME"] + "/advanrobot/hri_users.yaml")



def test_bad_access_file_exits_naming_the_rule(spawn, tmp_path):
    """The websocket's allow-list is checked at start: a rule naming an unknown field stops the node."""
    users_file = tmp_path / "users.yaml"
    from advanrobot_hri.users import write_demo_users

    write_demo_users(str(users_file))
    bad = tmp_path / "access.yaml"
    bad.write_text("rules:\n  - {op: subscribe, name: /map, type: nav_msgs/OccupancyGrid, roles: [operator]}\n"
                   "  - {op: publish, name: /teleop/cmd_vel, type: geometry_msgs/Twist, roles: [operator],\n"
                   "     fields: {linear.w: {min: 0, max: 1}}}\n")
    proc = spawn(["rosrun", "advanrobot_hri", "hri_server", "__name:=hri_bad_access", f"_port:={free_port()}",
                  f"_users_file:={users_file}", f"_access_file:={bad}"], name="hri_bad_access")
    wait_for(lambda: not proc.running(), 180, what="hri_server exiting on a bad access file")
    assert proc.returncode() != 0
    assert f"{bad}: rules[1] (publish /teleop/cmd_vel): geometry_msgs/Twist has no field linear.w" in proc.log_tail()
