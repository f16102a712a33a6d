<launch>
  <!-- Mapping stand-ins of advanrobot_sim for recognition runs: slam_gmapping builds /map from /scan,
       move_base plans on that /map (no static map). Save the map with `rosrun advanrobot_sim map_saver -f <name>`. -->
  <arg name="use_sim_time" default="true" doc="follow /clock of the simulator"/>
  <arg name="config" default="$(find advanrobot_sim)/config/nav_standins.yaml" doc="stand-in parameters"/>
  <arg name="output" default="log" doc="screen or log"/>

  <param name="/use_sim_time" value="$(arg use_sim_time)"/>
  <rosparam command="load" file="$(arg config)"/>

  <node pkg="advanrobot_sim" type="slam_gmapping" name="slam_gmapping" output="$(arg output)"/>
  <!-- move_base's cmd_vel goes to the twist_mux (sim.launch starts it): it is the only publisher of /cmd_vel -->
  <node pkg="advanrobot_sim" type="move_base" name="move_base" output="$(arg output)">
    <remap from="cmd_vel" to="/nav/cmd_vel"/>
  </node>
</launch>
