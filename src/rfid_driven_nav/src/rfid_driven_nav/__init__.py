"""Twist/Journey navigation control from the rate of new RFID identifications (thesis Algorithm 2,
section 4.3.2) and the live inventory.
"""
