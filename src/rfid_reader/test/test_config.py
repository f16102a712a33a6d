"""Parameters are validated once; a bad value is refused naming the parameter."""
import pytest

from rfid_reader.config import ConfigError, config_from_params


def test_defaults():
    config = config_from_params({"host": "192.0.2.11", "name": "reader_2"})
    assert config.port == 5084
    assert config.antennas == (1, 2, 3, 4)
    assert config.reader_index == 2  # from the trailing number of the name: frames antenna_2_<port>
    assert config.session == 2
    assert config.frequency_table_khz[0] == 865700


@pytest.mark.parametrize("params, name", [
    ({}, "~host"),
    ({"host": ""}, "~host"),
    ({"port": 0}, "~port"),
    ({"port": "5084"}, "~port"),
    ({"antennas": []}, "~antennas"),
    ({"antennas": [1, 1]}, "~antennas"),
    ({"antennas": [0]}, "~antennas"),
    ({"session": 4}, "~session"),
    ({"tx_power_dbm": 50.0}, "~tx_power_dbm"),
    ({"region": "mars"}, "~region"),
    ({"antenna_frames": {"x": "a"}}, "~antenna_frames"),
    ({"antenna_frames": ["a"]}, "~antenna_frames"),
    ({"reconnect_initial_s": 0.0}, "~reconnect_initial_s"),
    ({"reconnect_initial_s": 5.0, "reconnect_max_s": 1.0}, "~reconnect_max_s"),
    ({"clock_smoothing": 2.0}, "~clock_smoothing"),
    ({"trust_reader_clock": "yes"}, "~trust_reader_clock"),
    ({"name": "1 reader"}, "~name"),
    ({"mode_identifier": -5}, "~mode_identifier"),
])
def test_bad_values_name_the_parameter(params, name):
    full = {"host": "192.0.2.11"}
    full.update(params)
    if params == {}:
        full = {}
    with pytest.raises(ConfigError, match=name.replace("~", "~")):
        config_from_params(full)


def test_antenna_frames_keys_become_ports():
    config = config_from_params({"host": "h", "antenna_frames": {"1": "left_1", 2: "left_2"}})
    assert config.antenna_frames == {1: "left_1", 2: "left_2"}
