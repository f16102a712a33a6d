"""Missions across the linked zones of a site (thesis section 4.3.3), and recognition runs (section 4.3.1).

"A mission always follows an ordered sequence of zones, inventorying those that are selected and skipping
those that are not. Skipping a zone implies that the robot, instead of attempting to reach all the
inventory waypoints, moves directly to the zone's end point." The mission manager "serves maps and
inventory waypoints at the appropriate moments".

The runners here hold the logic only: every effect on the robot goes through a `ports` object passed in
(see `MissionPorts` / `RecognitionPorts`), so the same code runs under ROS (node.py), against fakes in unit
tests, on wall time or sim time.
"""
import dataclasses
import math
import os

from inventory_assessment.zone_result import ZoneInput, zone_results
from mission_manager.qr import DetectStatus
from mission_manager.site import SiteError, load_waypoints, relative_map_image, save_zone_poses
from mission_manager.tuning import TunerSettings, TuningError, TuningHistory, ZoneTuner

# Outcome codes of a zone and of a run; the zone codes are those of advanrobot_msgs/ZoneSummary.
SUCCEEDED, SKIPPED, CANCELLED, FAILED = "SUCCEEDED", "SKIPPED", "CANCELLED", "FAILED"
PREEMPTED, ABORTED = "PREEMPTED", "ABORTED"


class MissionError(ValueError):
    """A mission goal that cannot be run as given; the message says what to change."""


@dataclasses.dataclass
class DispatchOutcome:
    """What the waypoint dispatcher reported for one zone (advanrobot_msgs/DispatchWaypointsResult)."""

    status: str                  # SUCCEEDED, PREEMPTED or ABORTED (action state)
    total: int = 0
    reached: int = 0
    passed: int = 0
    skipped: int = 0
    message: str = ""


@dataclasses.dataclass
class ZoneSummary:
    zone: str
    selected: bool
    status: str = SUCCEEDED
    items: int = 0               # own items (items_raw when filter is "none"), advanrobot_msgs/ZoneSummary
    waypoints_total: int = 0
    waypoints_reached: int = 0
    waypoints_passed: int = 0
    waypoints_skipped: int = 0
    duration: float = 0.0        # [s]
    distance: float = 0.0        # [m]
    message: str = ""
    # what was found here: inventory_assessment.zone_result (the same rule in every tool)
    epcs: tuple = ()             # raw items: EPCs read while in the zone
    filter: str = "none"
    filter_spec: str = "{}"
    items_raw: int = 0
    items_own: int = 0
    items_other: int = 0
    expected: int = -1
    found: int = -1
    accuracy: float = math.nan   # [%]


def apply_zone_results(summaries, zones):
    """Fill each summary's found items from its raw EPCs and its zone's site filter (`zones`: name -> Zone):
    the one rule of inventory_assessment.zone_result, the one the task database and every report use."""
    inputs = [ZoneInput(zone=s.zone, selected=s.selected, raw=frozenset(s.epcs), filter=zones[s.zone].filter)
              for s in summaries]
    for summary, result, given in zip(summaries, zone_results(inputs), inputs):
        counts = result.counts()
        summary.filter, summary.filter_spec = result.filter, given.filter.to_json()
        summary.items_raw = counts["items_raw"]
        summary.items_own = counts["items_own"] or 0
        summary.items_other = counts["items_other"] or 0
        summary.items = summary.items_raw if counts["items_own"] is None else summary.items_own
        summary.expected = -1 if counts["expected"] is None else counts["expected"]
        summary.found = -1 if counts["found"] is None else counts["found"]
        summary.accuracy = math.nan if result.accuracy_pct is None else result.accuracy_pct


@dataclasses.dataclass
class MissionOutcome:
    status: str                  # SUCCEEDED, PREEMPTED, ABORTED
    zones: list
    items: int = 0
    duration: float = 0.0        # [s]
    distance: float = 0.0        # [m]
    message: str = ""


@dataclasses.dataclass(frozen=True)
class MissionSettings:
    settle_s: float = 1.0                 # wait after /initialpose before moving [s]
    cross_timeout_s: float = 300.0        # move_base goal to a zone end [s]
    goto_end_after_dispatch: bool = True  # after the waypoints, drive to the zone end (next zone's marker)
    remap_skip_fraction: float = 0.3      # skipped / total at or above which recognition is suggested again
    remap_scan_fraction: float = 0.25     # mean laser-vs-map disagreement at or above which it is suggested too
    # zones with `tune_thresholds: true` (mission_manager.tuning)
    tuner: TunerSettings = dataclasses.field(default_factory=TunerSettings)


def plan_mission(site, start_zone, selected):
    """The zones the mission goes through, in order, each with its selected flag.

    It starts at `start_zone` (where the robot stands) and ends with the last selected zone; unselected zones
    on the way are crossed. Selected zones before the start zone cannot be reached and are refused.
    """
    if not selected:
        raise MissionError("no zone selected; select at least one zone to inventory")
    names = site.zone_names()
    try:
        start = site.index(start_zone)
    except KeyError as err:
        raise MissionError(f"start zone: {err.args[0]}") from None
    indices = []
    for name in selected:
        if name not in names:
            raise MissionError(f"selected zone {name!r} is not a zone of site {site.name} ({names})")
        if names.index(name) < start:
            raise MissionError(f"selected zone {name!r} comes before the start zone {start_zone!r}; place the robot "
                               f"at the start of {name!r} or an earlier zone")
        indices.append(names.index(name))
    chosen = set(selected)
    plan = [(site.zones[i], site.zones[i].name in chosen) for i in range(start, max(indices) + 1)]
    unmapped = [z.name for z, _ in plan if not z.mapped]
    if unmapped:
        raise MissionError(f"zones {unmapped} have no map, waypoints and start/end poses yet; run the recognition of "
                           "them first")
    for zone, _ in plan:
        why = zone.map_error()
        if why:
            raise MissionError(f"zone {zone.name}: {why}")
    return plan


class MissionRunner:
    """Runs one mission through `ports` (see MissionPorts in node.py for the real one)."""

    def __init__(self, site, settings, ports):
        self._site = site
        self._settings = settings
        self._ports = ports
        self._nav_restore = {}   # per run: rfid_driven_nav parameters a zone changed -> the value before the mission
        self._tuner = ZoneTuner(settings.tuner)

    def run(self, start_zone, selected):
        plan = plan_mission(self._site, start_zone, selected)
        ports = self._ports
        ports.start_items()
        t0, d0 = ports.now(), ports.distance()
        summaries = []
        status, message = SUCCEEDED, ""
        self._nav_restore = {}
        try:
            for index, (zone, is_selected) in enumerate(plan):
                if ports.preempt_requested():
                    status, message = PREEMPTED, f"cancelled before zone {zone.name}"
                    break
                summary = self._run_zone(zone, is_selected, index, len(plan), summaries)
                summaries.append(summary)
                if summary.status == CANCELLED:
                    status, message = PREEMPTED, f"cancelled in zone {zone.name}"
                    break
                if summary.status == FAILED:
                    status, message = ABORTED, f"zone {zone.name} failed: {summary.message}"
                    break
        finally:
            ok, why = ports.rfid_control(active=False, reset=False)
            if not ok:
                message = (message + "; " if message else "") + f"could not deactivate rfid_driven_nav: {why}"
            if self._nav_restore:
                ok, why, _ = ports.rfid_configure(self._nav_restore)
                if not ok:
                    message = (message + "; " if message else "") + \
                        f"could not restore rfid_driven_nav's settings {self._nav_restore}: {why}"
        for zone, _ in plan[len(summaries):]:
            summaries.append(ZoneSummary(zone=zone.name, selected=zone.name in selected, status=SKIPPED,
                                         message="not reached"))
        apply_zone_results(summaries, {z.name: z for z, _ in plan})
        items = ports.items_seen()
        if status == SUCCEEDED:
            message = f"{len(plan)} zones, {sum(1 for _, s in plan if s)} inventoried, {items} items"
        ports.publish_feedback(zone=plan[-1][0].name, zone_index=len(plan) - 1, zone_count=len(plan),
                               selected=False, zone_items=0, items=items, waypoints_done=0, waypoints_total=0,
                               stage="DONE")
        return MissionOutcome(status=status, zones=summaries, items=items, duration=ports.now() - t0,
                              distance=ports.distance() - d0, message=message)

    def _tuned_pair(self, zone):
        """(pair, note) for a zone with `tune_thresholds`; the note says why (it goes into the zone's summary).
        An unreadable history does not stop the inventory: the zone runs the starting pair and says so."""
        ladder = self._settings.tuner.ladder
        try:
            records = TuningHistory(zone.directory).load(ladder, self._settings.tuner.history)
        except (TuningError, OSError) as err:
            pair = ladder[self._settings.tuner.start_rung]
            return pair, f"tuning history not used: {err}"
        rung, reason = self._tuner.choose(records)
        return ladder[rung], reason

    def _apply_zone_nav(self, zone, own):
        """The zone's own rfid_driven_nav settings (`own`: site.yaml `rfid_nav`, plus the tuned pair), and the
        mission's original values back for what an earlier zone changed and this one does not set.
        Returns an error message or ''."""
        target = {k: v for k, v in self._nav_restore.items() if k not in own}
        target.update(own)
        if not target:
            return ""
        ok, why, previous = self._ports.rfid_configure(target)
        if not ok:
            return f"rfid_driven_nav refused zone {zone.name}'s settings {target}: {why}"
        for key in target:
            if key in own:
                self._nav_restore.setdefault(key, previous[key])
            else:
                del self._nav_restore[key]
        return ""

    def _run_zone(self, zone, selected, index, count, done):
        ports, settings = self._ports, self._settings
        t0, d0 = ports.now(), ports.distance()
        items_before = ports.items_seen()
        # the zone's raw items: what is read from here on (a tuned zone's record holds them too)
        ports.start_zone_items(collect=True)
        summary = ZoneSummary(zone=zone.name, selected=selected)

        def feedback(stage, wp_done=0, wp_total=0):
            items = ports.items_seen()
            ports.publish_feedback(zone=zone.name, zone_index=index, zone_count=count, selected=selected,
                                   zone_items=items - items_before, items=items, waypoints_done=wp_done,
                                   waypoints_total=wp_total, stage=stage)

        def finish(status, message=""):
            # the raw items of the zone (crossed zones included); the counts are filled at the mission's end
            summary.status, summary.message = status, message
            summary.duration, summary.distance = ports.now() - t0, ports.distance() - d0
            summary.epcs = tuple(sorted(ports.zone_items()))
            return summary

        feedback("SWITCH_MAP")
        ok, why = ports.change_map(zone.map_file)
        if not ok:
            return finish(FAILED, f"change_map({zone.map_file}) failed: {why}")
        feedback("LOCALISE")
        ports.set_initial_pose(zone.start)
        ports.sleep(settings.settle_s)
        if not selected:
            ok, why = ports.rfid_control(active=False, reset=False)
            if not ok:
                return finish(FAILED, f"could not deactivate rfid_driven_nav: {why}")
            feedback("CROSS")
            state, why = ports.drive_to(zone.end, settings.cross_timeout_s)
            if state == PREEMPTED:
                return finish(CANCELLED, "cancelled while crossing")
            if state != SUCCEEDED:
                return finish(FAILED, f"could not reach the zone end: {why}")
            return finish(SUCCEEDED, "crossed to the zone end")
        try:
            waypoints = load_waypoints(zone.waypoints_file)
        except SiteError as err:
            return finish(FAILED, str(err))
        own, tuned, tuning_note = dict(zone.rfid_nav), None, ""
        if zone.tune_thresholds:
            tuned, tuning_note = self._tuned_pair(zone)
            own.update(th_twist=tuned[0], th_journey=tuned[1])
        why = self._apply_zone_nav(zone, own)
        if why:
            return finish(FAILED, why)
        ok, why = ports.rfid_control(active=True, reset=True)
        if not ok:
            return finish(FAILED, f"could not reset/activate rfid_driven_nav: {why}")
        summary.waypoints_total = len(waypoints)
        feedback("DISPATCH", 0, len(waypoints))
        ports.start_layout_check(zone)

        def on_dispatch_feedback(reached, passed, skipped):
            feedback("DISPATCH", reached + passed + skipped, len(waypoints))

        outcome = ports.dispatch(zone.name, waypoints, on_dispatch_feedback)
        scan_disagreement = ports.finish_layout_check()
        summary.waypoints_total = outcome.total or len(waypoints)
        summary.waypoints_reached, summary.waypoints_passed = outcome.reached, outcome.passed
        summary.waypoints_skipped = outcome.skipped
        if outcome.status == PREEMPTED:
            return finish(CANCELLED, "cancelled during the waypoints")
        self._record_zone_mission(zone, outcome, ports.wall_time(), scan_disagreement)
        if tuned is not None:   # shown with the zone (mission_manager/site, Reports -> Maps information)
            zone.state.last_mission.update(pair=list(tuned), tuning=tuning_note)
        if outcome.status != SUCCEEDED:
            return finish(FAILED, f"goal_dispatcher: {outcome.message or outcome.status}")
        if settings.goto_end_after_dispatch:
            # the last waypoint may have been skipped: the next zone starts at this zone's end marker
            feedback("CROSS", summary.waypoints_total, summary.waypoints_total)
            state, why = ports.drive_to(zone.end, settings.cross_timeout_s)
            if state == PREEMPTED:
                return finish(CANCELLED, "cancelled on the way to the zone end")
            if state != SUCCEEDED:
                return finish(FAILED, f"could not reach the zone end: {why}")
        message = outcome.message
        if tuned is not None:
            # only a whole inventory is a record: a cancelled or failed one would look like misses
            message = (message + "; " if message else "") + f"thresholds ({tuned[0]:g},{tuned[1]:g}): {tuning_note}"
            try:
                TuningHistory(zone.directory).append(tuned, ports.zone_items(), ports.wall_time())
            except OSError as err:
                message += f"; the tuning record could not be written ({err})"
        return finish(SUCCEEDED, message)

    def _record_zone_mission(self, zone, outcome, when, scan_disagreement):
        """Keeps the waypoint counts of the zone's last mission, and flags the zone for remapping when many
        waypoints were skipped or the laser disagreed with the map: the layout has likely changed (thesis 4.3.3,
        Reports -> Maps information 4.4.2). `scan_disagreement`: mean fraction, None when not measured."""
        total = max(outcome.total, 1)
        fraction = outcome.skipped / total
        zone.state.last_mission = {"date": when.isoformat(), "total": outcome.total, "reached": outcome.reached,
                                   "passed": outcome.passed, "skipped": outcome.skipped,
                                   "skipped_fraction": round(fraction, 3),
                                   "scan_disagreement": None if scan_disagreement is None else
                                   round(scan_disagreement, 3)}
        reasons = []
        if outcome.total and fraction >= self._settings.remap_skip_fraction:
            reasons.append(f"{outcome.skipped} of {outcome.total} waypoints skipped "
                           f"({fraction:.0%} >= {self._settings.remap_skip_fraction:.0%})")
        if scan_disagreement is not None and scan_disagreement >= self._settings.remap_scan_fraction:
            reasons.append(f"{scan_disagreement:.0%} of the laser returns fall where the map is free "
                           f"(>= {self._settings.remap_scan_fraction:.0%})")
        if reasons:
            zone.state.remap_suggested = True
            zone.state.remap_reason = f"{'; '.join(reasons)} on {when.date().isoformat()}: re-run recognition"
        self._site.save_state()


@dataclasses.dataclass
class RecognitionOutcome:
    status: str                  # SUCCEEDED, PREEMPTED (finished by the operator, still saved), ABORTED
    success: bool
    map_file: str = ""
    waypoints_file: str = ""
    waypoints: int = 0
    distance: float = 0.0        # [m]
    duration: float = 0.0        # [s]
    message: str = ""


class RecognitionRunner:
    """One zone's recognition: record waypoints while the operator drives, end at the next zone's code
    (§4.4.1 Recognition steps 8-10), save the map and the waypoints into the zone folder."""

    def __init__(self, site, ports, poll_s=0.5):
        self._site = site
        self._ports = ports
        self._poll_s = poll_s

    def run(self, zone_name):
        zone = self._site.zone(zone_name)
        closing = self._site.next_zone(zone_name)
        ports = self._ports
        t0, d0 = ports.now(), ports.distance()
        # every pose from tf in the mapping's frame, the frame of the map saved at the end (gmapping's starts where
        # the odometry started, not where the building's plan does)
        start, why = ports.robot_pose()
        if start is None:
            return RecognitionOutcome(ABORTED, False, message=f"no robot pose at the zone start: {why}")
        ok, why = ports.start_recording(zone.name)
        if not ok:
            return RecognitionOutcome(ABORTED, False, message=f"goal_profiler would not start recording: {why}")
        status, reason = SUCCEEDED, ""
        while True:
            ports.publish_feedback(stage="MAPPING", distance=ports.distance() - d0)
            if ports.preempt_requested():
                status, reason = PREEMPTED, "finished by the operator"
                break
            detection = ports.detect()
            if closing is not None and detection.zone is closing and \
                    detection.status in (DetectStatus.OK, DetectStatus.OFF_CENTRE):
                reason = f"reached the code of the next zone {closing.name}"
                break
            if not ports.sleep(self._poll_s):
                status, reason = ABORTED, "shutting down"
                break
        end, why_end = ports.robot_pose()
        ports.publish_feedback(stage="SAVING", distance=ports.distance() - d0)
        os.makedirs(zone.directory, exist_ok=True)
        ok_map, why_map = ports.save_map(zone.map_basename)
        if ok_map:   # map_saver wrote the absolute image path it was given: a moved site folder would lose it
            why_map = relative_map_image(zone.map_file)
            ok_map = not why_map
        ok_wp, why_wp, count, _ = ports.stop_recording(zone.waypoints_file)
        ok_poses = end is not None and ok_map and ok_wp
        if ok_poses:
            save_zone_poses(zone, start, end, ports.wall_time())
        outcome = RecognitionOutcome(status, ok_poses, map_file=zone.map_file if ok_map else "",
                                     waypoints_file=zone.waypoints_file if ok_wp else "", waypoints=count,
                                     distance=ports.distance() - d0, duration=ports.now() - t0)
        problems = ([] if ok_map else [f"map not saved: {why_map}"]) + ([] if ok_wp else [f"waypoints: {why_wp}"]) \
            + ([] if end is not None else [f"no robot pose at the zone end: {why_end}"])
        if outcome.success:
            self._site.mark_mapped(zone.name, ports.wall_time())
            outcome.message = f"zone {zone.name} mapped ({reason}): {count} waypoints"
        else:
            if status == SUCCEEDED:
                outcome.status = ABORTED
            outcome.message = f"zone {zone.name} not mapped ({reason}): " + "; ".join(problems)
        return outcome
