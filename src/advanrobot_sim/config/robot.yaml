# The simulated robot: a model of the reference robot of thesis §4.2 (50 cm round differential base,
# Hokuyo UST-10LX-like laser, a camera on top, 12 RFID antennas in two columns of six up to 2.5 m,
# three readers with four ports each). Frames follow REP 105; poses are parent -> child,
# xyz [m] and rpy [rad]. An antenna's boresight is the +x axis of its frame.
# The field robot's URDF (advanrobot_bringup) must agree with these numbers.
base:
  radius: 0.25             # footprint radius [m]
  max_linear_speed: 0.5    # [m/s]
  max_angular_speed: 1.0   # [rad/s]
  max_linear_accel: 0.5    # [m/s^2]
  max_angular_accel: 1.5   # [rad/s^2]
frames:
  - {frame: base_link,   parent: base_footprint, xyz: [0.0, 0.0, 0.05], rpy: [0, 0, 0]}
  - {frame: laser_link,  parent: base_link,      xyz: [0.18, 0.0, 0.20], rpy: [0, 0, 0]}
  - {frame: camera_link, parent: base_link,      xyz: [0.10, 0.0, 2.55], rpy: [0, 0, 0]}
  # optical frame of the colour camera (z forward, x right, y down): the frame of /camera/color/*
  - {frame: camera_color_optical_frame, parent: camera_link, xyz: [0.0, 0.0, 0.0], rpy: [-1.5707963, 0, -1.5707963]}
readers:
  # reader name -> ports; each port: antenna frame, side (left looks +y, right looks -y), height [m]
  reader_1:
    - {port: 1, frame: antenna_1_1, side: left,  height: 0.30}
    - {port: 2, frame: antenna_1_2, side: left,  height: 0.72}
    - {port: 3, frame: antenna_1_3, side: left,  height: 1.14}
    - {port: 4, frame: antenna_1_4, side: left,  height: 1.56}
  reader_2:
    - {port: 1, frame: antenna_2_1, side: left,  height: 1.98}
    - {port: 2, frame: antenna_2_2, side: left,  height: 2.40}
    - {port: 3, frame: antenna_2_3, side: right, height: 0.30}
    - {port: 4, frame: antenna_2_4, side: right, height: 0.72}
  reader_3:
    - {port: 1, frame: antenna_3_1, side: right, height: 1.14}
    - {port: 2, frame: antenna_3_2, side: right, height: 1.56}
    - {port: 3, frame: antenna_3_3, side: right, height: 1.98}
    - {port: 4, frame: antenna_3_4, side: right, height: 2.40}
antenna_offset: 0.22       # lateral offset of an antenna face from the base centre [m]
