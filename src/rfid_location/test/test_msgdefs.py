import os
import subprocess
import sys

from rfid_location import msgdefs

MSG_DIR = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", "..", "advanrobot_msgs", "msg"))


def test_shipped_copy_equals_the_message_files():
    if not os.path.isdir(MSG_DIR):
        import pytest

        pytest.skip("no advanrobot_msgs checkout next to this package (pip-installed copy)")
    assert msgdefs.msg_texts(MSG_DIR) == msgdefs.MSG_TEXT


def test_typestore_knows_the_types_with_the_noetic_md5():
    store = msgdefs.typestore()
    _text, md5 = store.generate_msgdef(msgdefs.TF_MESSAGE)
    assert md5 == "94810edda583a504dfda3829e70d7eec"  # tf2_msgs/TFMessage in ROS Noetic
    assert set(store.types[msgdefs.TAG_READ].__dataclass_fields__) >= {"stamp", "epc", "rssi", "antenna_frame"}


def test_package_imports_without_rospy():
    code = ("import sys; import rfid_location.cli, rfid_location.bag, rfid_location.bayes, rfid_location.plots;"
            "bad = [m for m in sys.modules if m.split('.')[0] in ('rospy', 'advanrobot_msgs', 'genpy', 'rosbag')];"
            "print(bad); sys.exit(1 if bad else 0)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
