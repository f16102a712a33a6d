"""The shipped rostests: each .test is registered with add_rostest, its test node is an executable under test/, the
package test-depends on rostest, every package with nodes has one, and the advanrobot_sim README's example is
the shipped sim_reads.test (so the example is run by make test)."""
import fnmatch
import pathlib
import re
import xml.etree.ElementTree as ET

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
SRC = ROOT / "src"
TESTS = sorted(SRC.glob("*/test/*.test"))
# rfid_location's nodes/rfid_location is its command-line tool (a bag reader), not a ROS node
NOT_ROS_NODES = {"rfid_location"}


def test_every_package_with_nodes_ships_a_rostest():
    with_nodes = {p.parent.name for p in SRC.glob("*/nodes")} - NOT_ROS_NODES
    with_tests = {t.parents[1].name for t in TESTS}
    assert with_nodes and with_nodes <= with_tests, sorted(with_nodes - with_tests)


@pytest.mark.parametrize("test_file", TESTS, ids=lambda p: f"{p.parents[1].name}/{p.name}")
def test_rostest_is_registered_and_its_node_ships(test_file):
    pkg = test_file.parents[1]
    cmake = (pkg / "CMakeLists.txt").read_text()
    block = re.search(r"if\(CATKIN_ENABLE_TESTING\)(.*?)endif\(\)", cmake, re.S)
    assert block, f"{pkg.name}: no if(CATKIN_ENABLE_TESTING) block"
    assert "find_package(rostest REQUIRED)" in block.group(1)
    assert f"add_rostest(test/{test_file.name})" in block.group(1)
    assert "<test_depend>rostest</test_depend>" in (pkg / "package.xml").read_text()
    tests = ET.parse(test_file).getroot().findall("test")
    assert tests, f"{test_file.name} has no <test>"
    nodes = {n.get("name") for n in ET.parse(test_file).getroot().iter("node")}
    for t in tests:
        assert t.get("time-limit"), f"{t.get('test-name')}: no time-limit"
        assert t.get("test-name") not in nodes, "rostest names the test node after test-name"
        script = SRC / t.get("pkg") / "test" / t.get("type")
        assert script.is_file() and script.stat().st_mode & 0o111, f"{script} missing or not executable"
        assert not fnmatch.fnmatch(script.name, "test_*.py"), f"{script.name}: pytest would collect it (pytest.ini)"


def test_the_readme_example_is_the_shipped_sim_reads_test():
    readme = (SRC / "advanrobot_sim" / "README.md").read_text()
    examples = re.findall(r"```xml\n(.*?)```", readme, re.S)
    assert (SRC / "advanrobot_sim" / "test" / "sim_reads.test").read_text() in examples


def test_the_fixture_has_the_documented_arguments():
    launch = ET.parse(SRC / "advanrobot_sim" / "launch" / "test_fixture.launch").getroot()
    args = {a.get("name") for a in launch.findall("arg")}
    assert {"world", "seed", "rtf", "nav"} <= args
    readme = (SRC / "advanrobot_sim" / "README.md").read_text()
    section = readme.split("## Writing a rostest against the simulated robot", 1)[1].split("\n## ", 1)[0]
    first_cells = re.findall(r"^\| ([^|]+) \|", section, re.M)
    documented = {name for cell in first_cells for name in re.findall(r"`(\w+)`", cell)}
    assert args == documented, (sorted(args - documented), sorted(documented - args))
