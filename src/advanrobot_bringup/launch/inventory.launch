<launch>
  <!-- Inventory stage (thesis 4.3): map server, localization, move_base, the RFID-driven navigation control,
       the goal dispatcher and the mission and task managers. Start robot.launch first (it runs the readers).
       sim:=true runs the simulator's stand-ins of map_server, amcl and move_base. -->
  <arg name="sim" default="false"/>
  <arg name="site_dir" doc="site folder with the recognised zones"/>
  <arg name="map_file" doc="map of the start zone (the mission manager switches maps with change_map)"/>
  <arg name="db_path" default="$(env HOME)/.ros/advanrobot/tasks.sqlite"/>
  <arg name="bag_dir" default="$(env HOME)/.ros/advanrobot/bags"/>
  <arg name="store_dir" default="$(env HOME)/.ros/advanrobot/live_inventory"/>
  <arg name="configuration" default="C" doc="RFID-driven navigation: A (off), B (stop), C (stop and twist), Table 5.3"/>
  <arg name="th_twist" default="1.0" doc="[items/s]"/>
  <arg name="th_journey" default="0.0" doc="[items/s]"/>
  <!-- the web interface (advanrobot_hri, thesis 4.4): its own server is the robot's only websocket, behind its
       logins and per-role allow-list; the stock rosbridge_server and rosapi are NOT started (no authentication,
       and rosbridge 0.11 binds 0.0.0.0 whatever its ~address says; see the bringup README) -->
  <arg name="hri" default="true" doc="start the web interface's server (false when a test starts its own)"/>
  <arg name="hri_bind_address" default="127.0.0.1" doc="0.0.0.0 to serve the robot's Wi-Fi"/>
  <arg name="hri_port" default="8080"/>
  <arg name="hri_allowed_origins" default="" doc="the page's origins on the Wi-Fi, e.g. https://192.168.1.20:8080"/>
  <arg name="hri_tls_self_signed" default="false" doc="HTTPS with a self-signed certificate made at first start"/>
  <arg name="hri_demo_users" default="$(arg sim)"
       doc="write the demo logins when the users file is missing (make demo NAV=real: simulated robot, real nodes)"/>

  <include if="$(arg sim)" file="$(find advanrobot_sim)/launch/navigation.launch">
    <arg name="map_file" value="$(arg map_file)"/>
  </include>
  <group unless="$(arg sim)">
    <node pkg="map_server" type="map_server" name="map_server" args="$(arg map_file)" output="screen"/>
    <node pkg="amcl" type="amcl" name="amcl" output="screen">
      <rosparam command="load" file="$(find advanrobot_bringup)/config/field/amcl.yaml"/>
    </node>
    <include file="$(find advanrobot_bringup)/launch/field/move_base.launch"/>
  </group>

  <include file="$(find rfid_driven_nav)/launch/rfid_driven_nav.launch">
    <arg name="configuration" value="$(arg configuration)"/>
    <arg name="th_twist" value="$(arg th_twist)"/>
    <arg name="th_journey" value="$(arg th_journey)"/>
    <arg name="store_dir" value="$(arg store_dir)"/>
  </include>
  <include file="$(find goal_dispatcher)/launch/goal_dispatcher.launch"/>
  <include file="$(find advanrobot_bringup)/launch/managers.launch">
    <arg name="sim" value="$(arg sim)"/>
    <arg name="site_dir" value="$(arg site_dir)"/>
    <arg name="db_path" value="$(arg db_path)"/>
    <arg name="bag_dir" value="$(arg bag_dir)"/>
  </include>

  <group if="$(arg hri)">
    <include file="$(find advanrobot_hri)/launch/hri.launch">
      <arg name="sim" value="$(arg hri_demo_users)"/>
      <arg name="bind_address" value="$(arg hri_bind_address)"/>
      <arg name="port" value="$(arg hri_port)"/>
      <arg name="allowed_origins" value="$(arg hri_allowed_origins)"/>
      <arg name="tls_self_signed" value="$(arg hri_tls_self_signed)"/>
      <arg name="db_path" value="$(arg db_path)"/>
    </include>
  </group>
</launch>
