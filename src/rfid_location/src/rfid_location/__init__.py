"""Offline item location from bags: clustering of identification streams (section 6.2) and recursive
Bayesian estimation (section 6.3).
"""
