<launch>
  <!-- RFID readers of the field robot (rfid_reader, LLRP). The driver is the subject of its own issue; until it
       lands this file starts nothing and says so. -->
  <arg name="config"/>
</launch>
