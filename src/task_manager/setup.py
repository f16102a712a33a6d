# Generated distutils setup for catkin: installs the task_manager Python module.
from catkin_pkg.python_setup import generate_distutils_setup
from setuptools import setup

setup(**generate_distutils_setup(packages=["task_manager"], package_dir={"": "src"}))
