<launch>
  <!-- The real move_base (navigation noetic-devel) with the reference robot's parameters. Field only. -->
  <node pkg="move_base" type="move_base" name="move_base" output="screen" respawn="false">
    <!-- to the twist_mux of robot.launch, the only publisher of /cmd_vel -->
    <remap from="cmd_vel" to="/nav/cmd_vel"/>
    <param name="base_global_planner" value="global_planner/GlobalPlanner"/>
    <param name="base_local_planner" value="dwa_local_planner/DWAPlannerROS"/>
    <rosparam command="load" file="$(find advanrobot_bringup)/config/field/move_base.yaml"/>
    <rosparam command="load" file="$(find advanrobot_bringup)/config/field/costmap_common.yaml" ns="global_costmap"/>
    <rosparam command="load" file="$(find advanrobot_bringup)/config/field/costmap_common.yaml" ns="local_costmap"/>
    <rosparam command="load" file="$(find advanrobot_bringup)/config/field/global_costmap.yaml"/>
    <rosparam command="load" file="$(find advanrobot_bringup)/config/field/local_costmap.yaml"/>
    <rosparam command="load" file="$(find advanrobot_bringup)/config/field/planners.yaml"/>
  </node>
</launch>
