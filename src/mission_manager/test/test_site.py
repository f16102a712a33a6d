import datetime

import pytest
import yaml

from mission_manager.site import Site, SiteError, load_waypoints

WHEN = datetime.datetime(2026, 12, 13, 20, 0, tzinfo=datetime.timezone.utc)


def _write(tmp_path, data):
    (tmp_path / "site.yaml").write_text(yaml.safe_dump(data) if not isinstance(data, str) else data)
    return tmp_path


def _zone(name="z1", **over):
    z = {"name": name, "qr_payload": f"P:{name}", "start": [0, 0, 0], "end": [1, 0, 0]}
    z.update(over)
    return z


def test_loads_ordered_linked_zones(site_dir):
    site = Site.load(str(site_dir))
    assert site.name == "test_store"
    assert site.zone_names() == ["zone_1", "zone_2", "zone_3"]
    assert site.zone("zone_2").start.x == 4.0 and site.zone("zone_2").end.x == 8.0
    assert site.zone_for_payload("ADVANROBOT:test_store:zone_3").name == "zone_3"
    assert site.zone_for_payload("nope") is None
    assert site.next_zone("zone_1").name == "zone_2"
    assert site.next_zone("zone_3").name == "zone_1"
    assert all(z.mapped for z in site.zones)
    assert site.zone("zone_1").mapped_at.tzinfo is not None


@pytest.mark.parametrize(("data", "expected"), [
    ("zones: [", "not valid YAML"),
    ([1, 2], "expected a mapping with keys 'site' and 'zones'"),
    ({"zones": [_zone()]}, "key 'site' must be a non-empty string"),
    ({"site": "s", "zones": []}, "key 'zones' must be a non-empty list"),
    ({"site": "s", "zones": ["z"]}, "zones[0]: expected a mapping"),
    ({"site": "s", "zones": [_zone(name="")]}, "zones[0]: key 'name'"),
    ({"site": "s", "zones": [_zone(qr_payload=3)]}, "zones[0]: key 'qr_payload'"),
    ({"site": "s", "zones": [_zone(start=[0, 0])]}, "zones[0]: key 'start' must be a list [x, y, yaw]"),
    ({"site": "s", "zones": [_zone(end=["a", 0, 0])]}, "zones[0]: key 'end' must hold three numbers"),
    ({"site": "s", "zones": [_zone(marker=[0, 0, float("nan")])]}, "key 'marker' must hold finite numbers"),
    ({"site": "s", "zones": [_zone("a"), _zone("a", qr_payload="x")]}, "zones[1]: key 'name' value 'a'"),
    ({"site": "s", "zones": [_zone("a"), _zone("b", qr_payload="P:a")]}, "zones[1]: key 'qr_payload'"),
])
def test_bad_site_files_name_file_key_and_expectation(tmp_path, data, expected):
    _write(tmp_path, data)
    with pytest.raises(SiteError) as err:
        Site.load(str(tmp_path))
    assert expected in str(err.value)
    assert str(tmp_path / "site.yaml") in str(err.value)


def test_missing_site_file_says_what_to_do(tmp_path):
    with pytest.raises(SiteError, match="site file not found; check ~site_dir"):
        Site.load(str(tmp_path))


def test_unmapped_zone_until_both_files_exist(tmp_path):
    _write(tmp_path, {"site": "s", "zones": [_zone("a")]})
    zone = Site.load(str(tmp_path)).zone("a")
    assert not zone.mapped and zone.mapped_at is None


def test_state_file_round_trip_keeps_dates_and_remap_flags(site_dir):
    site = Site.load(str(site_dir))
    when = datetime.datetime(2026, 12, 1, 10, 30, tzinfo=datetime.timezone.utc)
    site.zone("zone_2").state.remap_suggested = True
    site.zone("zone_2").state.remap_reason = "many skips"
    site.mark_mapped("zone_1", when)
    again = Site.load(str(site_dir))
    assert again.zone("zone_1").mapped_at == when
    assert again.zone("zone_2").state.remap_suggested
    site.mark_mapped("zone_2", when)
    assert not Site.load(str(site_dir)).zone("zone_2").state.remap_suggested
    summary = again.summary()
    assert summary["zones"][0]["mapped_at"] == when.isoformat()


def test_unknown_zone_lists_the_known_ones(site_dir):
    with pytest.raises(KeyError, match="zone_1"):
        Site.load(str(site_dir)).zone("kitchen")


def test_waypoints_file_errors(tmp_path):
    path = tmp_path / "waypoints.yaml"
    path.write_text(yaml.safe_dump({"frame_id": "map", "waypoints": [{"x": 1, "y": 2}]}))
    assert load_waypoints(str(path))[0].yaw == 0.0
    path.write_text(yaml.safe_dump({"frame_id": "map", "waypoints": [{"x": 1}]}))
    with pytest.raises(SiteError, match=r"waypoints\[0\] lacks key 'y'"):
        load_waypoints(str(path))
    path.write_text(yaml.safe_dump({"frame_id": "odom", "waypoints": []}))
    with pytest.raises(SiteError, match="'frame_id' must be 'map'"):
        load_waypoints(str(path))


def test_a_zone_s_products_and_expected_list_are_checked_at_load(site_dir):
    path = site_dir / "site.yaml"
    data = yaml.safe_load(path.read_text())
    assert [z.filter.kind for z in Site.load(str(site_dir)).zones] == ["none"] * 3   # the site gives no filter
    data["zones"][1]["products"] = ["08410000000016"]
    data["zones"][2]["expected"] = "zone_3.csv"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    with pytest.raises(SiteError, match=r"zone_3.csv: cannot read the expected list"):
        Site.load(str(site_dir))
    (site_dir / "zone_3.csv").write_text("epc\n3036014E4000000077359400\n")
    site = Site.load(str(site_dir))
    assert [z.filter.kind for z in site.zones] == ["none", "products", "expected"]
    assert [z["filter"] for z in site.summary()["zones"]] == ["none", "products", "expected"]
    data["zones"][1]["products"] = [8410000000016]   # unquoted in YAML: a number, its leading zero lost
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    with pytest.raises(SiteError, match=r"site.yaml: zones\[1\]: products\[0\]: .*quoted"):
        Site.load(str(site_dir))


def test_a_site_written_before_any_map_has_no_poses_until_its_recognition(tmp_path):
    from mission_manager.mock import write_map
    from mission_manager.site import Pose2D, save_zone_poses

    _write(tmp_path, {"site": "s", "zones": [{"name": n, "qr_payload": f"P:{n}"} for n in ("z1", "z2")]})
    site = Site.load(str(tmp_path))
    zone = site.zone("z1")
    assert zone.start is None and zone.end is None and not zone.mapped
    (tmp_path / "zones" / "z1").mkdir(parents=True)
    write_map(str(tmp_path / "zones" / "z1" / "map"))
    (tmp_path / "zones" / "z1" / "waypoints.yaml").write_text(yaml.safe_dump({"zone": "z1", "waypoints": []}))
    assert not Site.load(str(tmp_path)).zone("z1").mapped   # map and waypoints, but no poses yet
    save_zone_poses(zone, Pose2D(0.0, 0.0, 0.0), Pose2D(5.0, 1.0, 3.14), WHEN)
    again = Site.load(str(tmp_path))
    assert again.zone("z1").mapped and again.zone("z1").end == Pose2D(5.0, 1.0, 3.14)
    assert again.zone("z2").start is None   # each zone its own poses, in its own map: none shared


@pytest.mark.parametrize(("poses", "expected"), [
    ({"zone": "other", "start": [0, 0, 0], "end": [1, 0, 0]}, "key 'zone' is 'other'"),
    ({"zone": "z1", "frame_id": "world", "start": [0, 0, 0], "end": [1, 0, 0]}, "key 'frame_id' must be 'map'"),
    ({"zone": "z1", "start": [0, 0], "end": [1, 0, 0]}, "poses.yaml: key 'start' must be a list"),
])
def test_bad_zone_poses_files_are_refused_naming_file_and_key(tmp_path, poses, expected):
    _write(tmp_path, {"site": "s", "zones": [_zone()]})
    (tmp_path / "zones" / "z1").mkdir(parents=True)
    (tmp_path / "zones" / "z1" / "poses.yaml").write_text(yaml.safe_dump(poses))
    with pytest.raises(SiteError, match=expected):
        Site.load(str(tmp_path))
