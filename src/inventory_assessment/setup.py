# Generated distutils setup for catkin: installs the inventory_assessment Python module.
from catkin_pkg.python_setup import generate_distutils_setup
from setuptools import setup

setup(**generate_distutils_setup(packages=["inventory_assessment"], package_dir={"": "src"}))
