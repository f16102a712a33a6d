<launch>
  <!-- The robot's drivers. sim:=false (default, on the robot): base, laser, cameras and RFID readers.
       sim:=true: the simulator of advanrobot_sim stands in for all of them (readers included).
       roslaunch advanrobot_bringup robot.launch sim:=true world:=demo_store rtf:=10 -->
  <arg name="sim" default="false" doc="true: simulated robot and world (advanrobot_sim)"/>
  <!-- simulation -->
  <arg name="world" default="demo_store" doc="sim: world name or path"/>
  <arg name="rtf" default="10" doc="sim: real-time factor"/>
  <arg name="seed" default="0" doc="sim: seed"/>
  <arg name="start_pose" default="[]" doc="sim: [x, y, yaw] start pose; [] uses the world's"/>
  <arg name="laser_rate" default="40" doc="sim: /scan rate [Hz]"/>
  <arg name="camera_rate" default="2" doc="sim: camera rate [Hz]"/>
  <arg name="readers" default="" doc="sim: readers of robot.yaml to simulate (empty: all three)"/>
  <!-- field -->
  <arg name="base_driver" default="$(find advanrobot_bringup)/launch/field/base.launch" doc="field: launch file of the base driver"/>
  <arg name="laser_driver" default="$(find advanrobot_bringup)/launch/field/laser.launch" doc="field: launch file of the laser driver"/>
  <arg name="camera_driver" default="$(find advanrobot_bringup)/launch/field/cameras.launch" doc="field: launch file of the cameras"/>
  <arg name="readers_config" default="$(find advanrobot_bringup)/config/field/readers.yaml" doc="field: RFID readers"/>
  <!-- robot model -->
  <arg name="xacro" default="xacro" doc="xacro executable (PyPI xacro 1.13.3 on PATH; on Noetic also 'rosrun xacro xacro')"/>
  <arg name="model" default="$(find advanrobot_bringup)/urdf/advanrobot.urdf.xacro" doc="robot description (xacro)"/>

  <!-- The whole robot model, for rviz's RobotModel and anyone who needs the geometry (both modes). -->
  <param name="robot_description" command="$(arg xacro) $(arg model)"/>

  <group if="$(arg sim)">
    <include file="$(find advanrobot_sim)/launch/sim.launch">
      <arg name="world" value="$(arg world)"/>
      <arg name="rtf" value="$(arg rtf)"/>
      <arg name="seed" value="$(arg seed)"/>
      <arg name="nav" value="none"/>
      <arg name="start_pose" value="$(arg start_pose)"/>
      <arg name="laser_rate" value="$(arg laser_rate)"/>
      <arg name="camera_rate" value="$(arg camera_rate)"/>
      <arg name="readers" value="$(arg readers)"/>
      <arg name="twist_mux_config" value="$(find advanrobot_bringup)/config/twist_mux.yaml"/>
    </include>
    <!-- The simulator publishes the frames of its config/robot.yaml on /tf_static itself; publishing them again
         here would give every frame two publishers. robot_state_publisher adds only what the simulator lacks
         (the second camera), from a description that holds just base_link and those links. -->
    <group ns="second_camera">
      <param name="robot_description" command="$(arg xacro) $(arg model) second_camera_only:=true"/>
      <node pkg="robot_state_publisher" type="robot_state_publisher" name="robot_state_publisher"/>
    </group>
  </group>
  <group unless="$(arg sim)">
    <!-- every frame of the robot on /tf_static (all joints are fixed: no /joint_states needed) -->
    <node pkg="robot_state_publisher" type="robot_state_publisher" name="robot_state_publisher"/>
    <include file="$(arg base_driver)"/>
    <!-- the one arbiter of the base's /cmd_vel (config/twist_mux.yaml; in simulation sim.launch starts the
         advanrobot_sim stand-in with the same file) -->
    <node pkg="twist_mux" type="twist_mux" name="twist_mux" output="screen">
      <rosparam command="load" file="$(find advanrobot_bringup)/config/twist_mux.yaml"/>
      <remap from="cmd_vel_out" to="/cmd_vel"/>
    </node>
    <include file="$(arg laser_driver)"/>
    <include file="$(arg camera_driver)"/>
    <include file="$(find advanrobot_bringup)/launch/field/readers.launch">
      <arg name="config" value="$(arg readers_config)"/>
    </include>
  </group>
</launch>
