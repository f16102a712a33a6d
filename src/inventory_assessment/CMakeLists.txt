cmake_minimum_required(VERSION 3.0.2)
project(inventory_assessment)

find_package(catkin REQUIRED)
catkin_python_setup()
catkin_package()

catkin_install_python(PROGRAMS
  scripts/inventory-assessment
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
