"""The one status summary the interface reads: `/task_manager/summary`, JSON in a std_msgs/String.

(Not `task_manager/status`: that name is the action server's own actionlib_msgs/GoalStatusArray topic.)
"""
import json

LEVEL_NAMES = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}


def diagnostics_summary(statuses):
    """statuses: {name: (level, message, stamp_s)} of the latest /diagnostics entries -> worst level, counts and
    the entries that are not OK."""
    counts = {name: 0 for name in LEVEL_NAMES.values()}
    problems = []
    worst = 0
    for name, (level, message, _stamp) in sorted(statuses.items()):
        label = LEVEL_NAMES.get(level, "ERROR")
        counts[label] += 1
        worst = max(worst, level if level in LEVEL_NAMES else 2)
        if level != 0:
            problems.append({"name": name, "level": label, "message": message})
    return {"level": LEVEL_NAMES[worst] if statuses else "OK", "counts": counts, "problems": problems}


def status_json(now_s, machine_snapshot, diagnostics, next_schedule):
    """next_schedule: (time [s], entry) or None."""
    data = {"stamp": round(now_s, 3), "task": machine_snapshot, "diagnostics": diagnostics, "next_schedule": None}
    if next_schedule is not None:
        due_s, entry = next_schedule
        data["next_schedule"] = {"due": round(due_s, 3), "schedule_id": entry.id, "weekday": entry.weekday,
                                 "time": entry.time, "start_zone": entry.start_zone, "zones": list(entry.zones)}
    return json.dumps(data, sort_keys=True)
