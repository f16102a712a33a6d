import io
import os
import stat

import pytest

from advanrobot_hri import users


def test_hash_is_salted_and_verifies():
    a, b = users.hash_password("secret-1"), users.hash_password("secret-1")
    assert a != b and a.startswith("scrypt$16384$8$1$")
    assert users.verify_password("secret-1", a)
    assert not users.verify_password("secret-2", a)
    assert not users.verify_password("secret-1", "garbage")
    assert not users.verify_password("secret-1", "scrypt$x$y$z$a$b")


def test_demo_users_authenticate_with_their_roles(tmp_path):
    path = users.write_demo_users(str(tmp_path / "u.yaml"))
    assert stat.S_IMODE(os.stat(path).st_mode) == 0o600
    store = users.UserStore.load(path)
    assert store.authenticate("operator", "operator-demo").role == "operator"
    assert store.authenticate("admin", "admin-demo").is_admin
    assert store.authenticate("admin", "operator-demo") is None
    assert store.authenticate("nobody", "x") is None
    assert store.authenticate(None, None) is None


def test_missing_file_says_how_to_create_it(tmp_path):
    with pytest.raises(users.UsersError, match="python -m advanrobot_hri.users add"):
        users.UserStore.load(str(tmp_path / "none.yaml"))


@pytest.mark.parametrize("content, message", [
    ("users: 3", "users: \\["),
    ("users: [{username: 'a b', role: admin, password_hash: 'scrypt$1'}]", "username"),
    ("users: [{username: a, role: root, password_hash: 'scrypt$1'}]", "role"),
    ("users: [{username: a, role: admin, password_hash: plain}]", "password_hash"),
    ("users: [{username: a, role: admin, password_hash: 'scrypt$1'}, {username: a, role: admin, "
     "password_hash: 'scrypt$1'}]", "duplicate"),
])
def test_bad_users_file_names_the_field(tmp_path, content, message):
    path = tmp_path / "u.yaml"
    path.write_text(content)
    with pytest.raises(users.UsersError, match=message):
        users.UserStore.load(str(path))


def test_cli_adds_and_replaces_a_user(tmp_path, monkeypatch, capsys):
    path = str(tmp_path / "sub" / "u.yaml")
    monkeypatch.setattr("sys.stdin", io.StringIO("pw-one\n"))
    assert users.main(["add", "alice", "--role", "admin", "--file", path, "--password-stdin"]) == 0
    monkeypatch.setattr("sys.stdin", io.StringIO("pw-two\n"))
    assert users.main(["add", "alice", "--role", "operator", "--file", path, "--password-stdin"]) == 0
    store = users.UserStore.load(path)
    assert len(store) == 1
    assert store.authenticate("alice", "pw-one") is None
    assert store.authenticate("alice", "pw-two").role == "operator"
    monkeypatch.setattr("sys.stdin", io.StringIO("\n"))
    assert users.main(["add", "bob", "--file", path, "--password-stdin"]) == 2
    assert "non-empty" in capsys.readouterr().err


def test_set_password_writes_the_admin_into_the_default_users_file(tmp_path, monkeypatch, capsys):
    """A robot's first start: `rosrun advanrobot_hri set_password admin` with no users file yet makes one, in
    $ROS_HOME/advanrobot/hri_users.yaml (the node's default), mode 0600, with that admin."""
    monkeypatch.setenv("ROS_HOME", str(tmp_path))
    expected = tmp_path / "advanrobot" / "hri_users.yaml"
    assert users.default_users_file() == str(expected)
    monkeypatch.setattr("sys.stdin", io.StringIO("a-shop's-own-secret\n"))
    assert users.set_password_main(["admin", "--password-stdin"]) == 0
    assert stat.S_IMODE(os.stat(expected).st_mode) == 0o600
    store = users.UserStore.load(str(expected))
    assert len(store) == 1 and store.authenticate("admin", "a-shop's-own-secret").is_admin
    assert users.demo_password_users(store) == []


def test_set_password_refuses_the_demo_password(tmp_path, monkeypatch, capsys):
    path = str(tmp_path / "u.yaml")
    monkeypatch.setattr("sys.stdin", io.StringIO("admin-demo\n"))
    assert users.set_password_main(["admin", "--file", path, "--password-stdin"]) == 2
    assert "demo password" in capsys.readouterr().err
    assert not os.path.exists(path)


def test_demo_password_users_names_the_accounts_left_with_a_demo_password(tmp_path, monkeypatch):
    path = users.write_demo_users(str(tmp_path / "u.yaml"))
    assert users.demo_password_users(users.UserStore.load(path)) == ["admin", "operator"]
    monkeypatch.setattr("sys.stdin", io.StringIO("changed-1\n"))
    assert users.set_password_main(["admin", "--file", path, "--password-stdin"]) == 0
    assert users.demo_password_users(users.UserStore.load(path)) == ["operator"]


def test_missing_file_names_the_first_start_command(tmp_path):
    with pytest.raises(users.UsersError, match="rosrun advanrobot_hri set_password admin"):
        users.UserStore.load(str(tmp_path / "none.yaml"))
