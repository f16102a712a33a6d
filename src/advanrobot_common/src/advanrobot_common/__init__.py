"""Rospy-free helpers shared by the advanrobot packages (see the package README)."""
