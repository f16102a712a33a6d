"""sllurp_compat: a sllurp that would silently drop a driver setting is refused; untested versions are named."""
import pytest

from rfid_reader.config import config_from_params
from rfid_reader.driver import LlrpDriver, sllurp_settings
from rfid_reader.sllurp_compat import (
    SLLURP_VERSION,
    TESTED_VERSIONS,
    LLRPReaderConfig,
    SllurpVersionError,
    reader_config,
    unknown_settings,
    untested_version_note,
)


class OldReaderConfig:
    """sllurp 0.6.0's LLRPReaderConfig as far as the check sees it: no tx_power_dbm, no keepalive_interval,
    and unknown keys silently ignored."""

    def __init__(self, config_dict=None):
        self.antennas = [1]
        self.tx_power = 0
        self.session = 2
        self.mode_identifier = None
        self.tag_population = 4
        self.report_every_n_tags = None
        self.tag_content_selector = {}
        self.reconnect = False
        self.reset_on_connect = True
        self.start_inventory = True
        self.impinj_tag_content_selector = None
        for key, value in (config_dict or {}).items():
            if hasattr(self, key):
                setattr(self, key, value)


def _settings(**params):
    return sllurp_settings(config_from_params(dict({"host": "192.0.2.11"}, **params)))


def test_the_installed_sllurp_honours_every_setting_the_driver_passes():
    assert SLLURP_VERSION in TESTED_VERSIONS  # this test runs on 2.0.1 (Python 3.8) and on 3.0.5
    settings = _settings(tx_power_dbm=20.0, impinj_phase=True, keepalive_ms=5000)
    assert unknown_settings(settings) == []
    config = reader_config(settings)
    assert isinstance(config, LLRPReaderConfig)
    assert config.keepalive_interval == 5000 and config.reconnect is False
    assert config.tx_power_dbm == {1: 20.0, 2: 20.0, 3: 20.0, 4: 20.0} and config.antennas == [1, 2, 3, 4]


def test_a_sllurp_that_would_drop_settings_is_refused_naming_them():
    settings = _settings(tx_power_dbm=20.0)
    assert unknown_settings(settings, OldReaderConfig) == ["keepalive_interval", "tx_power_dbm"]
    with pytest.raises(SllurpVersionError) as err:
        reader_config(settings, OldReaderConfig, version="0.6.0")
    text = str(err.value)
    assert "sllurp 0.6.0" in text and "keepalive_interval, tx_power_dbm" in text
    assert "sllurp==3.0.5" in text and "sllurp==2.0.1" in text


def test_untested_versions_are_named_tested_ones_are_not():
    assert untested_version_note("2.0.1") == "" and untested_version_note("3.0.5") == ""
    note = untested_version_note("3.1.0")
    assert "sllurp 3.1.0" in note and "2.0.1, 3.0.5" in note


def test_the_driver_refuses_an_unfit_sllurp_at_construction(monkeypatch):
    monkeypatch.setattr("rfid_reader.driver.reader_config",
                        lambda settings: reader_config(settings, OldReaderConfig, version="0.6.0"))
    with pytest.raises(SllurpVersionError, match="keepalive_interval"):
        LlrpDriver(config_from_params({"host": "192.0.2.11"}), lambda reads: None, now_s=lambda: 0.0)
