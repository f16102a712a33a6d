"""Actionlib state machine for user tasks, battery watch, history and schedule (thesis section 4.3.4)."""
