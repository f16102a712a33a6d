<launch>
  <!-- The mission manager for one site. sim:=true uses the simulator's map_saver stand-in. -->
  <arg name="site_dir"/>
  <arg name="sim" default="false"/>
  <arg name="map_saver_cmd"
       default="$(eval 'rosrun advanrobot_sim map_saver -f' if arg('sim') else 'rosrun map_server map_saver -f')"/>
  <!-- catkin's devel relays start /usr/bin/python3, which does not see the workspace .venv (numpy, OpenCV):
       run the node with the python3 first on PATH (the .venv one under tools/run, the system one on a robot). -->
  <arg name="python" default="python3"/>
  <node pkg="mission_manager" type="mission_manager" name="mission_manager" output="screen" required="true"
        launch-prefix="$(arg python)">
    <rosparam command="load" file="$(find mission_manager)/config/mission_manager.yaml"/>
    <param name="site_dir" value="$(arg site_dir)"/>
    <param name="map_saver_cmd" value="$(arg map_saver_cmd)"/>
  </node>
</launch>
