# move_base (real, field robot). Why each value: see the comment beside it.
controller_frequency: 10.0      # [Hz] enough for 0.3 m/s in 0.7 m aisles; higher loads the on-board PC
planner_frequency: 1.0          # [Hz] re-plan once a second: shops change (trolleys, people)
planner_patience: 5.0           # [s] give up planning quickly: the goal dispatcher skips the waypoint
controller_patience: 10.0       # [s]
oscillation_timeout: 30.0       # [s] a twist (RFID-driven) is not an oscillation: it happens with no goal
oscillation_distance: 0.5       # [m]
shutdown_costmaps: false
recovery_behavior_enabled: true
clearing_rotation_allowed: false  # no spinning in a 0.7 m aisle next to shelves
conservative_reset_dist: 1.0    # [m]
