"""Per-zone tuning across missions (mission_manager.tuning): judging missions, walking the ladder, the history."""
import datetime
import json

import pytest

from mission_manager.tuning import (
    LADDER,
    MissionRecord,
    TunerSettings,
    TuningError,
    TuningHistory,
    ZoneTuner,
    judge,
)

ALL = frozenset(f"E{i:04d}" for i in range(1000))


def _rec(rung, missing=0, start=0):
    """A mission at `rung` that missed `missing` tags (E<start>...)."""
    return MissionRecord(rung=rung, epcs=ALL - {f"E{i:04d}" for i in range(start, start + missing)})


def test_a_mission_is_judged_by_the_tags_the_reference_missions_around_it_both_read():
    records = [_rec(0), _rec(2, missing=5), _rec(3, missing=9, start=100), _rec(0)]
    judged = judge(records)
    assert [(j.rung, j.missed, j.confirmed) for j in judged] == [(2, 5, 1000), (3, 9, 1000)]


def test_coarse_neighbours_do_not_hide_what_a_coarse_pair_misses():
    # the hard tags E0000-E0019 are read by the references only: a coarse mission between coarse ones still
    # counts them as missed (its immediate neighbours missed them too)
    records = [_rec(0), _rec(3, missing=20), _rec(3, missing=20), _rec(3, missing=20), _rec(0)]
    assert [j.missed for j in judge(records)] == [20, 20, 20]


def test_turnover_is_not_a_miss():
    # E0000-E0009 sold after mission 1 (absent from 2 and 3), E0990-E0999 new at mission 3: nothing confirmed missed
    sold = {f"E{i:04d}" for i in range(10)}
    new = {f"E{i:04d}" for i in range(990, 1000)}
    records = [MissionRecord(0, ALL - new), MissionRecord(0, ALL - new - sold), MissionRecord(0, ALL - sold)]
    (j,) = judge(records)
    assert j.missed == 0 and j.confirmed == 980


def test_tags_no_mission_reads_are_invisible():
    records = [_rec(0, missing=7), _rec(0, missing=7), _rec(0, missing=7)]
    assert judge(records)[0].missed == 0


def test_no_records_start_at_the_starting_pair():
    assert ZoneTuner().choose([])[0] == 0
    assert ZoneTuner(TunerSettings(start_rung=2)).choose([])[0] == 2


def test_stays_until_judged_then_climbs():
    tuner = ZoneTuner()
    hard = 5   # every mission misses a few tags of its own: a zone of hard tags, climbed one rung at a time
    assert tuner.choose([_rec(0, hard)])[0] == 0
    assert tuner.choose([_rec(0, hard), _rec(0, hard, start=100)])[0] == 0
    three = [_rec(0, hard), _rec(0, hard, start=100), _rec(0, hard, start=200)]
    rung, reason = tuner.choose(three)
    assert rung == 1 and "(1,0) missed 0.51%" in reason and "trying the coarser (2,1)" in reason
    # (2,1) is judged only once a reference mission follows it: one in every 4 runs (1,0)
    explored = [*three, _rec(1, hard, start=300), _rec(1, hard, start=400)]
    assert tuner.choose(explored)[0] == 1
    rung, reason = tuner.choose([*explored, _rec(1, hard, start=500)])
    assert rung == 0 and "reference mission" in reason
    # after the reference, the zone goes on from (2,1), now judged
    assert tuner.choose([*explored, _rec(1, hard, start=500), _rec(0, hard, start=600)])[0] == 2


def test_a_zone_that_misses_nothing_climbs_two_rungs_at_a_time():
    tuner = ZoneTuner()
    rung, reason = tuner.choose([_rec(0), _rec(0), _rec(0)])
    assert rung == 2 and "missed 0.00%" in reason and "(4,2)" in reason
    assert tuner.choose([_rec(0)] * 3 + [_rec(2)] * 3 + [_rec(0)])[0] == 4


@pytest.mark.parametrize(("missing", "expected"), [(6, 2), (8, 0)])   # limit: 5/990 + 0.2 % of 990 = 6.98 tags
def test_a_coarser_pair_may_miss_up_to_the_tolerance_more_than_the_most_thorough(missing, expected):
    records = [_rec(0, 5), _rec(0, 5, start=100), _rec(1, missing, start=200), _rec(0, 5, start=300)]
    # mission 1 (1,0) missed 5 of the 990 tags missions 0 and 3 both read; mission 2 (2,1) missed `missing`
    assert ZoneTuner().choose(records)[0] == expected


def test_a_bad_rung_sends_one_finer_and_is_not_retried_while_remembered():
    tuner = ZoneTuner(TunerSettings(history=6, reference_every=3))
    records = [_rec(0, 5), _rec(0, 5, start=100), _rec(0, 5, start=200), _rec(1, 20, start=300),
               _rec(0, 5, start=400)]
    rung, reason = tuner.choose(records)
    assert rung == 0 and "finer" in reason and "the references' 0.51%" in reason
    records += [_rec(0, 5, start=500)]   # back at (1,0); (2,1) still bad in the last 6
    rung, reason = tuner.choose(records)
    assert rung == 0 and "staying" in reason
    records += [_rec(0, 5, start=600 + 100 * k) for k in range(4)]   # the bad judgement has left the history
    assert tuner.choose(records)[0] == 1


def test_the_coarsest_pair_stays():
    top = len(LADDER) - 1
    rung, reason = ZoneTuner().choose([_rec(0)] * 3 + [_rec(top)] * 3 + [_rec(0)])
    assert rung == top and "coarsest" in reason


def test_too_few_confirmed_tags_are_not_judged():
    few = [MissionRecord(0, frozenset({"A", "B"}))] * 3
    assert "not judged" in ZoneTuner().choose(few)[1]


def test_a_record_outside_the_ladder_is_refused():
    with pytest.raises(TuningError, match="outside the ladder"):
        ZoneTuner().choose([MissionRecord(9, ALL)])


@pytest.mark.parametrize(("kw", "expected"), [
    ({"ladder": ((1.0, 2.0),)}, "th_twist > th_journey"),
    ({"ladder": ((4.0, 2.0), (2.0, 1.0))}, "must grow"),
    ({"start_rung": 5}, "start_rung"),
    ({"miss_tolerance": 1.0}, "miss_tolerance"),
    ({"history": 2}, "at least 3"),
    ({"reference_every": 1}, "reference_every"),
    ({"history": 6, "reference_every": 4}, r"history / 2"),
    ({"min_confirmed": 0}, "min_confirmed"),
])
def test_bad_settings_are_refused_naming_the_setting(kw, expected):
    with pytest.raises(TuningError, match=expected):
        TunerSettings(**kw)


def test_history_round_trip_keeps_order_and_the_last_files(tmp_path):
    history = TuningHistory(str(tmp_path), keep=3)
    when = datetime.datetime(2026, 12, 1, tzinfo=datetime.UTC)
    for day, pair in enumerate([(1.0, 0.0), (2.0, 1.0), (2.0, 1.0), (4.0, 2.0)]):
        history.append(pair, {f"E{day}", "X"}, when + datetime.timedelta(days=day))
    records = history.load(LADDER, 10)
    assert [r.rung for r in records] == [1, 1, 2]
    assert records[-1].epcs == frozenset({"E3", "X"}) and records[-1].when.startswith("2026-12-04")
    assert [r.rung for r in history.load(LADDER, 2)] == [1, 2]
    assert not list((tmp_path / "tuning").glob(".record.*"))   # no temporary file left


def test_history_names_an_unreadable_or_foreign_record(tmp_path):
    history = TuningHistory(str(tmp_path))
    (tmp_path / "tuning").mkdir()
    bad = tmp_path / "tuning" / "20261201T000000000000Z.json"
    bad.write_text(json.dumps({"pair": [3.0, 1.0], "epcs": []}))
    with pytest.raises(TuningError, match="not on the ladder"):
        history.load(LADDER, 10)
    bad.write_text("[")
    with pytest.raises(TuningError, match=r"20261201T000000000000Z\.json is unreadable"):
        history.load(LADDER, 10)


def test_a_missing_history_is_empty(tmp_path):
    assert TuningHistory(str(tmp_path / "nowhere")).load(LADDER, 10) == []


def test_two_records_at_the_same_time_are_both_kept(tmp_path):
    history = TuningHistory(str(tmp_path))
    when = datetime.datetime(2026, 12, 1, tzinfo=datetime.UTC)
    history.append((1.0, 0.0), {"A"}, when)
    history.append((2.0, 1.0), {"B"}, when)
    assert [r.rung for r in history.load(LADDER, 10)] == [0, 1]
