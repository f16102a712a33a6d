import pytest

from advanrobot_hri.config import ConfigError, HriConfig


def test_defaults_are_valid_and_paths_filled(monkeypatch, tmp_path):
    monkeypatch.setenv("ROS_HOME", str(tmp_path))
    cfg = HriConfig.from_mapping({})
    assert cfg.bind_address == "127.0.0.1" and cfg.port == 8080 and cfg.session_ttl_s == 3600.0
    assert cfg.users_file == str(tmp_path / "advanrobot" / "hri_users.yaml")
    assert cfg.web_dir.endswith("advanrobot_hri/web")
    demo = HriConfig.from_mapping({"create_demo_users": True})
    assert demo.users_file == str(tmp_path / "advanrobot" / "hri_demo_users.yaml")   # never the field users file


@pytest.mark.parametrize("name, value", [
    ("bind_address", "not an address!"), ("bind_address", 5), ("port", 0), ("port", 70000), ("port", "80"),
    ("session_ttl_s", 0), ("session_ttl_s", True), ("login_max_failures", 0), ("client_queue_messages", 0),
    ("client_queue_bytes", 10), ("socket_send_buffer_bytes", 100), ("service_timeout_s", -1.0), ("users_file", 3),
    ("nav_node", "bad name"), ("create_demo_users", "yes"), ("login_peer_max_failures", 0),
    ("login_max_backoff_s", 0.5), ("tls_self_signed", "true"), ("tls_cert_file", 3), ("allowed_origins", 8080),
    ("allowed_origins", ["http://host:8080/page"]), ("trusted_proxies", ["proxy.local"]),
])
def test_bad_value_names_the_parameter(name, value):
    with pytest.raises(ConfigError, match=f"~{name}"):
        HriConfig.from_mapping({name: value})


def test_unknown_parameter_refused():
    with pytest.raises(ConfigError, match="unknown parameter"):
        HriConfig.from_mapping({"prot": 80})


def test_addresses():
    assert HriConfig.from_mapping({"bind_address": "0.0.0.0"}).bind_address == "0.0.0.0"
    assert HriConfig.from_mapping({"bind_address": "::1"}).bind_address == "::1"
    assert HriConfig.from_mapping({"bind_address": "localhost"}).bind_address == "localhost"


@pytest.mark.parametrize("address, loopback", [
    ("127.0.0.1", True), ("127.0.1.1", True), ("::1", True), ("localhost", True),
    ("0.0.0.0", False), ("::", False), ("", False), ("192.168.1.20", False)])
def test_is_loopback_address(address, loopback):
    from advanrobot_hri.config import is_loopback_address

    assert is_loopback_address(address) is loopback
