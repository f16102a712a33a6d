local_costmap:
  global_frame: odom
  robot_base_frame: base_footprint
  update_frequency: 5.0         # [Hz]
  publish_frequency: 2.0        # [Hz]
  rolling_window: true
  width: 4                      # [m], an int (Costmap2D.cfg): aisles are short-sighted; a small window keeps the CPU free
  height: 4
  resolution: 0.05              # [m]
  plugins:
    - {name: obstacle_layer, type: "costmap_2d::ObstacleLayer"}
    - {name: inflation_layer, type: "costmap_2d::InflationLayer"}
