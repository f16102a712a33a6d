"""Message and service classes by type name (roslib, no rospy), and call_service arguments to a request."""
import roslib.message

from advanrobot_hri import conversions


class UnknownTypeError(LookupError):
    """A type name that no built package provides."""


def message_class(type_name):
    """The genpy class of `pkg/Type` (also `pkg/msg/Type`)."""
    return _lookup(roslib.message.get_message_class, type_name, "msg", "message")


def service_class(type_name):
    """The genpy service class of `pkg/Type` (also `pkg/srv/Type`)."""
    return _lookup(roslib.message.get_service_class, type_name, "srv", "service")


def _lookup(getter, type_name, folder, kind):
    try:
        cls = getter(type_name.replace(f"/{folder}/", "/"))
    except (ImportError, ValueError, AttributeError):
        cls = None
    if cls is None:
        raise UnknownTypeError(f"unknown {kind} type {type_name}; is its package built and sourced?")
    return cls


def args_to_request(request_class, args):
    """call_service args: an object of fields, or a list in field order (rosbridge accepts both)."""
    if isinstance(args, list):
        fields = request_class.__slots__
        if len(args) > len(fields):
            raise conversions.ConversionError(f"args: {request_class._type} takes at most {len(fields)} fields")
        args = dict(zip(fields, args))
    return conversions.dict_to_message(request_class, args, message_class, "args")
