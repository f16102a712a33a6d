"""Feeds inventory waypoints to move_base with timeouts, skips and passed-waypoint flags (thesis section 4.3.1)."""
