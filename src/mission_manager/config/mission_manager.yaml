# Defaults of the mission manager (see README.md for every parameter); site_dir is given by the launch file.
map_saver_cmd: "rosrun map_server map_saver -f"   # on a robot; the sim bringup passes the stand-in's command
map_saver_timeout_s: 60.0
max_offset_fraction: 0.2
settle_s: 1.0
cross_timeout_s: 300.0
goto_end_after_dispatch: true
remap_skip_fraction: 0.3
remap_scan_fraction: 0.25
layout_tolerance_m: 0.3
layout_scan_period_s: 1.0
recognition_poll_s: 0.5
server_timeout_s: 10.0
initial_pose_std_xy_m: 0.1
initial_pose_std_yaw_rad: 0.1
image_max_age_s: 2.0
tuning_miss_tolerance: 0.001   # zones with tune_thresholds: true (README "Per-zone tuning")
tuning_history: 12
tuning_confidence_z: 1.28
tuning_max_trials: 3
