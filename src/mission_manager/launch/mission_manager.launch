<launch>
  <!-- The mission manager for one site. sim:=true uses the simulator's map_saver stand-in. -->
  <arg name="site_dir"/>
  <arg name="sim" default="false"/>
  <arg name="map_saver_cmd"
       default="$(eval 'rosrun advanrobot_sim map_saver -f' if arg('sim') else 'rosrun map_server map_saver -f')"/>
  <node pkg="mission_manager" type="mission_manager" name="mission_manager" output="screen" required="true">
    <rosparam command="load" file="$(find mission_manager)/config/mission_manager.yaml"/>
    <param name="site_dir" value="$(arg site_dir)"/>
    <param name="map_saver_cmd" value="$(arg map_saver_cmd)"/>
  </node>
</launch>
