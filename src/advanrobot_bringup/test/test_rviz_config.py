"""rviz/advanrobot.rviz parses and names only topics, frames and parameters that the system really has.

rviz is not installed here, so the file cannot be opened; instead every topic it subscribes or publishes must
be in docs/ARCHITECTURE.md's interface table or published according to a package README's interface table
(a `| publishes | `name` | ...` row), every tf frame it lists must be in the URDF (or be map/odom), and the
RobotModel reads the parameter that robot.launch sets.
"""
import os
import re

import pytest
import xacro
import yaml

PKG_DIR = os.path.join(os.path.dirname(__file__), "..")
SRC_DIR = os.path.join(PKG_DIR, "..")
ARCHITECTURE = os.path.join(SRC_DIR, "..", "docs", "ARCHITECTURE.md")
RVIZ_FILE = os.path.join(PKG_DIR, "rviz", "advanrobot.rviz")
TOPIC_KEYS = ("Topic", "Marker Topic", "Image Topic")


def _global(name):
    return "/" + name.strip().strip("`").lstrip("/")


def architecture_topics():
    """Names in the first column of the `## Interfaces` table (a cell may hold several, comma separated)."""
    with open(ARCHITECTURE) as f:
        text = f.read()
    section = text.split("## Interfaces", 1)[1].split("\n## ", 1)[0]
    names = set()
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("|") and cells and cells[0] not in ("name", "") and not set(cells[0]) <= {"-"}:
            names |= {_global(n) for n in re.findall(r"`([^`]+)`", cells[0])}
    return names


def readme_published_topics():
    names = set()
    for pkg in os.listdir(SRC_DIR):
        readme = os.path.join(SRC_DIR, pkg, "README.md")
        if os.path.isfile(readme):
            with open(readme) as f:
                for m in re.finditer(r"^\| publishes \| `([^`]+)`", f.read(), flags=re.MULTILINE):
                    names.add(_global(m.group(1)))
    return names


def _walk(node):
    """Every (key, value) pair of nested dicts and lists."""
    if isinstance(node, dict):
        for k, v in node.items():
            yield k, v
            yield from _walk(v)
    elif isinstance(node, list):
        for v in node:
            yield from _walk(v)


@pytest.fixture(scope="module")
def rviz():
    with open(RVIZ_FILE) as f:
        return yaml.safe_load(f)


def test_architecture_table_is_parsed():
    names = architecture_topics()
    assert {"/map", "/scan", "/goal_profiler/waypoints", "/initialpose", "/rfid/reads"} <= names


def test_rviz_references_only_documented_topics(rviz):
    topics = {_global(v) for k, v in _walk(rviz) if k in TOPIC_KEYS}
    assert {"/map", "/goal_profiler/waypoints", "/goal_profiler/markers", "/initialpose"} <= topics
    unknown = topics - architecture_topics() - readme_published_topics()
    assert not unknown, f"rviz config names topics nobody documents: {sorted(unknown)}"


def test_rviz_shows_map_robot_antennas_and_waypoints(rviz):
    manager = rviz["Visualization Manager"]
    assert manager["Global Options"]["Fixed Frame"] == "map"
    displays = {d["Class"]: d for d in manager["Displays"]}
    assert {"rviz/Map", "rviz/RobotModel", "rviz/TF", "rviz/Path", "rviz/MarkerArray"} <= set(displays)
    assert displays["rviz/RobotModel"]["Robot Description"] == "robot_description"
    with open(os.path.join(PKG_DIR, "launch", "robot.launch")) as f:
        assert '<param name="robot_description"' in f.read()
    tf_frames = {k for k, v in displays["rviz/TF"]["Frames"].items() if isinstance(v, dict) and v.get("Value")}
    doc = xacro.process_file(os.path.join(PKG_DIR, "urdf", "advanrobot.urdf.xacro"), mappings={})
    links = {link.getAttribute("name") for link in doc.getElementsByTagName("link")}
    assert tf_frames - links <= {"map", "odom"}, "TF display lists frames the robot does not have"
    assert len({f for f in tf_frames if f.startswith("antenna_")}) == 12
