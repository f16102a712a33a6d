"""The dynamic_reconfigure description of the reconfigurable parameters, built without the cfg generator.

Why: Debian 12's ROS packages ship the dynamic_reconfigure Python server but not its CMake macros
(`generate_dynamic_reconfigure_options`), so the `RfidNavConfig` module that cfg/RfidNav.cfg would
generate is built here at run time in the same shape (config_description, defaults, min, max, level,
type). cfg/RfidNav.cfg declares the same parameters for builds that have the macros; a unit test keeps
both lists equal. The bounds are wide on purpose: the server only clamps, while NavConfig refuses a bad
value with a message naming the parameter and the node keeps the old value.
"""
import types

from rfid_driven_nav.config import NavConfig

# name, type, description
RECONFIGURABLE = (
    ("th_twist", "double", "R >= th_twist enters TWIST [items/s]"),
    ("th_journey", "double", "R <= th_journey returns to JOURNEY, < th_twist [items/s]"),
    ("window_s", "double", "T, window of new identifications [s]"),
    ("max_twist_s", "double", "longest stop per TWIST [s]"),
    ("cooldown_s", "double", "TWIST held off at most this long after a forced resume [s]"),
    ("watchdog_s", "double", "no reads for this long: warn, never stay stopped [s]"),
    ("twist_enabled", "bool", "twist in place while stopped (configuration C) or just stop (B)"),
    ("twist_amplitude_rad", "double", "yaw swing either side of the heading [rad]"),
    ("twist_angular_speed_rad_s", "double", "angular speed while twisting [rad/s]"),
)

_BOUND = 1.0e9


def config_type(defaults=None):
    """A stand-in for the generated RfidNavConfig module: what dynamic_reconfigure.server.Server reads."""
    defaults = defaults or NavConfig()
    parameters = []
    for name, kind, description in RECONFIGURABLE:
        value = getattr(defaults, name)
        parameters.append({
            "name": name, "type": kind, "default": value, "level": 0, "description": description,
            "min": False if kind == "bool" else -_BOUND, "max": True if kind == "bool" else _BOUND,
            "edit_method": "", "ctype": kind, "cconsttype": f"const {kind}",
        })
    description = {"name": "Default", "type": "", "state": True, "cstate": "true", "id": 0, "parent": 0,
                   "parameters": parameters, "groups": [], "class": "DEFAULT", "parentclass": "",
                   "parentname": "Default", "field": "default", "upper": "DEFAULT", "lower": "groups"}
    return types.SimpleNamespace(
        config_description=description,
        defaults={p["name"]: p["default"] for p in parameters},
        min={p["name"]: p["min"] for p in parameters},
        max={p["name"]: p["max"] for p in parameters},
        level={p["name"]: p["level"] for p in parameters},
        type={p["name"]: p["type"] for p in parameters},
        all_level=0,
    )
