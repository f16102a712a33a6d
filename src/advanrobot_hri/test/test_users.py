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
