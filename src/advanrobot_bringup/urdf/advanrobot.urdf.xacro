<?xml version="1.0"?>
<!-- The reference robot of thesis §4.2 (Figure 4.6): a 50 cm round differential base (Robotnik RB-1), a
     Hokuyo UST-10LX laser, two Orbbec Astra Mini RGB-D cameras on top of the RFID structure and 12 antennas
     in two columns of six (one column on each side, up to 2.5 m), fed by three readers with four ports each.

     Frames follow REP 105 and docs/ARCHITECTURE.md; lengths in metres, angles in radians. Every joint that
     the simulator also publishes (advanrobot_sim/config/robot.yaml) has the same transform there:
     test/test_urdf.py compares them, so the two cannot drift. Only the second camera (camera_2_*) is
     beyond the simulator's frames.

     Expand:  xacro advanrobot.urdf.xacro [second_camera_only:=true]
     second_camera_only:=true emits just base_link and the second camera's links, for robot_state_publisher
     next to the simulator, which publishes every other frame on /tf_static itself (launch/robot.launch).
     All joints are fixed, so robot_state_publisher needs no /joint_states. -->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="advanrobot">
  <xacro:arg name="second_camera_only" default="false"/>
  <xacro:property name="second_camera_only" value="$(arg second_camera_only)"/>

  <!-- base (thesis §4.2.2: 50 cm diameter, differential drive) -->
  <xacro:property name="base_radius" value="0.25"/>
  <xacro:property name="base_link_height" value="0.05"/>     <!-- base_link above base_footprint (wheel axle) -->
  <xacro:property name="base_body_height" value="0.30"/>     <!-- the base's body, floor to top -->
  <xacro:property name="wheel_radius" value="0.05"/>
  <!-- laser (Hokuyo UST-10LX, 270° field of view, thesis Figure 4.3) -->
  <xacro:property name="laser_xyz" value="0.18 0.0 0.20"/>   <!-- in base_link -->
  <!-- RFID structure (thesis §4.2.1): antenna faces at ±antenna_offset from the centre, boresight outwards -->
  <xacro:property name="antenna_offset" value="0.22"/>
  <xacro:property name="antenna_panel" value="0.25"/>        <!-- square patch antenna side -->
  <xacro:property name="mast_height" value="2.50"/>          <!-- top of the structure above the floor -->
  <!-- cameras on top of the structure (thesis §4.2.2); camera_link is the colour camera of /camera/color/* -->
  <xacro:property name="camera_z" value="2.55"/>             <!-- in base_link -->
  <xacro:property name="camera_x" value="0.10"/>

  <material name="base_grey"><color rgba="0.35 0.35 0.38 1.0"/></material>
  <material name="structure_white"><color rgba="0.92 0.92 0.90 1.0"/></material>
  <material name="antenna_blue"><color rgba="0.20 0.40 0.80 0.9"/></material>
  <material name="sensor_black"><color rgba="0.08 0.08 0.08 1.0"/></material>

  <!-- A fixed joint with its child link, which gets the `visual` block. -->
  <xacro:macro name="fixed_link" params="name parent xyz rpy:='0 0 0' *visual">
    <link name="${name}">
      <xacro:insert_block name="visual"/>
    </link>
    <joint name="${name}_joint" type="fixed">
      <parent link="${parent}"/>
      <child link="${name}"/>
      <origin xyz="${xyz}" rpy="${rpy}"/>
    </joint>
  </xacro:macro>

  <!-- An RGB-D camera body (Orbbec Astra Mini, ~8 x 8 x 2 cm) and its colour optical frame
       (z forward, x right, y down, REP 103), the frame_id of its colour images. -->
  <xacro:macro name="rgbd_camera" params="prefix xyz rpy">
    <xacro:fixed_link name="${prefix}_link" parent="base_link" xyz="${xyz}" rpy="${rpy}">
      <visual>
        <geometry><box size="0.02 0.08 0.08"/></geometry>
        <material name="sensor_black"/>
      </visual>
    </xacro:fixed_link>
    <link name="${prefix}_color_optical_frame"/>
    <joint name="${prefix}_color_optical_frame_joint" type="fixed">
      <parent link="${prefix}_link"/>
      <child link="${prefix}_color_optical_frame"/>
      <origin xyz="0 0 0" rpy="${-pi/2} 0 ${-pi/2}"/>
    </joint>
  </xacro:macro>

  <!-- An antenna port: frame antenna_<reader>_<port> under base_link, boresight (+x) to the robot's left (+y)
       or right (-y), centre at `height` above the floor. -->
  <xacro:macro name="antenna" params="reader port side height">
    <xacro:property name="sign" value="${1 if side == 'left' else -1}"/>
    <xacro:fixed_link name="antenna_${reader}_${port}" parent="base_link"
                      xyz="0 ${sign * antenna_offset} ${height - base_link_height}" rpy="0 0 ${sign * pi/2}">
      <visual>
        <geometry><box size="0.02 ${antenna_panel} ${antenna_panel}"/></geometry>
        <material name="antenna_blue"/>
      </visual>
    </xacro:fixed_link>
  </xacro:macro>

  <link name="base_link">
    <xacro:unless value="${second_camera_only}">
      <visual>   <!-- the round base -->
        <origin xyz="0 0 ${base_body_height / 2 - base_link_height}"/>
        <geometry><cylinder radius="${base_radius}" length="${base_body_height - 0.02}"/></geometry>
        <material name="base_grey"/>
      </visual>
      <visual>   <!-- the RFID structure between the two antenna columns -->
        <origin xyz="0 0 ${(base_body_height + mast_height) / 2 - base_link_height}"/>
        <geometry><box size="0.30 ${2 * antenna_offset - 0.04} ${mast_height - base_body_height}"/></geometry>
        <material name="structure_white"/>
      </visual>
      <visual>   <!-- left motor wheel -->
        <origin xyz="0 0.20 ${wheel_radius - base_link_height}" rpy="${pi/2} 0 0"/>
        <geometry><cylinder radius="${wheel_radius}" length="0.03"/></geometry>
        <material name="sensor_black"/>
      </visual>
      <visual>   <!-- right motor wheel -->
        <origin xyz="0 -0.20 ${wheel_radius - base_link_height}" rpy="${pi/2} 0 0"/>
        <geometry><cylinder radius="${wheel_radius}" length="0.03"/></geometry>
        <material name="sensor_black"/>
      </visual>
      <collision>
        <origin xyz="0 0 ${mast_height / 2 - base_link_height}"/>
        <geometry><cylinder radius="${base_radius}" length="${mast_height}"/></geometry>
      </collision>
    </xacro:unless>
  </link>

  <xacro:unless value="${second_camera_only}">
    <link name="base_footprint"/>
    <joint name="base_link_joint" type="fixed">
      <parent link="base_footprint"/>
      <child link="base_link"/>
      <origin xyz="0 0 ${base_link_height}" rpy="0 0 0"/>
    </joint>

    <xacro:fixed_link name="laser_link" parent="base_link" xyz="${laser_xyz}">
      <visual>
        <geometry><box size="0.05 0.05 0.07"/></geometry>
        <material name="sensor_black"/>
      </visual>
    </xacro:fixed_link>

    <!-- the front camera: QR codes of the zones, teleoperation (thesis §4.2.2, §4.3.3) -->
    <xacro:rgbd_camera prefix="camera" xyz="${camera_x} 0 ${camera_z}" rpy="0 0 0"/>

    <!-- 12 antennas: reader_1 ports 1-4 and reader_2 ports 1-2 on the left column, the rest on the right;
         0.42 m apart from 0.30 m to 2.40 m (thesis §4.2.1, Figure 4.1) -->
    <xacro:antenna reader="1" port="1" side="left" height="0.30"/>
    <xacro:antenna reader="1" port="2" side="left" height="0.72"/>
    <xacro:antenna reader="1" port="3" side="left" height="1.14"/>
    <xacro:antenna reader="1" port="4" side="left" height="1.56"/>
    <xacro:antenna reader="2" port="1" side="left" height="1.98"/>
    <xacro:antenna reader="2" port="2" side="left" height="2.40"/>
    <xacro:antenna reader="2" port="3" side="right" height="0.30"/>
    <xacro:antenna reader="2" port="4" side="right" height="0.72"/>
    <xacro:antenna reader="3" port="1" side="right" height="1.14"/>
    <xacro:antenna reader="3" port="2" side="right" height="1.56"/>
    <xacro:antenna reader="3" port="3" side="right" height="1.98"/>
    <xacro:antenna reader="3" port="4" side="right" height="2.40"/>
  </xacro:unless>

  <!-- the second camera looks backwards, so that the two views together leave few dead angles around the
       robot's body (thesis §4.2.2); depth only for obstacles, not simulated -->
  <xacro:rgbd_camera prefix="camera_2" xyz="${-camera_x} 0 ${camera_z}" rpy="0 0 ${pi}"/>
</robot>
