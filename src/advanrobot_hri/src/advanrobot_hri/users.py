"""Users of the interface (thesis section 4.4.3: Administration is for privileged operators) and their passwords.

Passwords are stored as salted scrypt hashes (hashlib.scrypt, a deliberately slow and memory-hard hash), as text
"scrypt$<n>$<r>$<p>$<salt b64>$<hash b64>" so that the cost parameters travel with the hash and can be raised later.

Users file (YAML): `users: [{username, role: operator|admin, password_hash}]`.
CLI: `python -m advanrobot_hri.users add NAME --role admin --file users.yaml [--password-stdin]`; on a robot, the
first start's `rosrun advanrobot_hri set_password admin` (the same, into the default users file).
"""
import argparse
import base64
import dataclasses
import getpass
import hashlib
import hmac
import os
import re
import sys
import tempfile

import yaml

ROLES = ("operator", "admin")
SCRYPT_N, SCRYPT_R, SCRYPT_P = 2 ** 14, 8, 1   # ~16 MiB and tens of ms per hash on the robot's CPU
_USERNAME = re.compile(r"^[A-Za-z0-9_.-]{1,64}$")
DEMO_USERS = (("operator", "operator-demo", "operator"), ("admin", "admin-demo", "admin"))


class UsersError(ValueError):
    """The users file or a user entry is unusable; the message says which and how to fix it."""


def hash_password(password, salt=None, n=SCRYPT_N, r=SCRYPT_R, p=SCRYPT_P):
    if not isinstance(password, str) or not password:
        raise UsersError("the password must be a non-empty string")
    salt = os.urandom(16) if salt is None else salt
    digest = hashlib.scrypt(password.encode(), salt=salt, n=n, r=r, p=p, maxmem=2 ** 26, dklen=32)
    return "$".join(("scrypt", str(n), str(r), str(p), base64.b64encode(salt).decode(),
                     base64.b64encode(digest).decode()))


def verify_password(password, stored):
    """True when `password` matches the stored hash text; False for anything else (never raises on bad input)."""
    try:
        scheme, n, r, p, salt_b64, digest_b64 = stored.split("$")
        if scheme != "scrypt":
            return False
        salt, expected = base64.b64decode(salt_b64), base64.b64decode(digest_b64)
        digest = hashlib.scrypt(password.encode(), salt=salt, n=int(n), r=int(r), p=int(p), maxmem=2 ** 26,
                                dklen=len(expected))
    except (ValueError, AttributeError, TypeError, MemoryError):
        return False
    return hmac.compare_digest(digest, expected)


@dataclasses.dataclass(frozen=True)
class User:
    username: str
    role: str
    password_hash: str

    @property
    def is_admin(self):
        return self.role == "admin"


def _parse_user(raw, index, where):
    if not isinstance(raw, dict):
        raise UsersError(f"{where}: users[{index}] must be a mapping with username, role, password_hash")
    username, role, password_hash = raw.get("username"), raw.get("role"), raw.get("password_hash")
    if not isinstance(username, str) or not _USERNAME.match(username):
        raise UsersError(f"{where}: users[{index}].username must be 1-64 letters, digits or . _ -, got {username!r}")
    if role not in ROLES:
        raise UsersError(f"{where}: users[{index}].role must be one of {', '.join(ROLES)}, got {role!r}")
    if not isinstance(password_hash, str) or not password_hash.startswith("scrypt$"):
        raise UsersError(f"{where}: users[{index}].password_hash must be a scrypt hash written by "
                         "'python -m advanrobot_hri.users add'")
    return User(username, role, password_hash)


class UserStore:
    """The users loaded from a users file; `authenticate` checks a password."""

    def __init__(self, users):
        self._users = {u.username: u for u in users}
        # a constant-cost check for unknown names, so that timing does not reveal which names exist
        self._dummy_hash = hash_password("not-a-user", salt=b"\0" * 16)

    @classmethod
    def load(cls, path):
        if not os.path.isfile(path):
            raise UsersError(f"users file {path} does not exist (a robot's first start): set the admin's password "
                             f"with 'rosrun advanrobot_hri set_password admin --file {path}', or "
                             f"'python -m advanrobot_hri.users add NAME --role admin --file {path}' "
                             "(or write_demo_users() for a demo)")
        try:
            with open(path) as f:
                data = yaml.safe_load(f) or {}
        except (OSError, yaml.YAMLError) as exc:
            raise UsersError(f"users file {path} cannot be read: {exc}") from exc
        return cls(read_users(data, path))

    def get(self, username):
        return self._users.get(username)

    def __len__(self):
        return len(self._users)

    def authenticate(self, username, password):
        """The User when the password matches, otherwise None."""
        user = self._users.get(username) if isinstance(username, str) else None
        if user is None or not isinstance(password, str):
            verify_password(str(password), self._dummy_hash)
            return None
        return user if verify_password(password, user.password_hash) else None


def read_users(data, where):
    if not isinstance(data, dict) or not isinstance(data.get("users"), list):
        raise UsersError(f"{where}: expected 'users: [ ... ]' at the top level")
    users = [_parse_user(raw, i, where) for i, raw in enumerate(data["users"])]
    names = [u.username for u in users]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise UsersError(f"{where}: duplicate usernames {duplicates}")
    return users


def _write_users(path, users):
    """Atomic write with mode 0600 (the file holds password hashes)."""
    directory = os.path.dirname(os.path.abspath(path))
    os.makedirs(directory, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=directory, prefix=".users-", suffix=".yaml")
    try:
        with os.fdopen(fd, "w") as f:
            yaml.safe_dump({"users": [dataclasses.asdict(u) for u in users]}, f, sort_keys=False)
        os.chmod(tmp, 0o600)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def add_user(path, username, role, password):
    """Adds (or replaces the password and role of) one user in the users file, creating it when missing."""
    users = []
    if os.path.exists(path):
        users = list(UserStore.load(path)._users.values())
    new = _parse_user({"username": username, "role": role, "password_hash": hash_password(password)}, len(users),
                      path)
    users = [u for u in users if u.username != username] + [new]
    _write_users(path, users)
    return new


def write_demo_users(path):
    """Demo and test users: operator / operator-demo (operator) and admin / admin-demo (admin)."""
    users = [User(name, role, hash_password(password)) for name, password, role in DEMO_USERS]
    _write_users(path, users)
    return path


def default_users_file():
    """$ROS_HOME/advanrobot/hri_users.yaml, the node's ~users_file when none is given (config.default_data_dir)."""
    return os.path.join(os.environ.get("ROS_HOME", os.path.expanduser("~/.ros")), "advanrobot", "hri_users.yaml")


def demo_password_users(store):
    """Names of the users whose password is still a demo one (DEMO_USERS): such a file must not serve a network,
    since those passwords are printed in the README."""
    return sorted(name for name, password, _ in DEMO_USERS if store.authenticate(name, password) is not None)


def set_password_main(argv=None):
    """`rosrun advanrobot_hri set_password NAME`: a robot's first start (no users file yet) sets the admin's
    password here; also changes one later. Role admin unless --role says otherwise."""
    parser = argparse.ArgumentParser(prog="rosrun advanrobot_hri set_password",
                                     description="set a user's password in the interface's users file")
    parser.add_argument("username")
    parser.add_argument("--role", choices=ROLES, default="admin")
    parser.add_argument("--file", default=None, help=f"users file (default {default_users_file()})")
    parser.add_argument("--password-stdin", action="store_true", help="read the password from stdin (one line)")
    args = parser.parse_args(argv)
    forwarded = ["add", args.username, "--role", args.role, "--file", args.file or default_users_file()]
    return main(forwarded + (["--password-stdin"] if args.password_stdin else []))


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m advanrobot_hri.users", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    add = sub.add_parser("add", help="add a user or change a user's password and role")
    add.add_argument("username")
    add.add_argument("--role", choices=ROLES, default="operator")
    add.add_argument("--file", required=True, help="users file (YAML), created when missing")
    add.add_argument("--password-stdin", action="store_true", help="read the password from stdin (one line)")
    demo = sub.add_parser("demo", help="write the demo users (operator/operator-demo, admin/admin-demo)")
    demo.add_argument("--file", required=True)
    args = parser.parse_args(argv)
    try:
        if args.command == "demo":
            write_demo_users(args.file)
            print(f"wrote the demo users to {args.file}")
            return 0
        if args.password_stdin:
            password = sys.stdin.readline().rstrip("\n")
        else:
            password = getpass.getpass(f"password for {args.username}: ")
            if password != getpass.getpass("again: "):
                print("the two passwords differ; nothing written", file=sys.stderr)
                return 2
        if (args.username, password) in {(n, p) for n, p, _ in DEMO_USERS}:
            print("error: that is the demo password, printed in the README; choose another", file=sys.stderr)
            return 2
        user = add_user(args.file, args.username, args.role, password)
    except UsersError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"{user.username} ({user.role}) written to {args.file}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
