"""The URDF (expanded from xacro) agrees with the simulator's robot.yaml, joint by joint, so they cannot drift.

The simulator publishes the frames of advanrobot_sim/config/robot.yaml (antenna frames derived from the
reader ports) on /tf_static; on the field robot_state_publisher publishes the URDF's. Both must give the same
transform for every frame, or a bag recorded in simulation and one recorded on the robot disagree.
"""
import os

import numpy as np
import pytest
import xacro

from advanrobot_sim.robot_model import DEFAULT_ROBOT_YAML, RobotModel, transform_matrix

XACRO_FILE = os.path.join(os.path.dirname(__file__), "..", "urdf", "advanrobot.urdf.xacro")
# frames of the URDF that the simulator does not publish (robot.launch sim:=true adds them, see the README)
URDF_ONLY_FRAMES = {"camera_2_link", "camera_2_color_optical_frame"}
ARCHITECTURE_FRAMES = {"base_footprint", "base_link", "laser_link", "camera_link"}


def _joints(**mappings):
    """{child link: (parent link, joint type, 4x4 child->parent)} of the expanded URDF, and its link names."""
    doc = xacro.process_file(XACRO_FILE, mappings=mappings)
    joints = {}
    for j in doc.getElementsByTagName("joint"):
        child = j.getElementsByTagName("child")[0].getAttribute("link")
        parent = j.getElementsByTagName("parent")[0].getAttribute("link")
        origin = j.getElementsByTagName("origin")
        xyz = [float(v) for v in origin[0].getAttribute("xyz").split()] if origin else [0.0, 0.0, 0.0]
        rpy = [float(v) for v in origin[0].getAttribute("rpy").split()] if origin else [0.0, 0.0, 0.0]
        joints[child] = (parent, j.getAttribute("type"), transform_matrix(xyz, rpy))
    links = {link.getAttribute("name") for link in doc.getElementsByTagName("link")}
    return joints, links


@pytest.fixture(scope="module")
def full():
    return _joints()


@pytest.fixture(scope="module")
def robot():
    return RobotModel.from_yaml(DEFAULT_ROBOT_YAML)


def test_every_simulator_frame_has_the_same_joint_in_the_urdf(full, robot):
    joints, _ = full
    assert len(robot.frames) == 16, "robot.yaml: 4 frames + 12 antennas expected"
    for frame in robot.frames:
        assert frame.frame in joints, f"URDF lacks the frame {frame.frame} of robot.yaml"
        parent, joint_type, matrix = joints[frame.frame]
        assert parent == frame.parent, f"{frame.frame}: URDF parent {parent}, robot.yaml {frame.parent}"
        assert joint_type == "fixed", frame.frame
        np.testing.assert_allclose(matrix, frame.matrix(), atol=1e-6,
                                   err_msg=f"{frame.frame}: URDF and robot.yaml transforms differ")


def test_the_urdf_has_no_frame_beyond_robot_yaml_but_the_second_camera(full, robot):
    joints, links = full
    assert set(joints) - {f.frame for f in robot.frames} == URDF_ONLY_FRAMES
    assert links == set(joints) | {"base_footprint"}, "one root, base_footprint, and a joint per other link"
    assert links >= ARCHITECTURE_FRAMES


def test_twelve_antennas_in_two_columns_of_six_up_to_2_5_m(robot):
    by_side = {}
    for a in robot.antennas:
        m = robot.in_base(a.frame)
        by_side.setdefault(np.sign(m[1, 3]), []).append(m[2, 3])
        boresight = m[:3, 0]
        np.testing.assert_allclose(boresight, [0.0, np.sign(m[1, 3]), 0.0], atol=1e-9, err_msg=a.frame)
    assert sorted(len(v) for v in by_side.values()) == [6, 6]
    assert max(max(v) for v in by_side.values()) <= 2.5


def test_second_camera_only_description_adds_just_those_links_under_base_link(full):
    joints, links = _joints(second_camera_only="true")
    assert set(joints) == URDF_ONLY_FRAMES
    assert links == URDF_ONLY_FRAMES | {"base_link"}
    for child, (parent, joint_type, matrix) in joints.items():
        full_parent, _, full_matrix = full[0][child]
        assert parent == full_parent and joint_type == "fixed"
        np.testing.assert_allclose(matrix, full_matrix, atol=1e-12)


def test_the_base_is_a_50_cm_disc():
    doc = xacro.process_file(XACRO_FILE, mappings={})
    base = next(link for link in doc.getElementsByTagName("link") if link.getAttribute("name") == "base_link")
    radii = {float(c.getAttribute("radius")) for c in base.getElementsByTagName("cylinder")}
    assert 0.25 in radii
