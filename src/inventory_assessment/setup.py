"""Two ways to install one package (as src/rfid_location/setup.py).

Under catkin (catkin_make interrogates this file through interrogate_setup_dot_py.py, and its install step sets
CATKIN_BINARY_DIR) the metadata comes from package.xml through catkin_pkg, as in every package of the workspace;
the command is then scripts/inventory-assessment, installed by CMakeLists.txt (catkin's devel space does not
support setuptools entry_points). Anywhere else (`pip install src/inventory_assessment`) pyproject.toml drives a
plain setuptools build with an `inventory-assessment` console script, so neither ROS nor catkin_pkg is needed.
"""
import os
import sys

from setuptools import setup

_MAIN_FILE = getattr(sys.modules.get("__main__"), "__file__", "") or ""
_UNDER_CATKIN = (bool(os.environ.get("CATKIN_BINARY_DIR"))
                 or "interrogate_setup_dot_py" in os.path.basename(sys.argv[0] if sys.argv else "")
                 or "interrogate_setup_dot_py" in os.path.basename(_MAIN_FILE))

if _UNDER_CATKIN:
    from catkin_pkg.python_setup import generate_distutils_setup

    setup(**generate_distutils_setup(packages=["inventory_assessment"], package_dir={"": "src"}))
else:
    setup()
