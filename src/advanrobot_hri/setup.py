# Generated distutils setup for catkin: installs the advanrobot_hri Python module.
from catkin_pkg.python_setup import generate_distutils_setup
from setuptools import setup

setup(**generate_distutils_setup(packages=["advanrobot_hri"], package_dir={"": "src"}))
