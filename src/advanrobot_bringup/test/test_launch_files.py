"""Every bringup launch file resolves with sim:=true and sim:=false (roslaunch API, nothing started).

With sim:=false the field-only packages (gmapping, amcl, map_server, move_base) are not installed here:
they appear only as declared node package names, which is what we check.
"""
import os

import pytest

LAUNCH_DIR = os.path.join(os.path.dirname(__file__), "..", "launch")


def _load(name, **args):
    import roslaunch.config
    import roslaunch.xmlloader

    config = roslaunch.config.ROSLaunchConfig()
    loader = roslaunch.xmlloader.XmlLoader(resolve_anon=False)
    argv = [f"{k}:={v}" for k, v in args.items()]
    loader.load(os.path.join(LAUNCH_DIR, name), config, argv=argv, verbose=False)
    return config


def _nodes(config):
    return {(n.package, n.type, n.name) for n in config.nodes}


COMMON = {("goal_profiler", "goal_profiler", "goal_profiler")}
MANAGERS = {("mission_manager", "mission_manager", "mission_manager"), ("task_manager", "task_manager", "task_manager")}


@pytest.mark.parametrize("sim", ["true", "false"])
def test_recognition_launch_resolves(sim):
    nodes = _nodes(_load("recognition.launch", sim=sim, site_dir="/tmp/site"))
    assert nodes >= COMMON | MANAGERS
    mapping = ("advanrobot_sim", "slam_gmapping", "slam_gmapping") if sim == "true" else \
        ("gmapping", "slam_gmapping", "slam_gmapping")
    move_base = ("advanrobot_sim" if sim == "true" else "move_base", "move_base", "move_base")
    assert mapping in nodes and move_base in nodes


@pytest.mark.parametrize("sim", ["true", "false"])
def test_inventory_launch_resolves(sim):
    config = _load("inventory.launch", sim=sim, site_dir="/tmp/site", map_file="/tmp/site/zones/z/map.yaml")
    nodes = _nodes(config)
    assert nodes >= MANAGERS
    assert ("rfid_driven_nav", "rfid_driven_nav", "rfid_driven_nav") in nodes
    assert ("goal_dispatcher", "goal_dispatcher", "goal_dispatcher") in nodes
    nav_pkg = {"true": {"map_server": "advanrobot_sim", "amcl": "advanrobot_sim", "move_base": "advanrobot_sim"},
               "false": {"map_server": "map_server", "amcl": "amcl", "move_base": "move_base"}}[sim]
    for name, pkg in nav_pkg.items():
        assert (pkg, name, name) in nodes, (name, sorted(nodes))
    map_server = next(n for n in config.nodes if n.name == "map_server")
    assert map_server.args.endswith("/tmp/site/zones/z/map.yaml")
    params = {p.key: p.value for p in config.params.values()}
    if sim == "false":
        assert params["/move_base/local_costmap/robot_radius"] == 0.25
        assert params["/move_base/DWAPlannerROS/max_vel_x"] == 0.3


def test_robot_launch_sim_starts_the_simulator_and_field_starts_no_fake():
    sim_nodes = _nodes(_load("robot.launch", sim="true", world="demo_store"))
    assert ("advanrobot_sim", "simulator", "simulator") in sim_nodes
    field_nodes = _nodes(_load("robot.launch", sim="false"))
    assert not any(pkg == "advanrobot_sim" for pkg, _, _ in field_nodes)


def _params(config):
    return {p.key: p.value for p in config.params.values()}


def test_robot_launch_field_publishes_the_whole_model_with_robot_state_publisher():
    config = _load("robot.launch", sim="false")
    assert ("robot_state_publisher", "robot_state_publisher", "robot_state_publisher") in _nodes(config)
    rsp = next(n for n in config.nodes if n.type == "robot_state_publisher")
    assert rsp.namespace == "/", "field: the one robot_state_publisher reads /robot_description"
    description = _params(config)["/robot_description"]
    for frame in ("base_footprint", "base_link", "laser_link", "camera_link", "antenna_1_1", "antenna_3_4"):
        assert f'<link name="{frame}"' in description, frame


def test_robot_launch_sim_publishes_only_the_frames_the_simulator_lacks():
    config = _load("robot.launch", sim="true", world="demo_store")
    params = _params(config)
    assert '<link name="antenna_1_1"' in params["/robot_description"], "rviz's RobotModel needs the whole model"
    rsps = [n for n in config.nodes if n.type == "robot_state_publisher"]
    assert [n.namespace for n in rsps] == ["/second_camera/"], "sim: no second publisher of robot.yaml's frames"
    partial = params["/second_camera/robot_description"]
    assert '<link name="camera_2_link"' in partial
    for frame in ("base_footprint", "laser_link", "camera_link", "antenna_1_1"):
        assert f'<link name="{frame}"' not in partial, f"{frame} is published by the simulator already"


def test_view_launch_opens_rviz_with_the_package_config():
    config = _load("view.launch")
    rviz = next(n for n in config.nodes if n.package == "rviz")
    assert rviz.args.startswith("-d ") and rviz.args.endswith("/rviz/advanrobot.rviz")
    assert os.path.isfile(rviz.args[3:])


def _remaps(node):
    return dict(node.remap_args)


def _mux_and_move_base(config):
    mux = [n for n in config.nodes if n.type == "twist_mux"]
    move_base = [n for n in config.nodes if n.type == "move_base"]
    return mux, move_base


@pytest.mark.parametrize("sim", ["true", "false"])
def test_robot_launch_starts_one_twist_mux_with_the_bringup_config_feeding_the_base(sim):
    config = _load("robot.launch", sim=sim, world="demo_store")
    mux, _ = _mux_and_move_base(config)
    assert [n.package for n in mux] == ["advanrobot_sim" if sim == "true" else "twist_mux"], mux
    assert mux[0].name == "twist_mux" and _remaps(mux[0]) == {"cmd_vel_out": "/cmd_vel"}
    params = _params(config)
    assert [t["topic"] for t in params["/twist_mux/topics"]] == ["/nav/cmd_vel", "/rfid_nav/cmd_vel",
                                                                 "/teleop/cmd_vel"]
    assert [(lk["topic"], lk["priority"]) for lk in params["/twist_mux/locks"]] == [("/emergency_stop", 255)]


@pytest.mark.parametrize("sim", ["true", "false"])
@pytest.mark.parametrize("name", ["recognition.launch", "inventory.launch"])
def test_move_base_commands_the_mux_not_the_base(sim, name):
    config = _load(name, sim=sim, site_dir="/tmp/site", map_file="/tmp/site/zones/z/map.yaml")
    mux, move_base = _mux_and_move_base(config)
    assert not mux, "the stage launch files leave the mux to robot.launch (one per base)"
    assert len(move_base) == 1 and _remaps(move_base[0]) == {"cmd_vel": "/nav/cmd_vel"}, move_base


# Packages whose nodes open a network port with no login of their own: none may run on the robot (issue 17, #6;
# the stock rosbridge 0.11 also binds 0.0.0.0 whatever its ~address says).
UNAUTHENTICATED_SERVERS = {"rosbridge_server", "rosapi", "web_video_server", "roswww", "tf2_web_republisher"}
HRI_LAUNCH = os.path.join(os.path.dirname(__file__), "..", "..", "advanrobot_hri", "launch", "hri.launch")


def _load_path(path, **args):
    import roslaunch.config
    import roslaunch.xmlloader

    config = roslaunch.config.ROSLaunchConfig()
    loader = roslaunch.xmlloader.XmlLoader(resolve_anon=False)
    loader.load(path, config, argv=[f"{k}:={v}" for k, v in args.items()], verbose=False)
    return config


@pytest.mark.parametrize("name, args", [
    ("robot.launch", {}),
    ("recognition.launch", {"site_dir": "/tmp/site"}),
    ("inventory.launch", {"site_dir": "/tmp/site", "map_file": "/tmp/m.yaml", "hri_bind_address": "0.0.0.0"}),
])
def test_field_launch_opens_no_unauthenticated_port(name, args):
    """Field (sim:=false) serving the Wi-Fi: no stock rosbridge/rosapi; the one node that listens on
    hri_bind_address is the interface's own server (logins + per-role allow-list), and it writes no demo users."""
    config = _load(name, sim="false", **args)
    nodes = _nodes(config)
    assert not {pkg for pkg, _, _ in nodes} & UNAUTHENTICATED_SERVERS, sorted(nodes)
    params = _params(config)
    binders = sorted(k for k, v in params.items() if k.rsplit("/", 1)[-1] in ("address", "bind_address", "host"))
    if name != "inventory.launch":
        assert binders == []
        return
    assert binders == ["/hri_server/bind_address"] and params["/hri_server/bind_address"] == "0.0.0.0"
    assert ("advanrobot_hri", "hri_server", "hri_server") in nodes
    assert params["/hri_server/create_demo_users"] is False
    assert params["/hri_server/users_file"] == ""   # the default $ROS_HOME/advanrobot/hri_users.yaml


def test_hri_launch_defaults_to_the_field_and_writes_demo_users_only_in_the_demo():
    field = _params(_load_path(HRI_LAUNCH))
    assert field["/hri_server/create_demo_users"] is False and field["/hri_server/bind_address"] == "127.0.0.1"
    assert _params(_load_path(HRI_LAUNCH, sim="true"))["/hri_server/create_demo_users"] is True
    sim = _params(_load("inventory.launch", sim="true", site_dir="/tmp/site", map_file="/tmp/m.yaml"))
    assert sim["/hri_server/create_demo_users"] is True
