"""Every parameter of the field's navigation yaml files is one the real node reads, with the type it reads.

The lists below are pinned from the real nodes' sources (no network at test time):
- amcl: ros-planning/navigation noetic-devel, amcl/src/amcl_node.cpp (private_nh_.param calls) and
  amcl/cfg/AMCL.cfg;
- move_base: move_base/src/move_base.cpp and move_base/cfg/MoveBase.cfg;
- GlobalPlanner: global_planner/src/planner_core.cpp and global_planner/cfg/GlobalPlanner.cfg;
- DWAPlannerROS: dwa_local_planner/cfg/DWAPlanner.cfg, base_local_planner/src/local_planner_limits/__init__.py
  (LocalPlannerLimits) and dwa_local_planner/src/dwa_planner_ros.cpp / dwa_planner.cpp;
- costmaps: costmap_2d/src/costmap_2d_ros.cpp, costmap_2d/cfg/Costmap2D.cfg, costmap_2d/plugins/
  static_layer.cpp, obstacle_layer.cpp (and each observation source's params), inflation_layer.cpp with
  cfg/InflationPlugin.cfg, cfg/ObstaclePlugin.cfg, cfg/GenericPlugin.cfg;
- slam_gmapping: ros-perception/slam_gmapping melodic-devel (the noetic release), gmapping/src/slam_gmapping.cpp
  and the member types in slam_gmapping.h.
Types: "double" accepts an int (roscpp converts it), "int" must be an int, "bool" a bool, "str" a string.
"""
import math
import os

import pytest
import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
FIELD = os.path.join(HERE, "..", "config", "field")
NAV_STANDINS = os.path.join(HERE, "..", "..", "advanrobot_sim", "config", "nav_standins.yaml")

AMCL = {
    "base_frame_id": "str", "beam_skip_distance": "double", "beam_skip_error_threshold": "double",
    "beam_skip_threshold": "double", "do_beamskip": "bool", "first_map_only": "bool",
    "force_update_after_initialpose": "bool", "force_update_after_set_map": "bool", "global_frame_id": "str",
    "gui_publish_rate": "double", "initial_cov_aa": "double", "initial_cov_xx": "double", "initial_cov_yy": "double",
    "initial_pose_a": "double", "initial_pose_x": "double", "initial_pose_y": "double", "kld_err": "double",
    "kld_z": "double", "laser_lambda_short": "double", "laser_likelihood_max_dist": "double",
    "laser_max_beams": "int", "laser_max_range": "double", "laser_min_range": "double", "laser_model_type": "str",
    "laser_sigma_hit": "double", "laser_z_hit": "double", "laser_z_max": "double", "laser_z_rand": "double",
    "laser_z_short": "double", "max_particles": "int", "min_particles": "int", "odom_alpha1": "double",
    "odom_alpha2": "double", "odom_alpha3": "double", "odom_alpha4": "double", "odom_alpha5": "double",
    "odom_frame_id": "str", "odom_model_type": "str", "recovery_alpha_fast": "double",
    "recovery_alpha_slow": "double", "resample_interval": "int", "save_pose_rate": "double",
    "selective_resampling": "bool", "std_warn_level_x": "double", "std_warn_level_y": "double",
    "std_warn_level_yaw": "double", "tf_broadcast": "bool", "transform_tolerance": "double",
    "update_min_a": "double", "update_min_d": "double", "use_map_topic": "bool", "bag_scan_period": "double",
}
MOVE_BASE = {
    "base_global_planner": "str", "base_local_planner": "str", "clearing_radius": "double",
    "clearing_rotation_allowed": "bool", "conservative_reset_dist": "double", "controller_frequency": "double",
    "controller_patience": "double", "make_plan_add_unreachable_goal": "bool", "make_plan_clear_costmap": "bool",
    "max_planning_retries": "int", "oscillation_distance": "double", "oscillation_timeout": "double",
    "planner_frequency": "double", "planner_patience": "double", "recovery_behavior_enabled": "bool",
    "shutdown_costmaps": "bool", "recovery_behaviors": "list",
}
GLOBAL_PLANNER = {
    "allow_unknown": "bool", "default_tolerance": "double", "old_navfn_behavior": "bool", "outline_map": "bool",
    "planner_window_x": "double", "planner_window_y": "double", "publish_scale": "int", "use_dijkstra": "bool",
    "use_grid_path": "bool", "use_quadratic": "bool", "lethal_cost": "int", "neutral_cost": "int",
    "cost_factor": "double", "publish_potential": "bool", "orientation_mode": "int",
    "orientation_window_size": "int",
}
DWA = {
    "max_vel_trans": "double", "min_vel_trans": "double", "max_vel_x": "double", "min_vel_x": "double",
    "max_vel_y": "double", "min_vel_y": "double", "max_vel_theta": "double", "min_vel_theta": "double",
    "acc_lim_x": "double", "acc_lim_y": "double", "acc_lim_theta": "double", "acc_lim_trans": "double",
    "prune_plan": "bool", "xy_goal_tolerance": "double", "yaw_goal_tolerance": "double",
    "trans_stopped_vel": "double", "theta_stopped_vel": "double", "latch_xy_goal_tolerance": "bool",
    "sim_time": "double", "sim_granularity": "double", "angular_sim_granularity": "double",
    "path_distance_bias": "double", "goal_distance_bias": "double", "occdist_scale": "double",
    "twirling_scale": "double", "stop_time_buffer": "double", "oscillation_reset_dist": "double",
    "oscillation_reset_angle": "double", "forward_point_distance": "double", "scaling_speed": "double",
    "max_scaling_factor": "double", "vx_samples": "int", "vy_samples": "int", "vth_samples": "int",
    "use_dwa": "bool", "cheat_factor": "double", "publish_cost_grid_pc": "bool", "publish_traj_pc": "bool",
    "sum_scores": "bool", "global_frame_id": "str",
}
COSTMAP = {
    "global_frame": "str", "robot_base_frame": "str", "transform_tolerance": "double", "update_frequency": "double",
    "publish_frequency": "double", "width": "int", "height": "int", "resolution": "double", "origin_x": "double",
    "origin_y": "double", "footprint": "list", "robot_radius": "double", "footprint_padding": "double",
    "rolling_window": "bool", "track_unknown_space": "bool", "always_send_full_costmap": "bool",
    "plugins": "list", "footprint_topic": "str", "published_footprint_topic": "str",
    # found by the obstacle layer's searchParam from a source upwards
    "obstacle_range": "double", "raytrace_range": "double",
}
LAYERS = {
    "costmap_2d::StaticLayer": {"enabled": "bool", "first_map_only": "bool", "lethal_cost_threshold": "int",
                                "map_topic": "str", "subscribe_to_updates": "bool", "track_unknown_space": "bool",
                                "trinary_costmap": "bool", "unknown_cost_value": "int", "use_maximum": "bool"},
    "costmap_2d::ObstacleLayer": {"enabled": "bool", "footprint_clearing_enabled": "bool",
                                  "max_obstacle_height": "double", "combination_method": "int",
                                  "observation_sources": "str", "track_unknown_space": "bool",
                                  "obstacle_range": "double", "raytrace_range": "double"},
    "costmap_2d::InflationLayer": {"enabled": "bool", "cost_scaling_factor": "double", "inflation_radius": "double",
                                   "inflate_unknown": "bool"},
}
OBSERVATION_SOURCE = {
    "topic": "str", "sensor_frame": "str", "observation_persistence": "double", "expected_update_rate": "double",
    "data_type": "str", "min_obstacle_height": "double", "max_obstacle_height": "double", "inf_is_valid": "bool",
    "clearing": "bool", "marking": "bool", "obstacle_range": "double", "raytrace_range": "double",
}
GMAPPING = {
    "base_frame": "str", "map_frame": "str", "odom_frame": "str", "map_update_interval": "double",
    "maxUrange": "double", "maxRange": "double", "sigma": "double", "kernelSize": "int", "lstep": "double",
    "astep": "double", "iterations": "int", "lsigma": "double", "ogain": "double", "lskip": "int",
    "minimumScore": "double", "srr": "double", "srt": "double", "str": "double", "stt": "double",
    "linearUpdate": "double", "angularUpdate": "double", "temporalUpdate": "double",
    "resampleThreshold": "double", "particles": "int", "xmin": "double", "ymin": "double", "xmax": "double",
    "ymax": "double", "delta": "double", "occ_thresh": "double", "llsamplerange": "double",
    "llsamplestep": "double", "lasamplerange": "double", "lasamplestep": "double", "tf_delay": "double",
    "transform_publish_period": "double", "throttle_scans": "int",
}


def _load(name):
    with open(os.path.join(FIELD, name)) as f:
        return yaml.safe_load(f) or {}


def _type_ok(kind, value):
    if kind == "double":
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if kind == "int":
        return isinstance(value, int) and not isinstance(value, bool)
    if kind == "bool":
        return isinstance(value, bool)
    if kind == "str":
        return isinstance(value, str)
    if kind == "list":
        return isinstance(value, list)
    raise AssertionError(f"unknown kind {kind}")


def _check(params, known, where):
    problems = []
    for name, value in params.items():
        if name not in known:
            problems.append(f"{where}/{name}: not a parameter of the real node")
        elif not _type_ok(known[name], value):
            problems.append(f"{where}/{name}: {value!r} is not a {known[name]}")
    return problems


def _costmap(ns, params):
    """Costmap2DROS parameters of `ns` (common file merged under it), each plugin's and each source's."""
    problems = []
    plugins = {p["name"]: p["type"] for p in params.get("plugins", [])}
    top = {k: v for k, v in params.items() if k not in plugins}
    problems += _check(top, COSTMAP, ns)
    for name, kind in plugins.items():
        layer = params.get(name, {})
        problems += _check({k: v for k, v in layer.items() if not isinstance(v, dict)}, LAYERS[kind], f"{ns}/{name}")
        if kind == "costmap_2d::ObstacleLayer":
            for source in layer.get("observation_sources", "").split():
                problems += _check(layer[source], OBSERVATION_SOURCE, f"{ns}/{name}/{source}")
    # the layers in the common file that this costmap's plugins do not list are loaded and never read
    return problems


def _move_base_namespace():
    """The parameters as field/move_base.launch loads them into the move_base node."""
    ns = dict(_load("move_base.yaml"))
    common = _load("costmap_common.yaml")
    for costmap, name in (("global_costmap", "global_costmap.yaml"), ("local_costmap", "local_costmap.yaml")):
        merged = dict(common)
        merged.update(_load(name)[costmap])
        ns[costmap] = merged
    ns.update(_load("planners.yaml"))
    return ns


def test_amcl_parameters_are_amcls():
    assert _check(_load("amcl.yaml"), AMCL, "amcl") == []


def test_gmapping_parameters_are_slam_gmappings():
    assert _check(_load("gmapping.yaml"), GMAPPING, "slam_gmapping") == []


def test_move_base_planner_and_costmap_parameters_are_theirs():
    ns = _move_base_namespace()
    problems = _check({k: v for k, v in ns.items() if k not in ("global_costmap", "local_costmap", "GlobalPlanner",
                                                                "DWAPlannerROS")}, MOVE_BASE, "move_base")
    problems += _check(ns["GlobalPlanner"], GLOBAL_PLANNER, "move_base/GlobalPlanner")
    problems += _check(ns["DWAPlannerROS"], DWA, "move_base/DWAPlannerROS")
    for costmap in ("global_costmap", "local_costmap"):
        problems += _costmap(f"move_base/{costmap}", ns[costmap])
    assert problems == []


def test_the_checker_refuses_an_unknown_name_and_a_wrong_type():
    assert _check({"use_grid_paths": True}, GLOBAL_PLANNER, "x") == ["x/use_grid_paths: not a parameter of the "
                                                                     "real node"]
    assert _check({"laser_max_beams": 60.0}, AMCL, "x") == ["x/laser_max_beams: 60.0 is not a int"]
    assert _check({"update_min_d": 1}, AMCL, "x") == []  # roscpp reads an int as a double


def test_the_issue_21_parameter_details_are_fixed():
    amcl = _load("amcl.yaml")
    assert amcl["use_map_topic"] is True  # change_map must reach amcl
    assert amcl["odom_model_type"] == "diff-corrected"
    for k in range(1, 5):  # the corrected model's alphas are variances: 0.2 is the old model's default
        assert amcl[f"odom_alpha{k}"] <= 0.02
    ns = _move_base_namespace()
    assert ns["GlobalPlanner"]["use_dijkstra"] is False and ns["GlobalPlanner"]["use_grid_path"] is True
    for costmap in ("global_costmap", "local_costmap"):
        assert "static_map" not in ns[costmap], "static_map beside plugins is a pre-Hydro leftover"
        assert ns[costmap]["obstacle_layer"]["laser"]["inf_is_valid"] is True  # +inf beams clear


@pytest.mark.parametrize("name", ["use_map_topic", "transform_tolerance", "update_min_d", "update_min_a",
                                  "resample_interval"])
def test_the_amcl_stand_in_runs_with_the_fields_values(name):
    with open(NAV_STANDINS) as f:
        standin = yaml.safe_load(f)["amcl"]
    assert standin[name] == _load("amcl.yaml")[name]


def test_the_move_base_stand_in_plans_with_the_fields_planner_and_footprint():
    with open(NAV_STANDINS) as f:
        standin = yaml.safe_load(f)["move_base"]
    field = _move_base_namespace()
    for name in ("use_dijkstra", "use_grid_path", "allow_unknown"):
        assert standin["GlobalPlanner"][name] == field["GlobalPlanner"][name], name
    for name in ("robot_radius", "footprint_padding"):  # the inscribed radius: where the planner may go
        assert math.isclose(standin[name], field["global_costmap"][name]), name
