"""HriNode.setup refuses to serve a non-loopback address while an account keeps a demo password (the README prints
them): the demo accounts exist only in the demo. No socket is ever made here: socket.socket is replaced by one that
records what would have been bound, so a regression cannot open a port on the machine's interfaces."""
import pytest

from advanrobot_hri import node, users
from advanrobot_hri.config import HriConfig


class _NoSocket:
    bound: "list"   # the addresses binds were asked for, set per test by the fixture

    def __init__(self, *args, **kwargs):
        pass

    def setsockopt(self, *args):
        pass

    def settimeout(self, *args):
        pass

    def bind(self, address):
        _NoSocket.bound.append(address)
        raise OSError("this test binds nothing")

    def close(self):
        pass


@pytest.fixture
def no_socket(monkeypatch):
    _NoSocket.bound = []
    monkeypatch.setattr(node, "_server_socket", _NoSocket)  # only the server's socket, not the process's
    return _NoSocket


def _config(tmp_path, bind_address, users_file):
    return HriConfig.from_mapping({"bind_address": bind_address, "port": 8080, "users_file": str(users_file),
                                   "db_path": str(tmp_path / "tasks.sqlite"),
                                   "settings_file": str(tmp_path / "settings.yaml")})


@pytest.mark.parametrize("bind_address", ["0.0.0.0", "::", "192.168.1.20"])
def test_demo_passwords_are_refused_on_a_network_address(tmp_path, no_socket, bind_address, caplog):
    demo = users.write_demo_users(str(tmp_path / "users.yaml"))
    assert node.HriNode(_config(tmp_path, bind_address, demo)).setup() is False
    assert no_socket.bound == []   # refused before any bind


def test_a_changed_password_leaves_only_the_demo_operator_refused(tmp_path, no_socket, monkeypatch):
    demo = users.write_demo_users(str(tmp_path / "users.yaml"))
    users.add_user(demo, "admin", "admin", "a-real-secret")
    assert users.demo_password_users(users.UserStore.load(demo)) == ["operator"]
    assert node.HriNode(_config(tmp_path, "0.0.0.0", demo)).setup() is False
    assert no_socket.bound == []
    users.add_user(demo, "operator", "operator", "another-secret")
    assert node.HriNode(_config(tmp_path, "0.0.0.0", demo)).setup() is False   # the fake socket refuses the bind
    assert no_socket.bound == [("0.0.0.0", 8080)]   # it got as far as listening


def test_demo_users_on_loopback_are_the_demo(tmp_path, no_socket):
    demo = users.write_demo_users(str(tmp_path / "users.yaml"))
    assert node.HriNode(_config(tmp_path, "127.0.0.1", demo)).setup() is False   # the fake socket's refusal
    assert no_socket.bound == [("127.0.0.1", 8080)]
