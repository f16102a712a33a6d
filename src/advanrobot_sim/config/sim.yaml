# Defaults of the simulator node (private parameters of `simulator`; every one is in the README).
# sim.launch loads this file, then the launch arguments override world, rtf and seed.
step: 0.05                  # fixed step [s of sim time]
cmd_vel_timeout: 0.5        # the base stops when /cmd_vel is older than this [s]
laser_rate: 40.0            # /scan rate [Hz of sim time]; Hokuyo UST-10LX: 40 Hz
laser_noise: 0.01           # range noise, standard deviation [m]
laser_range_max: 10.0       # [m]
camera_rate: 2.0            # /camera/color/image_raw rate [Hz of sim time]; 0 disables the camera
camera_width: 640           # [px]
camera_height: 480          # [px]
camera_noise: 4.0           # sensor noise, standard deviation [grey levels]
camera_range_max: 2.5       # farthest a zone marker is rendered [m]
marker_size: 0.45           # side of a printed zone QR card [m]
battery_capacity: 35.0      # [Ah]
battery_initial: 1.0        # charge at start, 0-1
battery_idle_power: 70.0    # power drawn at rest [W]
odom_noise_linear: 0.005    # odometry drift: std of distance per metre travelled [m/m]
odom_noise_angular: 0.01    # std of rotation per radian turned [rad/rad]
odom_noise_angular_per_m: 0.002  # std of rotation per metre travelled [rad/m]
diagnostic_period: 1.0      # /diagnostics period [s of sim time]
rfid: {}                    # RFID model parameters, passed to RfidConfig.from_dict (docs/rfid_model.md)
