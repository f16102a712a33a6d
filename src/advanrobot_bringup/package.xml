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
  <!-- inventory_assessment.zone_result: the one definition of a zone's result (issue 18) -->
  <exec_depend>inventory_assessment</exec_depend>
  <exec_depend>advanrobot_common</exec_depend>
  <exec_depend>advanrobot_sim</exec_depend>
  <exec_depend>rfid_reader</exec_depend>
  <exec_depend>rfid_driven_nav</exec_depend>
  <exec_depend>rfid_location</exec_depend>
  <exec_depend>goal_dispatcher</exec_depend>
  <exec_depend>goal_profiler</exec_depend>
  <exec_depend>mission_manager</exec_depend>
  <exec_depend>task_manager</exec_depend>
  <exec_depend>advanrobot_hri</exec_depend>
  <exec_depend>roslaunch</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>xacro</exec_depend>
  <exec_depend>rviz</exec_depend>
  <exec_depend>gmapping</exec_depend>
  <exec_depend>amcl</exec_depend>
  <exec_depend>map_server</exec_depend>
  <exec_depend>move_base</exec_depend>
  <exec_depend>global_planner</exec_depend>
  <exec_depend>dwa_local_planner</exec_depend>
  <exec_depend>twist_mux</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>tf2_msgs</test_depend>
</package>
