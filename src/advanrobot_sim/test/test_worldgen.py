"""The generator is deterministic per seed; the shipped worlds load and match the thesis' figures."""
import collections
import math
import os

import numpy as np
import pytest
import yaml

from advanrobot_sim import epc, worldgen
from advanrobot_sim.world import WORLDS_DIR, Block, load_world

ROBOT_RADIUS_M = 0.25


def test_sgtin96_matches_the_tds_example_and_round_trips():
    # GS1 EPC Tag Data Standard example: urn:epc:tag:sgtin-96:3.0614141.812345.6789
    assert epc.sgtin96_hex("80614141123458", 6789, 7, 3) == "3074257BF7194E4000001A85"
    gtin = epc.isbn13_gtin14("978848319613")
    assert gtin == "09788483196137"
    assert epc.decode_sgtin96(epc.sgtin96_hex(gtin, 2000000123)) == (gtin, 2000000123)
    with pytest.raises(ValueError, match="not an SGTIN-96"):
        epc.decode_sgtin96("E2801160600002")


def test_generator_is_deterministic_per_seed():
    spec = worldgen.demo_store_spec()
    a = worldgen.generate(spec, seed=7)
    b = worldgen.generate(spec, seed=7)
    c = worldgen.generate(spec, seed=8)
    assert a.items == b.items
    assert [i.epc for i in a.items] == [i.epc for i in b.items]
    assert [(i.x, i.y, i.z) for i in a.items] != [(i.x, i.y, i.z) for i in c.items]


def test_cli_writes_a_world_and_its_site(tmp_path):
    out = tmp_path / "worlds"
    assert worldgen.main(["demo_store", "--out", str(out), "--sites", str(tmp_path / "sites")]) == 0
    w = load_world(str(out / "demo_store.yaml"))
    site = yaml.safe_load((tmp_path / "sites" / "demo_store" / "site.yaml").read_text())
    assert [z["name"] for z in site["zones"]] == [z.name for z in w.zones]
    for a, b in zip(site["zones"], site["zones"][1:]):
        assert a["end"] == b["start"]  # zone ends link to the next start


def _zone_counts(world):
    return collections.Counter(i.zone for i in world.items)


def _aisle_gaps(world):
    """Free widths between consecutive parallel racks of equal x extent [m]."""
    by_x = collections.defaultdict(list)
    for r in world.racks:
        by_x[(round(r.pose.x - r.length / 2, 3), round(r.length, 3))].append(r)
    gaps = []
    for racks in by_x.values():
        racks.sort(key=lambda r: r.pose.y)
        for a, b in zip(racks, racks[1:]):
            gaps.append(round((b.pose.y - b.depth / 2) - (a.pose.y + a.depth / 2), 3))
    return gaps


@pytest.fixture(scope="module")
def shipped():
    return {name: load_world(name) for name in ("demo_store", "library_aisle", "library_full", "store_zones")}


def test_shipped_files_are_small():
    total = sum(os.path.getsize(os.path.join(WORLDS_DIR, f)) for f in os.listdir(WORLDS_DIR))
    assert total < 5e6


def test_library_aisle_matches_table_5_2(shipped):
    w = shipped["library_aisle"]
    zone = w.zone("aisle")
    assert _zone_counts(w)["aisle"] == pytest.approx(3115, rel=0.03)
    xs, ys = zip(*zone.area)
    area = (max(xs) - min(xs)) * (max(ys) - min(ys))
    assert area == pytest.approx(12.0, rel=0.03)
    assert _zone_counts(w)["aisle"] / area == pytest.approx(260, rel=0.05)
    assert max(xs) - min(xs) == pytest.approx(5.0)
    assert _aisle_gaps(w) == [1.05]
    assert _zone_counts(w)[""] > 0  # the neighbouring aisles are labelled too


def test_library_full_matches_section_6_1(shipped):
    w = shipped["library_full"]
    assert len(w.items) == pytest.approx(7000, rel=0.03)
    assert 225 <= len(w.blocks()) <= 256
    refs = [i for i in w.items if i.reference]
    assert len(refs) == 24
    assert sorted(collections.Counter(Block.parse(i.block).row for i in refs).values()) == [4] * 6
    assert set(_aisle_gaps(w)) == {1.05}


def test_store_zones_match_table_5_8(shipped):
    w = shipped["store_zones"]
    counts = _zone_counts(w)
    for name, items, aisle, area, length, _ in worldgen.STORE_TABLE_5_8:
        assert counts[name] == pytest.approx(items, rel=0.03)
        xs, ys = zip(*w.zone(name).area)
        assert (max(xs) - min(xs)) * (max(ys) - min(ys)) == pytest.approx(area, rel=0.03)
        prefix = {"zone_a": "A", "zone_b": "B", "zone_c": "C"}[name]
        racks = [r for r in w.racks if r.id.startswith(prefix)]
        gaps = _aisle_gaps(type(w)(name=name, outline=w.outline, racks=racks))
        assert set(gaps) == {aisle}
        assert sum(r.length for r in racks[:-1]) == pytest.approx(length, rel=0.03)


def test_every_world_decodes_skus_and_leaves_room_to_drive(shipped):
    for name, w in shipped.items():
        assert w.is_free(w.start_pose.x, w.start_pose.y, ROBOT_RADIUS_M + 0.05), name
        for z in w.zones:
            assert w.is_free(z.start.x, z.start.y, ROBOT_RADIUS_M + 0.05), (name, z.name)
            assert w.is_free(z.end.x, z.end.y, ROBOT_RADIUS_M + 0.05), (name, z.name)
        gtins = {epc.decode_sgtin96(i.epc)[0] for i in w.items[:200]}
        assert gtins, name
        if w.items[0].material == "books":
            assert all(g.startswith("0978") for g in gtins)
        # the aisles the robot drives leave a corridor of at least 0.8 m (zone C of the store excepted:
        # its 0.65 m aisles are read from the corridors, as documented)
        gaps = [g for g in _aisle_gaps(w) if not math.isclose(g, 0.65)]
        assert min(gaps) >= 0.8 - 1e-9, name


def test_demo_store_is_small_and_linked(shipped):
    w = shipped["demo_store"]
    counts = _zone_counts(w)
    assert [counts[z.name] for z in w.zones] == [300, 300, 300]
    assert min(_aisle_gaps(w)) >= 0.9
    for a, b in zip(w.zones, w.zones[1:]):
        assert a.end == b.start
    for z in w.zones:
        assert z.marker is not None
        # a zone's aisle is short enough to inventory in about a minute at cruise speed (0.3 m/s)
        xs = [p[0] for p in z.area]
        assert (max(xs) - min(xs)) / 0.3 < 30.0
    assert np.all(w.item_positions()[:, 2] > 0)
