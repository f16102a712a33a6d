"""Per-zone tuning of rfid_driven_nav's thresholds across missions (issue 4 item 8; thesis §5.2.3).

The thesis notes that the best pair (th_twist, th_journey) changes from place to place and must be set up for
each. The rate of new identifications within one mission does not tell where stopping pays: a dense zone of
easy tags and a zone of hard tags both give a high rate, and a sparse zone read completely at cruise speed
gives a low one (rfid_driven_nav docs/experiments.md, "mixed_zones"). What does tell is how many tags a
mission *missed*, and a store is inventoried again and again (daily), so the missions measure it for each other.

One mission in every `reference_every` is a *reference*: it runs the most thorough pair. A tag is *confirmed*
present for mission j when the reference missions before and after it both read it in the zone; a confirmed tag
that mission j did not read is a miss of j. Requiring both sides makes the measure robust to stock turnover
(an item sold after the earlier reference is not read by the later one either; a new one was not read by the
earlier one) and blind to tags no mission ever reads (no pair can do anything for those). References rather
than the immediate neighbours: between two coarse missions a coarse one would be judged only on what coarse
pairs read, look clean, and the zone would drift coarser (it did, through ROS). Judging mission j therefore
waits for the next reference.

The tuner walks a ladder of pairs, from the most thorough (§5.2.3's (1,0), configuration C) towards coarser
ones. What a coarser rung costs is its *excess*: the share of the confirmed tags its judged missions missed beyond
what the reference missions themselves missed (hard tags are missed a little by every pair; what counts is what a
coarser pair loses on top). One mission's miss share is noisy (through ROS about ±0.15 point on a zone of 3,000
books, as large as the differences between neighbouring rungs), so a rung is judged on the missions pooled, with
a confidence bound: *good* when the upper bound of its excess is within `miss_tolerance`, *bad* when the lower
bound is above it, *undecided* otherwise. An undecided rung is tried again (each trial followed at once by a
reference, which judges it), for at most `max_trials` judged missions; a rung still undecided then counts as bad,
so that a zone does not keep paying for a pair that cannot show it is as good. From a good rung the zone tries the
next coarser one (two rungs at a time while nothing at all was missed: an easy zone); from a bad one it goes back
to the highest rung shown good. Judgements are kept for the last `history` missions only, so a rung found bad is
tried again once that evidence is old (the layout and the goods change).
Plain logic, no rospy: the mission manager stores the records and applies the choice.
"""
import dataclasses
import datetime
import json
import math
import os
import tempfile

# §5.2.3's threshold pairs (Fig. 5.8), most thorough first; (32,16) is left out: it never reached 99 %.
LADDER = ((1.0, 0.0), (2.0, 1.0), (4.0, 2.0), (8.0, 4.0), (16.0, 8.0))


class TuningError(ValueError):
    """A tuner setting or a stored record that cannot be used; the message names it."""


@dataclasses.dataclass(frozen=True)
class TunerSettings:
    ladder: tuple = LADDER
    start_rung: int = 0              # where a zone without records starts (0 = the most thorough pair)
    miss_tolerance: float = 0.001    # share of the confirmed tags a pair may miss beyond the references
    history: int = 12                # missions kept per zone (judgements older than that are forgotten)
    reference_every: int = 4         # at least one mission in this many runs the most thorough pair (rung 0)
    min_confirmed: int = 20          # confirmed tags needed to judge a mission (fewer: not judged)
    confidence_z: float = 1.28       # confidence bounds of a rung's excess miss share: ± z standard errors (90 %)
    max_trials: int = 3              # judged missions a rung may stay undecided before it counts as bad

    def __post_init__(self):
        if not self.ladder or any(len(p) != 2 or not p[0] > p[1] >= 0 for p in self.ladder):
            raise TuningError(f"ladder {self.ladder!r}: every rung must be a pair th_twist > th_journey >= 0")
        if not all(a[0] < b[0] for a, b in zip(self.ladder, self.ladder[1:])):
            raise TuningError(f"ladder {self.ladder!r}: th_twist must grow from rung to rung (thorough first)")
        if not 0 <= self.start_rung < len(self.ladder):
            raise TuningError(f"start_rung {self.start_rung}: must be in [0, {len(self.ladder) - 1}]")
        if not 0.0 <= self.miss_tolerance < 1.0:
            raise TuningError(f"miss_tolerance {self.miss_tolerance}: must be in [0, 1)")
        if self.history < 3:
            raise TuningError(f"history {self.history}: at least 3 missions are needed to judge one")
        if not 2 <= self.reference_every <= self.history // 2:
            raise TuningError(f"reference_every {self.reference_every}: must be in [2, history / 2] so that the "
                              "history holds references on both sides of a mission")
        if self.min_confirmed < 1:
            raise TuningError(f"min_confirmed {self.min_confirmed}: must be at least 1")
        if not self.confidence_z >= 0.0:
            raise TuningError(f"confidence_z {self.confidence_z}: must be at least 0 (0: no confidence bounds)")
        if self.max_trials < 1:
            raise TuningError(f"max_trials {self.max_trials}: must be at least 1")


@dataclasses.dataclass(frozen=True)
class MissionRecord:
    """What one mission read in one zone, and the ladder rung it ran with."""

    rung: int
    epcs: frozenset
    when: str = ""               # ISO time of the mission (for people reading the history)


@dataclasses.dataclass(frozen=True)
class Judgement:
    rung: int
    missed: int
    confirmed: int


def judge(records, min_confirmed=1, reference_rung=0):
    """Judgements of the missions that have a reference mission (run at `reference_rung`, the most thorough pair)
    on both sides, oldest first: the confirmed tags are those the nearest reference before and after both read.

    References, not the immediate neighbours: a mission between two coarse ones would be judged only on the tags
    coarse pairs read, so a coarse pair would look clean and the zone would drift coarser (seen through ROS)."""
    refs = [i for i, r in enumerate(records) if r.rung == reference_rung]
    out = []
    for j, this in enumerate(records):
        before = [i for i in refs if i < j]
        after = [i for i in refs if i > j]
        if not before or not after:
            continue
        confirmed = records[before[-1]].epcs & records[after[0]].epcs
        if len(confirmed) >= min_confirmed:
            out.append(Judgement(this.rung, len(confirmed - this.epcs), len(confirmed)))
    return out


@dataclasses.dataclass(frozen=True)
class RungEvidence:
    """What a rung's judged missions show against the references: its pooled miss share, how much it exceeds the
    references' (`excess`) and the standard error of that excess (binomial, pooled over the judged missions)."""

    rung: int
    missions: int
    share: float
    excess: float
    stderr: float
    status: str          # GOOD, BAD or UNDECIDED
    why: str = ""        # for BAD: the bound above the tolerance, or the trials used up

    @property
    def verdict(self):
        """The status with its reason, as people read it: 'bad (not shown within ...)'."""
        return f"{self.status} ({self.why})" if self.why else self.status


GOOD, BAD, UNDECIDED = "good", "bad", "undecided"


class ZoneTuner:
    """Chooses the ladder rung of a zone's next mission from its records (see the module docstring)."""

    def __init__(self, settings=None):
        self.settings = settings if settings is not None else TunerSettings()

    @staticmethod
    def _pooled(judgements, rung):
        mine = [j for j in judgements if j.rung == rung]
        return len(mine), sum(j.missed for j in mine), sum(j.confirmed for j in mine)

    def evidence(self, judgements):
        """{rung: RungEvidence} for the rungs with judged missions; {} while the references are not judged.

        A rung is GOOD when the upper confidence bound of its excess is within `miss_tolerance`, BAD when the lower
        bound is above it, or when it stayed UNDECIDED for `max_trials` judged missions (it had its chance to show it
        is as good: the zone stops paying for it). The binomial error fits what was measured: through ROS the books'
        miss share with (1,0) varies by 0.13 point from day to day, its binomial error is 0.14 point."""
        s = self.settings
        n0, missed0, confirmed0 = self._pooled(judgements, 0)
        if not n0:
            return {}
        floor = missed0 / confirmed0
        out = {0: RungEvidence(0, n0, floor, 0.0, 0.0, GOOD)}
        for rung in sorted({j.rung for j in judgements} - {0}):
            n, missed, confirmed = self._pooled(judgements, rung)
            share = missed / confirmed
            excess = share - floor
            stderr = math.sqrt(share * (1 - share) / confirmed + floor * (1 - floor) / confirmed0)
            status, why = UNDECIDED, ""
            if excess + s.confidence_z * stderr <= s.miss_tolerance:
                status = GOOD
            elif excess - s.confidence_z * stderr > s.miss_tolerance:
                status, why = BAD, f"more than {s.miss_tolerance:.2%} beyond them"
            elif n >= s.max_trials:
                status, why = BAD, f"not shown within {s.miss_tolerance:.2%} of them in {n} judged missions"
            out[rung] = RungEvidence(rung, n, share, excess, stderr, status, why)
        return out

    def choose(self, records):
        """(rung, reason) for the next mission; `records` oldest first (only the last `history` are used)."""
        s = self.settings
        records = list(records)[-s.history:]
        for r in records:
            if not 0 <= r.rung < len(s.ladder):
                raise TuningError(f"a stored mission ran rung {r.rung}, outside the ladder of {len(s.ladder)} "
                                  "pairs; delete the zone's tuning history or restore the ladder")
        if not records:
            return s.start_rung, "no missions recorded yet: the starting pair"
        reference = f"reference mission with the most thorough pair {self.name(0)}"
        recent = records[-(s.reference_every - 1):]
        if len(recent) == s.reference_every - 1 and all(r.rung != 0 for r in recent):
            return 0, f"{reference} (one in every {s.reference_every}): it measures what the coarser pairs miss"
        current = records[-1].rung
        if current == 0 and len(records) > 1 and records[-2].rung != 0:
            current = records[-2].rung   # after a reference mission, go on where the zone was
        evidence = self.evidence(judge(records, s.min_confirmed))
        pair = self.name(current)
        if not evidence:
            return current, f"{pair}: the most thorough pair {self.name(0)} not judged yet (two references needed)"
        status = evidence[current].status if current in evidence else None
        if records[-1].rung != 0 and status != GOOD:
            # a mission at a pair not shown good yet is judged at once: by a reference right after it
            return 0, f"{reference}: it judges the last mission's {pair}, not shown to be good yet"
        # the highest rung shown good with no bad rung below it: where the zone goes back to from a bad trial
        base = 0
        for rung in range(1, len(s.ladder)):
            state = evidence[rung].status if rung in evidence else None
            if state == BAD:
                break
            if state == GOOD:
                base = rung
        if status in (BAD, UNDECIDED) or (status is None and current > base):
            if status != BAD:   # a trial judged undecided: tried again (a reference follows it)
                return current, f"{pair}: {self._describe(evidence.get(current))}: trying it again"
            return base, f"{pair}: {self._describe(evidence[current])}: back to {self.name(base)}"
        if current < base:
            return base, f"{self.name(base)} shown good ({self._describe(evidence[base])})"
        if current + 1 == len(s.ladder):
            return current, f"{pair}: {self._describe(evidence[current])}, and it is the coarsest pair"
        above = evidence.get(current + 1)
        if above is not None and above.status == BAD:
            return current, (f"{pair}: {self._describe(evidence[current])}; {self.name(current + 1)}: "
                             f"{self._describe(above)} in recent missions: staying")
        step = 1
        two = evidence.get(current + 2)
        if evidence[current].share == 0.0 and current + 2 < len(s.ladder) and above is None and \
                (two is None or two.status != BAD):
            step = 2   # nothing missed at all: an easy zone, so the ladder is climbed two rungs at a time
        return current + step, (f"{pair}: {self._describe(evidence[current])}: trying the coarser "
                                f"{self.name(current + step)}")

    def _describe(self, ev):
        if ev is None:
            return "not judged yet"
        if ev.rung == 0:
            return f"missed {ev.share:.2%} of the confirmed tags (the references)"
        z = self.settings.confidence_z
        return (f"missed {ev.share:.2%} of the confirmed tags in {ev.missions} judged missions, "
                f"{ev.excess:+.2%} ± {z * ev.stderr:.2%} beyond the references' {ev.share - ev.excess:.2%}: "
                f"{ev.verdict}")

    def name(self, rung):
        """The pair of `rung` as people write it, e.g. (2,1)."""
        a, b = self.settings.ladder[rung]
        return f"({a:g},{b:g})"


class TuningHistory:
    """A zone's mission records on disk: `<zone dir>/tuning/<UTC stamp>.json`, one file per finished inventory.

    Each file holds the pair the mission ran with, its time and the EPCs read in the zone; it is written to a
    temporary name and renamed, so a crash never leaves half a record. The files are the tuner's only state;
    the last `keep` are kept (older ones are deleted: the inventories themselves are in the task database).
    """

    FORMAT = 1

    def __init__(self, zone_dir, keep=50):
        self.directory = os.path.join(zone_dir, "tuning")
        self._keep = keep

    def _files(self):
        try:
            names = sorted(n for n in os.listdir(self.directory) if n.endswith(".json") and not n.startswith("."))
        except FileNotFoundError:
            return []
        return [os.path.join(self.directory, n) for n in names]

    def load(self, ladder, last):
        """The last `last` records, oldest first, with their pair mapped to a rung of `ladder`."""
        records = []
        for path in self._files()[-last:]:
            try:
                with open(path) as f:
                    data = json.load(f)
                pair = (float(data["pair"][0]), float(data["pair"][1]))
                epcs = frozenset(str(e) for e in data["epcs"])
                when = str(data.get("when", ""))
            except (OSError, ValueError, KeyError, TypeError, IndexError) as err:
                raise TuningError(f"tuning record {path} is unreadable ({err}); delete it (the zone's inventories "
                                  "are in the task database) and the tuner goes on with the others") from None
            if pair not in ladder:
                raise TuningError(f"tuning record {path} ran the pair {pair}, which is not on the ladder {ladder}; "
                                  "delete the zone's tuning folder to start its tuning afresh")
            records.append(MissionRecord(rung=ladder.index(pair), epcs=epcs, when=when))
        return records

    def append(self, pair, epcs, when):
        """Write one record (`when`: an aware datetime); returns its path."""
        os.makedirs(self.directory, exist_ok=True)
        stamp = when.astimezone(datetime.timezone.utc).strftime("%Y%m%dT%H%M%S%fZ")
        path = os.path.join(self.directory, f"{stamp}.json")
        serial = 0
        while os.path.exists(path):   # two records in the same microsecond (a clock set back): keep both
            serial += 1
            path = os.path.join(self.directory, f"{stamp}_{serial:03d}.json")   # sorts after it
        data = {"format": self.FORMAT, "when": when.isoformat(), "pair": list(pair), "epcs": sorted(epcs)}
        fd, tmp = tempfile.mkstemp(dir=self.directory, prefix=".record.", suffix=".json")
        with os.fdopen(fd, "w") as f:
            json.dump(data, f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
        for old in self._files()[:-self._keep]:
            os.remove(old)
        return path
