"""RFID reader drivers (LLRP through sllurp) publishing advanrobot_msgs/TagReadArray."""
