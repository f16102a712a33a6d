# gmapping (real, field robot) for recognition runs.
base_frame: base_footprint
odom_frame: odom
map_frame: map
map_update_interval: 2.0        # [s] the operator watches the map grow on the phone
maxUrange: 9.5                  # [m] just under the UST-10LX's 10 m
delta: 0.05                     # [m] map resolution, as the navigation uses
linearUpdate: 0.3               # [m]
angularUpdate: 0.25             # [rad]
particles: 40
xmin: -20.0
ymin: -20.0
xmax: 20.0
ymax: 20.0
