# The one arbiter of /cmd_vel (issue 16). Loaded into the mux node's private namespace by robot.launch
# (sim:=false: the stock twist_mux package; sim:=true, through advanrobot_sim's sim.launch: its stand-in).
# Same format and meaning for both (ros-teleop/twist_mux noetic-devel):
# - topics: Twist inputs. A message is forwarded unchanged when its topic is the highest-priority one that is
#   neither expired (older than timeout [s]; 0.0: never) nor below the lock priority; equal priorities: the
#   first listed wins. Nothing is published when a source stops or a lock engages: the base's own command
#   timeout stops it (the simulator's ~cmd_vel_timeout, 0.5 s; a field base driver must have one too).
# - locks: Bool inputs. Engaged while the last message was true, or while expired if timeout > 0; an engaged
#   lock blocks every topic whose priority is strictly lower than its own.
# Write timeouts as floats (0.5, 0.0) and priorities as ints in [0, 255]: the stock node aborts on an int
# timeout, and the stand-in refuses it.
topics:
  - name: navigation        # move_base (real or stand-in), its cmd_vel remapped; controller_frequency 10 Hz
    topic: /nav/cmd_vel
    timeout: 0.5
    priority: 10
  - name: rfid_twist        # rfid_driven_nav's twist, control_rate_hz 10 Hz while in TWIST
    topic: /rfid_nav/cmd_vel
    timeout: 0.5
    priority: 50
  - name: teleop            # the web interface's control pad (5 Hz while held), the scripted operators
    topic: /teleop/cmd_vel
    timeout: 0.5
    priority: 100
locks:
  - name: e_stop            # the robot's emergency stop: true while pressed. timeout 0.0, because no
    topic: /emergency_stop  # heartbeat is specified for it (with a timeout > 0, a silent e-stop locks for good)
    timeout: 0.0
    priority: 255
