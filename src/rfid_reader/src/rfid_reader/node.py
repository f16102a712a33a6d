"""ROS wrapper of one LLRP reader: parameters, /rfid/reads publisher, /diagnostics. Logic lives in driver.py."""
import math
import sys

import diagnostic_msgs.msg
import diagnostic_updater
import rospy

from advanrobot_common.shutdown import ShutdownGuard, install_signal_shutdown, spin
from advanrobot_msgs.msg import TagRead, TagReadArray
from rfid_reader.config import ConfigError, config_from_params
from rfid_reader.driver import LlrpDriver
from rfid_reader.sllurp_compat import SllurpVersionError

PARAM_NAMES = (
    "host", "name", "port", "reader_index", "antennas", "tx_power_dbm", "session", "mode_identifier",
    "tag_population", "region", "use_reader_frequency_table", "impinj_phase", "trust_reader_clock",
    "clock_smoothing", "antenna_frames", "connect_timeout_s", "reconnect_initial_s", "reconnect_max_s",
    "keepalive_ms",
)


def read_params():
    """The node's private parameters that are set, as a dict (names without '~'); `name` defaults to the node's."""
    params = {n: rospy.get_param("~" + n) for n in PARAM_NAMES if rospy.has_param("~" + n)}
    params.setdefault("name", rospy.get_name().rsplit("/", 1)[-1])
    return params


def tag_read_msg(read):
    """driver.StampedRead -> advanrobot_msgs/TagRead (NaN phase stays NaN: the reader did not report it)."""
    return TagRead(
        stamp=rospy.Time.from_sec(read.stamp_s), epc=read.epc, reader=read.reader, antenna=read.antenna,
        antenna_frame=read.antenna_frame, rssi=read.rssi_dbm, phase=read.phase_rad, frequency=read.frequency_khz)


class ReaderNode:
    def __init__(self, config):
        self.config = config
        self.publisher = rospy.Publisher("/rfid/reads", TagReadArray, queue_size=100)
        self._guard = ShutdownGuard.for_node(rospy)  # reads and diagnostics racing the shutdown stay quiet
        self.driver = LlrpDriver(config, self._guard(self._publish), now_s=lambda: rospy.get_time())
        self.updater = diagnostic_updater.Updater()
        self.updater.setHardwareID(f"llrp://{config.host}:{config.port}")
        self.updater.add(f"rfid_reader {config.name}", self._diagnose)
        self._timer = None

    def setup(self, timeout_s):
        """Connect and start inventory; False (and a logged hint) if the reader does not inventory in time."""
        if not self.driver.setup(timeout_s):
            if self._guard.shutting_down():
                return False  # interrupted while connecting: shutdown() stops the driver
            rospy.logerr(f"reader {self.config.name}: no inventory from {self.config.host}:{self.config.port} within "
                         f"{timeout_s:.0f} s ({self.driver.stats()['last_error'] or 'no answer'}); check the "
                         "address, the network and that the reader speaks LLRP on that port")
            self.driver.shutdown()
            return False
        self._timer = rospy.Timer(rospy.Duration(1.0), self._guard(lambda _event: self.updater.update()))
        return True

    def shutdown(self):
        if self._timer is not None:
            self._timer.shutdown()
        self.driver.shutdown()

    def _publish(self, reads):
        msg = TagReadArray(reads=[tag_read_msg(r) for r in reads])
        msg.header.stamp = rospy.Time.now()
        self.publisher.publish(msg)
        aggregated = sum(1 for r in reads if r.seen_count > 1)
        if aggregated:
            rospy.logwarn_throttle(30.0, f"reader {self.config.name}: {aggregated} read(s) with TagSeenCount > 1; "
                                         "the reader accumulates despite ROReportSpec N = 1 (see README)")

    def _diagnose(self, status):
        stats = self.driver.stats()
        level = diagnostic_msgs.msg.DiagnosticStatus
        if not stats["connected"]:
            status.summary(level.ERROR, f"not connected: {stats['last_error'] or 'connecting'}")
        elif stats["reads_total"] and any(n == 0 for n in stats["reads_by_antenna"].values()):
            status.summary(level.WARN, "inventorying; some antenna ports have no reads")
        else:
            status.summary(level.OK, "inventorying")
        status.add("connected", stats["connected"])
        status.add("reads per second", f"{stats['reads_per_second']:.1f}")
        status.add("reads total", stats["reads_total"])
        for port, count in sorted(stats["reads_by_antenna"].items()):
            status.add(f"reads antenna {port}", count)
        status.add("sessions", stats["sessions"])
        status.add("connection attempts", stats["connection_attempts"])
        status.add("aggregated reports", stats["aggregated_reports"])
        status.add("bad reports", stats["bad_reports"])
        offset = stats["clock_offset_s"]
        status.add("clock offset [s]", "n/a" if offset is None or math.isnan(offset) else f"{offset:.6f}")
        status.add("last error", stats["last_error"])
        return status


def main(argv=None):
    """Entry point of nodes/llrp_reader; returns the exit code (2: bad parameter, 1: reader unreachable,
    3: the installed sllurp cannot carry out the configuration)."""
    rospy.init_node("llrp_reader", argv=argv if argv is not None else sys.argv, disable_signals=True)
    install_signal_shutdown(rospy)
    try:
        config = config_from_params(read_params())
    except ConfigError as exc:
        rospy.logfatal(f"llrp_reader {rospy.get_name()}: {exc}; fix it in the readers YAML or on the command line")
        return 2
    try:
        node = ReaderNode(config)
    except SllurpVersionError as exc:
        rospy.logfatal(f"llrp_reader {rospy.get_name()}: {exc}")
        return 3
    rospy.on_shutdown(node.shutdown)  # before setup: a Ctrl-C while connecting ends the wait for the reader
    if not node.setup(config.connect_timeout_s):
        return 0 if rospy.is_shutdown() else 1
    rospy.loginfo(f"reader {config.name}: inventorying {config.host}:{config.port}")
    spin(rospy)
    return 0
