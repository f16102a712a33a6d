cmake_minimum_required(VERSION 3.0.2)
project(rfid_driven_nav)

find_package(catkin REQUIRED)
catkin_python_setup()
catkin_package()

# cfg/RfidNav.cfg is not run through generate_dynamic_reconfigure_options(): Debian 12 ships the
# dynamic_reconfigure Python server but not its CMake macros, so the node builds the same description at
# run time (src/rfid_driven_nav/reconfigure.py). See the README, "dynamic_reconfigure".

catkin_install_python(PROGRAMS nodes/${PROJECT_NAME}
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

install(DIRECTORY cfg config launch
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  add_rostest(test/control.test)
endif()
