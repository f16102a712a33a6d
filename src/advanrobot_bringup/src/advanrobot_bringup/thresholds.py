"""Starting points for th_twist / th_journey from the bag of a first inventory (thesis §5.2.3, Figure 5.8).

The thesis tunes the pair empirically: inventories of one aisle with doubling pairs (1,0), (2,1), ... (32,16),
keeping the largest pair whose accuracy stays at 99 % or more. Runs are expensive, so this module reads the
reads of a first run (made with the most thorough pair, (1,0)) and tells which pairs are worth trying:

- the rate of new identifications R [items/s] over the run (Algorithm 2 line 8, window T), as the
  RFID-driven navigation control computed it, and its percentiles while new items came in;
- for each candidate pair, replayed through the same control (rfid_driven_nav.control.NavControl) on the
  recorded reads: how often it would have stopped and how long it would have stayed stopped.

A pair whose th_twist is above the run's peak R never stops the robot: it behaves like configuration A (no
RFID-driven navigation), so trying it is pointless. The replay is not a counterfactual: with another pair the
robot would have moved differently and read other tags when; it ranks the pairs, the accuracy runs decide.
No rospy here; `main()` is the command line (`python -m advanrobot_bringup.thresholds BAG`).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys

import numpy as np

READS_TOPIC = "/rfid/reads"
# thesis §5.2.3: doubling pairs from the most thorough one
CANDIDATE_PAIRS = ((1.0, 0.0), (2.0, 1.0), (4.0, 2.0), (8.0, 4.0), (16.0, 8.0), (32.0, 16.0))


class ThresholdsError(ValueError):
    """A bag this tool cannot use; the message says what is wrong and what to do."""


@dataclasses.dataclass(frozen=True)
class Batch:
    """One /rfid/reads message: its header stamp [s] and its reads as (epc, stamp [s]) pairs."""

    stamp_s: float
    reads: tuple


@dataclasses.dataclass(frozen=True)
class _Read:
    epc: str
    stamp: float


@dataclasses.dataclass(frozen=True)
class PairReplay:
    """What the control would have done with one pair on the recorded reads."""

    th_twist: float
    th_journey: float
    stops: int                 # JOURNEY -> TWIST transitions
    twist_s: float             # time spent in TWIST [s]
    twist_share: float         # twist_s / duration of the run
    never_stops: bool          # th_twist above the run's peak R: behaves like configuration A


@dataclasses.dataclass(frozen=True)
class Profile:
    """R over a run and the replay of the candidate pairs."""

    duration_s: float
    reads: int
    items: int
    window_s: float
    rate_percentiles: dict     # {"p50": R, ...} over the batches that brought a new item [items/s]
    peak_rate: float
    pairs: tuple

    def suggested(self):
        """The candidate pairs worth an accuracy run, in the thesis' doubling order (those that still stop)."""
        return [(p.th_twist, p.th_journey) for p in self.pairs if not p.never_stops]


def profile(batches, window_s=1.0, pairs=CANDIDATE_PAIRS):
    """Replay `batches` (in recording order) through the control, once to measure R and once per pair.

    The control keeps its defaults otherwise (start in TWIST, max_twist_s, watchdog), as the node runs it;
    time is the batches' header stamps (the reads' own stamps for unstamped batches).
    """
    from rfid_driven_nav.config import NavConfig
    from rfid_driven_nav.control import NavControl, NavState

    batches = [b for b in batches if b.reads or b.stamp_s > 0]
    if not batches or not any(b.reads for b in batches):
        raise ThresholdsError("the bag has no reads on /rfid/reads: record a whole inventory (the task "
                              "manager's bag of the task does) and try again")
    t0 = min(b.stamp_s if b.stamp_s > 0 else min(r.stamp for r in b.reads) for b in batches)
    t_end = max(max([b.stamp_s] + [r.stamp for r in b.reads]) for b in batches)
    duration_s = max(t_end - t0, 1e-9)

    def clock(batch):
        return batch.stamp_s if batch.stamp_s > 0 else max(r.stamp for r in batch.reads)

    # R as the node saw it, sampled at every batch that identified something new
    measure = NavControl(NavConfig(enabled=False, window_s=window_s), clock(batches[0]))
    rates = []
    for b in batches:
        new, _ = measure.process(b.reads, clock(b), b.stamp_s)
        if new:
            rates.append(measure.rate_items_s)
    rates = np.asarray(rates, dtype=float)
    percentiles = {f"p{q}": float(np.percentile(rates, q)) if rates.size else 0.0 for q in (50, 75, 90, 99)}
    peak = float(rates.max()) if rates.size else 0.0

    replays = []
    for th_twist, th_journey in pairs:
        control = NavControl(NavConfig(th_twist=th_twist, th_journey=th_journey, window_s=window_s),
                             clock(batches[0]))
        stops, twist_s = 0, 0.0
        since_s = clock(batches[0]) if control.state == NavState.TWIST else None  # Algorithm 2 line 1
        for b in batches:
            now_s = clock(b)
            _, change = control.process(b.reads, now_s, b.stamp_s)
            for c in (change, control.tick(now_s)):
                if c is None:
                    continue
                if c.state == NavState.TWIST and since_s is None:
                    stops, since_s = stops + 1, now_s
                elif c.state != NavState.TWIST and since_s is not None:
                    twist_s, since_s = twist_s + now_s - since_s, None
        if since_s is not None:
            twist_s += t_end - since_s
        replays.append(PairReplay(th_twist, th_journey, stops, twist_s, twist_s / duration_s, th_twist > peak))
    return Profile(duration_s, sum(len(b.reads) for b in batches), measure.inventory_size, window_s, percentiles,
                   peak,
                   tuple(replays))


def read_batches(path, topic=READS_TOPIC):
    """The /rfid/reads batches of a ROS 1 bag, in recording order (rosbags; no ROS install needed)."""
    from rosbags.rosbag1 import Reader, ReaderError

    from rfid_location import msgdefs

    if not os.path.isfile(path):
        raise ThresholdsError(f"bag '{path}' does not exist; give the bag of an inventory task "
                              f"(the task manager writes them to its bag_dir)")
    store = msgdefs.typestore()
    batches = []
    try:
        with Reader(path) as reader:
            conns = [c for c in reader.connections if c.topic == topic]
            if not conns:
                have = ", ".join(sorted({c.topic for c in reader.connections})) or "none"
                raise ThresholdsError(f"bag '{path}' has no {topic}; it has: {have}")
            for conn, _t, raw in reader.messages(connections=conns):
                msg = store.deserialize_ros1(raw, conn.msgtype)
                stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
                reads = tuple(_Read(r.epc.upper(), r.stamp.sec + 1e-9 * r.stamp.nanosec) for r in msg.reads)
                batches.append(Batch(stamp, reads))
    except ReaderError as e:
        raise ThresholdsError(f"bag '{path}' is corrupt or truncated ({e}); run `rosbag reindex` on a copy") from e
    return batches


def format_profile(prof, source=""):
    lines = [f"first run {source}: {prof.duration_s:.0f} s, {prof.reads} reads, {prof.items} items, "
             f"window T = {prof.window_s:g} s",
             "R (new items/s) when new items came: " + ", ".join(f"{k} {v:.1f}" for k, v in
                                                                prof.rate_percentiles.items())
             + f", peak {prof.peak_rate:.1f}",
             "",
             "| th_twist | th_journey | stops | time stopped [s] | share of the run | note |",
             "|---|---|---|---|---|---|"]
    for p in prof.pairs:
        note = "never stops (like configuration A)" if p.never_stops else ""
        lines.append(f"| {p.th_twist:g} | {p.th_journey:g} | {p.stops} | {p.twist_s:.0f} | "
                     f"{100 * p.twist_share:.0f} % | {note} |")
    suggested = prof.suggested()
    lines += ["", "try, in this order, keeping the largest pair with accuracy >= 99 % (thesis 5.2.3): "
              + (", ".join(f"({a:g},{b:g})" for a, b in suggested) or "none: R never reached 1 item/s")]
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m advanrobot_bringup.thresholds", description=__doc__.split(
        "\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("bag", help="bag of a first inventory task (with /rfid/reads)")
    parser.add_argument("--window-s", type=float, default=1.0, help="T of rfid_driven_nav (~window_s) [s]")
    parser.add_argument("--json", help="also write the profile to this JSON file")
    args = parser.parse_args(argv)
    if not (math.isfinite(args.window_s) and args.window_s > 0):
        parser.error(f"--window-s must be a positive number of seconds, got {args.window_s}")
    try:
        prof = profile(read_batches(args.bag), window_s=args.window_s)
    except ThresholdsError as e:
        print(f"thresholds: {e}", file=sys.stderr)
        return 1
    print(format_profile(prof, args.bag))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({**dataclasses.asdict(prof), "suggested": prof.suggested()}, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
