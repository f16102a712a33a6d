# goal_dispatcher parameters (see README.md for units and meaning).
timeout_factor: 2.0
average_speed_mps: 0.3
timeout_margin_s: 10.0
passed_radius_m: 0.3
passed_yaw_tolerance_rad: 1.5707963
duplicate_tolerance_m: 0.05
duplicate_yaw_tolerance_rad: 0.1
pose_check_rate_hz: 5.0
move_base_wait_s: 10.0
move_base_action: move_base
map_frame: map
robot_frame: base_footprint
transform_timeout_s: 1.0
