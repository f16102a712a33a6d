"""Test harness: a private ROS master per test session, node processes, a /clock helper.

Used through the pytest plugin `tests.harness.plugin` (enabled in pytest.ini); the classes
here have no pytest dependency so benchmarks and scripts can use them too.
"""
