"""hri.launch with sim:=true starts a server that writes the demo users (in ROS_HOME, never the field users file)
and serves logins; a missing users file without demo users makes the node exit with a hint (bad parameters are
refused the same way: test_config.py)."""
import json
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

