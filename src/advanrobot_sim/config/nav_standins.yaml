# Parameters of the navigation stand-ins of advanrobot_sim (simulation only). Top-level keys are the
# node names, so `<rosparam command="load" file="nav_standins.yaml"/>` at the launch file's root sets
# each stand-in's private parameters. Names and meanings follow the real nodes (docs/navigation.md).
map_server:
  frame_id: map

amcl:
  global_frame_id: map
  odom_frame_id: odom
  base_frame_id: base_footprint
  # the field's amcl.yaml values of the parameters both have (a unit test compares them)
  use_map_topic: true          # follow /map, so the mission manager's change_map reaches amcl
  transform_tolerance: 0.3     # [s] future-dating of map->odom
  update_min_d: 0.1            # [m] filter update after this much travel
  update_min_a: 0.2            # [rad] or this much rotation
  resample_interval: 1         # /amcl_pose after every update
  # the stand-in's error model, like real amcl in demo_store's aisles (docs/navigation.md); seed: the simulator's
  noise_scale: 1.0             # 0: perfect estimate (navigation.launch arg amcl_noise_scale)
  ground_truth_topic: /sim/ground_truth

move_base:
  global_frame: map
  robot_base_frame: base_footprint
  controller_frequency: 10.0   # [Hz]
  planner_frequency: 1.0       # [Hz]
  planner_patience: 5.0        # [s]
  oscillation_timeout: 30.0    # [s]
  oscillation_distance: 0.5    # [m]
  conservative_reset_dist: 3.0 # [m]
  obstacle_update_rate: 5.0    # [Hz of sim time] scans used for the obstacle layer
  # costmap: robot_radius and footprint_padding (the inscribed radius, which decides where the planner may go) are
  # the field's (advanrobot_bringup/config/field/costmap_common.yaml; a unit test compares them). The inflation is
  # wider than the field's 0.35 m / 10: the stand-in's pure-pursuit follower cuts corners that DWA does not, and
  # needs plans farther from the racks (docs/navigation.md, differences)
  robot_radius: 0.25           # [m] 50 cm round base
  footprint_padding: 0.02      # [m]
  inflation_radius: 0.55       # [m]
  cost_scaling_factor: 5.0     # [1/m]
  obstacle_range: 2.5          # [m]
  raytrace_range: 3.0          # [m]
  # the global planner: the field's planners.yaml GlobalPlanner values (a unit test compares them)
  GlobalPlanner:
    use_dijkstra: false        # A*
    use_grid_path: true        # the gradient path on A* potentials fails in narrow aisles
    allow_unknown: false
  # local controller
  max_vel_x: 0.3               # [m/s]
  max_rot_vel: 1.0             # [rad/s]
  acc_lim_x: 0.5               # [m/s^2]
  acc_lim_theta: 1.5           # [rad/s^2]
  xy_goal_tolerance: 0.15      # [m]
  yaw_goal_tolerance: 0.15     # [rad]
  latch_xy_goal_tolerance: false

slam_gmapping:
  map_frame: map
  odom_frame: odom
  base_frame: base_footprint
  delta: 0.05                  # [m]
  xmin: -10.0
  ymin: -10.0
  xmax: 10.0
  ymax: 10.0
  map_update_interval: 2.0     # [s]
  linearUpdate: 0.3            # [m]
  angularUpdate: 0.25          # [rad]
  occ_thresh: 0.25
  ground_truth_topic: /sim/ground_truth
