<launch>
  <!-- The web interface's server (thesis 4.4): the page, login, REST reports/settings and a rosbridge v2 subset at
       ws://<bind_address>:<port>/rosbridge, the robot's only websocket (no stock rosbridge_server). Demo accounts
       only with sim:=true; on a robot, set the admin password once: rosrun advanrobot_hri set_password admin -->
  <arg name="sim" default="false" doc="true: demo/simulation, writes the demo users when the users file is missing"/>
  <arg name="bind_address" default="127.0.0.1" doc="0.0.0.0 to serve the robot's Wi-Fi"/>
  <arg name="port" default="8080"/>
  <arg name="users_file" default="" doc="create with: python -m advanrobot_hri.users add NAME --role admin --file FILE;
       empty: ~/.ros/advanrobot/hri_users.yaml, or hri_demo_users.yaml (demo users written when missing) with sim"/>
  <arg name="db_path" default="$(env HOME)/.ros/advanrobot/tasks.sqlite" doc="task_manager's database"/>
  <arg name="settings_file" default="$(env HOME)/.ros/advanrobot/hri_settings.yaml"/>
  <arg name="session_ttl_s" default="3600"/>
  <arg name="allowed_origins" default="" doc="origins of the page, separated by spaces, e.g. http://192.168.1.20:8080;
       empty: what bind_address:port serves (see the README's threat model)"/>
  <arg name="trusted_proxies" default="" doc="addresses of a reverse proxy whose X-Forwarded-For is believed"/>
  <arg name="tls_self_signed" default="false" doc="HTTPS with a self-signed certificate made at first start"/>
  <arg name="tls_cert_file" default="" doc="PEM certificate for HTTPS (with tls_key_file)"/>
  <arg name="tls_key_file" default=""/>

  <node pkg="advanrobot_hri" type="hri_server" name="hri_server" output="screen">
    <param name="bind_address" value="$(arg bind_address)"/>
    <param name="port" value="$(arg port)"/>
    <param name="users_file" value="$(arg users_file)"/>
    <param name="create_demo_users" value="$(arg sim)"/>
    <param name="db_path" value="$(arg db_path)"/>
    <param name="settings_file" value="$(arg settings_file)"/>
    <param name="session_ttl_s" value="$(arg session_ttl_s)" type="double"/>
    <param name="allowed_origins" value="$(arg allowed_origins)" type="str"/>
    <param name="trusted_proxies" value="$(arg trusted_proxies)" type="str"/>
    <param name="tls_self_signed" value="$(arg tls_self_signed)" type="bool"/>
    <param name="tls_cert_file" value="$(arg tls_cert_file)" type="str"/>
    <param name="tls_key_file" value="$(arg tls_key_file)" type="str"/>
  </node>
</launch>
