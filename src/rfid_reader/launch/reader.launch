<launch>
  <!-- One LLRP reader. `params` is an optional YAML of further parameters (see the README table). -->
  <arg name="name" default="reader_1"/>
  <arg name="host"/>
  <arg name="port" default="5084"/>
  <arg name="params" default="$(find rfid_reader)/config/reader_defaults.yaml"/>
  <node pkg="rfid_reader" type="llrp_reader" name="$(arg name)" ns="rfid" output="screen" respawn="true"
        respawn_delay="10">
    <rosparam command="load" file="$(arg params)"/>
    <param name="host" value="$(arg host)"/>
    <param name="port" value="$(arg port)"/>
  </node>
</launch>
