<launch>
  <!-- The simulated robot for rostests (yours and ours): the simulator with its RFID readers on /use_sim_time,
       faster than real time, and the navigation stand-ins per `nav`. Include it from a .test file:
         <include file="$(find advanrobot_sim)/launch/test_fixture.launch">
           <arg name="world" value="demo_store"/>
         </include>
       and add a <test> node; see the README, "Writing a rostest against the simulated robot".
       Its defaults keep a test quick on a small machine: rtf 10, /scan at 10 Hz, no camera. -->
  <arg name="world" default="demo_store" doc="world name (worlds/NAME.yaml) or path of a world file"/>
  <arg name="seed" default="0" doc="seed of every random stream: the same seed and commands give the same run"/>
  <arg name="rtf" default="10" doc="real-time factor: sim time runs this many times faster than wall time (0: as fast as possible)"/>
  <arg name="nav" default="none" doc="amcl: map_server + localization + move_base stand-ins (map: map_file); mapping: gmapping + move_base stand-ins; none: no map frame"/>
  <arg name="map_file" default="$(find advanrobot_sim)/maps/$(arg world)/map.yaml" doc="map of nav:=amcl"/>
  <arg name="readers" default="" doc="readers of robot.yaml to simulate, space separated (empty: all three)"/>
  <arg name="start_pose" default="[]" doc="[x, y, yaw] start pose in the world frame (the odometry starts there); []: the world's start_pose"/>
  <arg name="laser_rate" default="10" doc="/scan rate [Hz of sim time]"/>
  <arg name="camera_rate" default="0" doc="camera rate [Hz of sim time]; 0: no camera (a test of zone QR codes sets 2)"/>
  <arg name="config" default="$(find advanrobot_sim)/config/sim.yaml" doc="simulator parameters file (e.g. a copy with rfid: {session: S1})"/>
  <arg name="output" default="log" doc="screen or log"/>
  <arg name="amcl_noise_scale" default="1.0" doc="nav:=amcl: scale of the amcl stand-in's localisation error (0: perfect)"/>

  <include file="$(find advanrobot_sim)/launch/sim.launch">
    <arg name="world" value="$(arg world)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="rtf" value="$(arg rtf)"/>
    <arg name="nav" value="$(arg nav)"/>
    <arg name="map_file" value="$(arg map_file)"/>
    <arg name="readers" value="$(arg readers)"/>
    <arg name="start_pose" value="$(arg start_pose)"/>
    <arg name="laser_rate" value="$(arg laser_rate)"/>
    <arg name="camera_rate" value="$(arg camera_rate)"/>
    <arg name="config" value="$(arg config)"/>
    <arg name="output" value="$(arg output)"/>
    <arg name="amcl_noise_scale" value="$(arg amcl_noise_scale)"/>
  </include>
</launch>
