# amcl (real, field robot).
odom_model_type: diff-corrected
odom_frame_id: odom
base_frame_id: base_footprint
global_frame_id: map
transform_tolerance: 0.3        # [s]
min_particles: 200
max_particles: 3000             # long repetitive aisles are ambiguous: keep enough particles
laser_model_type: likelihood_field
laser_max_beams: 60
laser_max_range: 10.0           # [m] UST-10LX
update_min_d: 0.1               # [m] update often: aisles offer few features
update_min_a: 0.2               # [rad]
resample_interval: 1
recovery_alpha_slow: 0.001
recovery_alpha_fast: 0.1
odom_alpha1: 0.2
odom_alpha2: 0.2
odom_alpha3: 0.2
odom_alpha4: 0.2
