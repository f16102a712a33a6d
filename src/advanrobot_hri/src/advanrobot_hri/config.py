"""The node's parameters, read once at start into a validated, immutable config (a bad value is refused with a
message naming the parameter). Every parameter is documented in the package README."""
import dataclasses
import ipaddress
import os
import re
import socket
import urllib.parse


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
    login_max_failures: int = 5           # failed logins of one account from one peer address ...
    login_peer_max_failures: int = 20     # ... or of any account from one peer address, within login_window_s,
    login_window_s: float = 60.0          # before that pair / peer is refused (429) for a backoff [s] that doubles
    login_max_backoff_s: float = 3600.0   # with each further failure, up to this [s]
    allowed_origins: tuple = ()           # origins (scheme://host[:port]) whose pages may use the websocket and the
    #                                       state-changing REST calls; their host[:port] are the Host headers
    #                                       accepted; () = what bind_address:port serves (see default_origins)
    trusted_proxies: tuple = ()           # peer addresses whose X-Forwarded-For/-Proto are believed; () = none
    tls_cert_file: str = ""               # PEM certificate (chain): HTTPS and wss, Secure cookies; "" = plain HTTP
    tls_key_file: str = ""                # PEM private key of tls_cert_file
    tls_self_signed: bool = False         # generate a self-signed certificate at first start (cert/key paths
    #                                       default to <data dir>/hri_tls_cert.pem, hri_tls_key.pem)
    client_queue_messages: int = 200      # outgoing messages held per websocket client (oldest dropped)
    client_queue_bytes: int = 8 * 2 ** 20  # outgoing bytes held per websocket client (oldest dropped) [bytes]
    max_incoming_bytes: int = 2 ** 20     # largest request body or websocket message accepted from a client,
    #                                       refused before it is read whole (413 / close 1009) [bytes]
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
            "login_peer_max_failures": _int(merged, "login_peer_max_failures", 1, 100000),
            "login_window_s": _float(merged, "login_window_s", 1.0, 86400.0),
            "login_max_backoff_s": _float(merged, "login_max_backoff_s", 1.0, 7 * 86400.0),
            "client_queue_messages": _int(merged, "client_queue_messages", 1, 100000),
            "client_queue_bytes": _int(merged, "client_queue_bytes", 2 ** 16, 2 ** 30),
            "max_incoming_bytes": _int(merged, "max_incoming_bytes", 2 ** 10, 2 ** 28),
            "socket_send_buffer_bytes": _send_buffer(merged),
            "service_timeout_s": _float(merged, "service_timeout_s", 0.1, 600.0),
            "nav_node": _name(merged, "nav_node"),
            "trusted_proxies": _proxies(merged),
            "tls_self_signed": _bool(merged, "tls_self_signed"),
        }
        cert, key = _path(merged, "tls_cert_file", ""), _path(merged, "tls_key_file", "")
        if checked["tls_self_signed"]:
            cert = cert or os.path.join(data_dir, "hri_tls_cert.pem")
            key = key or os.path.join(data_dir, "hri_tls_key.pem")
        if bool(cert) != bool(key):
            missing = "tls_key_file" if cert else "tls_cert_file"
            raise ConfigError(f"~{missing} must be set together with ~tls_cert_file and ~tls_key_file (or set "
                              "~tls_self_signed), got only one of them")
        checked.update(tls_cert_file=cert, tls_key_file=key)
        scheme = "https" if cert else "http"
        checked["allowed_origins"] = _origins(merged, scheme) or default_origins(
            scheme, checked["bind_address"], checked["port"])
        return cls(**checked)

    @property
    def tls(self):
        return bool(self.tls_cert_file)

    @property
    def allowed_hosts(self):
        """The Host headers accepted: host:port of each allowed origin (and the bare host on the scheme's default
        port, as browsers send it)."""
        hosts = set()
        for origin in self.allowed_origins:
            scheme, netloc = origin.split("://", 1)
            hosts.add(netloc)
            if ":" not in netloc.rsplit("]", 1)[-1]:
                hosts.add(f"{netloc}:{_DEFAULT_PORTS[scheme]}")
        return frozenset(hosts)


_DEFAULT_PORTS = {"http": 80, "https": 443}
_LOOPBACK_NAMES = ("127.0.0.1", "localhost")


def is_loopback_address(address):
    """True for an address only this machine reaches (127.0.0.0/8, ::1, localhost); 0.0.0.0 and '' are every
    interface, the shop's Wi-Fi included."""
    if address == "localhost":
        return True
    try:
        return ipaddress.ip_address(address).is_loopback
    except ValueError:
        return False


def default_origins(scheme, bind_address, port):
    """What bind_address:port serves: the address itself, plus localhost/127.0.0.1 on a loopback or wildcard bind,
    plus this machine's host name (and its .local mDNS name) on a wildcard bind. A robot reached by its Wi-Fi IP
    address or another DNS name lists it in ~allowed_origins."""
    names = []
    wildcard = bind_address in ("0.0.0.0", "::")
    if not wildcard:
        names.append(bind_address)
    if wildcard or bind_address in ("127.0.0.1", "::1", "localhost"):
        names.extend(_LOOPBACK_NAMES)
    if wildcard:
        host = socket.gethostname().lower()
        if host and _HOSTNAME.match(host):
            names.extend([host, host.split(".")[0] + ".local"])
    origins = []
    for name in names:
        origin = _normalise_origin(f"{scheme}://{_bracket(name)}:{port}")
        if origin not in origins:
            origins.append(origin)
    return tuple(origins)


def _bracket(host):
    return f"[{host}]" if ":" in host else host


def _normalise_origin(text):
    """scheme://host[:port] in lower case without the scheme's default port (as browsers send Origin); None when
    `text` is not such an origin (a path, user info, query or another scheme)."""
    try:
        parts = urllib.parse.urlsplit(text.strip())
        port = parts.port
    except ValueError:
        return None
    if parts.scheme not in _DEFAULT_PORTS or not parts.hostname or parts.username is not None \
            or parts.password is not None or parts.path not in ("", "/") or parts.query or parts.fragment:
        return None
    host = parts.hostname.lower()
    try:
        host = str(ipaddress.ip_address(host))
    except ValueError:
        if not _HOSTNAME.match(host):
            return None
    netloc = _bracket(host) if port in (None, _DEFAULT_PORTS[parts.scheme]) else f"{_bracket(host)}:{port}"
    return f"{parts.scheme}://{netloc}"


def _list(values, name):
    """A list parameter: a YAML list of strings, or one string of items separated by spaces or commas (as a
    launch file's <param value="..."> gives it)."""
    value = values[name]
    if isinstance(value, str):
        return [item for item in re.split(r"[\s,]+", value) if item]
    if isinstance(value, (list, tuple)) and all(isinstance(item, str) for item in value):
        return list(value)
    raise ConfigError(f"~{name} must be a list of strings (or one string separated by spaces), got {value!r}")


def _origins(values, scheme):
    origins = []
    for item in _list(values, "allowed_origins"):
        origin = _normalise_origin(item)
        if origin is None:
            raise ConfigError(f"~allowed_origins: {item!r} is not an origin such as {scheme}://192.168.1.20:8080 "
                              "(http or https, a host, an optional port, no path)")
        if origin not in origins:
            origins.append(origin)
    return tuple(origins)


def _proxies(values):
    proxies = []
    for item in _list(values, "trusted_proxies"):
        try:
            proxies.append(str(ipaddress.ip_address(item)))
        except ValueError:
            raise ConfigError(f"~trusted_proxies: {item!r} is not an IP address (the reverse proxy's address as "
                              "this server sees it, such as 127.0.0.1)") from None
    return tuple(proxies)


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
