"""Validated configuration of one LLRP reader node, built once from the node's private parameters."""
import re
from dataclasses import dataclass, field

from rfid_reader.conversions import REGION_FREQUENCIES_KHZ


class ConfigError(ValueError):
    """A parameter with a bad value; the message names the parameter and what to do."""


@dataclass(frozen=True)
class ReaderConfig:
    """Everything the driver needs; see the README table for units and defaults."""

    host: str
    name: str = "reader_1"
    port: int = 5084
    reader_index: int = 1
    antennas: tuple = (1, 2, 3, 4)
    tx_power_dbm: float = 0.0  # 0 = the reader's maximum
    session: int = 2
    mode_identifier: int = -1  # -1 = the reader's default mode
    tag_population: int = 32
    region: str = "etsi_302208"
    use_reader_frequency_table: bool = True
    impinj_phase: bool = False
    trust_reader_clock: bool = False
    clock_smoothing: float = 0.01
    antenna_frames: dict = field(default_factory=dict)  # port -> frame
    connect_timeout_s: float = 10.0
    reconnect_initial_s: float = 0.5
    reconnect_max_s: float = 30.0
    keepalive_ms: int = 10000

    @property
    def frequency_table_khz(self):
        return REGION_FREQUENCIES_KHZ[self.region]


def _typed(params, name, kind, default):
    value = params.get(name, default)
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if kind is int and isinstance(value, bool):
        raise ConfigError(f"parameter ~{name}: expected an integer, got {value!r}")
    if not isinstance(value, kind):
        raise ConfigError(f"parameter ~{name}: expected {kind.__name__}, got {value!r} ({type(value).__name__})")
    return value


def _trailing_number(text):
    match = re.search(r"(\d+)$", text)
    return int(match.group(1)) if match else 1


def config_from_params(params):
    """Private parameters (a dict, names without '~') -> ReaderConfig, or ConfigError naming the parameter."""
    host = params.get("host")
    if not isinstance(host, str) or not host.strip():
        raise ConfigError("parameter ~host: required, the reader's IP address or host name (e.g. 192.0.2.11)")
    name = _typed(params, "name", str, "reader_1")
    if not re.match(r"^[A-Za-z][A-Za-z0-9_]*$", name):
        raise ConfigError(f"parameter ~name: {name!r} must be a ROS-style name like reader_1")
    port = _typed(params, "port", int, 5084)
    if not 1 <= port <= 65535:
        raise ConfigError(f"parameter ~port: {port} is not a TCP port (LLRP uses 5084)")
    reader_index = _typed(params, "reader_index", int, _trailing_number(name))
    antennas = params.get("antennas", [1, 2, 3, 4])
    if (not isinstance(antennas, (list, tuple)) or not antennas
            or not all(isinstance(a, int) and not isinstance(a, bool) and 1 <= a <= 255 for a in antennas)
            or len(set(antennas)) != len(antennas)):
        raise ConfigError(f"parameter ~antennas: {antennas!r} must be a non-empty list of distinct ports 1..255")
    tx_power_dbm = _typed(params, "tx_power_dbm", float, 0.0)
    if not (tx_power_dbm == 0.0 or 0.0 < tx_power_dbm <= 36.0):
        raise ConfigError(f"parameter ~tx_power_dbm: {tx_power_dbm} dBm out of range (0 = max, else 0..36)")
    session = _typed(params, "session", int, 2)
    if session not in (0, 1, 2, 3):
        raise ConfigError(f"parameter ~session: {session} is not a Gen2 session (0..3; S1 or S2 for inventory)")
    mode_identifier = _typed(params, "mode_identifier", int, -1)
    if mode_identifier < -1:
        raise ConfigError(f"parameter ~mode_identifier: {mode_identifier} (use -1 for the reader default)")
    tag_population = _typed(params, "tag_population", int, 32)
    if not 1 <= tag_population <= 65535:
        raise ConfigError(f"parameter ~tag_population: {tag_population} must be 1..65535")
    region = _typed(params, "region", str, "etsi_302208")
    if region not in REGION_FREQUENCIES_KHZ:
        raise ConfigError(f"parameter ~region: {region!r} unknown; one of {sorted(REGION_FREQUENCIES_KHZ)}")
    clock_smoothing = _typed(params, "clock_smoothing", float, 0.01)
    if not 0.0 <= clock_smoothing <= 1.0:
        raise ConfigError(f"parameter ~clock_smoothing: {clock_smoothing} must be in [0, 1]")
    frames_param = params.get("antenna_frames", {})
    if not isinstance(frames_param, dict):
        raise ConfigError(f"parameter ~antenna_frames: {frames_param!r} must be a map port -> frame")
    antenna_frames = {}
    for key, frame in frames_param.items():
        try:
            port_key = int(key)
        except (TypeError, ValueError):
            raise ConfigError(f"parameter ~antenna_frames: key {key!r} is not a port number") from None
        if not isinstance(frame, str) or not frame:
            raise ConfigError(f"parameter ~antenna_frames: frame of port {key} must be a non-empty string")
        antenna_frames[port_key] = frame
    timeouts = {}
    for pname, default in (("connect_timeout_s", 10.0), ("reconnect_initial_s", 0.5), ("reconnect_max_s", 30.0)):
        timeouts[pname] = _typed(params, pname, float, default)
        if timeouts[pname] <= 0.0:
            raise ConfigError(f"parameter ~{pname}: {timeouts[pname]} s must be > 0")
    if timeouts["reconnect_max_s"] < timeouts["reconnect_initial_s"]:
        raise ConfigError("parameter ~reconnect_max_s: must be >= ~reconnect_initial_s")
    keepalive_ms = _typed(params, "keepalive_ms", int, 10000)
    if keepalive_ms < 0:
        raise ConfigError(f"parameter ~keepalive_ms: {keepalive_ms} must be >= 0 (0 = no keepalives)")
    return ReaderConfig(
        host=host.strip(), name=name, port=port, reader_index=reader_index, antennas=tuple(antennas),
        tx_power_dbm=tx_power_dbm, session=session, mode_identifier=mode_identifier,
        tag_population=tag_population, region=region,
        use_reader_frequency_table=_typed(params, "use_reader_frequency_table", bool, True),
        impinj_phase=_typed(params, "impinj_phase", bool, False),
        trust_reader_clock=_typed(params, "trust_reader_clock", bool, False),
        clock_smoothing=clock_smoothing, antenna_frames=antenna_frames, keepalive_ms=keepalive_ms, **timeouts,
    )
