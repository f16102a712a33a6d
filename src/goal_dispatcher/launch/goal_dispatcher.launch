<launch>
  <!-- DispatchWaypoints action server `goal_dispatcher` in front of move_base (thesis 4.3.1). -->
  <arg name="config" default="$(find goal_dispatcher)/config/goal_dispatcher.yaml"/>
  <arg name="move_base_action" default="move_base"/>
  <node pkg="goal_dispatcher" type="goal_dispatcher" name="goal_dispatcher" output="screen">
    <rosparam command="load" file="$(arg config)"/>
    <param name="move_base_action" value="$(arg move_base_action)"/>
  </node>
</launch>
