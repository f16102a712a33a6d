# Generated distutils setup for catkin: installs the rfid_location Python module.
from catkin_pkg.python_setup import generate_distutils_setup
from setuptools import setup

setup(**generate_distutils_setup(packages=["rfid_location"], package_dir={"": "src"}))
