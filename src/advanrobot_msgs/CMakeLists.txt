cmake_minimum_required(VERSION 3.0.2)
project(advanrobot_msgs)

find_package(catkin REQUIRED COMPONENTS
  actionlib_msgs geometry_msgs message_generation nav_msgs sensor_msgs std_msgs)

add_message_files(FILES
  NavControlState.msg
  TagRead.msg
  TagReadArray.msg
  Zone.msg
  ZoneSummary.msg)

add_service_files(FILES
  DetectZone.srv
  EditWaypoint.srv
  InjectFault.srv
  SetRecording.srv)

add_action_files(FILES
  DispatchWaypoints.action
  Mission.action
  Recognition.action
  Task.action)

generate_messages(DEPENDENCIES actionlib_msgs geometry_msgs nav_msgs sensor_msgs std_msgs)

catkin_package(CATKIN_DEPENDS actionlib_msgs geometry_msgs message_runtime nav_msgs sensor_msgs std_msgs)
