<?xml version="1.0"?>
<package format="3">
  <name>advanrobot_common</name>
  <version>0.1.0</version>
  <description>Small rospy-free helpers shared by the advanrobot packages: planar geometry (yaw and quaternions, planar poses of transforms), the odometer of the distance travelled, and the repair of subscriptions that rospy's registration race left unconnected.</description>
  <maintainer email="dev@advanrobot.invalid">advanrobot developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend>python3-setuptools</buildtool_depend>
  <exec_depend>rosgraph</exec_depend>
  <test_depend>python3-pytest</test_depend>
</package>
