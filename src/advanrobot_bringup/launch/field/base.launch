<launch>
  <!-- Placeholder for the robot's own base driver: replace with (or pass robot.launch base_driver:=) the
       launch file of your hardware. Deliberately starts nothing, so robot.launch resolves on any robot. -->
</launch>
