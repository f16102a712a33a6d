<?xml version="1.0"?>
<package format="3">
  <name>inventory_assessment</name>
  <version>0.1.0</version>
  <description>Inventory accuracy baselines and figures of merit (thesis section 5.1): raw, filtered and
    verified accuracy, layout measures, effective speed and read speed, HTML/CSV reports comparing robot and
    handheld inventories. An offline tool: no ROS master needed.</description>
  <maintainer email="dev@advanrobot.invalid">advanrobot developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend>python3-setuptools</buildtool_depend>
  <!-- no advanrobot_msgs: bags are decoded with the message definitions stored in them (msgdefs.py) -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- epcpy comes from PyPI (requirements-noetic.txt, requirements.txt): it has no rosdep key -->
  <exec_depend>python3-rosbags-pip</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
</package>
