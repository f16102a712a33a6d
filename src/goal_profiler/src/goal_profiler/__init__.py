"""Records inventory waypoints during a recognition run (thesis section 4.3.1)."""
