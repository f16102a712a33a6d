<?xml version="1.0"?>
<package format="3">
  <name>advanrobot_sim</name>
  <version>0.1.0</version>
  <description>Simulated worlds, base, laser, camera, battery and RFID readers, and stand-ins for map_server, amcl, move_base and gmapping.</description>
  <maintainer email="dev@advanrobot.invalid">advanrobot developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend>python3-setuptools</buildtool_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>advanrobot_msgs</exec_depend>
  <exec_depend>advanrobot_common</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>move_base_msgs</exec_depend>
  <exec_depend>actionlib</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>diagnostic_updater</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <test_depend>rfid_driven_nav</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>rostest</test_depend>
</package>
