# Generated distutils setup for catkin: installs the inventory_assessment Python module. The command
# itself is scripts/inventory-assessment, installed by CMakeLists.txt (rosrun); catkin's devel space does
# not support setuptools entry_points, so there is no console_scripts entry here.
from catkin_pkg.python_setup import generate_distutils_setup
from setuptools import setup

setup(**generate_distutils_setup(packages=["inventory_assessment"], package_dir={"": "src"}))
