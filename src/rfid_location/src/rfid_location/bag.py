"""Reading and writing ROS 1 bags with rosbags: message-to-domain conversion lives here and only here.

A read gets the pose of its antenna at its own stamp: the robot pose (map -> odom -> base_footprint from /tf, or
map -> base_footprint from /amcl_pose) interpolated at the stamp, composed with the fixed chain base_footprint ->
... -> antenna frame from /tf_static.
"""
from __future__ import annotations

import os

import numpy as np
from rosbags.rosbag1 import Reader, ReaderError, Writer
from tqdm import tqdm

from . import msgdefs
from .data import LocationError, Reads, Run, signal_notes
from .transforms import DynamicEdge, TfTree

READS_TOPIC = "/rfid/reads"
POSE_SOURCES = ("tf", "amcl")

#: the fields read_run reads: a bag whose types have another md5 is still read when these are there
REQUIRED_FIELDS = {
    msgdefs.TAG_READ_ARRAY: {"reads"},
    msgdefs.TAG_READ: {"stamp", "epc", "antenna_frame", "rssi", "phase", "frequency"},
    msgdefs.TF_MESSAGE: {"transforms"},
    "geometry_msgs/msg/PoseWithCovarianceStamped": {"header", "pose"},
}


def _stamp(t):
    return t.sec + t.nanosec * 1e-9


def _topic_list(reader):
    return {c.topic: c.msgtype for c in reader.connections}


def _format_topics(topics):
    return ", ".join(f"{t} ({m})" for t, m in sorted(topics.items())) or "none"


def read_run(path, pose_source="tf", root_frame="map", base_frame="base_footprint", tolerance_s=0.05,
             max_gap_s=1.0, reads_topic=READS_TOPIC, progress=True):
    """Read a bag into a Run: reads with antenna poses, the tf tree, and counts of reads skipped for lack of pose.

    Raises LocationError for a missing file, a corrupt or truncated bag, or a bag without the needed topics
    (the message lists the topics it has).
    """
    if pose_source not in POSE_SOURCES:
        raise LocationError(f"pose source '{pose_source}' unknown; use one of {POSE_SOURCES}")
    if not os.path.isfile(path):
        raise LocationError(f"bag '{path}' does not exist")
    need = [reads_topic, "/tf_static"] + (["/tf"] if pose_source == "tf" else ["/amcl_pose"])
    posed = True
    cols = {k: [] for k in ("stamp", "epc", "antenna", "rssi", "phase", "frequency")}
    static, dyn = {}, {}
    bad_values = 0
    try:
        with Reader(path) as reader:
            topics = _topic_list(reader)
            if not {"/tf", "/tf_static", "/amcl_pose"} & set(topics):
                posed = False  # a handheld or fixed-reader recording without poses: the reads alone
                need = [reads_topic]
            elif pose_source == "tf":  # antenna poses from /tf alone or (fixed antennas) /tf_static alone
                need = [reads_topic] + [t for t in ("/tf_static", "/tf") if t in topics]
            missing = [t for t in need if t not in topics]
            if missing:
                raise LocationError(
                    f"bag '{path}' lacks the topics {missing} needed for pose source '{pose_source}'; "
                    f"it has: {_format_topics(topics)}. Record them (see the package README) or try "
                    f"--pose-source {'amcl' if pose_source == 'tf' else 'tf'}.")
            conns = [c for c in reader.connections if c.topic in need]
            try:
                store, notes = msgdefs.bag_typestore(conns, REQUIRED_FIELDS)
            except msgdefs.DefinitionError as e:
                raise LocationError(f"bag '{path}': {e}") from e
            total = sum(c.msgcount for c in conns)
            bar = tqdm(total=total, desc="reading bag", unit="msg", disable=not progress, leave=False)
            for conn, _t, raw in reader.messages(connections=conns):
                bar.update()
                msg = store.deserialize_ros1(raw, conn.msgtype)
                if conn.topic == reads_topic:
                    for r in msg.reads:
                        if not (np.isfinite(r.rssi) and np.isfinite(r.phase)):
                            bad_values += 1
                            continue
                        cols["stamp"].append(_stamp(r.stamp))
                        cols["epc"].append(str(r.epc).upper())
                        cols["antenna"].append(r.antenna_frame or
                                               f"{getattr(r, 'reader', '')}.{getattr(r, 'antenna', '')}")
                        cols["rssi"].append(float(r.rssi))
                        cols["phase"].append(float(r.phase))
                        cols["frequency"].append(int(r.frequency))
                elif conn.topic in ("/tf", "/tf_static"):
                    for tr in msg.transforms:
                        tt, rr = tr.transform.translation, tr.transform.rotation
                        pose = ((tt.x, tt.y, tt.z), (rr.x, rr.y, rr.z, rr.w))
                        child, parent = tr.child_frame_id.lstrip("/"), tr.header.frame_id.lstrip("/")
                        if conn.topic == "/tf_static":
                            static[child] = (parent, np.array(pose[0]), np.array(pose[1]))
                        elif pose_source == "tf":
                            dyn.setdefault(child, (parent, []))[1].append((_stamp(tr.header.stamp), *pose[0],
                                                                           *pose[1]))
                else:  # /amcl_pose
                    p, o = msg.pose.pose.position, msg.pose.pose.orientation
                    key = base_frame
                    dyn.setdefault(key, (msg.header.frame_id.lstrip("/") or root_frame, []))[1].append(
                        (_stamp(msg.header.stamp), p.x, p.y, p.z, o.x, o.y, o.z, o.w))
            bar.close()
    except ReaderError as e:
        raise LocationError(f"bag '{path}' is corrupt or truncated ({e}); re-record it or run "
                            f"`rosbag reindex` on a copy") from e
    except (KeyError, ValueError, IndexError, AssertionError, AttributeError, TypeError, UnicodeDecodeError) as e:
        digests = ", ".join(f"{c.msgtype.replace('/msg/', '/')} md5 {c.digest}" for c in conns)
        raise LocationError(f"bag '{path}': a message could not be decoded ({type(e).__name__}: {e}) with the "
                            f"definitions stored in the bag ({digests}); the bag may be truncated") from e

    tree = TfTree(static=static, tolerance_s=tolerance_s, max_gap_s=max_gap_s)
    for child, (parent, rows) in dyn.items():
        a = np.array(rows, dtype=float)
        a = a[np.argsort(a[:, 0], kind="stable")]
        _, keep = np.unique(a[:, 0], return_index=True)
        a = a[keep]
        tree.dynamic[child] = DynamicEdge(parent, a[:, 0], a[:, 1:4], a[:, 4:8])
    if pose_source == "amcl":
        # /tf may also carry map->odom and odom->base; amcl's pose replaces them, the static chain stays
        tree.static.pop(base_frame, None)

    stamp = np.array(cols["stamp"], dtype=float)
    antenna = np.array(cols["antenna"], dtype=str) if cols["antenna"] else np.zeros(0, dtype="U32")
    position = np.full((len(stamp), 3), np.nan)
    quat = np.tile([0.0, 0.0, 0.0, 1.0], (len(stamp), 1))
    ok = np.zeros(len(stamp), dtype=bool)
    skipped = {}
    for frame in sorted(set(antenna.tolist())) if posed else []:
        m = antenna == frame
        if tree.chain(root_frame, frame) is None:
            skipped[f"no transform chain {root_frame} -> {frame}"] = int(m.sum())
            continue
        p, q, good = tree.lookup(root_frame, frame, stamp[m])
        position[m], quat[m], ok[m] = p, q, good
        if (~good).sum():
            skipped[f"{frame}: stamp outside the robot poses or in a gap > {max_gap_s} s"] = int((~good).sum())
    reads = Reads(stamp, np.array(cols["epc"], dtype=str) if cols["epc"] else np.zeros(0, dtype="U24"), antenna,
                  np.array(cols["rssi"], dtype=float), np.array(cols["phase"], dtype=float),
                  np.array(cols["frequency"], dtype=np.int64), position, quat)
    if bad_values:
        skipped["RSSI or phase is NaN or infinite"] = bad_values
    if len(reads) == 0:
        raise LocationError(f"bag '{path}' has no usable reads on {reads_topic}"
                            + (f" ({bad_values} with a NaN or infinite RSSI or phase)" if bad_values else "")
                            + "; nothing to locate")
    if not posed:
        ok[:] = True
        notes.append(f"bag '{path}' has no poses (/tf, /tf_static, /amcl_pose): a handheld or fixed-reader recording; "
                     "clustering uses the read streams only")
    notes.extend(signal_notes(reads))
    if not ok.any():
        why = "; ".join(f"{n} {reason}" for reason, n in sorted(skipped.items()))
        raise LocationError(f"bag '{path}': all {len(reads)} reads were skipped for lack of an antenna pose ({why}); "
                            f"try --pose-source {'amcl' if pose_source == 'tf' else 'tf'} or record the missing "
                            "transforms")
    return Run(reads=reads.subset(ok), tf=tree, root_frame=root_frame, skipped=skipped, topics=topics,
               source=path, notes=notes)


class BagWriter:
    """Writes the location topics of a run (/rfid/reads, /tf, /tf_static, /amcl_pose) to a ROS 1 bag.

    Used by the synthetic data generator, the CSV importer and the simulator bench script. The bag is written
    to a temp name and renamed on `close()`, so a crash leaves no bag that looks complete.
    """

    def __init__(self, path):
        self.path = path
        self.tmp = path + ".part"
        if os.path.exists(self.tmp):
            os.unlink(self.tmp)
        self.store = msgdefs.typestore()
        self.writer = Writer(self.tmp)
        self.writer.open()
        self.conns = {}
        self.t = self.store.types

    def _conn(self, topic, msgtype, latching=None):
        if topic not in self.conns:
            self.conns[topic] = self.writer.add_connection(topic, msgtype, typestore=self.store, latching=latching)
        return self.conns[topic]

    def _time(self, s):
        sec, nanosec = divmod(int(round(s * 1e9)), 1000000000)
        return self.t["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)

    def _header(self, s, frame=""):
        return self.t["std_msgs/msg/Header"](seq=0, stamp=self._time(s), frame_id=frame)

    def _write(self, topic, msgtype, stamp_s, msg, latching=None):
        conn = self._conn(topic, msgtype, latching)
        self.writer.write(conn, int(round(stamp_s * 1e9)), self.store.serialize_ros1(msg, msgtype))

    def _transform(self, stamp_s, parent, child, xyz, quat):
        T = self.t
        return T["geometry_msgs/msg/TransformStamped"](
            header=self._header(stamp_s, parent), child_frame_id=child,
            transform=T["geometry_msgs/msg/Transform"](
                translation=T["geometry_msgs/msg/Vector3"](x=float(xyz[0]), y=float(xyz[1]), z=float(xyz[2])),
                rotation=T["geometry_msgs/msg/Quaternion"](x=float(quat[0]), y=float(quat[1]), z=float(quat[2]),
                                                           w=float(quat[3]))))

    def write_static(self, stamp_s, transforms):
        """transforms: iterable of (parent, child, xyz, quat xyzw)."""
        msg = self.t["tf2_msgs/msg/TFMessage"](transforms=[self._transform(stamp_s, *tr) for tr in transforms])
        self._write("/tf_static", "tf2_msgs/msg/TFMessage", stamp_s, msg, latching=1)

    def write_tf(self, stamp_s, transforms):
        msg = self.t["tf2_msgs/msg/TFMessage"](transforms=[self._transform(stamp_s, *tr) for tr in transforms])
        self._write("/tf", "tf2_msgs/msg/TFMessage", stamp_s, msg)

    def write_amcl(self, stamp_s, xyz, quat, frame="map"):
        T = self.t
        pose = T["geometry_msgs/msg/Pose"](
            position=T["geometry_msgs/msg/Point"](x=float(xyz[0]), y=float(xyz[1]), z=float(xyz[2])),
            orientation=T["geometry_msgs/msg/Quaternion"](x=float(quat[0]), y=float(quat[1]), z=float(quat[2]),
                                                          w=float(quat[3])))
        msg = T["geometry_msgs/msg/PoseWithCovarianceStamped"](
            header=self._header(stamp_s, frame),
            pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)))
        self._write("/amcl_pose", "geometry_msgs/msg/PoseWithCovarianceStamped", stamp_s, msg)

    def write_reads(self, stamp_s, reads):
        """reads: iterable of (stamp_s, epc, reader, port, frame, rssi_dbm, phase_rad, frequency_khz)."""
        T = self.t
        items = [T[msgdefs.TAG_READ](stamp=self._time(r[0]), epc=str(r[1]), reader=str(r[2]), antenna=int(r[3]),
                                     antenna_frame=str(r[4]), rssi=float(r[5]), phase=float(r[6]),
                                     frequency=int(r[7])) for r in reads]
        msg = T[msgdefs.TAG_READ_ARRAY](header=self._header(stamp_s), reads=items)
        self._write(READS_TOPIC, msgdefs.TAG_READ_ARRAY, stamp_s, msg)

    def close(self):
        self.writer.close()
        os.replace(self.tmp, self.path)

    def abort(self):
        try:
            self.writer.close()
        finally:
            if os.path.exists(self.tmp):
                os.unlink(self.tmp)

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self.close()
        else:
            self.abort()
