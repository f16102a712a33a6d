"""Launch files, parameters, URDF/xacro and rviz configuration of the reference robot, for the field
(sim:=false) and the simulator (sim:=true).
"""
