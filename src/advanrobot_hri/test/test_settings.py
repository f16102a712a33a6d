import os
import stat

import pytest

from advanrobot_hri import settings

GOOD = {"configuration": "B", "th_twist": 2.0, "th_journey": 0.5, "low_battery_fraction": 0.25}


def test_operation_stored_and_reloaded(tmp_path):
    path = str(tmp_path / "s.yaml")
    store = settings.SettingsStore(path)
    assert store.operation()["configuration"] == "C"
    store.set_operation(GOOD)
    assert stat.S_IMODE(os.stat(path).st_mode) == 0o600
    assert settings.SettingsStore(path).operation() == GOOD


@pytest.mark.parametrize("change, message", [
    ({"configuration": "D"}, "configuration"), ({"th_journey": 2.0}, "smaller than th_twist"),
    ({"th_twist": "1"}, "th_twist"), ({"low_battery_fraction": 1.0}, "low_battery_fraction"),
    ({"extra": 1}, "unknown"),
])
def test_bad_operation_refused(tmp_path, change, message):
    with pytest.raises(settings.SettingsError, match=message):
        settings.SettingsStore(str(tmp_path / "s.yaml")).set_operation({**GOOD, **change})


def test_wifi_password_never_returned_and_kept_for_the_same_network(tmp_path):
    path = str(tmp_path / "s.yaml")
    store = settings.SettingsStore(path)
    assert store.set_wifi({"ssid": "shop", "security": "wpa2", "password": "12345678"}) == \
        {"ssid": "shop", "security": "wpa2", "has_password": True}
    store.set_wifi({"ssid": "shop", "security": "wpa2"})
    assert settings.SettingsStore(path)._data["wifi"]["password"] == "12345678"
    with pytest.raises(settings.SettingsError, match="WPA2 password"):
        store.set_wifi({"ssid": "other", "security": "wpa2"})
    with pytest.raises(settings.SettingsError, match="open network"):
        store.set_wifi({"ssid": "x", "security": "open", "password": "12345678"})
    assert store.set_wifi({"ssid": "x", "security": "open", "password": ""})["has_password"] is False


def test_corrupt_file_refused_with_hint(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("operation: {configuration: Z}")
    with pytest.raises(settings.SettingsError, match="fix or remove"):
        settings.SettingsStore(str(path))
