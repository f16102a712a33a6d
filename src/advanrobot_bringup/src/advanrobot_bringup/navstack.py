"""Which navigation nodes a simulated run composes: the simulator's stand-ins or the real nodes.

Why here and only here: our operator, recognition and mission code must not know which nodes run. The choice is
made once, in the launch composition (`recognition.launch` / `inventory.launch` with `sim:=true` start the
stand-ins of advanrobot_sim, `sim:=false` the real gmapping, amcl, map_server and move_base), and this module
only tells the demo which `sim:=` to pass and whether the real nodes are installed. It never imports rospy: the
lookups are passed in, so the check is tested without ROS packages installed or missing.
"""
from __future__ import annotations

NAV_CHOICES = ("standins", "real")

# (ROS package, executable the launch files start or None for a plugin / library package, Noetic apt package)
REAL_NODES = (
    ("gmapping", "slam_gmapping", "ros-noetic-gmapping"),
    ("map_server", "map_server", "ros-noetic-map-server"),
    ("map_server", "map_saver", "ros-noetic-map-server"),
    ("amcl", "amcl", "ros-noetic-amcl"),
    ("move_base", "move_base", "ros-noetic-move-base"),
    ("global_planner", None, "ros-noetic-global-planner"),
    ("dwa_local_planner", None, "ros-noetic-dwa-local-planner"),
    ("costmap_2d", None, "ros-noetic-costmap-2d"),
    ("clear_costmap_recovery", None, "ros-noetic-clear-costmap-recovery"),
    ("rotate_recovery", None, "ros-noetic-rotate-recovery"),
)
# the metapackages that bring all of the above on a Noetic machine
METAPACKAGES = ("ros-noetic-navigation", "ros-noetic-slam-gmapping")


class NavChoiceError(ValueError):
    """The navigation choice is unknown, or its nodes are not installed; the message says what to do."""


def launch_sim_arg(nav):
    """The `sim:=` value of recognition.launch / inventory.launch for a navigation choice."""
    if nav not in NAV_CHOICES:
        raise NavChoiceError(f"NAV must be one of {', '.join(NAV_CHOICES)}, not {nav!r}")
    return "true" if nav == "standins" else "false"


def missing_real_nodes(has_package, has_executable):
    """The entries of REAL_NODES that cannot be started here, in table order.

    `has_package(pkg)` and `has_executable(pkg, exe)` answer from the ROS environment (rospack / catkin_find on a
    robot, fakes in tests). An executable of a missing package is not asked for: its package is reported once.
    """
    missing = []
    known = {}
    for pkg, exe, apt in REAL_NODES:
        if pkg not in known:
            known[pkg] = bool(has_package(pkg))
        if not known[pkg]:
            if not any(m[0] == pkg for m in missing):
                missing.append((pkg, exe, apt))
        elif exe is not None and not has_executable(pkg, exe):
            missing.append((pkg, exe, apt))
    return missing


def missing_message(missing):
    """What a user reads when the real nodes are missing: what is missing and what to install."""
    what = ", ".join(f"{pkg} ({exe})" if exe else pkg for pkg, exe, _apt in missing)
    apts = " ".join(dict.fromkeys(apt for _pkg, _exe, apt in missing))
    return (f"NAV=real needs the real navigation nodes, and these are not installed in this ROS environment: "
            f"{what}. On ROS Noetic (Ubuntu 20.04): sudo apt install {' '.join(METAPACKAGES)} (or only {apts}). "
            "Elsewhere build navigation (noetic-devel), slam_gmapping and openslam_gmapping in a catkin workspace "
            "and source its devel/setup.bash before make. Debian 12 packages none of them; `make demo` without NAV "
            "runs the simulator's stand-ins.")


def check_real_nodes(has_package, has_executable):
    """Raise NavChoiceError naming what to install when any real node is missing."""
    missing = missing_real_nodes(has_package, has_executable)
    if missing:
        raise NavChoiceError(missing_message(missing))
