"""The simulated reads look like a real reader's (issue 20 item 3): RSSI steps and range, phase wrapping.

Ranges (docs/rfid_model.md, "Read statistics"): RFID-PHYSICS.md ("Reported RSSI: 0.5–1 dB resolution,
typically between −30 and −85 dBm"; phase mod 2π) and thesis eq. 6.2 / Table 6.2 (the AdvanReader-150
reports whole dBm in [−85, −30] and phase in [0, π]). The reads come from one cruise pass along
library_aisle (configuration A of the calibration scenario: a few seconds of CPU).
"""
import math

import numpy as np
import pytest

from advanrobot_sim.rfid_model import RfidConfig, RfidSimulator
from advanrobot_sim.rfid_scenarios import PATH_OFFSET_STD_M, PATH_WOBBLE_M, drive_passes, robot_antennas
from advanrobot_sim.world import load_world

RSSI_BOUNDS_DBM = (-85.0, -30.0)     # every read (thesis eq. 6.2; RFID-PHYSICS.md)
RSSI_BULK_DBM = (-80.0, -40.0)       # 5th and 95th percentiles inside this ("about -80 to -40 dBm")


def _reads(**config):
    world = load_world("library_aisle")
    ports, mounts = robot_antennas()
    zone = world.zone("aisle")
    sim = RfidSimulator(world, ports, RfidConfig(**config), seed=4)
    result = drive_passes(sim, mounts, zone.start.x, zone.end.x, zone.start.y, passes=1, nav=None, seed=4,
                          path_offset_std_m=PATH_OFFSET_STD_M, path_wobble_m=PATH_WOBBLE_M, keep_reads=True)
    assert len(result.all_reads) > 1000  # a pass along 3,000 books reads most of them
    return result.all_reads


@pytest.fixture(scope="module")
def default_reads():
    return _reads()


def _check_rssi(reads, step_db):
    rssi = np.array([r.rssi_dbm for r in reads])
    steps = rssi / step_db
    assert np.allclose(steps, np.round(steps), atol=1e-9), "RSSI not on the reader's grid"
    assert len(np.unique(rssi)) >= 10 / step_db   # not one or two values: it varies with the link
    assert rssi.min() >= RSSI_BOUNDS_DBM[0] and rssi.max() <= RSSI_BOUNDS_DBM[1], (rssi.min(), rssi.max())
    p5, p95 = np.percentile(rssi, [5, 95])
    assert RSSI_BULK_DBM[0] <= p5 < p95 <= RSSI_BULK_DBM[1], (p5, p95)


def _check_phase(reads, wrap_rad):
    phase = np.array([r.phase_rad for r in reads])
    assert phase.min() >= 0.0 and phase.max() < wrap_rad
    # spread over the whole range (4πd/λ, the tag's and the port's offsets, hopping): every quarter holds
    # between 15 % and 35 % of the reads
    share = np.histogram(phase, bins=4, range=(0.0, wrap_rad))[0] / phase.size
    assert share.min() > 0.15 and share.max() < 0.35, share


def test_default_reader_reports_half_db_steps_inside_the_thesis_range_and_phase_over_2pi(default_reads):
    _check_rssi(default_reads, 0.5)
    assert np.any(np.abs(np.array([r.rssi_dbm for r in default_reads]) % 1.0 - 0.5) < 1e-9)  # half steps occur
    _check_phase(default_reads, 2 * math.pi)


def test_the_thesis_reader_reports_whole_dbm_and_wraps_phase_at_pi():
    """The AdvanReader-150 of the thesis: whole dBm and phase in [0, π) (eq. 6.2, Table 6.2)."""
    reads = _reads(rssi_resolution_db=1.0, phase_wrap="pi")
    _check_rssi(reads, 1.0)
    _check_phase(reads, math.pi)
