# Defaults of rfid_driven_nav (configuration C of thesis Table 5.3). Every parameter is documented,
# with its unit, in the package README; a unit test keeps these equal to NavConfig's defaults.
enabled: true                    # false = configuration A: state DISABLED, navigation never interrupted
twist_enabled: true              # false = configuration B: stop without twisting
th_twist: 1.0                    # R >= th_twist enters TWIST [items/s]
th_journey: 0.0                  # R <= th_journey returns to JOURNEY; must be < th_twist [items/s]
window_s: 1.0                    # T, width of the window of new identifications [s]
start_in_twist: true             # Algorithm 2 line 1: start each inventory in TWIST
start_active: false              # false: idle at start (never moves the base) until ~activate true (mission manager)
threshold_mode: fixed            # fixed: th_twist / th_journey as set; auto: per zone from rho * v (README)
auto_twist_fraction: 0.1         # auto: th_twist = this * rho [new ids/m] * v [m/s]
auto_journey_ratio: 0.2          # auto: th_journey = this * th_twist; 0 <= ratio < 1
auto_horizon_m: 1.0              # auto: rho and v over the last this many metres travelled [m]
auto_min_th_twist: 1.0           # auto: lower clamp of th_twist [items/s]
auto_max_th_twist: 64.0          # auto: upper clamp of th_twist [items/s]
auto_deadband_m: 0.02            # auto: position steps below this are jitter, not travel [m]
auto_max_step_m: 0.5             # auto: a larger step is a relocalisation jump, not travel [m]
max_twist_s: 30.0                # longest stop per TWIST, then the journey resumes [s]
cooldown_s: 10.0                 # after a forced resume TWIST is held off this long at most [s]
watchdog_s: 5.0                  # no reads at all for this long: warn, never stay stopped [s]
max_stamp_ahead_s: 2.0           # read stamps later than the clock + this are clamped [s]
twist_amplitude_rad: 0.35        # yaw swing either side of the heading at the stop [rad]
twist_angular_speed_rad_s: 0.3   # angular speed while twisting [rad/s]; period = 4 A / w
control_rate_hz: 10.0            # twist commands and safeguards [Hz]
state_rate_hz: 2.0               # steady /rfid_nav/state rate, besides every change [Hz]
pose_rate_hz: 5.0                # tf lookups map -> base_footprint [Hz]
map_frame: map
base_frame: base_footprint
store_dir: ""                    # "" = $ROS_HOME/rfid_driven_nav
store_flush_s: 1.0               # count / best-RSSI updates written at least this often [s]
task_id: 0                       # written in the store's rows
zone: ""                         # written in the store's rows; re-read at ~reset and ~enable
