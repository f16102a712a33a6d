"""Inventory accuracy baselines and figures of merit (thesis section 5.1)."""
