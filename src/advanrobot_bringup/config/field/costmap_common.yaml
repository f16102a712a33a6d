# Shared by the global and local costmaps (namespaces set in move_base.launch).
robot_radius: 0.25              # [m] 50 cm round base (thesis 4.2.2)
footprint_padding: 0.02         # [m]
transform_tolerance: 0.3        # [s] amcl publishes map->odom future-dated by about this much
obstacle_layer:
  observation_sources: laser
  laser: {sensor_frame: laser_link, data_type: LaserScan, topic: /scan, marking: true, clearing: true,
          obstacle_range: 2.5, raytrace_range: 3.0,   # [m] UST-10LX is good to 10 m; near obstacles matter
          inf_is_valid: true}   # the laser reports +inf for no return (REP 117): such beams must clear too
inflation_layer:
  inflation_radius: 0.35        # [m] small: a 0.7 m aisle leaves only 0.1 m each side of the base
  cost_scaling_factor: 10.0     # [1/m] cost falls fast so the planner still enters narrow aisles
