"""readers.launch: one node per YAML entry, validated before anything starts."""
import xml.etree.ElementTree as ET

import pytest
import yaml

from rfid_reader.config import ConfigError
from rfid_reader.launcher import launch_xml, reader_params

DOC = {"defaults": {"session": 1},
       "readers": [{"name": "reader_1", "host": "192.0.2.11", "ports": [1, 2, 3, 4]},
                   {"name": "reader_2", "host": "192.0.2.12", "ports": [1, 2], "session": 2}]}


def test_one_node_per_reader_with_its_parameters():
    root = ET.fromstring(launch_xml(DOC))
    nodes = root.findall("node")
    assert [n.get("name") for n in nodes] == ["reader_1", "reader_2"]
    assert all(n.get("type") == "llrp_reader" and n.get("ns") == "rfid" for n in nodes)
    params = [yaml.safe_load(n.find("rosparam").text) for n in nodes]
    assert params[0]["antennas"] == [1, 2, 3, 4] and params[0]["session"] == 1
    assert params[1]["antennas"] == [1, 2] and params[1]["session"] == 2 and params[1]["host"] == "192.0.2.12"


def test_bad_entry_is_named():
    doc = {"readers": [{"name": "reader_1", "host": "h"}, {"name": "reader_2", "host": "h", "session": 7}]}
    with pytest.raises(ConfigError, match=r"entry 1 \(reader_2\).*~session"):
        reader_params(doc)
    with pytest.raises(ConfigError, match="twice"):
        reader_params({"readers": [{"name": "a", "host": "h"}, {"name": "a", "host": "h"}]})
    with pytest.raises(ConfigError, match="readers"):
        reader_params({"reader": []})


def test_shipped_readers_yaml_is_valid():
    import pathlib
    path = pathlib.Path(__file__).resolve().parents[1] / "config" / "readers.yaml"
    assert len(reader_params(yaml.safe_load(path.read_text()))) == 3
