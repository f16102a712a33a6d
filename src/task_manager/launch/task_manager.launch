<launch>
  <!-- The task manager: the one entry point for user tasks. db_path and bag_dir default under $ROS_HOME. -->
  <arg name="sim" default="false"/>
  <arg name="db_path" default="$(env HOME)/.ros/advanrobot/tasks.sqlite"/>
  <arg name="bag_dir" default="$(env HOME)/.ros/advanrobot/bags"/>
  <node pkg="task_manager" type="task_manager" name="task_manager" output="screen" required="true">
    <rosparam command="load" file="$(find task_manager)/config/task_manager.yaml"/>
    <param name="sim" value="$(arg sim)"/>
    <param name="db_path" value="$(arg db_path)"/>
    <param name="bag_dir" value="$(arg bag_dir)"/>
  </node>
</launch>
