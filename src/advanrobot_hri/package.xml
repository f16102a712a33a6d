<?xml version="1.0"?>
<package format="3">
  <name>advanrobot_hri</name>
  <version>0.1.0</version>
  <description>The web human-robot interface and its server (thesis section 4.4): login, reports, settings and a
    rosbridge v2 subset over a websocket.</description>
  <maintainer email="dev@advanrobot.invalid">advanrobot developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend>python3-setuptools</buildtool_depend>
  <!-- PyPI (pinned in requirements.txt): fastapi, uvicorn, websockets; tests: roslibpy, schemathesis -->
  <exec_depend>rospy</exec_depend>
  <exec_depend>roslib</exec_depend>
  <exec_depend>rosgraph</exec_depend>
  <exec_depend>rosservice</exec_depend>
  <exec_depend>genpy</exec_depend>
  <exec_depend>advanrobot_msgs</exec_depend>
  <!-- inventory_assessment.zone_result: the one definition of a zone's result (issue 18) -->
  <exec_depend>inventory_assessment</exec_depend>
  <exec_depend>advanrobot_common</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>diagnostic_updater</exec_depend>
  <exec_depend>dynamic_reconfigure</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <exec_depend>python3-fastapi</exec_depend>
  <exec_depend>python3-pydantic</exec_depend>
  <exec_depend>python3-typing-extensions</exec_depend>
  <exec_depend>python3-uvicorn</exec_depend>
  <exec_depend>python3-websockets</exec_depend>
  <exec_depend>python3-cryptography</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>task_manager</test_depend>
  <test_depend>rostest</test_depend>
</package>
