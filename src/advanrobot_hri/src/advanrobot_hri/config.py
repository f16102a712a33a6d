"""The node's parameters, read once at start into a validated, immutable config (a bad value is refused with a
message naming the parameter). Every parameter is documented in the package README."""
import dataclasses
import ipaddress
import os
import re


class ConfigError(ValueError):
    """A parameter with a bad value; the message names it and says what is expected."""


def default_data_dir():
    return os.path.join(os.environ.get("ROS_HOME", os.path.expanduser("~/.ros")), "advanrobot")


def package_access_file():
    """src/advanrobot_hri/config/access.yaml, the reviewed per-role allow-list of the websocket's ROS operations."""
    return os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "config",
                                         "access.yaml"))


def package_web_dir():
    """src/advanrobot_hri/web (the page, owned by the web engineer), found from this file's location."""
    return os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "web"))


_HOSTNAME = re.compile(r"^[A-Za-z0-9]([A-Za-z0-9.-]{0,252})$")


@dataclasses.dataclass(frozen=True)
class HriConfig:
    bind_address: str = "127.0.0.1"       # interface to listen on ("0.0.0.0" on the robot's Wi-Fi)
    port: int = 8080                      # TCP port of HTTP and the websocket
    users_file: str = ""                  # YAML users file (see users.py); "" = <data dir>/hri_users.yaml, or
    #                                       <data dir>/hri_demo_users.yaml with create_demo_users
    create_demo_users: bool = False       # simulation/demo only: write the demo users when the file is missing
    db_path: str = ""                     # task_manager's SQLite database; "" = <data dir>/tasks.sqlite
    settings_file: str = ""               # operation + Wi-Fi settings (YAML, mode 0600); "" = <data dir>/...
    web_dir: str = ""                     # the page's files; "" = the package's web/ folder
    access_file: str = ""                 # per-role allow-list of websocket ROS operations; "" = the package's
    #                                       config/access.yaml
    session_ttl_s: float = 3600.0         # a session expires this long after login [s]
    login_max_failures: int = 5           # failed logins per client address within login_window_s ...
    login_window_s: float = 60.0          # ... before logins from it are refused (429) [s]
    client_queue_messages: int = 200      # outgoing messages held per websocket client (oldest dropped)
    client_queue_bytes: int = 8 * 2 ** 20  # outgoing bytes held per websocket client (oldest dropped) [bytes]
    max_incoming_bytes: int = 2 ** 20     # largest websocket message accepted from a client [bytes]
    socket_send_buffer_bytes: int = 2 ** 16  # kernel send buffer per client (0 = OS autotuning, up to MBs of
    #                                          stale data): small, so a slow client's backlog stays in the bounded
    #                                          queue, where the oldest is dropped [bytes]
    service_timeout_s: float = 10.0       # call_service gives up after this long [s]
    nav_node: str = "rfid_driven_nav"     # node whose dynamic_reconfigure takes the operation settings

    @classmethod
    def names(cls):
        return [f.name for f in dataclasses.fields(cls)]

    @classmethod
    def from_mapping(cls, values):
        """Validated config from {name: value}; unknown names and bad values raise ConfigError."""
        unknown = sorted(set(values) - set(cls.names()))
        if unknown:
            raise ConfigError(f"unknown parameter(s) {unknown}; known: {cls.names()}")
        defaults = cls()
        merged = {f.name: values.get(f.name, getattr(defaults, f.name)) for f in dataclasses.fields(cls)}
        data_dir = default_data_dir()
        checked = {
            "bind_address": _address(merged["bind_address"]),
            "port": _int(merged, "port", 1, 65535),
            "create_demo_users": _bool(merged, "create_demo_users"),
            "users_file": _path(merged, "users_file", os.path.join(
                data_dir, "hri_demo_users.yaml" if merged["create_demo_users"] is True else "hri_users.yaml")),
            "db_path": _path(merged, "db_path", os.path.join(data_dir, "tasks.sqlite")),
            "settings_file": _path(merged, "settings_file", os.path.join(data_dir, "hri_settings.yaml")),
            "web_dir": _path(merged, "web_dir", package_web_dir()),
            "access_file": _path(merged, "access_file", package_access_file()),
            "session_ttl_s": _float(merged, "session_ttl_s", 1.0, 7 * 86400.0),
            "login_max_failures": _int(merged, "login_max_failures", 1, 1000),
            "login_window_s": _float(merged, "login_window_s", 1.0, 86400.0),
            "client_queue_messages": _int(merged, "client_queue_messages", 1, 100000),
            "client_queue_bytes": _int(merged, "client_queue_bytes", 2 ** 16, 2 ** 30),
            "max_incoming_bytes": _int(merged, "max_incoming_bytes", 2 ** 10, 2 ** 28),
            "socket_send_buffer_bytes": _send_buffer(merged),
            "service_timeout_s": _float(merged, "service_timeout_s", 0.1, 600.0),
            "nav_node": _name(merged, "nav_node"),
        }
        return cls(**checked)


def _address(value):
    if not isinstance(value, str) or not value:
        raise ConfigError(f"~bind_address must be an IP address or host name such as 127.0.0.1, got {value!r}")
    try:
        return str(ipaddress.ip_address(value))
    except ValueError:
        if _HOSTNAME.match(value):
            return value
        raise ConfigError(f"~bind_address must be an IP address or host name such as 127.0.0.1, got {value!r}"
                          ) from None


def _int(values, name, low, high):
    value = values[name]
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ConfigError(f"~{name} must be an integer in [{low}, {high}], got {value!r}")
    return value


def _bool(values, name):
    value = values[name]
    if not isinstance(value, bool):
        raise ConfigError(f"~{name} must be true or false, got {value!r}")
    return value


def _send_buffer(values):
    value = values["socket_send_buffer_bytes"]
    if value == 0:
        return 0
    return _int(values, "socket_send_buffer_bytes", 2 ** 12, 2 ** 26)


def _float(values, name, low, high):
    value = values[name]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not low <= value <= high:
        raise ConfigError(f"~{name} must be a number in [{low}, {high}], got {value!r}")
    return float(value)


def _path(values, name, default):
    value = values[name]
    if not isinstance(value, str):
        raise ConfigError(f"~{name} must be a file path (string), got {value!r}")
    return os.path.expanduser(value) if value else default


def _name(values, name):
    value = values[name]
    if not isinstance(value, str) or not re.match(r"^/?[A-Za-z][A-Za-z0-9_/]*$", value):
        raise ConfigError(f"~{name} must be a ROS node name such as rfid_driven_nav, got {value!r}")
    return value
