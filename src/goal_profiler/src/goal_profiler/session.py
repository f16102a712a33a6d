"""The goal profiler's service logic (start, stop and save, operator edits), free of ROS.

Nothing recorded is lost on a failed save: the recording stays in memory and a second stop (with
another output file) writes it. A run without motion writes nothing and says so.
"""
from dataclasses import dataclass

from goal_profiler import waypoints_file
from goal_profiler.recorder import EditError, WaypointRecorder


@dataclass(frozen=True)
class Outcome:
    """Answer to a recording or edit request: waypoints [count], distance [m]."""

    success: bool
    message: str
    waypoints: int = 0
    distance_m: float = 0.0


class ProfilerSession:
    """Holds the current recording between the service calls and the tf samples."""

    def __init__(self, config):
        self._cfg = config
        self._recorder = None
        self._recording = False

    @property
    def recording(self):
        return self._recording

    @property
    def zone(self):
        return self._recorder.zone if self._recorder else ""

    def waypoints(self):
        return self._recorder.waypoints() if self._recorder else []

    def _outcome(self, success, message):
        r = self._recorder
        return Outcome(success, message, len(r.waypoints()) if r else 0, r.distance_m if r else 0.0)

    def start(self, zone):
        dropped = self._recorder is not None and self._recording
        self._recorder = WaypointRecorder(self._cfg, zone=zone)
        self._recording = True
        note = " (the unsaved recording before it was dropped)" if dropped else ""
        return self._outcome(True, f"recording zone '{zone or '(none)'}'{note}")

    def sample(self, t, x, y, yaw):
        """A robot pose [s, m, m, rad]; True when the waypoint list changed."""
        return self._recording and self._recorder.add_sample(t, x, y, yaw)

    def output_path(self, output_file):
        path = output_file or self._cfg.waypoints_file
        return path.replace("{zone}", self.zone or "zone")

    def stop(self, output_file, recorded_at):
        """End the recording and save it; `recorded_at` is an ISO-8601 UTC time string."""
        if self._recorder is None:
            return self._outcome(False, "nothing recorded: start a recording first")
        self._recording = False
        r = self._recorder
        r.finish()
        if r.samples == 0:
            return self._outcome(False, f"no pose received from tf {self._cfg.map_frame}→{self._cfg.robot_frame} "
                                        "during the recording: nothing written (is localisation running?)")
        if not r.has_motion():
            return self._outcome(False, "no motion recorded: nothing written (drive the zone's route between "
                                        "start and stop)")
        path = self.output_path(output_file)
        if not path:
            return self._outcome(False, "no output file: give output_file or set ~waypoints_file; the recording "
                                        "is kept, call stop again")
        data = waypoints_file.WaypointsFile(zone=r.zone, frame_id=self._cfg.map_frame, recorded_at=recorded_at,
                                            waypoints=tuple((w.x, w.y, w.yaw) for w in r.waypoints()))
        try:
            waypoints_file.save(path, data)
        except waypoints_file.WaypointsFileError as exc:
            return self._outcome(False, f"{exc}; the recording is kept, call stop again")
        return self._outcome(True, f"saved {len(data.waypoints)} waypoint(s) of zone '{r.zone}' "
                                   f"({r.distance_m:.1f} m driven) to {path}")

    def add(self, index, x, y, yaw):
        if self._recorder is None:
            return self._outcome(False, "no recording to edit: start a recording first")
        try:
            self._recorder.add(index, x, y, yaw)
        except EditError as exc:
            return self._outcome(False, f"not added: {exc}")
        where = "appended" if index == -1 else f"inserted at {index}"
        return self._outcome(True, f"waypoint ({x:.2f}, {y:.2f}, {yaw:.2f}) {where}{self._unsaved_note()}")

    def drop(self, index):
        if self._recorder is None:
            return self._outcome(False, "no recording to edit: start a recording first")
        try:
            self._recorder.drop(index)
        except EditError as exc:
            return self._outcome(False, f"not dropped: {exc}")
        return self._outcome(True, f"waypoint {index} dropped{self._unsaved_note()}")

    def _unsaved_note(self):
        return "" if self._recording else "; call stop again to save the edit"
