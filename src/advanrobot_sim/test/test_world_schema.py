"""World schema validation: errors name the file, the key and what was expected; unknown names list known ones."""
import copy

import pytest
import yaml

from advanrobot_sim.world import WorldError, known_worlds, load_world, parse_world

BASE = {
    "name": "tiny",
    "floor": {"outline": [[0, 0], [4, 0], [4, 3], [0, 3]]},
    "racks": [{"id": "R01", "pose": [2, 1, 0], "size": [1.8, 0.5, 2.0], "shelf_heights": [0.1, 0.8]}],
    "zones": [{"name": "z1", "qr_payload": "ADVANROBOT:tiny:z1", "start": [0.5, 2, 0], "end": [3.5, 2, 0]}],
    "items": {"columns": ["epc", "x", "y", "z", "block"], "defaults": {"material": "books", "zone": "z1"},
              "rows": [["303655710C132740499602D2", 1.5, 1.2, 0.2, "R01:front:1:1"]]},
}


def _with(path, value):
    data = copy.deepcopy(BASE)
    node = data
    for key in path[:-1]:
        node = node[key]
    if value is KeyError:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return data


def test_valid_world_parses_with_compact_defaults():
    w = parse_world(copy.deepcopy(BASE), source="tiny.yaml")
    assert len(w.items) == 1 and w.items[0].material == "books" and w.items[0].zone == "z1"
    assert [b.id for b in w.blocks()] == ["R01:front:1:1", "R01:front:1:2", "R01:front:2:1", "R01:front:2:2",
                                          "R01:back:1:1", "R01:back:1:2", "R01:back:2:1", "R01:back:2:2"]


@pytest.mark.parametrize(("path", "value", "expect"), [
    (("name",), KeyError, "key 'name' is missing"),
    (("racks", 0, "size"), [1.0, -0.5, 2.0], "racks[0].size"),
    (("racks", 0, "shelf_heights"), [0.8, 0.1], "increasing heights"),
    (("racks", 0, "faces"), ["left"], "racks[0].faces"),
    (("zones", 0, "start"), [0.5, 2], "a list of 3 numbers"),
    (("items", "rows", 0, 0), "30zz", "upper-case hex"),
    (("items", "defaults", "material"), "granite", "one of apparel"),
    (("items", "rows", 0, 4), "NOPE:front:1:1", "a block of a rack defined in racks"),
    (("items", "columns"), ["epc", "x", "y", "colour", "block"], "item keys among"),
])
def test_schema_errors_name_file_key_and_expectation(path, value, expect):
    with pytest.raises(WorldError) as e:
        parse_world(_with(path, value), source="bad_world.yaml")
    msg = str(e.value)
    assert msg.startswith("bad_world.yaml"), msg
    assert expect in msg, msg


def test_invalid_yaml_file_names_the_file(tmp_path):
    p = tmp_path / "broken.yaml"
    p.write_text("name: [unclosed\n")
    with pytest.raises(WorldError, match="broken.yaml: not valid YAML"):
        load_world(str(p))


def test_duplicate_epc_is_refused(tmp_path):
    data = copy.deepcopy(BASE)
    data["items"]["rows"].append(list(data["items"]["rows"][0]))
    p = tmp_path / "dup.yaml"
    p.write_text(yaml.safe_dump(data))
    with pytest.raises(WorldError, match=r"dup.yaml: key 'items\[1\].epc': expected an EPC not used by another item"):
        load_world(str(p))


def test_unknown_world_lists_known_ones():
    with pytest.raises(WorldError) as e:
        load_world("no_such_world")
    msg = str(e.value)
    assert "unknown world 'no_such_world'" in msg
    for name in ("demo_store", "library_aisle", "library_full", "store_zones"):
        assert name in msg and name in known_worlds()
