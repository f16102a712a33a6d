# Zone 1 of demo_store as a recognition would record it: two waypoints along the first aisle (map frame).
zone: zone_1
frame_id: map
recorded_at: "2026-12-13T20:00:00Z"
waypoints:
- {x: 2.4, y: 1.1, yaw: 0.0}
- {x: 3.6, y: 1.1, yaw: 0.0}
