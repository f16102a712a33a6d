# goal_profiler parameters (see README.md for units and meaning).
min_distance_m: 0.5
min_turn_rad: 0.35
dwell_time_s: 3.0
dwell_radius_m: 0.1
simplify_tolerance_m: 0.15
max_spacing_m: 3.0
min_motion_m: 0.2
sample_rate_hz: 5.0
tf_warn_after_s: 2.0
map_frame: map
robot_frame: base_footprint
