<launch>
  <!-- Mapping stand-ins of advanrobot_sim for recognition runs: slam_gmapping builds /map from /scan,
       move_base plans on that /map (no static map). Save the map with `rosrun advanrobot_sim map_saver -f <name>`. -->
  <arg name="use_sim_time" default="true" doc="follow /clock of the simulator"/>
  <arg name="config" default="$(find advanrobot_sim)/config/nav_standins.yaml" doc="stand-in parameters"/>
  <arg name="output" default="log" doc="screen or log"/>

  <param name="/use_sim_time" value="$(arg use_sim_time)"/>
  <rosparam command="load" file="$(arg config)"/>

  <node pkg="advanrobot_sim" type="slam_gmapping" name="slam_gmapping" output="$(arg output)"/>
  <node pkg="advanrobot_sim" type="move_base" name="move_base" output="$(arg output)"/>
</launch>
