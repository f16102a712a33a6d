"""Properties of the RFID reader model (issue 3, "Done when"): each comes out of the model's mechanisms."""
import math

import numpy as np
import pytest

from advanrobot_sim.rfid_model import AntennaPort, RfidConfig, RfidSimulator
from advanrobot_sim.world import Item, World

WAVELENGTH_M = 299_792_458.0 / 866.3e6


def _world(points, material="plastic"):
    items = [Item(epc=f"30{i:022X}", x=float(p[0]), y=float(p[1]), z=float(p[2]), material=material)
             for i, p in enumerate(points)]
    return World(name="test", outline=[(-20, -20), (20, -20), (20, 20), (-20, 20)], items=items)


def _pose(x=0.0, y=0.0, z=1.0, yaw=0.0):
    m = np.eye(4)
    c, s = math.cos(yaw), math.sin(yaw)
    m[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    m[:3, 3] = (x, y, z)
    return m


ONE_PORT = [AntennaPort("reader_1", 1, "antenna_1_1")]


def _run(sim, seconds, dt=0.05, pose=None, frame="antenna_1_1"):
    pose = _pose() if pose is None else pose
    reads = []
    for k in range(int(round(seconds / dt))):
        reads.extend(sim.step(k * dt, dt, {frame: pose}))
    return reads


def _cluster(center, n, rng, spread=0.15):
    return np.asarray(center) + rng.uniform(-spread, spread, (n, 3))


def test_reach_falls_with_distance_and_angle():
    rng = np.random.default_rng(0)
    distances = (1.0, 3.0, 6.0, 12.0)
    angles_deg = (0.0, 50.0, 90.0, 160.0)
    pts = [_cluster((d, 0, 1), 30, rng) for d in distances]
    pts += [_cluster((1.5 * math.cos(math.radians(a)), 1.5 * math.sin(math.radians(a)), 1), 30, rng)
            for a in angles_deg]
    sim = RfidSimulator(_world(np.vstack(pts)), ONE_PORT, RfidConfig(session="S1"), seed=1)
    reads = _run(sim, 4.0)
    read = {r.epc for r in reads}
    frac = [np.mean([f"30{i:022X}" in read for i in range(g * 30, g * 30 + 30)]) for g in range(8)]
    by_distance, by_angle = frac[:4], frac[4:]
    assert by_distance[0] > 0.9 and by_distance[-1] < 0.1
    assert all(a >= b for a, b in zip(by_distance, by_distance[1:])), by_distance
    assert by_angle[0] > 0.8 and by_angle[-1] < 0.2
    assert all(a >= b for a, b in zip(by_angle, by_angle[1:])), by_angle
    # RSSI falls with distance too (round trip)
    rssi = {g: np.mean([r.rssi_dbm for r in reads if int(r.epc, 16) % 2**88 // 30 == g]) for g in (0, 1)}
    assert rssi[0] > rssi[1] + 10


def test_reader_never_exceeds_its_throughput_cap():
    rng = np.random.default_rng(1)
    cfg = RfidConfig(session="S1", s1_persistence_s=0.5, max_singulation_rate_hz=400.0)
    ports = [AntennaPort("reader_1", p, f"a{p}") for p in (1, 2)]
    sim = RfidSimulator(_world(_cluster((1.0, 0, 1), 600, rng, 0.4)), ports, cfg, seed=2)
    reads = []
    for k in range(60):  # 3 s
        reads.extend(sim.step(k * 0.05, 0.05, {"a1": _pose(), "a2": _pose(yaw=0.1)}))
    stamps = np.array([r.stamp_s for r in reads])
    assert len(reads) > 300  # the field is busy
    for t in np.arange(0.0, 2.0, 0.1):  # every 1 s window
        assert np.sum((stamps >= t) & (stamps < t + 1.0)) <= 400
    assert all(np.diff(stamps) >= 0)


def test_s2_yields_fewer_reads_per_tag_than_s1():
    rng = np.random.default_rng(2)
    world = _world(_cluster((1.2, 0, 1), 80, rng, 0.3))
    per_tag = {}
    for session in ("S1", "S2"):
        sim = RfidSimulator(world, ONE_PORT, RfidConfig(session=session), seed=3)
        reads = _run(sim, 10.0)
        per_tag[session] = len(reads) / max(1, len({r.epc for r in reads}))
    assert per_tag["S2"] < per_tag["S1"] / 2, per_tag


def _twist_pose(yaw, y=0.0):
    """An antenna 0.22 m off the base centre (robot.yaml antenna_offset), the base turned by yaw."""
    c, s = math.cos(yaw), math.sin(yaw)
    m = np.eye(4)
    m[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    m[:3, 3] = (-0.22 + 0.22 * c, y + 0.22 * s, 1.0)
    return m


def test_fading_is_correlated_over_short_moves_and_changes_over_a_quarter_wavelength_or_a_small_turn():
    rng = np.random.default_rng(3)
    pts = np.column_stack([rng.uniform(1.5, 2.5, 1000), rng.uniform(-0.8, 0.8, 1000), rng.uniform(0.5, 1.5, 1000)])
    world = _world(pts)
    sim = RfidSimulator(world, ONE_PORT, RfidConfig(), seed=4)
    free = RfidSimulator(world, ONE_PORT, RfidConfig(fading_paths=0), seed=4)  # same tags, no scattered waves

    def fade_db(pose):
        with np.errstate(invalid="ignore"):  # -inf - -inf for tags out of reach
            return sim.forward_power_dbm(pose) - free.forward_power_dbm(pose)

    base = fade_db(_twist_pose(0.0))
    nulls = base < -6.0
    assert nulls.sum() >= 10

    def still_null(pose):
        return float(np.mean(fade_db(pose)[nulls] < -6.0))

    def mean_change(pose):
        f = fade_db(pose)
        ok = np.isfinite(f) & np.isfinite(base)
        return float(np.mean(np.abs(f[ok] - base[ok])))

    assert still_null(_twist_pose(0.0, y=0.005)) >= 0.9          # 5 mm: the same tags sit in nulls
    assert mean_change(_twist_pose(0.0, y=0.005)) < 0.3
    assert still_null(_twist_pose(0.0, y=WAVELENGTH_M / 4)) <= 0.5  # λ/4: most nulls have moved
    assert mean_change(_twist_pose(0.0, y=WAVELENGTH_M / 4)) > 1.0
    assert still_null(_twist_pose(math.radians(10.0))) <= 0.8     # a 10° twist of the base moves some too
    assert mean_change(_twist_pose(math.radians(10.0))) > 3 * mean_change(_twist_pose(0.0, y=0.005))


def test_a_denser_field_reads_more_slowly():
    rng = np.random.default_rng(4)
    per_tag_s = {}
    collisions_per_read = {}
    for n in (10, 400):
        world = _world(_cluster((0.8, 0, 1), n, rng, 0.2))
        sim = RfidSimulator(world, ONE_PORT, RfidConfig(session="S2"), seed=5)
        reads = _run(sim, 4.0)
        first = {}
        for r in reads:
            first.setdefault(r.epc, r.stamp_s)
        assert len(first) >= 0.95 * n
        per_tag_s[n] = sorted(first.values())[int(0.95 * n) - 1] / n  # time to inventory 95 % of the field
        # the first dwell, where the Q algorithm has to climb from q_initial to the field's size
        sim = RfidSimulator(world, ONE_PORT, RfidConfig(session="S2"), seed=5)
        _run(sim, 0.25)
        st = sim.stats()["readers"]["reader_1"]
        collisions_per_read[n] = st["slots_collision"] / max(1, st["slots_success"])
    assert per_tag_s[400] > per_tag_s[10], per_tag_s
    assert collisions_per_read[400] > collisions_per_read[10], collisions_per_read


def test_a_disconnected_reader_reads_nothing_and_reads_again_when_back():
    rng = np.random.default_rng(5)
    ports = [AntennaPort("reader_1", 1, "a"), AntennaPort("reader_2", 1, "b")]
    sim = RfidSimulator(_world(_cluster((1.0, 0, 1), 50, rng)), ports, RfidConfig(session="S1"), seed=6)
    poses = {"a": _pose(), "b": _pose(yaw=0.2)}
    sim.set_reader_connected("reader_2", False)
    reads = [r for k in range(40) for r in sim.step(k * 0.05, 0.05, poses)]
    assert reads and {r.reader for r in reads} == {"reader_1"}
    sim.set_reader_connected("reader_2", True)
    reads = [r for k in range(40, 80) for r in sim.step(k * 0.05, 0.05, poses)]
    assert "reader_2" in {r.reader for r in reads}
    with pytest.raises(KeyError, match="known: reader_1, reader_2"):
        sim.set_reader_connected("reader_9", False)


def test_reproducible_from_the_seed():
    rng = np.random.default_rng(6)
    world = _world(_cluster((1.0, 0, 1), 120, rng, 0.4))
    runs = [_run(RfidSimulator(world, ONE_PORT, RfidConfig(session="S1"), seed=s), 2.0) for s in (11, 11, 12)]
    assert runs[0] == runs[1]
    assert runs[0] != runs[2]


def test_reads_carry_phase_rssi_and_hopping_frequency():
    rng = np.random.default_rng(7)
    cfg = RfidConfig(session="S1", s1_persistence_s=0.6)
    sim = RfidSimulator(_world(_cluster((1.0, 0, 1), 30, rng)), ONE_PORT, cfg, seed=8)
    reads = _run(sim, 6.0)
    assert {r.frequency_khz for r in reads} == {865_700, 866_300, 866_900, 867_500}
    assert all(0 <= r.phase_rad < 2 * math.pi for r in reads)
    assert all(abs(r.rssi_dbm * 2 - round(r.rssi_dbm * 2)) < 1e-9 for r in reads)  # 0.5 dB steps
    assert all(-90 < r.rssi_dbm < -10 for r in reads)


@pytest.mark.parametrize(("params", "key"), [
    ({"session": "S3"}, "session"),
    ({"region": "JP"}, "region"),
    ({"dwell_time_s": 0}, "dwell_time_s"),
    ({"tx_power_dbm": "high"}, "tx_power_dbm"),
    ({"q_step": 0.9}, "q_step"),
    ({"fading_paths": 2.5}, "fading_paths"),
    ({"material_extinction_m2": {"granite": 1.0}}, "material_extinction_m2"),
    ({"dwel_time_s": 0.2}, "dwel_time_s"),
    ({"phase_wrap": "tau"}, "phase_wrap"),
    ({"geometry_update_deg": 0}, "geometry_update_deg"),
    ({"reach_fading_margin_db": -1}, "reach_fading_margin_db"),
    ({"pattern_table_size": 3}, "pattern_table_size"),
    ({"tag_backscatter_spread_db": -0.5}, "tag_backscatter_spread_db"),
])
def test_config_refuses_bad_values_naming_the_key(params, key):
    with pytest.raises(ValueError, match=f"'?{key}'?"):
        RfidConfig.from_dict(params)


def test_config_from_dict_accepts_documented_keys():
    cfg = RfidConfig.from_dict({"session": "S1", "dwell_time_s": 0.5, "fading_paths": 3,
                                "material_detuning_db": {"books": 9}})
    assert cfg.session == "S1" and cfg.dwell_time_s == 0.5 and cfg.material_detuning_db["books"] == 9
    assert cfg.material_detuning_db["apparel"] == RfidConfig().material_detuning_db["apparel"]


def test_every_config_field_has_a_row_with_a_source_in_the_docs():
    """docs/rfid_model.md's parameter table names every RfidConfig field and gives each a source."""
    import dataclasses
    import pathlib

    doc = (pathlib.Path(__file__).resolve().parents[1] / "docs" / "rfid_model.md").read_text()
    rows = [line for line in doc.splitlines() if line.startswith("| `")]
    named = {}
    for line in rows:
        cells = [c.strip() for c in line.strip("|").split("|")]
        for name in cells[0].replace("`", "").split(" / "):
            named[name.strip()] = cells
    missing = [f.name for f in dataclasses.fields(RfidConfig) if f.name not in named]
    assert not missing, f"parameters without a row in docs/rfid_model.md: {missing}"
    unsourced = [n for n, cells in named.items() if len(cells) < 4 or not cells[3]]
    assert not unsourced, f"rows without a source: {unsourced}"
