<launch>
  <!-- Placeholder for the robot's own cameras driver: replace with (or pass robot.launch camera_driver:=) the
       launch file of your hardware. Deliberately starts nothing, so robot.launch resolves on any robot. -->
</launch>
