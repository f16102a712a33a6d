"""tuning_report: the evidence behind a tuned zone's pair, from its records, and clear errors for bad input."""
import datetime

import yaml

from mission_manager.site import Site
from mission_manager.tuning import TuningHistory
from mission_manager.tuning_report import main

WHEN = datetime.datetime(2026, 12, 1, tzinfo=datetime.timezone.utc)
TAGS = {f"E{i:04d}" for i in range(1000)}


def _tune(site_dir, zones):
    path = site_dir / "site.yaml"
    data = yaml.safe_load(path.read_text())
    for zone in data["zones"]:
        zone["tune_thresholds"] = zone["name"] in zones
    path.write_text(yaml.safe_dump(data, sort_keys=False))


def _missions(site_dir, zone, pairs_and_misses):
    history = TuningHistory(Site.load(str(site_dir)).zone(zone).directory)
    for day, (pair, missed) in enumerate(pairs_and_misses):
        history.append(pair, TAGS - {f"E{i:04d}" for i in range(100 * day, 100 * day + missed)},
                       WHEN + datetime.timedelta(days=day))


def test_the_report_shows_each_pairs_evidence_and_the_next_choice(site_dir, capsys):
    _tune(site_dir, ["zone_1"])
    # three references missing 5 tags each, then (2,1) missing 40 and a reference: (2,1) is bad
    _missions(site_dir, "zone_1", [((1.0, 0.0), 5), ((1.0, 0.0), 5), ((1.0, 0.0), 5), ((2.0, 1.0), 40),
                                   ((1.0, 0.0), 5)])
    assert main([str(site_dir)]) == 0
    out = capsys.readouterr().out
    assert "zone zone_1: tuned, 5 of the last 12 missions recorded" in out
    assert "last mission 2026-12-05" in out and "ran (1,0)" in out
    assert "next mission: (1,0): (2,1): missed" in out and "back to (1,0)" in out
    assert "| (1,0) | 4 | 2 | 0.51 | (the references) | good |" in out   # 5 of the 990 confirmed
    assert "| (2,1) | 1 | 1 | 4.04 | +3.54 ± " in out and "bad (more than 0.10% beyond them)" in out
    assert "| (4,2) | 0 | 0 | – | – | not run |" in out
    assert "zone_2" not in out   # only the tuned zones by default


def test_a_named_zone_without_records_is_reported_as_such(site_dir, capsys):
    assert main([str(site_dir), "zone_2"]) == 0
    out = capsys.readouterr().out
    assert "zone zone_2: not tuned (site.yaml: tune_thresholds is not true), 0 of the last 12" in out
    assert "next mission: (1,0): no missions recorded yet" in out


def test_bad_input_is_refused_with_what_to_do(site_dir, tmp_path, capsys):
    assert main([str(site_dir)]) == 2
    err = capsys.readouterr().err
    assert "no zone of" in err and "name the zones to report" in err
    assert main([str(site_dir), "zone_9"]) == 2
    assert "unknown zone 'zone_9'" in capsys.readouterr().err
    assert main([str(tmp_path / "nowhere")]) == 2
    assert "site file not found" in capsys.readouterr().err
    assert main([str(site_dir), "zone_1", "--max-trials", "0"]) == 2
    assert "max_trials 0" in capsys.readouterr().err


def test_an_unreadable_record_is_named_and_the_other_zones_still_reported(site_dir, capsys):
    _tune(site_dir, ["zone_1", "zone_2"])
    folder = site_dir / "zones" / "zone_1" / "tuning"
    folder.mkdir(parents=True)
    (folder / "20261201T000000000000Z.json").write_text("{")
    assert main([str(site_dir)]) == 1
    out = capsys.readouterr().out
    assert "zone zone_1: tuning record" in out and "is unreadable" in out
    assert "zone zone_2: tuned, 0 of the last 12" in out
