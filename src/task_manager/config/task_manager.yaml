# Defaults of the task manager (see README.md for every parameter).
low_battery_fraction: 0.2
sim: false
allow_power_commands: false
halt_cmd: "sudo systemctl poweroff"
reboot_cmd: "sudo systemctl reboot"
bag_cmd: "rosrun rosbag record"   # the recorder binary itself (the rosbag wrapper exits before the bag is closed)
timezone: "UTC"
server_timeout_s: 10.0
status_period_s: 1.0
schedule: []          # e.g. [{weekday: monday, time: "07:30", start_zone: zone_1, zones: [zone_1, zone_3]}]
