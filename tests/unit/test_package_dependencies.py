"""Each package declares what its code imports, in a form a Noetic robot can install.

A third-party module imported by a package's code (src/, nodes/) needs either a rosdep key in that package.xml that
resolves on Ubuntu 20.04 (checked against rosdistro's rosdep/*.yaml when this table was written), or, where no key
exists, a line in requirements-noetic.txt (pip, versions from constraints-py38.txt). The table is the reviewed list:
a new import fails here until someone decides how a robot gets it.
"""
import ast
import os
import re
import sys

import pytest

TOP = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# module -> (rosdep key that resolves on focal, or None when PyPI only; the PyPI name)
THIRD_PARTY = {
    "numpy": ("python3-numpy", "numpy"),
    "scipy": ("python3-scipy", "scipy"),
    "sklearn": ("python3-sklearn", "scikit-learn"),
    "matplotlib": ("python3-matplotlib", "matplotlib"),
    "cv2": ("python3-opencv", "opencv-python-headless"),
    "yaml": ("python3-yaml", "PyYAML"),
    "dateutil": ("python3-dateutil", "python-dateutil"),
    "tqdm": ("python3-tqdm", "tqdm"),
    "PIL": ("python3-pil", None),
    "rosbags": ("python3-rosbags-pip", "rosbags"),
    "fastapi": ("python3-fastapi", "fastapi"),
    "pydantic": ("python3-pydantic", "pydantic"),
    "typing_extensions": ("python3-typing-extensions", "typing_extensions"),
    "uvicorn": ("python3-uvicorn", "uvicorn"),
    "starlette": ("python3-fastapi", "starlette"),   # FastAPI's own framework: comes with it
    "cryptography": ("python3-cryptography", None),   # advanrobot_hri.tls (only for TLS): the distribution's package
    "epcpy": (None, "epcpy"),
    "sllurp": (None, "sllurp"),
}
STDLIB_OR_ROS = set(getattr(sys, "stdlib_module_names", ())) | {
    "rospy", "rosgraph", "roslib", "rospkg", "rosbag", "roslaunch", "rosservice", "rostopic", "rosnode", "genpy",
    "actionlib", "actionlib_msgs", "tf2_ros", "tf2_geometry_msgs", "dynamic_reconfigure", "diagnostic_updater",
    "catkin_pkg", "std_msgs", "std_srvs", "geometry_msgs", "nav_msgs", "sensor_msgs", "diagnostic_msgs",
    "move_base_msgs", "tf2_msgs", "visualization_msgs", "rosgraph_msgs", "map_msgs", "xacro", "__future__",
    "tests"}  # tests: `make demo` (advanrobot_bringup.demo) runs in this workspace and reuses its test harness


def _packages():
    src = os.path.join(TOP, "src")
    return sorted(p for p in os.listdir(src) if os.path.isfile(os.path.join(src, p, "package.xml")))


def _imports(pkg):
    found = set()
    for sub in ("src", "nodes"):
        for root, _dirs, files in os.walk(os.path.join(TOP, "src", pkg, sub)):
            for name in files:
                path = os.path.join(root, name)
                if not (name.endswith(".py") or sub == "nodes"):
                    continue
                with open(path, encoding="utf-8") as f:
                    tree = ast.parse(f.read(), filename=path)
                for node in ast.walk(tree):
                    if isinstance(node, ast.Import):
                        found.update(a.name.split(".")[0] for a in node.names)
                    elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                        found.add(node.module.split(".")[0])
    return found


def _noetic_requirements():
    with open(os.path.join(TOP, "requirements-noetic.txt"), encoding="utf-8") as f:
        return {line.split("#")[0].strip().lower() for line in f if line.split("#")[0].strip()}


@pytest.mark.skipif(sys.version_info < (3, 10), reason="sys.stdlib_module_names needs Python 3.10")
@pytest.mark.parametrize("pkg", _packages())
def test_every_third_party_import_has_a_rosdep_key_or_a_noetic_pip_line(pkg):
    with open(os.path.join(TOP, "src", pkg, "package.xml"), encoding="utf-8") as f:
        keys = set(re.findall(r"<(?:exec_)?depend>([^<]+)</", f.read()))
    ours = set(_packages())
    pip = _noetic_requirements()
    for module in sorted(_imports(pkg) - STDLIB_OR_ROS - ours):
        assert module in THIRD_PARTY, f"{pkg} imports {module}: add it to THIRD_PARTY here, package.xml and docs"
        key, pypi = THIRD_PARTY[module]
        if key is not None:
            assert key in keys, f"{pkg} imports {module} but its package.xml has no <exec_depend>{key}</exec_depend>"
        if pypi:
            assert pypi.lower() in pip, f"{pkg} imports {module}: requirements-noetic.txt lacks {pypi}"


def test_requirements_noetic_are_pinned_for_python_38_and_known_to_requirements_txt():
    def names(path):
        with open(os.path.join(TOP, path), encoding="utf-8") as f:
            return {re.split(r"[=<>;\s]", line.strip())[0].lower() for line in f
                    if line.strip() and not line.lstrip().startswith("#")}
    noetic = _noetic_requirements()
    assert noetic <= names("constraints-py38.txt"), noetic - names("constraints-py38.txt")
    # python-dateutil and PyYAML come from Debian's packages on the Debian 12 side
    assert noetic - {"python-dateutil", "pyyaml"} <= names("requirements.txt")
