"""The mission manager's parameters: defaults, and bad values refused naming the parameter."""
import pytest

from mission_manager.config import ConfigError, MissionManagerConfig


def _get(tmp_path, **params):
    values = {"site_dir": str(tmp_path), **params}
    return lambda name, default: values.get(name, default)


def test_defaults(tmp_path):
    cfg = MissionManagerConfig.from_params(_get(tmp_path))
    assert cfg.tuning_miss_tolerance == 0.001 and cfg.tuning_history == 12 and cfg.site_dir == str(tmp_path)


@pytest.mark.parametrize(("params", "expected"), [
    ({"tuning_history": 7}, "~tuning_history must be an integer >= 8"),
    ({"tuning_history": 6.5}, "~tuning_history must be an integer"),
    ({"tuning_history": True}, "~tuning_history must be an integer"),
    ({"tuning_miss_tolerance": 0.9}, "~tuning_miss_tolerance must be <= 0.5"),
    ({"tuning_miss_tolerance": -0.1}, "~tuning_miss_tolerance must be >= 0"),
    ({"tuning_confidence_z": -1}, "~tuning_confidence_z must be >= 0"),
    ({"tuning_max_trials": 0}, "~tuning_max_trials must be an integer >= 1"),
    ({"settle_s": "1"}, "~settle_s must be a number"),
    ({"site_dir": ""}, "~site_dir must name the site folder"),
    ({"map_saver_cmd": ""}, "~map_saver_cmd must be a command line"),
])
def test_bad_values_name_the_parameter(tmp_path, params, expected):
    with pytest.raises(ConfigError, match=expected.replace(".", r"\.")):
        MissionManagerConfig.from_params(_get(tmp_path, **params))
