<launch>
  <!-- Mission manager and task manager, shared by the recognition and inventory stages. -->
  <arg name="sim" default="false"/>
  <arg name="site_dir"/>
  <arg name="db_path"/>
  <arg name="bag_dir"/>
  <include file="$(find mission_manager)/launch/mission_manager.launch">
    <arg name="sim" value="$(arg sim)"/>
    <arg name="site_dir" value="$(arg site_dir)"/>
  </include>
  <include file="$(find task_manager)/launch/task_manager.launch">
    <arg name="sim" value="$(arg sim)"/>
    <arg name="db_path" value="$(arg db_path)"/>
    <arg name="bag_dir" value="$(arg bag_dir)"/>
  </include>
</launch>
