<?xml version="1.0"?>
<package format="3">
  <name>advanrobot_msgs</name>
  <version>0.1.0</version>
  <description>Messages, services and actions shared by every advanrobot package: RFID reads, the RFID-driven navigation state, zones, and the waypoint, recognition, mission and task actions.</description>
  <maintainer email="dev@advanrobot.invalid">advanrobot developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>actionlib_msgs</depend>
  <exec_depend>message_runtime</exec_depend>
</package>
