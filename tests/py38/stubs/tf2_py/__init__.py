"""Import-only stand-in for tf2_py, used by `make test-py38` alone.

Debian's tf2_py is a C++ extension built for Debian's Python 3.11, so Python 3.8 cannot load it. tf2_ros (pure Python)
imports these names at import time; the 3.8 layer only imports the node modules, it never runs tf. Anything that
would use tf here fails loudly instead of computing something.
"""


class TransformException(Exception):
    pass


class ConnectivityException(TransformException):
    pass


class LookupException(TransformException):
    pass


class ExtrapolationException(TransformException):
    pass


class InvalidArgumentException(TransformException):
    pass


class TimeoutException(TransformException):
    pass


class BufferCore:
    def __init__(self, *args, **kwargs):
        raise RuntimeError("tf2_py is a stub in the Python 3.8 import layer (tests/py38/stubs): tf cannot run here")
