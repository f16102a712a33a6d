<launch>
  <!-- RFID readers of the field robot: one LLRP reader node (rfid_reader) per entry of the YAML file. -->
  <arg name="config" doc="YAML list of readers (name, host, ports), e.g. config/field/readers.yaml"/>
  <include file="$(find rfid_reader)/launch/readers.launch">
    <arg name="config" value="$(arg config)"/>
  </include>
</launch>
