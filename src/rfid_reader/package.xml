<?xml version="1.0"?>
<package format="3">
  <name>rfid_reader</name>
  <version>0.1.0</version>
  <description>RFID reader drivers (LLRP through sllurp) publishing advanrobot_msgs/TagReadArray.
    Needs the Python package sllurp from PyPI (no rosdep key; requirements-noetic.txt): 3.0.5 on Python 3.10 and
    later, 2.0.1 on Python 3.8 (constraints-py38.txt).</description>
  <maintainer email="dev@advanrobot.invalid">advanrobot developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend>python3-setuptools</buildtool_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>roslaunch</exec_depend>
  <exec_depend>advanrobot_common</exec_depend>
  <exec_depend>advanrobot_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>diagnostic_updater</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>rostest</test_depend>
</package>
