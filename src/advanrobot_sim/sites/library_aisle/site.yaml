# Site of the simulated world 'library_aisle', written by advanrobot_sim.worldgen.
site: library_aisle
zones:
- name: aisle
  qr_payload: ADVANROBOT:library_aisle:aisle
  start: [-0.8, 0.0, 0.0]
  end: [5.8, 0.0, 0.0]
  marker: [0.2, 0.0, -3.1416]
