"""Zones, QR zone detection, map and waypoint serving, zone skipping (thesis section 4.3.3)."""
