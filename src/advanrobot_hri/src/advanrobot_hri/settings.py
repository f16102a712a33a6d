"""Settings the administrator changes from the page (thesis 4.4.3: operation parameters, Wi-Fi), validated and
stored in one YAML file written atomically with mode 0600 (it holds the Wi-Fi password)."""
import copy
import math
import os
import tempfile
import threading

import yaml

CONFIGURATIONS = ("A", "B", "C")   # Table 5.3: A no RFID-driven control, B stop, C stop and twist
SECURITIES = ("wpa2", "open")
DEFAULTS = {
    "operation": {"configuration": "C", "th_twist": 1.0, "th_journey": 0.0, "low_battery_fraction": 0.2},
    "wifi": {"ssid": "", "security": "wpa2", "password": ""},
}


class SettingsError(ValueError):
    """A setting with a bad value; the message names the field and the rule."""


def _number(raw, name, low, high):
    value = raw.get(name)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SettingsError(f"{name} must be a number, got {value!r}")
    if not low <= value <= high:
        raise SettingsError(f"{name} must be in [{low}, {high}], got {value!r}")
    return float(value)


def validate_operation(raw):
    if not isinstance(raw, dict):
        raise SettingsError("operation settings must be an object")
    unknown = sorted(set(raw) - set(DEFAULTS["operation"]))
    if unknown:
        raise SettingsError(f"unknown operation setting(s) {unknown}")
    configuration = raw.get("configuration")
    if configuration not in CONFIGURATIONS:
        raise SettingsError(f"configuration must be one of A (RFID control off), B (stop), C (stop and twist), "
                            f"got {configuration!r}")
    th_twist = _number(raw, "th_twist", 0.0, 1000.0)
    th_journey = _number(raw, "th_journey", 0.0, 1000.0)
    if not th_journey < th_twist:   # Algorithm 2: the hysteresis needs th_journey < th_twist
        raise SettingsError(f"th_journey ({th_journey}) must be smaller than th_twist ({th_twist}) [items/s]")
    low = _number(raw, "low_battery_fraction", 0.0, 0.99)
    return {"configuration": configuration, "th_twist": th_twist, "th_journey": th_journey,
            "low_battery_fraction": low}


def validate_wifi(raw, current):
    """The new Wi-Fi settings; a missing (null) password keeps the stored one for the same network."""
    if not isinstance(raw, dict):
        raise SettingsError("Wi-Fi settings must be an object")
    unknown = sorted(set(raw) - {"ssid", "security", "password"})
    if unknown:
        raise SettingsError(f"unknown Wi-Fi setting(s) {unknown}")
    ssid = raw.get("ssid")
    if not isinstance(ssid, str) or not 1 <= len(ssid.encode()) <= 32 or any(ord(c) < 32 for c in ssid):
        raise SettingsError("ssid must be 1 to 32 bytes of printable text")
    security = raw.get("security", "wpa2")
    if security not in SECURITIES:
        raise SettingsError(f"security must be one of {', '.join(SECURITIES)}, got {security!r}")
    password = raw.get("password")
    if password is None:
        same = current["ssid"] == ssid and current["security"] == security
        password = current["password"] if same else ""
    if not isinstance(password, str):
        raise SettingsError("password must be a string")
    if security == "wpa2" and not 8 <= len(password) <= 63:
        raise SettingsError("a WPA2 password must be 8 to 63 characters (send it again when changing the network)")
    if security == "open" and password:
        raise SettingsError("an open network takes no password; send an empty one or choose wpa2")
    return {"ssid": ssid, "security": security, "password": password}


class SettingsStore:
    def __init__(self, path):
        self.path = path
        self._lock = threading.Lock()
        self._data = copy.deepcopy(DEFAULTS)
        if os.path.exists(path):
            self._load()

    def _load(self):
        try:
            with open(self.path) as f:
                data = yaml.safe_load(f) or {}
        except (OSError, yaml.YAMLError) as exc:
            raise SettingsError(f"settings file {self.path} cannot be read: {exc}; fix or remove it") from exc
        if not isinstance(data, dict):
            raise SettingsError(f"settings file {self.path}: expected a mapping; fix or remove it")
        try:
            if "operation" in data:
                self._data["operation"] = validate_operation(data["operation"])
            if "wifi" in data:
                self._data["wifi"] = validate_wifi(data["wifi"], DEFAULTS["wifi"]) if data["wifi"].get("ssid") \
                    else copy.deepcopy(DEFAULTS["wifi"])
        except (SettingsError, AttributeError) as exc:
            raise SettingsError(f"settings file {self.path}: {exc}; fix or remove it") from exc

    def operation(self):
        with self._lock:
            return dict(self._data["operation"])

    def wifi_public(self):
        with self._lock:
            wifi = self._data["wifi"]
            return {"ssid": wifi["ssid"], "security": wifi["security"], "has_password": bool(wifi["password"])}

    def set_operation(self, raw):
        value = validate_operation(raw)
        with self._lock:
            self._data["operation"] = value
            self._save()
        return dict(value)

    def set_wifi(self, raw):
        with self._lock:
            value = validate_wifi(raw, self._data["wifi"])
            self._data["wifi"] = value
            self._save()
        return self.wifi_public()

    def _save(self):
        directory = os.path.dirname(os.path.abspath(self.path))
        os.makedirs(directory, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=directory, prefix=".hri-settings-", suffix=".yaml")
        try:
            os.fchmod(fd, 0o600)
            with os.fdopen(fd, "w") as f:
                yaml.safe_dump(self._data, f, sort_keys=True)
            os.replace(tmp, self.path)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise
