# Site of the simulated world 'store_zones', written by advanrobot_sim.worldgen.
site: store_zones
zones:
- name: zone_a
  qr_payload: ADVANROBOT:store_zones:zone_a
  start: [0.5, -0.6, 1.5708]
  end: [11.5, -0.6, 1.5708]
  marker: [0.5, 0.4, -1.5708]
- name: zone_b
  qr_payload: ADVANROBOT:store_zones:zone_b
  start: [11.5, -0.6, 1.5708]
  end: [23.5, -0.6, 1.5708]
  marker: [11.5, 0.4, -1.5708]
- name: zone_c
  qr_payload: ADVANROBOT:store_zones:zone_c
  start: [23.5, -0.6, 1.5708]
  end: [33.8125, -0.6, 0.0]
  marker: [23.5, 0.4, -1.5708]
