<launch>
  <!-- Recognition stage (thesis 4.3.1): mapping, the goal profiler, the mission and task managers.
       Start robot.launch first. sim:=true runs the simulator's mapping and move_base stand-ins instead of
       gmapping and move_base. -->
  <arg name="sim" default="false"/>
  <arg name="site_dir" doc="site folder: site.yaml, zones/ (maps and waypoints are written there)"/>
  <arg name="db_path" default="$(env HOME)/.ros/advanrobot/tasks.sqlite"/>
  <arg name="bag_dir" default="$(env HOME)/.ros/advanrobot/bags"/>

  <include if="$(arg sim)" file="$(find advanrobot_sim)/launch/mapping.launch"/>
  <group unless="$(arg sim)">
    <node pkg="gmapping" type="slam_gmapping" name="slam_gmapping" output="screen">
      <rosparam command="load" file="$(find advanrobot_bringup)/config/field/gmapping.yaml"/>
    </node>
    <include file="$(find advanrobot_bringup)/launch/field/move_base.launch"/>
  </group>

  <include file="$(find goal_profiler)/launch/goal_profiler.launch"/>
  <include file="$(find advanrobot_bringup)/launch/managers.launch">
    <arg name="sim" value="$(arg sim)"/>
    <arg name="site_dir" value="$(arg site_dir)"/>
    <arg name="db_path" value="$(arg db_path)"/>
    <arg name="bag_dir" value="$(arg bag_dir)"/>
  </include>
</launch>
