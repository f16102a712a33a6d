<?xml version="1.0"?>
<package format="3">
  <name>rfid_location</name>
  <version>0.1.0</version>
  <description>Offline item location from bags: clustering of identification streams (section 6.2) and recursive Bayesian estimation (section 6.3). Pure Python; needs no ROS at run time.</description>
  <maintainer email="dev@advanrobot.invalid">advanrobot developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend>python3-setuptools</buildtool_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-sklearn</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <test_depend>python3-pytest</test_depend>
</package>
