# The ROS operations each role may do through the interface's websocket (/rosbridge). Deny by default: anything
# not listed here is refused with a status error and logged with the user. Reviewed file: every rule is one view
# of the page (src/advanrobot_hri/web/js); grant nothing a view does not use. Format and threat model: the
# package README, "Websocket access control". The node refuses to start when this file is invalid.
#
# Not granted to any role, on purpose (issue 17, finding 1):
#   /cmd_vel (the twist_mux's output), /mission/goal and the mission_manager / recognition action goals (a mission
#   starts only as a task of the task manager, with its history row and requester), /emergency_stop and
#   /mission_manager/site (published by the robot, never by a page), /rfid_driven_nav/set_parameters and
#   /rfid_driven_nav/enable (operation settings: admins use REST PUT /api/settings/operation), /sim/inject_fault.
rules:
  # ---- status every view shows (app.js)
  - {op: subscribe, name: /battery_state, type: sensor_msgs/BatteryState, roles: [operator, admin]}
  - {op: subscribe, name: /emergency_stop, type: std_msgs/Bool, roles: [operator, admin]}
  - {op: subscribe, name: /task_manager/summary, type: std_msgs/String, roles: [operator, admin]}
  - {op: subscribe, name: /mission/feedback, type: advanrobot_msgs/MissionActionFeedback, roles: [operator, admin]}

  # ---- tasks: the one entry point (app.js, task.js). The goal's requested_by is the session's user.
  - op: action
    name: /task_manager
    type: advanrobot_msgs/TaskAction
    roles: [operator]
    why: inventory and recognition views (TaskGoal RECOGNITION = 0, INVENTORY = 1)
    fields:
      type: {enum: [0, 1]}
    requester: requested_by
  - op: action
    name: /task_manager
    type: advanrobot_msgs/TaskAction
    roles: [admin]
    why: those plus administration (MANUAL_INVENTORY = 2, TELEOP = 3, HALT = 4, REBOOT = 5); DIAGNOSE is no view's
    fields:
      type: {enum: [0, 1, 2, 3, 4, 5]}
    requester: requested_by

  # ---- inventory, recognition, manual inventory: zone detection (widgets.js ZoneDetector)
  - {op: call_service, name: /detect_zone, type: advanrobot_msgs/DetectZone, roles: [operator, admin]}

  # ---- inventory and recognition maps (views/inventory.js, views/recognition.js)
  - {op: subscribe, name: /map, type: nav_msgs/OccupancyGrid, roles: [operator, admin]}
  - {op: subscribe, name: /amcl_pose, type: geometry_msgs/PoseWithCovarianceStamped, roles: [operator, admin]}
  # the robot in the mapping's frame from tf, while gmapping maps (views/recognition.js; mission_manager publishes it)
  - {op: subscribe, name: /mission_manager/robot_pose, type: geometry_msgs/PoseStamped, roles: [operator, admin]}
  - {op: subscribe, name: /goal_profiler/waypoints, type: nav_msgs/Path, roles: [operator, admin]}
  - op: subscribe
    name: /recognition/feedback
    type: advanrobot_msgs/RecognitionActionFeedback
    roles: [operator, admin]

  # ---- the control pad (widgets.js ControlPad: recognition for operators, manual inventory and teleoperation for
  # admins). The twist_mux's teleop input, never /cmd_vel. Bounds: the field base's limits (bringup
  # config/field/planners.yaml max_vel_x 0.3 m/s, max_vel_theta 1.0 rad/s); a differential base: no y, no roll
  # or pitch. The pad sends at most 0.3 m/s and 0.8 rad/s.
  - op: publish
    name: /teleop/cmd_vel
    type: geometry_msgs/Twist
    roles: [operator, admin]
    fields:
      linear.x: {min: -0.3, max: 0.3}
      linear.y: {min: 0, max: 0}
      linear.z: {min: 0, max: 0}
      angular.x: {min: 0, max: 0}
      angular.y: {min: 0, max: 0}
      angular.z: {min: -1.0, max: 1.0}

  # ---- administration only: the live camera of manual inventory and teleoperation (views/admin.js)
  - {op: subscribe, name: /camera/color/image_raw, type: sensor_msgs/Image, roles: [admin]}
