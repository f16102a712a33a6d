# Generated distutils setup for catkin: installs the rfid_driven_nav Python module.
from catkin_pkg.python_setup import generate_distutils_setup
from setuptools import setup

setup(**generate_distutils_setup(packages=["rfid_driven_nav"], package_dir={"": "src"}))
