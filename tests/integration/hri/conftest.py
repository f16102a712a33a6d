"""Fixtures of the HRI server tests: the real hri_server node (rosrun) against the harness master, demo users, an
empty task database made by task_manager's own code, and logins over HTTP."""
import contextlib
import json
import urllib.error
import urllib.request

import pytest

from advanrobot_hri.users import write_demo_users
from tests.harness.master import free_port
from tests.harness.plugin import wait_for


class HriServer:
    def __init__(self, spawn, work, **params):
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.ws_url = f"ws://127.0.0.1:{self.port}/rosbridge"
        self.users_file = work / "users.yaml"
        self.db_path = work / "tasks.sqlite"
        write_demo_users(str(self.users_file))
        from task_manager.db import TaskDatabase

        TaskDatabase(str(self.db_path)).close()
        argv = ["rosrun", "advanrobot_hri", "hri_server", "_bind_address:=127.0.0.1", f"_port:={self.port}",
                f"_users_file:={self.users_file}", f"_db_path:={self.db_path}",
                f"_settings_file:={work / 'settings.yaml'}", "_nav_node:=no_such_nav_node",
                "_service_timeout_s:=2.0"]
        argv += [f"_{k}:={v}" for k, v in params.items()]
        self.proc = spawn(argv, name="hri_server")
        wait_for(self._up, 180, period_s=0.2, what="hri_server answering on its port")

    def _up(self):
        assert self.proc.running(), f"hri_server exited:\n{self.proc.log_tail(30)}"
        try:
            self.request("GET", "/openapi.json")
            return True
        except OSError:
            return False

    def request(self, method, path, body=None, token=None):
        """(status, parsed JSON or None, headers)."""
        headers = {"content-type": "application/json"}
        if token:
            headers["Authorization"] = f"Bearer {token}"
        data = None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(self.url + path, data=data, headers=headers, method=method)
        try:
            with urllib.request.urlopen(req, timeout=10) as response:
                raw = response.read()
                return response.status, json.loads(raw) if raw else None, response.headers
        except urllib.error.HTTPError as exc:
            raw = exc.read()
            return exc.code, json.loads(raw) if raw else None, exc.headers

    def login(self, username):
        status, body, _headers = self.request("POST", "/api/login",
                                              {"username": username, "password": f"{username}-demo"})
        assert status == 200, body
        return body["token"]


@pytest.fixture
def hri(spawn, tmp_path):
    """A fresh server for one test."""
    return HriServer(spawn, tmp_path)


@pytest.fixture(scope="module")
def shared_hri(request, ros_client, ros_master, tmp_path_factory):
    """One server for a module (keeps the suite short on two cores); the module's HRI_PARAMS are its parameters."""
    procs = []

    def spawn(argv, name=None):
        proc = ros_master.spawn(argv, name=name)
        procs.append(proc)
        return proc

    try:
        yield HriServer(spawn, tmp_path_factory.mktemp("hri"), **getattr(request.module, "HRI_PARAMS", {}))
    finally:
        for proc in procs:
            proc.stop()
        # its private parameters outlive the per-test reset of the harness (set before the test started)
        with contextlib.suppress(KeyError):
            ros_client.delete_param("/hri_server")
