"""ROS message <-> JSON dictionaries, as rosbridge v2 encodes them, done generically from each message class's
`__slots__` and `_slot_types` (so any message type the page names works, with no per-type code).

Encoding (rosbridge's): time and duration as {"secs", "nsecs"}; uint8[] and char[] as base64 text (a list of
integers is accepted too on the way in); other arrays as lists; floats that are NaN or infinite become null, since
JSON has no such numbers (a browser's JSON.parse would refuse the whole message). Fields missing from an incoming
dictionary keep their defaults; unknown fields and wrong types are refused with the field's path in the message.
"""
import base64
import binascii
import math
import re

import genpy

_INT_RANGES = {
    "int8": (-2 ** 7, 2 ** 7 - 1), "uint8": (0, 2 ** 8 - 1), "byte": (-2 ** 7, 2 ** 7 - 1), "char": (0, 2 ** 8 - 1),
    "int16": (-2 ** 15, 2 ** 15 - 1), "uint16": (0, 2 ** 16 - 1), "int32": (-2 ** 31, 2 ** 31 - 1),
    "uint32": (0, 2 ** 32 - 1), "int64": (-2 ** 63, 2 ** 63 - 1), "uint64": (0, 2 ** 64 - 1),
}
_FLOATS = ("float32", "float64")
_BYTES = ("uint8", "char")
_ARRAY = re.compile(r"^(.+)\[(\d*)\]$")


class ConversionError(ValueError):
    """An incoming dictionary does not fit the message type; the message names the field."""


def _split_array(slot_type):
    match = _ARRAY.match(slot_type)
    if not match:
        return slot_type, None, None
    return match.group(1), True, int(match.group(2)) if match.group(2) else None


def _finite(value):
    return value if math.isfinite(value) else None


def message_to_dict(msg):
    """A genpy message as a JSON-ready dictionary (rosbridge's encoding)."""
    out = {}
    for name, slot_type in zip(msg.__slots__, msg._slot_types):
        out[name] = _value_to_json(getattr(msg, name), slot_type)
    return out


def _value_to_json(value, slot_type):
    base, is_array, _length = _split_array(slot_type)
    if is_array:
        if base in _BYTES:
            raw = value if isinstance(value, (bytes, bytearray)) else bytes(value)
            return base64.b64encode(raw).decode("ascii")
        if base in _INT_RANGES or base == "bool" or base == "string":
            return list(value)
        if base in _FLOATS:
            return [_finite(v) for v in value]
        return [_value_to_json(v, base) for v in value]
    if base in _INT_RANGES or base == "bool" or base == "string":
        return value
    if base in _FLOATS:
        return _finite(value)
    if base in ("time", "duration"):
        return {"secs": value.secs, "nsecs": value.nsecs}
    return message_to_dict(value)


def dict_to_message(msg_class, data, resolve, path="msg"):
    """A new `msg_class` instance filled from `data`; `resolve(type_name)` gives nested message classes
    (roslib.message.get_message_class in the node)."""
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConversionError(f"{path}: expected an object for {msg_class._type}, got {type(data).__name__}")
    msg = msg_class()
    slots = dict(zip(msg.__slots__, msg._slot_types))
    unknown = sorted(set(data) - set(slots))
    if unknown:
        raise ConversionError(f"{path}: {msg_class._type} has no field(s) {unknown}; its fields are "
                              f"{list(slots)}")
    for name, value in data.items():
        setattr(msg, name, _value_from_json(value, slots[name], resolve, f"{path}.{name}",
                                            getattr(msg, name)))
    return msg


def _value_from_json(value, slot_type, resolve, path, current):
    base, is_array, length = _split_array(slot_type)
    if is_array:
        if base in _BYTES and isinstance(value, str):
            try:
                items = base64.b64decode(value, validate=True)
            except (binascii.Error, ValueError):
                raise ConversionError(f"{path}: expected base64 text or a list of integers for {slot_type}"
                                      ) from None
        else:
            if not isinstance(value, list):
                raise ConversionError(f"{path}: expected a list for {slot_type}, got {type(value).__name__}")
            item_current = _default_item(base, resolve)
            items = [_value_from_json(v, base, resolve, f"{path}[{i}]", item_current) for i, v in enumerate(value)]
            if base in _BYTES:
                items = bytes(items)
        if length is not None and len(items) != length:
            raise ConversionError(f"{path}: {slot_type} needs exactly {length} items, got {len(items)}")
        return items
    if base in _INT_RANGES:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConversionError(f"{path}: expected an integer ({base}), got {value!r}")
        low, high = _INT_RANGES[base]
        if not low <= value <= high:
            raise ConversionError(f"{path}: {value} is out of range for {base} [{low}, {high}]")
        return value
    if base in _FLOATS:
        if value is None:
            return math.nan
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConversionError(f"{path}: expected a number ({base}), got {value!r}")
        try:
            return float(value)
        except OverflowError:
            raise ConversionError(f"{path}: {value} is too large for {base}") from None
    if base == "bool":
        if not isinstance(value, bool):
            raise ConversionError(f"{path}: expected true or false, got {value!r}")
        return value
    if base == "string":
        if not isinstance(value, str):
            raise ConversionError(f"{path}: expected a string, got {value!r}")
        return value
    if base in ("time", "duration"):
        if not isinstance(value, dict) or set(value) - {"secs", "nsecs"}:
            raise ConversionError(f"{path}: expected {{\"secs\": int, \"nsecs\": int}} for {base}, got {value!r}")
        secs, nsecs = value.get("secs", 0), value.get("nsecs", 0)
        for part, number in (("secs", secs), ("nsecs", nsecs)):
            if isinstance(number, bool) or not isinstance(number, int):
                raise ConversionError(f"{path}.{part}: expected an integer, got {number!r}")
        kind = genpy.Time if base == "time" else genpy.Duration
        try:
            return kind(secs, nsecs)
        except (TypeError, ValueError) as exc:
            raise ConversionError(f"{path}: {exc}") from None
    msg_class = type(current) if isinstance(current, genpy.Message) else _resolve(base, resolve, path)
    return dict_to_message(msg_class, value, resolve, path)


def _default_item(base, resolve):
    if base in _INT_RANGES or base in _FLOATS or base in ("bool", "string", "time", "duration"):
        return None
    return None if resolve is None else resolve(_full_name(base))()


def _full_name(base):
    return "std_msgs/Header" if base == "Header" else base


def _resolve(base, resolve, path):
    msg_class = resolve(_full_name(base)) if resolve else None
    if msg_class is None:
        raise ConversionError(f"{path}: unknown message type {base}")
    return msg_class


def response_to_dict(response):
    """A service response (a genpy message) as rosbridge's `values`."""
    return message_to_dict(response)
