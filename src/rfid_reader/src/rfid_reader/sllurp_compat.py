"""The one place that knows which sllurp the driver runs on; the rest of rfid_reader imports sllurp from here.

Supported and tested: sllurp 3.0.5 (requirements.txt; sllurp 3 needs Python >= 3.10) and 2.0.1, the newest
release that installs on Python 3.8, ROS Noetic's (constraints-py38.txt; PyPI has no 2.1). Between the two
(github.com/sllurp/sllurp v2.0.1..v3.0.5, both formatted alike) nothing the driver uses changed: the
LLRPReaderConfig keys and defaults, the LLRPReaderState names and numbers, the client's state / message /
tag-report callbacks, getROSpec(force_new=), disconnect() and hard_disconnect(), the handshake, stop and
lost-connection sequences, and the TagReportData field names are the same. 3.x dropped Python 2 and < 3.10,
reformatted the code, added GPI port configuration and changed access-spec (tag write) targets, none of which
the driver uses. So no version switch is needed, and none is written.

What does differ between sllurp releases, silently: `LLRPReaderConfig` sets only the keys it knows and ignores the
others. On the release before 2.0.1 (0.6.0, what an old `pip install sllurp` left behind) `tx_power_dbm` and
`keepalive_interval` do not exist, so the driver's power and keepalive settings would be dropped without a word
(maximum power, sllurp's 60 s keepalive). reader_config() refuses such a sllurp instead, naming the settings.
"""
import sllurp
from sllurp.llrp import LLRPReaderClient, LLRPReaderConfig, LLRPReaderState
from sllurp.llrp_errors import LLRPError, ReaderConfigurationError

__all__ = [
    "LLRPError", "LLRPReaderClient", "LLRPReaderState", "ReaderConfigurationError", "SllurpVersionError",
    "SLLURP_VERSION", "TESTED_VERSIONS", "reader_config", "unknown_settings", "untested_version_note",
]

SLLURP_VERSION = sllurp.__version__
TESTED_VERSIONS = ("2.0.1", "3.0.5")  # 2.0.1 on Python 3.8 (tools/test_py38.sh), 3.0.5 on Debian's 3.11


class SllurpVersionError(RuntimeError):
    """The installed sllurp cannot carry out the driver's configuration (says which settings and what to install)."""


def unknown_settings(settings, config_cls=LLRPReaderConfig):
    """Keys of `settings` that `config_cls` would ignore: sllurp applies only attributes its defaults define."""
    defaults = config_cls()
    return sorted(key for key in settings if not hasattr(defaults, key))


def reader_config(settings, config_cls=LLRPReaderConfig, version=SLLURP_VERSION):
    """`config_cls(settings)`, or SllurpVersionError if this sllurp would silently drop any of the settings."""
    unknown = unknown_settings(settings, config_cls)
    if unknown:
        raise SllurpVersionError(
            f"sllurp {version} ignores the reader setting(s) {', '.join(unknown)}; install sllurp==3.0.5 "
            "(Python >= 3.10) or sllurp==2.0.1 (Python 3.8)")
    return config_cls(settings)


def untested_version_note(version=SLLURP_VERSION):
    """A warning text when `version` is not one the tests ran on, else ""."""
    if version in TESTED_VERSIONS:
        return ""
    return (f"sllurp {version} is not one of the tested versions ({', '.join(TESTED_VERSIONS)}); if reads or the "
            "reconnect misbehave, install a tested one")
