GlobalPlanner:
  use_dijkstra: false           # A* (thesis 4.3.1)
  use_grid_path: true           # the gradient path on A* potentials fails in these aisles (issue 21)
  allow_unknown: false
DWAPlannerROS:
  # Tuned for 0.7 m aisles: slow, smooth, and able to turn in place.
  max_vel_x: 0.3                # [m/s] cruise speed of the inventory (Table 5.4 configuration A)
  min_vel_x: 0.0
  max_vel_y: 0.0
  min_vel_y: 0.0
  max_vel_trans: 0.3
  min_vel_trans: 0.05
  max_vel_theta: 1.0            # [rad/s]
  min_vel_theta: 0.2
  acc_lim_x: 0.5                # [m/s^2]
  acc_lim_theta: 1.5            # [rad/s^2]
  xy_goal_tolerance: 0.15       # [m] waypoints are coverage points, not docking targets
  yaw_goal_tolerance: 0.3       # [rad]
  sim_time: 1.5                 # [s] short horizon: long ones clip shelf corners in narrow aisles
  vx_samples: 10
  vth_samples: 20
  path_distance_bias: 32.0      # stay on the global path down the aisle centre
  goal_distance_bias: 20.0
  occdist_scale: 0.05           # low: shelves are always near in an aisle
  forward_point_distance: 0.2
  oscillation_reset_dist: 0.05
