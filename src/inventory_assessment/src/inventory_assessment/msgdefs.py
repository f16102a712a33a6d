"""The advanrobot_msgs/TagRead definition this tool expects, and decoding bags with the definitions they carry.

Every ROS 1 bag connection stores the full message definition and its md5, so bags are decoded with THEIR
definitions (`bag_typestore`), not through a path into a source tree: `pip install` needs no catkin workspace. The
copy of the .msg text below only gives the md5 this version expects (the test suite checks it equals
src/advanrobot_msgs/msg/*.msg); a bag whose TagRead has another md5 is read when it has the fields the tool needs
(`REQUIRED_FIELDS`), else refused with a message naming the type and both md5s.
rosbags is imported here, and this module only where bags are read (rosbags is slow to import).
"""
from __future__ import annotations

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

#: the fields inventory-assessment reads from /rfid/reads
REQUIRED_FIELDS = {TAG_READ_ARRAY: {"reads"}, TAG_READ: {"stamp", "epc"}}


def expected_typestore():
    """A ROS 1 Noetic typestore with this version's TagRead and TagReadArray registered."""
    store = get_typestore(Stores.ROS1_NOETIC)
    types = {}
    for name, text in MSG_TEXT.items():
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
    ours = expected_typestore()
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
