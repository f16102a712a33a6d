# amcl (real, field robot). Why each value: the bringup README's table "Field parameters".
use_map_topic: true             # follow /map: the mission manager's per-zone change_map must reach amcl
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
# diff-corrected (Probabilistic Robotics' sample_motion_odometry): variances per unit of motion; 0.2 is the
# old model's default and much too large for it (amcl docs). sqrt(alpha) = std per unit, a few times the base's
odom_alpha1: 0.005              # rotation from rotation: 0.07 rad/rad (sim odometry: 0.01 rad/rad)
odom_alpha2: 0.002              # rotation from translation: 0.045 rad/m (sim: 0.002 rad/m)
odom_alpha3: 0.005              # translation from translation: 0.07 m/m (sim: 0.005 m/m)
odom_alpha4: 0.002              # translation from rotation: 0.045 m/rad
