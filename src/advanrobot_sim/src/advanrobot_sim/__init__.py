"""Simulated worlds, base, laser, camera, battery and RFID readers, and stand-ins for map_server, amcl,
move_base and gmapping.
"""
