"""advanrobot_bringup.thresholds: R over a first run and the replay of the candidate pairs (no ROS master)."""
import json

import pytest

from advanrobot_bringup import thresholds
from advanrobot_bringup.thresholds import Batch, ThresholdsError, profile
from rfid_location.bag import BagWriter


def _read(epc, stamp_s):
    return thresholds._Read(epc, stamp_s)


def _run():
    """10 s of a run at 10 batches/s: a shelf of 30 new items in 1 s (R peaks at 30/s), then only known tags."""
    batches = []
    for i in range(100):
        t = 100.0 + 0.1 * i
        reads = [_read(f"E{3 * i + k:04d}", t) for k in range(3)] if 20 <= i < 30 else [_read("E0000", t)]
        batches.append(Batch(t, tuple(reads)))
    return batches


def test_rate_peak_and_pairs_above_it_never_stop():
    prof = profile(_run(), window_s=1.0)
    assert prof.items == 31  # the known tag and the shelf
    assert prof.peak_rate == pytest.approx(30.0)
    by_pair = {(p.th_twist, p.th_journey): p for p in prof.pairs}
    assert not by_pair[(16.0, 8.0)].never_stops and by_pair[(32.0, 16.0)].never_stops
    assert by_pair[(32.0, 16.0)].stops == 0
    assert (32.0, 16.0) not in prof.suggested() and prof.suggested()[0] == (1.0, 0.0)


def test_lower_thresholds_stop_at_least_as_long():
    prof = profile(_run(), window_s=1.0)
    stopped = [p.twist_s for p in prof.pairs]
    assert stopped == sorted(stopped, reverse=True)
    assert prof.pairs[0].stops >= 1 and prof.pairs[0].twist_s > 0


def test_a_run_without_reads_is_refused_with_advice():
    with pytest.raises(ThresholdsError, match="no reads"):
        profile([Batch(1.0, ())])


def test_command_on_a_bag(tmp_path, capsys):
    bag = str(tmp_path / "first.bag")
    writer = BagWriter(bag)
    for b in _run():
        writer.write_reads(b.stamp_s, [(r.stamp, r.epc, "reader_1", 1, "antenna_1_1", -60.0, 0.0, 866900)
                                       for r in b.reads])
    writer.close()
    out_json = tmp_path / "profile.json"
    assert thresholds.main([bag, "--json", str(out_json)]) == 0
    printed = capsys.readouterr().out
    assert "31 items" in printed and "| 32 | 16 | 0 |" in printed
    data = json.loads(out_json.read_text())
    assert data["peak_rate"] == pytest.approx(30.0) and [1.0, 0.0] in data["suggested"]


def test_command_on_a_missing_bag_says_what_to_give(tmp_path, capsys):
    assert thresholds.main([str(tmp_path / "none.bag")]) == 1
    assert "does not exist" in capsys.readouterr().err


def test_command_refuses_a_bad_window(tmp_path):
    with pytest.raises(SystemExit):
        thresholds.main([str(tmp_path / "x.bag"), "--window-s", "0"])
