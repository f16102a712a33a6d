<launch>
  <!-- The simulated robot in a simulated world, and optionally the navigation stand-ins.
       roslaunch advanrobot_sim sim.launch world:=<name|path> rtf:=<factor> seed:=<n> nav:=<amcl|mapping|none> -->
  <arg name="world" default="library_aisle" doc="world name (worlds/NAME.yaml) or path of a world file"/>
  <arg name="rtf" default="10" doc="real-time factor: sim time runs this many times faster than wall time (0: as fast as possible)"/>
  <arg name="seed" default="0" doc="seed of every random stream of the run"/>
  <arg name="nav" default="none" doc="amcl: map_server + localization + move_base stand-ins; mapping: mapping + move_base stand-ins; none"/>
  <arg name="map_file" default="$(find advanrobot_sim)/maps/$(arg world)/map.yaml" doc="map for nav:=amcl"/>
  <arg name="readers" default="" doc="readers of robot.yaml to simulate, space separated (empty: all)"/>
  <arg name="laser_rate" default="40" doc="/scan rate [Hz of sim time]"/>
  <arg name="camera_rate" default="2" doc="camera rate [Hz of sim time]; 0 disables it"/>
  <arg name="start_pose" default="[]" doc="[x, y, yaw] start pose in the world frame (the odometry starts there); [] uses the world's start_pose"/>
  <arg name="robot" default="$(find advanrobot_sim)/config/robot.yaml" doc="robot description"/>
  <arg name="config" default="$(find advanrobot_sim)/config/sim.yaml" doc="simulator parameters file"/>
  <arg name="twist_mux_config" default="$(find advanrobot_bringup)/config/twist_mux.yaml"
       doc="topics and locks of the twist_mux stand-in (the robot's own file, shared with the stock twist_mux)"/>
  <arg name="output" default="log" doc="screen or log"/>
  <arg name="amcl_noise_scale" default="1.0" doc="nav:=amcl: scale of the amcl stand-in's localisation error (0: perfect)"/>

  <param name="/use_sim_time" value="true"/>

  <node pkg="advanrobot_sim" type="simulator" name="simulator" output="$(arg output)" required="true">
    <rosparam command="load" file="$(arg config)"/>
    <param name="world" value="$(arg world)"/>
    <param name="rtf" value="$(arg rtf)" type="double"/>
    <param name="seed" value="$(arg seed)" type="int"/>
    <param name="robot" value="$(arg robot)"/>
    <param name="readers" value="$(arg readers)" type="str"/>
    <param name="laser_rate" value="$(arg laser_rate)" type="double"/>
    <param name="camera_rate" value="$(arg camera_rate)" type="double"/>
    <rosparam param="start_pose" subst_value="true">$(arg start_pose)</rosparam>
  </node>

  <!-- The one arbiter of the base's /cmd_vel: navigation (/nav/cmd_vel), the RFID twist (/rfid_nav/cmd_vel),
       teleop (/teleop/cmd_vel) and the /emergency_stop lock (docs/navigation.md, twist_mux stand-in). -->
  <node pkg="advanrobot_sim" type="twist_mux" name="twist_mux" output="$(arg output)" required="true">
    <rosparam command="load" file="$(arg twist_mux_config)"/>
    <remap from="cmd_vel_out" to="/cmd_vel"/>
  </node>

  <include if="$(eval nav == 'amcl')" file="$(find advanrobot_sim)/launch/navigation.launch">
    <arg name="map_file" value="$(arg map_file)"/>
    <arg name="amcl_noise_scale" value="$(arg amcl_noise_scale)"/>
  </include>
  <include if="$(eval nav == 'mapping')" file="$(find advanrobot_sim)/launch/mapping.launch"/>
</launch>
