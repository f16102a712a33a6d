<launch>
  <!-- All LLRP readers of a robot: one llrp_reader node per entry of the YAML list `config`
       (format: config/readers.yaml), in namespace `ns`, all publishing /rfid/reads. -->
  <arg name="config" default="$(find rfid_reader)/config/readers.yaml"/>
  <arg name="ns" default="rfid"/>
  <node pkg="rfid_reader" type="readers_launcher" name="rfid_readers" args="$(arg config) $(arg ns)" output="screen"/>
</launch>
