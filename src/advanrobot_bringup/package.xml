<?xml version="1.0"?>
<package format="3">
  <name>advanrobot_bringup</name>
  <version>0.1.0</version>
  <description>Launch files, parameters, URDF/xacro and rviz configuration of the reference robot, for the field (sim:=false) and the simulator (sim:=true).</description>
  <maintainer email="dev@advanrobot.invalid">advanrobot developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend>python3-setuptools</buildtool_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>advanrobot_msgs</exec_depend>
  <test_depend>python3-pytest</test_depend>
</package>
