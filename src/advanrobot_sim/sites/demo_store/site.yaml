# Site of the simulated world 'demo_store', written by advanrobot_sim.worldgen.
site: demo_store
zones:
- name: zone_1
  qr_payload: ADVANROBOT:demo_store:zone_1
  start: [0.6, 1.1, 0.0]
  end: [8.1, 2.7, 3.1416]
  marker: [1.6, 1.1, -3.1416]
- name: zone_2
  qr_payload: ADVANROBOT:demo_store:zone_2
  start: [8.1, 2.7, 3.1416]
  end: [0.6, 4.3, 0.0]
  marker: [7.1, 2.7, 0.0]
- name: zone_3
  qr_payload: ADVANROBOT:demo_store:zone_3
  start: [0.6, 4.3, 0.0]
  end: [8.1, 4.3, 0.0]
  marker: [1.6, 4.3, -3.1416]
