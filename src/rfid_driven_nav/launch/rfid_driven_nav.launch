<launch>
  <!-- RFID-driven navigation control and live inventory. configuration: A (no control), B (stop only),
       C (stop and twist) as in thesis Table 5.3. -->
  <arg name="configuration" default="C"/>
  <arg name="th_twist" default="1.0"/>
  <arg name="th_journey" default="0.0"/>
  <arg name="threshold_mode" default="fixed" doc="fixed: th_twist / th_journey as given; auto: set per zone (README)"/>
  <arg name="store_dir" default=""/>
  <arg name="start_active" default="false" doc="false: idle until ~activate true (the mission manager); true: run alone"/>
  <node pkg="rfid_driven_nav" type="rfid_driven_nav" name="rfid_driven_nav" output="screen" required="true">
    <rosparam command="load" file="$(find rfid_driven_nav)/config/rfid_driven_nav.yaml"/>
    <param name="enabled" value="$(eval configuration != 'A')"/>
    <param name="twist_enabled" value="$(eval configuration == 'C')"/>
    <param name="th_twist" value="$(arg th_twist)"/>
    <param name="th_journey" value="$(arg th_journey)"/>
    <param name="threshold_mode" value="$(arg threshold_mode)"/>
    <param name="store_dir" value="$(arg store_dir)"/>
    <param name="start_active" value="$(arg start_active)"/>
  </node>
</launch>
