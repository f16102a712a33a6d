cmake_minimum_required(VERSION 3.0.2)
project(advanrobot_bringup)

find_package(catkin REQUIRED)
catkin_python_setup()
catkin_package()

install(DIRECTORY config launch rviz urdf DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
