"""Import-only stand-in for PyKDL (a C++ extension built for Debian's Python 3.11), used by `make test-py38` alone.

tf2_geometry_msgs imports it; our nodes import tf2_geometry_msgs only to register its message types with tf2.
"""


class _Unavailable:
    def __init__(self, *args, **kwargs):
        raise RuntimeError("PyKDL is a stub in the Python 3.8 import layer (tests/py38/stubs): KDL cannot run here")


class Frame(_Unavailable):
    pass


class Rotation(_Unavailable):
    pass


class Vector(_Unavailable):
    pass
