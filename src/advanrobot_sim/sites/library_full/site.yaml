# Site of the simulated world 'library_full', written by advanrobot_sim.worldgen.
site: library_full
zones:
- name: library
  qr_payload: ADVANROBOT:library_full:library
  start: [-0.8, 1.2, 0.0]
  end: [5.3, 6.375, 0.0]
  marker: [0.2, 1.2, -3.1416]
