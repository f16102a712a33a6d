"""The advanrobot_msgs message definitions, registered into a rosbags typestore.

A copy of the .msg text lives here so that the package reads bags where no catkin workspace exists; the test
suite checks that the copy equals src/advanrobot_msgs/msg/*.msg. When the workspace's files are found they are
used instead (`msg_dir`), so a changed message shows up as a test failure rather than a silent mismatch.
"""
from __future__ import annotations

import os

from rosbags.typesys import Stores, get_types_from_msg, get_typestore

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
