# Generated distutils setup for catkin: installs the advanrobot_common Python module.
from catkin_pkg.python_setup import generate_distutils_setup
from setuptools import setup

setup(**generate_distutils_setup(packages=["advanrobot_common"], package_dir={"": "src"}))
