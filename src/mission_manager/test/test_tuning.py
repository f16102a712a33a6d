"""Per-zone tuning across missions (mission_manager.tuning): judging missions, walking the ladder, the history."""
import datetime
import json

import pytest

from mission_manager.tuning import (
    BAD,
    GOOD,
    LADDER,
    UNDECIDED,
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


def test_a_trial_is_judged_by_a_reference_mission_right_after_it():
    tuner = ZoneTuner()
    hard = 5   # every mission misses a few tags of its own: a zone of hard tags, climbed one rung at a time
    assert tuner.choose([_rec(0, hard)])[0] == 0
    rung, reason = tuner.choose([_rec(0, hard), _rec(0, hard, start=100)])
    assert rung == 0 and "not judged yet" in reason
    three = [_rec(0, hard), _rec(0, hard, start=100), _rec(0, hard, start=200)]
    rung, reason = tuner.choose(three)
    assert rung == 1 and "(1,0): missed 0.51%" in reason and "trying the coarser (2,1)" in reason
    rung, reason = tuner.choose([*three, _rec(1, hard, start=300)])
    assert rung == 0 and "judges the last mission's (2,1)" in reason


BIG = frozenset(f"B{i:05d}" for i in range(20000))


def _big(rung, missing, start):
    return MissionRecord(rung=rung, epcs=BIG - {f"B{i:05d}" for i in range(start, start + missing)})


def _trials(misses):
    """A zone of 20,000 tags whose references miss 100 each (0.5 %); one trial of (2,1) per entry of `misses`
    (the tags it missed), each followed by a reference."""
    records = [_big(0, 100, 0), _big(0, 100, 1000), _big(0, 100, 2000)]
    for k, missed in enumerate(misses):
        records += [_big(1, missed, 3000 + 2000 * k), _big(0, 100, 4000 + 2000 * k)]
    return records


@pytest.mark.parametrize(("missed", "status"), [(100, GOOD), (120, UNDECIDED), (160, BAD)])
def test_a_pair_is_judged_with_confidence_bounds_on_what_it_misses_beyond_the_references(missed, status):
    # one trial, 19,800 confirmed tags: excess 0, 0.1 % and 0.3 %, about ±0.08 % (1.28 standard errors) around it;
    # good only when the bound is within the tolerance of 0.1 %, bad only when it is beyond
    tuner = ZoneTuner()
    records = _trials([missed])
    ev = tuner.evidence(judge(records, 20))
    assert ev[0].share == pytest.approx(100 / 19800) and ev[1].missions == 1
    assert ev[1].status == status
    rung, reason = tuner.choose(records)
    assert rung == {GOOD: 2, UNDECIDED: 1, BAD: 0}[status]
    assert {GOOD: "trying the coarser (4,2)", UNDECIDED: "trying it again", BAD: "back to (1,0)"}[status] in reason


def test_an_undecided_pair_gets_max_trials_judged_missions_then_counts_as_bad():
    tuner = ZoneTuner()
    assert tuner.choose(_trials([120]))[0] == 1
    assert tuner.choose(_trials([120, 120]))[0] == 1
    rung, reason = tuner.choose(_trials([120, 120, 120]))
    assert rung == 0 and "not shown within 0.10% of them in 3 judged missions" in reason and "back to (1,0)" in reason
    # more trials pool into a tighter bound: with max_trials 5 the same misses end undecided, not given up early
    assert ZoneTuner(TunerSettings(max_trials=5)).choose(_trials([120, 120, 120]))[0] == 1


def test_without_confidence_bounds_one_lucky_trial_would_pass():
    # z = 0 is the old rule (the pooled share against the tolerance alone): a pair missing 0.08 % more passes at once
    assert ZoneTuner(TunerSettings(confidence_z=0.0)).choose(_trials([116]))[0] == 2
    assert ZoneTuner().choose(_trials([116]))[0] == 1


def test_a_zone_that_misses_nothing_climbs_two_rungs_at_a_time():
    tuner = ZoneTuner()
    rung, reason = tuner.choose([_rec(0), _rec(0), _rec(0)])
    assert rung == 2 and "missed 0.00%" in reason and "(4,2)" in reason
    assert tuner.choose([_rec(0)] * 3 + [_rec(2)])[0] == 0          # the trial is judged by a reference
    assert tuner.choose([_rec(0)] * 3 + [_rec(2), _rec(0)])[0] == 4


def test_the_coarsest_pair_stays_with_a_reference_in_every_four_missions():
    top = len(LADDER) - 1
    records = [_rec(0)] * 3 + [_rec(top), _rec(0)]
    rung, reason = ZoneTuner().choose(records)
    assert rung == top and "coarsest" in reason
    assert ZoneTuner().choose([*records, _rec(top), _rec(top)])[0] == top   # shown good: no reference after each
    rung, reason = ZoneTuner().choose([*records, _rec(top), _rec(top), _rec(top)])
    assert rung == 0 and "one in every 4" in reason


def test_a_bad_rung_sends_back_to_the_highest_good_one_and_is_not_retried_while_remembered():
    tuner = ZoneTuner(TunerSettings(history=8, reference_every=3))
    # (2,1) shown good (nothing missed), (4,2) missed 30 of 1000: bad
    records = [_rec(0), _rec(0), _rec(0), _rec(1), _rec(0), _rec(2, 30), _rec(0)]
    rung, reason = tuner.choose(records)
    assert rung == 1 and "(4,2): missed 3.00%" in reason and "bad (more than 0.10% beyond them)" in reason
    records += [_rec(1)]
    rung, reason = tuner.choose(records)
    assert rung == 1 and "staying" in reason
    records += [_rec(1), _rec(0)]   # a reference in every 3
    assert tuner.choose(records)[0] == 1
    records += [_rec(1)] * 2 + [_rec(0)]    # the bad judgement has left the last 8 missions
    rung, reason = tuner.choose(records)
    # tried again (and as (2,1) missed nothing, two rungs up)
    assert rung == 3 and "trying the coarser (8,4)" in reason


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
    ({"confidence_z": -1.0}, "confidence_z"),
    ({"confidence_z": float("nan")}, "confidence_z"),
    ({"max_trials": 0}, "max_trials"),
])
def test_bad_settings_are_refused_naming_the_setting(kw, expected):
    with pytest.raises(TuningError, match=expected):
        TunerSettings(**kw)


def test_history_round_trip_keeps_order_and_the_last_files(tmp_path):
    history = TuningHistory(str(tmp_path), keep=3)
    when = datetime.datetime(2026, 12, 1, tzinfo=datetime.timezone.utc)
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
    when = datetime.datetime(2026, 12, 1, tzinfo=datetime.timezone.utc)
    history.append((1.0, 0.0), {"A"}, when)
    history.append((2.0, 1.0), {"B"}, when)
    assert [r.rung for r in history.load(LADDER, 10)] == [0, 1]
