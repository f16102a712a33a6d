"""Offline location of RFID-tagged items from recorded bags (thesis chapter 6).

Two approaches: clustering of identification streams with reference tags (§6.2, `clustering`) and recursive
Bayesian estimation with a learned detection model (§6.3, `bayes`). Bags are read with `rosbags`; nothing here
imports rospy or a catkin-generated module, so the package works without a ROS install.
"""

__version__ = "0.1.0"
