"""Who may do which ROS operation through the websocket: a per-role allow-list, deny by default (issue 17).

The list lives in one reviewed YAML file (config/access.yaml, the node's ~access_file), loaded and validated at
start: a bad file stops the node with a message naming the entry. Each rule grants one operation on one exact ROS
name and type to some roles; a publisher's rule can also bound what the message carries:

    rules:
      - op: publish                    # subscribe | publish | call_service | action
        name: /teleop/cmd_vel          # exact, global: no patterns (a pattern would grant names nobody reviewed)
        type: geometry_msgs/Twist
        roles: [operator, admin]
        fields:                        # dotted paths; a missing field is checked at its ROS default (0 or "")
          linear.x: {min: -0.3, max: 0.3}
      - op: action                     # the goal and cancel topics of an action, and its status/feedback/result
        name: /task_manager
        type: advanrobot_msgs/TaskAction
        roles: [operator]
        fields:                        # paths inside the goal (TaskGoal), not the TaskActionGoal envelope
          type: {enum: [0, 1]}
        requester: requested_by        # the bridge writes the session's user name here, whatever the client sent

No rospy here: the node passes the log function, and the type check gets a message-class resolver.
"""
import collections
import math
import re
import threading

import yaml

from advanrobot_hri.users import ROLES

OPS = ("subscribe", "publish", "call_service", "action")
_NAME = re.compile(r"^(/[A-Za-z][A-Za-z0-9_]*)+$")
_TYPE = re.compile(r"^[A-Za-z][A-Za-z0-9_]*/(msg/|srv/)?[A-Za-z][A-Za-z0-9_]*$")
_FIELD = re.compile(r"^[A-Za-z][A-Za-z0-9_]*(\.[A-Za-z][A-Za-z0-9_]*)*$")
_RULE_KEYS = {"op", "name", "type", "roles", "fields", "requester", "why"}
GOAL_ID_TYPE = "actionlib_msgs/GoalID"
STATUS_TYPE = "actionlib_msgs/GoalStatusArray"
_NUMERIC_SLOTS = {"int8", "uint8", "int16", "uint16", "int32", "uint32", "int64", "uint64", "float32", "float64",
                  "byte", "char", "bool"}


class AccessError(ValueError):
    """A bad access file; the message names the file and the entry."""


class AccessDeniedError(Exception):
    """An operation the session's role may not do; the text says what and, when another role may, which."""


def normal_type(type_name):
    """`pkg/msg/Type` and `pkg/srv/Type` are `pkg/Type` (rosbridge clients send either)."""
    return type_name.replace("/msg/", "/").replace("/srv/", "/") if isinstance(type_name, str) else type_name


class FieldBound:
    """What one field of a published message may hold: a closed range of numbers, or one of some values."""

    def __init__(self, path, low=None, high=None, enum=None):
        self.path = path
        self.low, self.high, self.enum = low, high, enum

    @property
    def numeric(self):
        return self.enum is None or all(_is_number(v) for v in self.enum)

    def check(self, msg):
        """None when `msg` (a JSON dict) satisfies the bound, else the reason."""
        value = msg
        for part in self.path.split("."):
            if value is None:
                break
            if not isinstance(value, dict):
                return f"{self.path}: expected an object on the way, got {type(value).__name__}"
            value = value.get(part)
        if value is None:   # absent: ROS fills the field with its default, which must be allowed too
            value = 0 if self.numeric else ""
        if self.enum is not None:
            if isinstance(value, bool) or not any(value == v and type(value) is not bool for v in self.enum):
                return f"{self.path}={value!r} is not one of {self.enum}"
            return None
        if not _is_number(value) or not math.isfinite(value):
            return f"{self.path} must be a finite number, got {value!r}"
        if not self.low <= value <= self.high:
            return f"{self.path}={value!r} is outside [{self.low}, {self.high}]"
        return None

    def describe(self):
        if self.enum is not None:
            return f"{self.path} in {self.enum}"
        return f"{self.low} <= {self.path} <= {self.high}"


def _is_number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool)


class Grant:
    """One operation on one topic or service for one role, as the bridge checks it (an action rule gives five)."""

    def __init__(self, kind, name, type_name, rule, bounds=(), requester=None, prefix=""):
        self.kind = kind             # subscribe | publish | call_service
        self.name = name
        self.type = type_name
        self.rule = rule             # "access.yaml: rules[3] (action /task_manager)", for messages
        self.bounds = tuple(bounds)  # FieldBound, paths relative to `prefix` of the message
        self.requester = requester   # field (relative to prefix) the session's user name is written into
        self.prefix = prefix         # "goal" for an action's goal topic

    def carry(self, msg, username):
        """The message to publish: bounds checked (AccessDeniedError), requester written from the session."""
        inner = msg
        if self.prefix:
            inner = msg.get(self.prefix, {})
            if inner is None:
                inner = {}
            if not isinstance(inner, dict):
                raise AccessDeniedError(f"publish {self.name}: '{self.prefix}' must be an object")
        for bound in self.bounds:
            reason = bound.check(inner)
            if reason is not None:
                where = self.prefix + "." if self.prefix else ""
                raise AccessDeniedError(f"publish {self.name}: {where}{reason}")
        if self.requester is not None:
            inner = {**inner, self.requester: username}
            msg = {**msg, self.prefix: inner} if self.prefix else inner
        return msg


class AccessPolicy:
    """The grants of every role, from the rules of the access file. `grant(role, kind, name)` or None."""

    def __init__(self, grants=(), source="access policy"):
        self.source = source
        self._grants = {}
        for role, grant in grants:
            self._grants[(role, grant.kind, grant.name)] = grant

    @classmethod
    def load(cls, path):
        try:
            with open(path, encoding="utf-8") as stream:
                data = yaml.safe_load(stream)
        except OSError as exc:
            raise AccessError(f"cannot read the access file {path}: {exc}") from None
        except yaml.YAMLError as exc:
            raise AccessError(f"{path} is not valid YAML: {exc}") from None
        return cls.from_mapping(data, path)

    @classmethod
    def from_mapping(cls, data, where="access policy"):
        if not isinstance(data, dict) or set(data) != {"rules"} or not isinstance(data["rules"], list):
            raise AccessError(f"{where}: expected a mapping with one key, 'rules', a list of rules")
        grants = []
        seen = {}
        for index, raw in enumerate(data["rules"]):
            for role, grant in _parse_rule(raw, f"{where}: rules[{index}]"):
                key = (role, grant.kind, grant.name)
                if key in seen:
                    raise AccessError(f"{grant.rule}: {grant.kind} {grant.name} for {role} is already granted by "
                                      f"{seen[key]}; one rule per role, operation and name")
                seen[key] = grant.rule
                grants.append((role, grant))
        return cls(grants, where)

    def grant(self, role, kind, name):
        return self._grants.get((role, kind, name))

    def grants(self):
        """[(role, Grant)] sorted, for the tests and the README."""
        return sorted(((role, g) for (role, _k, _n), g in self._grants.items()),
                      key=lambda rg: (rg[1].kind, rg[1].name, rg[0]))

    def roles_with(self, kind, name):
        return sorted(role for (role, k, n) in self._grants if (k, n) == (kind, name))

    def check_types(self, message_class, service_class):
        """Every rule's type exists and every bounded field is a number or string of that type (AccessError
        naming the rule): a typo in the file stops the node instead of silently granting nothing."""
        for _role, grant in self.grants():
            try:
                cls = service_class(grant.type) if grant.kind == "call_service" else message_class(grant.type)
            except LookupError as exc:
                raise AccessError(f"{grant.rule}: {exc}") from None
            for bound in grant.bounds:
                path = f"{grant.prefix}.{bound.path}" if grant.prefix else bound.path
                slot = _slot_type(cls, path, message_class)
                if slot is None:
                    raise AccessError(f"{grant.rule}: {grant.type} has no field {path}")
                if (slot in _NUMERIC_SLOTS) != bound.numeric:
                    raise AccessError(f"{grant.rule}: {grant.type} field {path} is {slot}; the bound "
                                      f"{bound.describe()} does not fit it")
            if grant.requester is not None:
                path = f"{grant.prefix}.{grant.requester}" if grant.prefix else grant.requester
                if _slot_type(cls, path, message_class) != "string":
                    raise AccessError(f"{grant.rule}: requester {path} is not a string field of {grant.type}")


def _slot_type(cls, path, message_class):
    """The slot type of a dotted path in a genpy class (a scalar type name), or None."""
    parts = path.split(".")
    for depth, part in enumerate(parts):
        slots = dict(zip(cls.__slots__, cls._slot_types))
        if part not in slots:
            return None
        slot = slots[part]
        if depth == len(parts) - 1:
            return slot
        if "[" in slot or "/" not in slot and slot != "Header":
            return None
        try:
            cls = message_class("std_msgs/Header" if slot == "Header" else slot)
        except LookupError:
            return None
    return None


def _parse_rule(raw, where):
    """[(role, Grant)] of one rule; AccessError naming the rule."""
    if not isinstance(raw, dict):
        raise AccessError(f"{where}: a rule must be a mapping with op, name, type and roles")
    op, name, type_name = raw.get("op"), raw.get("name"), raw.get("type")
    where = f"{where} ({op} {name})"
    unknown = sorted(set(raw) - _RULE_KEYS)
    if unknown:
        raise AccessError(f"{where}: unknown key(s) {unknown}; a rule has {sorted(_RULE_KEYS)}")
    if op not in OPS:
        raise AccessError(f"{where}: op must be one of {', '.join(OPS)}, got {op!r}")
    if not isinstance(name, str) or not _NAME.match(name):
        raise AccessError(f"{where}: name must be an exact global ROS name such as /teleop/cmd_vel, got {name!r}")
    if not isinstance(type_name, str) or not _TYPE.match(type_name):
        raise AccessError(f"{where}: type must be a ROS type such as geometry_msgs/Twist, got {type_name!r}")
    type_name = normal_type(type_name)
    roles = raw.get("roles")
    if not isinstance(roles, list) or not roles or any(r not in ROLES for r in roles) or len(set(roles)) != len(roles):
        raise AccessError(f"{where}: roles must be a non-empty list of distinct roles among {', '.join(ROLES)}, "
                          f"got {roles!r}")
    bounds = _parse_fields(raw.get("fields"), op, where)
    requester = raw.get("requester")
    if requester is not None and (op != "action" or not isinstance(requester, str) or not _FIELD.match(requester)):
        raise AccessError(f"{where}: requester is the goal field (a name) an action rule fills from the session")
    if op == "action":
        if not type_name.endswith("Action"):
            raise AccessError(f"{where}: an action rule's type is the action's, such as advanrobot_msgs/TaskAction")
        base = type_name[:-len("Action")]
        grants = [Grant("publish", name + "/goal", base + "ActionGoal", where, bounds, requester, prefix="goal"),
                  Grant("publish", name + "/cancel", GOAL_ID_TYPE, where),
                  Grant("subscribe", name + "/status", STATUS_TYPE, where),
                  Grant("subscribe", name + "/feedback", base + "ActionFeedback", where),
                  Grant("subscribe", name + "/result", base + "ActionResult", where)]
    else:
        grants = [Grant(op, name, type_name, where, bounds)]
    return [(role, grant) for role in roles for grant in grants]


def _parse_fields(fields, op, where):
    if fields is None:
        return []
    if op not in ("publish", "action"):
        raise AccessError(f"{where}: only publish and action rules bound fields")
    if not isinstance(fields, dict) or not fields:
        raise AccessError(f"{where}: fields must be a mapping of field path to {{min, max}} or {{enum}}")
    bounds = []
    for path, spec in fields.items():
        at = f"{where} field {path!r}"
        if not isinstance(path, str) or not _FIELD.match(path):
            raise AccessError(f"{at}: a field path is dotted names such as linear.x")
        if not isinstance(spec, dict) or set(spec) not in ({"min", "max"}, {"enum"}):
            raise AccessError(f"{at}: give either min and max, or enum")
        if "enum" in spec:
            values = spec["enum"]
            if (not isinstance(values, list) or not values
                    or not (all(_is_number(v) for v in values) or all(isinstance(v, str) for v in values))):
                raise AccessError(f"{at}: enum must be a non-empty list of numbers or of strings")
            bounds.append(FieldBound(path, enum=list(values)))
        else:
            low, high = spec["min"], spec["max"]
            if not (_is_number(low) and _is_number(high) and math.isfinite(low) and math.isfinite(high)
                    and low <= high):
                raise AccessError(f"{at}: min and max must be finite numbers with min <= max")
            bounds.append(FieldBound(path, low=low, high=high))
    return bounds


class AccessGate:
    """The policy as the bridge applies it to one session's ops; refusals are logged with the user, at most once
    per `log_period_s` for the same user, operation and name (with the count of those not logged)."""

    MAX_LOG_KEYS = 1000

    def __init__(self, policy, log=None, clock=None, log_period_s=60.0):
        self.policy = policy
        self._log = log
        self._clock = clock
        self._period = log_period_s
        self._lock = threading.Lock()
        self._logged = collections.OrderedDict()   # (user, kind, name) -> [last logged at, not logged since]
        self.refused = 0

    def _grant(self, session, kind, name, type_name=None):
        grant = self.policy.grant(session.role, kind, name)
        if grant is None:
            others = [r for r in self.policy.roles_with(kind, name) if r != session.role]
            hint = (f"it needs the {' or '.join(others)} role" if others else
                    "it is not in the access list of any role (deny by default)")
            raise AccessDeniedError(f"{kind} {name} is not allowed for {session.username} ({session.role}): {hint}")
        if type_name and normal_type(type_name) != grant.type:
            raise AccessDeniedError(f"{kind} {name} is allowed as {grant.type} only, not {type_name}")
        return grant

    def subscribe(self, session, topic, type_name):
        """The type to subscribe with (the granted one)."""
        return self._grant(session, "subscribe", topic, type_name).type

    def advertise(self, session, topic, type_name):
        return self._grant(session, "publish", topic, type_name).type

    def publish(self, session, topic, msg):
        """The message to publish (bounds checked, requester set); AccessDeniedError otherwise."""
        grant = self._grant(session, "publish", topic)
        try:
            return grant.carry(msg, session.username)
        except AccessDeniedError as exc:
            others = [r for r in self.policy.roles_with("publish", topic) if r != session.role
                      and _carries(self.policy.grant(r, "publish", topic), msg)]
            if others:
                raise AccessDeniedError(f"{exc}: that needs the {' or '.join(others)} role; {session.username} is an "
                                   f"{session.role}") from None
            raise

    def call_service(self, session, service, type_name):
        return self._grant(session, "call_service", service, type_name).type

    def note_refusal(self, session, op, name, reason, peer=""):
        """Logs a refusal (throttled per user, op and name)."""
        with self._lock:
            self.refused += 1
            if self._log is None:
                return
            now = self._clock() if self._clock is not None else 0.0
            key = (session.username, op, name)
            entry = self._logged.get(key)
            if entry is not None and now - entry[0] < self._period:
                entry[1] += 1
                return
            suppressed = entry[1] if entry is not None else 0
            self._logged[key] = [now, 0]
            self._logged.move_to_end(key)
            while len(self._logged) > self.MAX_LOG_KEYS:
                self._logged.popitem(last=False)
        more = f" (and {suppressed} more like it since the last report)" if suppressed else ""
        self._log(f"hri_server: refused {op} {name} for {session.username} ({session.role})"
                  f"{' from ' + peer if peer else ''}: {reason}{more}")


def _carries(grant, msg):
    try:
        grant.carry(msg, "")
        return True
    except AccessDeniedError:
        return False


def deny_all():
    """The gate of a bridge given no policy: nothing is allowed."""
    return AccessGate(AccessPolicy((), "no access policy"))
