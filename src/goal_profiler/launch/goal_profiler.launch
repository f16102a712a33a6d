<launch>
  <!-- Waypoint recording during recognition (thesis 4.3.1); start/stop with the goal_profiler/recording service. -->
  <arg name="config" default="$(find goal_profiler)/config/goal_profiler.yaml"/>
  <arg name="waypoints_file" default=""/>
  <node pkg="goal_profiler" type="goal_profiler" name="goal_profiler" output="screen">
    <rosparam command="load" file="$(arg config)"/>
    <param name="waypoints_file" value="$(arg waypoints_file)"/>
  </node>
</launch>
