cmake_minimum_required(VERSION 3.0.2)
project(advanrobot_sim)
# sim.launch loads advanrobot_bringup's config/twist_mux.yaml by default (one file for the stand-in and the stock
# twist_mux); an exec_depend on advanrobot_bringup would be a cycle (bringup runs the simulator)
#catkin_lint: ignore launch_depend

find_package(catkin REQUIRED)
catkin_python_setup()
catkin_package()

catkin_install_python(PROGRAMS
  nodes/amcl
  nodes/map_saver
  nodes/map_server
  nodes/map_truth
  nodes/move_base
  nodes/simulator
  nodes/slam_gmapping
  nodes/twist_mux
  nodes/world_to_map
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

install(DIRECTORY config launch maps sites worlds
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  add_rostest(test/sim_reads.test)
endif()
