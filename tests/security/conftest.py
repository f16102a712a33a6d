"""The intruder suite's server: the real hri_server node (rosrun, tests/integration/hri's HriServer) on a private
master, 127.0.0.1 only, demo users, low login limits so a storm is short. One server per module."""
import contextlib

import pytest

from tests.integration.hri.conftest import HriServer


@pytest.fixture(scope="module")
def node(request, ros_client, ros_master, tmp_path_factory):
    procs = []

    def spawn(argv, name=None):
        procs.append(ros_master.spawn(argv, name=name))
        return procs[-1]

    try:
        yield HriServer(spawn, tmp_path_factory.mktemp("hri_security"), login_max_failures=3,
                        login_peer_max_failures=6, max_incoming_bytes=65536,
                        **getattr(request.module, "HRI_PARAMS", {}))
    finally:
        for proc in procs:
            proc.stop()
        with contextlib.suppress(KeyError):
            ros_client.delete_param("/hri_server")
