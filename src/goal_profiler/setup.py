# Generated distutils setup for catkin: installs the goal_profiler Python module.
from catkin_pkg.python_setup import generate_distutils_setup
from setuptools import setup

setup(**generate_distutils_setup(packages=["goal_profiler"], package_dir={"": "src"}))
