# A zone of a site (thesis section 4.3.3): zones are linked, the end of one is the start of the next.
string name                   # zone name, unique in its site, e.g. "jeans"
string qr_payload             # payload of the QR code that marks the zone start
geometry_msgs/Pose start_pose # robot pose at the start marker, map frame of this zone [m, quaternion]
geometry_msgs/Pose end_pose   # robot pose at the end marker (start of the next zone) [m, quaternion]
string map_file               # path of the zone's map_server YAML file; empty until mapped
string waypoints_file         # path of the zone's waypoints.yaml; empty until mapped
bool mapped                   # true once a recognition run saved map and waypoints
time mapped_at                # when the zone was last mapped [s]; zero if never
