<launch>
  <!-- rviz with the robot's view: map, robot model, antenna frames, laser, amcl pose and the goal profiler's
       waypoints. Run it on the operator's machine against the robot's master:
       ROS_MASTER_URI=http://<robot>:11311 roslaunch advanrobot_bringup view.launch -->
  <arg name="config" default="$(find advanrobot_bringup)/rviz/advanrobot.rviz" doc="rviz configuration"/>
  <node pkg="rviz" type="rviz" name="rviz" args="-d $(arg config)"/>
</launch>
