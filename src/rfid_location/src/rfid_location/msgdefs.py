"""The advanrobot_msgs message definitions, registered into a rosbags typestore.

A copy of the .msg text lives here so that the package writes bags where no catkin workspace exists; the test
suite checks that the copy equals src/advanrobot_msgs/msg/*.msg. Bags are READ with the definitions they carry
(`bag_typestore`: every ROS 1 connection stores its full message definition and md5), so a bag recorded with an
older or newer TagRead decodes as it was written; the copy here only says which md5 this version expects.
"""
from __future__ import annotations

import os

from rosbags.typesys import Stores, TypesysError, get_types_from_msg, get_typestore

TAG_READ = "advanrobot_msgs/msg/TagRead"
TAG_READ_ARRAY = "advanrobot_msgs/msg/TagReadArray"

#: verbatim copies of src/advanrobot_msgs/msg/{TagRead,TagReadArray}.msg
MSG_TEXT = {
    TAG_READ: """\
# One singulation of one tag by one antenna port of one reader.
# Every read keeps its own stamp, even when a reader reports reads in batches.
time stamp            # when the reader singulated the tag, reader clock turned into ROS time [s]
string epc            # Electronic Product Code, upper-case hex, no separators (24 digits for SGTIN-96)
string reader         # name of the reader that made the read, e.g. "reader_1"
uint8 antenna         # antenna port on that reader, 1-based [port number]
string antenna_frame  # tf frame of that antenna, e.g. "antenna_1_1"
float32 rssi          # received signal strength of the backscatter [dBm]
float32 phase         # backscatter phase [rad], in [0, 2*pi)
uint32 frequency      # carrier frequency of the read [kHz], e.g. 865700
""",
    TAG_READ_ARRAY: """\
# A batch of reads, as a reader reports them; each read carries its own stamp.
Header header         # stamp: when the batch was published [s]; frame_id: unused (empty)
TagRead[] reads       # the reads of the batch, in the order the reader reported them
""",
}


def msg_texts(msg_dir=None):
    """The .msg texts by type name: from `msg_dir` (a checkout's advanrobot_msgs/msg) if given, else the copy."""
    if msg_dir is None:
        return dict(MSG_TEXT)
    out = {}
    for name in MSG_TEXT:
        with open(os.path.join(msg_dir, name.rsplit("/", 1)[1] + ".msg")) as f:
            out[name] = f.read()
    return out


#: tf2_msgs/TFMessage is not in rosbags' ROS 1 store; its definition is one line (tf2_msgs/msg/TFMessage.msg)
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
TF_MESSAGE_TEXT = "geometry_msgs/TransformStamped[] transforms\n"


def typestore(msg_dir=None):
    """A ROS 1 Noetic typestore that also knows advanrobot_msgs/TagRead, TagReadArray and tf2_msgs/TFMessage."""
    store = get_typestore(Stores.ROS1_NOETIC)
    types = dict(get_types_from_msg(TF_MESSAGE_TEXT, TF_MESSAGE)) if TF_MESSAGE not in store.types else {}
    for name, text in msg_texts(msg_dir).items():
        types.update(get_types_from_msg(text, name))
    store.register(types)
    return store


class DefinitionError(ValueError):
    """A bag's message definition cannot be used: the message names the topic, the type and both md5s."""


def _short(msgtype):
    return msgtype.replace("/msg/", "/")


def bag_typestore(connections, required=None):
    """A typestore that decodes `connections` (rosbags Connection) with the definitions stored in the bag.

    Each connection's definition text is parsed and checked against the md5 stored with it (a mismatch means a
    damaged bag). Where the md5 differs from the one this package expects (`typestore()`), the bag is still read
    if its type has every field the tool needs (`required`: {msgtype: set of field names}); else DefinitionError
    names the type, both md5s and the missing fields. Returns (store, notes), notes saying what was read by a
    definition other than ours.
    """
    required = required or {}
    ours = typestore()
    store = get_typestore(Stores.EMPTY)
    notes, done = [], {}
    for c in connections:
        if c.msgtype in done:
            if done[c.msgtype] != c.digest:
                raise DefinitionError(f"topic {c.topic}: type {_short(c.msgtype)} has md5 {c.digest} here and "
                                      f"{done[c.msgtype]} on another connection of the same bag; split the bag")
            continue
        expected = ours.generate_msgdef(c.msgtype)[1] if c.msgtype in ours.types else None
        text = getattr(c.msgdef, "data", c.msgdef) or ""  # rosbags >= 0.10.10: a MessageDefinition, else a str
        if not text.strip():
            if expected != c.digest:
                raise DefinitionError(f"topic {c.topic}: the bag stores no definition of {_short(c.msgtype)} (md5 "
                                      f"{c.digest}) and this tool knows "
                                      f"{'md5 ' + expected if expected else 'no such type'}; re-record the bag")
            text = ours.generate_msgdef(c.msgtype)[0]
        try:
            store.register(get_types_from_msg(text, c.msgtype))
            got = store.generate_msgdef(c.msgtype)[1]
        except (TypesysError, KeyError, ValueError) as e:
            raise DefinitionError(f"topic {c.topic}: the definition of {_short(c.msgtype)} stored in the bag (md5 "
                                  f"{c.digest}) cannot be parsed or clashes with another of its types ({e})") from e
        if got != c.digest:
            raise DefinitionError(f"topic {c.topic}: the definition of {_short(c.msgtype)} stored in the bag hashes "
                                  f"to md5 {got}, not to the md5 {c.digest} stored with it; the bag is damaged")
        done[c.msgtype] = c.digest
        if expected is not None and expected != c.digest:
            for name, fields in required.items():
                if name not in store.types:
                    continue
                have = set(store.types[name].__dataclass_fields__)
                missing = sorted(set(fields) - have)
                if missing:
                    raise DefinitionError(
                        f"topic {c.topic}: the bag's {_short(c.msgtype)} has md5 {c.digest}, this tool expects "
                        f"{expected}, and its {_short(name)} lacks the fields {', '.join(missing)} the tool needs "
                        f"(it has {', '.join(sorted(have - {'__msgtype__'}))}); convert the bag to the current "
                        "advanrobot_msgs or use the tool version it was recorded with")
            notes.append(f"topic {c.topic}: {_short(c.msgtype)} md5 {c.digest} (this tool's: {expected}) read with "
                         "the bag's own definition; the fields needed are there")
    return store, notes
