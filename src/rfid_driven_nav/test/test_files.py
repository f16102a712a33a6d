"""The shipped defaults and the dynamic_reconfigure declarations agree with NavConfig."""
import pathlib
import re

import yaml

from rfid_driven_nav.config import NavConfig
from rfid_driven_nav.reconfigure import RECONFIGURABLE, config_type

PKG = pathlib.Path(__file__).resolve().parents[1]


def test_yaml_defaults_equal_navconfig_defaults():
    values = yaml.safe_load((PKG / "config" / "rfid_driven_nav.yaml").read_text())
    assert NavConfig.from_mapping(values) == NavConfig()
    assert set(values) == set(NavConfig.names())


def test_cfg_declares_the_reconfigurable_parameters_with_the_defaults():
    text = (PKG / "cfg" / "RfidNav.cfg").read_text()
    declared = re.findall(r'gen\.add\("(\w+)", \w+, 0, "[^"]*", ([^,)]+)', text)
    defaults = NavConfig()
    assert [name for name, _ in declared] == [name for name, _kind, _d in RECONFIGURABLE]
    for name, default in declared:
        assert eval(default) == getattr(defaults, name), name


def test_config_type_has_what_the_server_reads():
    kind = config_type(NavConfig(th_twist=4.0, th_journey=2.0))
    assert kind.defaults["th_twist"] == 4.0 and kind.type["twist_enabled"] == "bool"
    assert {p["name"] for p in kind.config_description["parameters"]} == set(kind.min) == set(kind.max)


def test_readme_documents_every_parameter():
    readme = (PKG / "README.md").read_text()
    for name in NavConfig.names():
        assert f"`{name}`" in readme, name
