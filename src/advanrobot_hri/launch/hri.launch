<launch>
  <!-- The web interface's server (thesis 4.4): the page, login, REST reports/settings and a rosbridge v2 subset at
       ws://<bind_address>:<port>/rosbridge. With sim:=false the stock rosbridge_server is expected next to it (the
       bringup starts it); this server is then still the one that serves the page, the REST API and logins. -->
  <arg name="sim" default="true"/>
  <arg name="bind_address" default="127.0.0.1" doc="0.0.0.0 to serve the robot's Wi-Fi"/>
  <arg name="port" default="8080"/>
  <arg name="users_file" default="" doc="create with: python -m advanrobot_hri.users add NAME --role admin --file FILE;
       empty: ~/.ros/advanrobot/hri_users.yaml, or hri_demo_users.yaml (demo users written when missing) with sim"/>
  <arg name="db_path" default="$(env HOME)/.ros/advanrobot/tasks.sqlite" doc="task_manager's database"/>
  <arg name="settings_file" default="$(env HOME)/.ros/advanrobot/hri_settings.yaml"/>
  <arg name="session_ttl_s" default="3600"/>

  <node pkg="advanrobot_hri" type="hri_server" name="hri_server" output="screen">
    <param name="bind_address" value="$(arg bind_address)"/>
    <param name="port" value="$(arg port)"/>
    <param name="users_file" value="$(arg users_file)"/>
    <param name="create_demo_users" value="$(arg sim)"/>
    <param name="db_path" value="$(arg db_path)"/>
    <param name="settings_file" value="$(arg settings_file)"/>
    <param name="session_ttl_s" value="$(arg session_ttl_s)" type="double"/>
  </node>
</launch>
