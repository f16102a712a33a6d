<launch>
  <!-- Navigation stand-ins of advanrobot_sim for simulation: map_server, amcl and move_base with the
       interfaces of the real nodes (docs/navigation.md). On a robot, use the real navigation stack. -->
  <arg name="map_file" doc="map_server YAML file of the site (e.g. $(find advanrobot_sim)/maps/demo_store/map.yaml)"/>
  <arg name="use_sim_time" default="true" doc="follow /clock of the simulator"/>
  <arg name="config" default="$(find advanrobot_sim)/config/nav_standins.yaml" doc="stand-in parameters"/>
  <arg name="output" default="log" doc="screen or log"/>
  <arg name="amcl_noise_scale" default="1.0"
       doc="scale of the amcl stand-in's localisation error (1: like real amcl in the aisles, docs/navigation.md; 0: perfect, for tests of other things)"/>

  <param name="/use_sim_time" value="$(arg use_sim_time)"/>
  <rosparam command="load" file="$(arg config)"/>

  <node pkg="advanrobot_sim" type="map_server" name="map_server" args="$(arg map_file)" output="$(arg output)"
        required="true"/>
  <!-- amcl localises against the map, in its frame (a gmapping map's starts where the odometry started): the stand-in
       gets the simulator's truth in the served map's frame from map_truth, which lays each map on the world -->
  <node pkg="advanrobot_sim" type="map_truth" name="map_truth" output="$(arg output)"/>
  <node pkg="advanrobot_sim" type="amcl" name="amcl" output="$(arg output)">
    <param name="ground_truth_topic" value="/sim/ground_truth_map"/>
    <param name="noise_scale" value="$(arg amcl_noise_scale)" type="double"/>
  </node>
  <!-- move_base's cmd_vel goes to the twist_mux (sim.launch starts it): it is the only publisher of /cmd_vel -->
  <node pkg="advanrobot_sim" type="move_base" name="move_base" output="$(arg output)">
    <remap from="cmd_vel" to="/nav/cmd_vel"/>
  </node>
</launch>
