"""Bags are decoded with the message definitions stored in them (each connection's msgdef, checked by md5)."""
import numpy as np
import pytest
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from rfid_location import msgdefs
from rfid_location.bag import READS_TOPIC, BagWriter, read_run
from rfid_location.cli import main
from rfid_location.data import LocationError

#: a TagRead of another layout: a field in front (every offset moves) and the antenna port wider
TAG_READ_V2 = """\
uint16 channel
time stamp
string epc
string reader
uint16 antenna
string antenna_frame
float32 rssi
float32 phase
uint32 frequency
"""
#: a TagRead without the epc the tools need
TAG_READ_NO_EPC = "time stamp\nuint64 tag_serial\nstring antenna_frame\nfloat32 rssi\nfloat32 phase\nuint32 frequency\n"


def _store(tag_read_text):
    """A Noetic typestore whose advanrobot_msgs/TagRead is `tag_read_text`."""
    store = get_typestore(Stores.ROS1_NOETIC)
    types = dict(get_types_from_msg(msgdefs.TF_MESSAGE_TEXT, msgdefs.TF_MESSAGE))
    types.update(get_types_from_msg(tag_read_text, msgdefs.TAG_READ))
    types.update(get_types_from_msg(msgdefs.MSG_TEXT[msgdefs.TAG_READ_ARRAY], msgdefs.TAG_READ_ARRAY))
    store.register(types)
    return store


def _write_bag(path, tag_read_text, n=40):
    """A bag with /tf_static, /tf and /rfid/reads whose TagRead has the definition `tag_read_text`."""
    with BagWriter(str(path)) as w:
        store = _store(tag_read_text)
        w.write_static(0.0, [("base_footprint", "antenna_1_1", (0, 0.2, 0.5), (0, 0, 0, 1))])
        for k in range(n):
            t = 1.0 + 0.1 * k
            w.write_tf(t, [("map", "base_footprint", (0.05 * k, 0, 0), (0, 0, 0, 1))])
        T = store.types
        fields = set(T[msgdefs.TAG_READ].__dataclass_fields__)
        reads = []
        for k in range(1, n - 1):
            values = {"stamp": T["builtin_interfaces/msg/Time"](sec=1, nanosec=k * 100_000_000),
                      "epc": f"{k % 4 + 1:024X}", "reader": "reader_1", "antenna": 300, "channel": 7,
                      "antenna_frame": "antenna_1_1", "rssi": -50.0 - k % 5, "phase": 0.5, "frequency": 866300,
                      "tag_serial": k % 4 + 1}
            reads.append(T[msgdefs.TAG_READ](**{f: values[f] for f in fields if f != "__msgtype__"}))
        msg = T[msgdefs.TAG_READ_ARRAY](header=T["std_msgs/msg/Header"](seq=0, stamp=reads[0].stamp, frame_id=""),
                                        reads=reads)
        conn = w.writer.add_connection(READS_TOPIC, msgdefs.TAG_READ_ARRAY, typestore=store)
        w.writer.write(conn, 2 * 10**9, store.serialize_ros1(msg, msgdefs.TAG_READ_ARRAY))
    return str(path)


def _store_md5(tag_read_text):
    return _store(tag_read_text).generate_msgdef(msgdefs.TAG_READ_ARRAY)[1]


def test_the_layout_of_a_bag_is_its_own(tmp_path):
    """A TagRead with another layout (another md5) is read field by field, as it was written."""
    bag = _write_bag(tmp_path / "v2.bag", TAG_READ_V2)
    run = read_run(bag, progress=False)
    assert len(run.reads) == 38
    assert set(run.reads.epc.tolist()) == {f"{k:024X}" for k in (1, 2, 3, 4)}
    assert np.all(run.reads.rssi <= -50.0) and np.all(run.reads.frequency == 866300)
    ours = msgdefs.typestore().generate_msgdef(msgdefs.TAG_READ_ARRAY)[1]
    (note,) = (n for n in run.notes if n.startswith("topic "))  # besides the notes on constant columns
    assert _store_md5(TAG_READ_V2) in note and ours in note


def test_a_layout_without_the_needed_fields_is_refused_naming_type_and_both_md5s(tmp_path, capsys):
    bag = _write_bag(tmp_path / "noepc.bag", TAG_READ_NO_EPC)
    ours = msgdefs.typestore().generate_msgdef(msgdefs.TAG_READ_ARRAY)[1]
    with pytest.raises(LocationError) as e:
        read_run(bag, progress=False)
    text = str(e.value)
    assert "advanrobot_msgs/TagReadArray" in text and "lacks the fields epc" in text
    assert _store_md5(TAG_READ_NO_EPC) in text and ours in text
    gt = tmp_path / "gt.csv"
    gt.write_text("epc,x,y,z,block,reference\n" + f"{1:024X},1,1,1,R1:front:1:1,1\n")
    assert main(["train", bag, "--ground-truth", str(gt), "--model", str(tmp_path / "m.npz"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and ours in err


def test_the_current_layout_reads_without_a_note(synthetic):
    bag, _gt, _ = synthetic
    assert read_run(bag, progress=False).notes == []
