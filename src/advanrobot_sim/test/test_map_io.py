"""map_server file format: round trip, thresholds, and errors that name the file."""
import numpy as np
import pytest

from advanrobot_sim import map_io
from advanrobot_sim.map_io import MapError, OccupancyMap, load_map, map_from_world, save_map
from advanrobot_sim.mock import rack_room_world


def _sample_map():
    grid = np.zeros((40, 60), dtype=np.int8)
    grid[10:20, 30:35] = 100
    grid[0:5, 0:5] = -1
    return OccupancyMap(grid=grid, resolution=0.05, origin=(-1.0, 2.5, 0.0))


def test_round_trip_keeps_cells_resolution_and_origin(tmp_path):
    m = _sample_map()
    yaml_path = save_map(m, str(tmp_path / "room"))
    back = load_map(yaml_path)
    assert back.grid.shape == m.grid.shape
    assert np.array_equal(back.grid, m.grid)
    assert back.resolution == pytest.approx(0.05)
    assert back.origin == pytest.approx((-1.0, 2.5, 0.0))
    assert (tmp_path / "room.pgm").read_bytes()[:2] == b"P5"


def test_image_row_zero_is_the_top_of_the_map(tmp_path):
    grid = np.zeros((10, 10), dtype=np.int8)
    grid[0, 0] = 100  # lowest y, lowest x
    save_map(OccupancyMap(grid, 0.1), str(tmp_path / "m"))
    import cv2
    img = cv2.imread(str(tmp_path / "m.pgm"), cv2.IMREAD_UNCHANGED)
    assert img[9, 0] == map_io.PIXEL_OCCUPIED and img[0, 0] == map_io.PIXEL_FREE


def test_trinary_thresholds_and_negate(tmp_path):
    import cv2
    img = np.array([[0, 100, 205, 254]], dtype=np.uint8)
    cv2.imwrite(str(tmp_path / "t.pgm"), img)
    (tmp_path / "t.yaml").write_text("image: t.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: 0\n"
                                     "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
    assert load_map(str(tmp_path / "t.yaml")).grid.tolist() == [[100, -1, -1, 0]]
    (tmp_path / "n.yaml").write_text("image: t.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: 1\n"
                                     "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
    assert load_map(str(tmp_path / "n.yaml")).grid.tolist() == [[0, -1, 100, 100]]  # p = v / 255


def test_missing_file_is_named(tmp_path):
    with pytest.raises(MapError, match="nope.yaml' does not exist") as e:
        load_map(str(tmp_path / "nope.yaml"))
    assert e.value.kind == "missing"


@pytest.mark.parametrize(("text", "match"), [
    ("image: t.pgm\norigin: [0, 0, 0]\noccupied_thresh: 0.65\nfree_thresh: 0.2\n", "'resolution' is missing"),
    ("image: t.pgm\nresolution: -1\norigin: [0, 0, 0]\noccupied_thresh: 0.65\nfree_thresh: 0.2\n", "positive"),
    ("image: t.pgm\nresolution: 0.1\norigin: [0, 0]\noccupied_thresh: 0.65\nfree_thresh: 0.2\n", "'origin'"),
    ("image: t.pgm\nresolution: 0.1\norigin: [0, 0, 0]\noccupied_thresh: 0.1\nfree_thresh: 0.2\n", "thresholds"),
    ("image: t.pgm\nresolution: 0.1\norigin: [0, 0, 0]\noccupied_thresh: 0.6\nfree_thresh: 0.2\nmode: raw\n",
     "trinary"),
    ("[1, 2", "not a readable YAML"),
])
def test_bad_metadata_is_refused_with_file_and_key(tmp_path, text, match):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(MapError, match=match) as e:
        load_map(str(path))
    assert str(path) in str(e.value)
    assert e.value.kind == "metadata"


def test_bad_image_is_invalid_data(tmp_path):
    (tmp_path / "t.pgm").write_bytes(b"not an image")
    (tmp_path / "t.yaml").write_text("image: t.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n"
                                     "occupied_thresh: 0.65\nfree_thresh: 0.2\n")
    with pytest.raises(MapError, match="t.pgm") as e:
        load_map(str(tmp_path / "t.yaml"))
    assert e.value.kind == "data"
    (tmp_path / "u.yaml").write_text("image: gone.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n"
                                     "occupied_thresh: 0.65\nfree_thresh: 0.2\n")
    with pytest.raises(MapError, match="gone.pgm' does not exist"):
        load_map(str(tmp_path / "u.yaml"))


def test_world_map_marks_the_rack_and_frees_the_aisle(tmp_path):
    world = rack_room_world()
    m = map_from_world(world, resolution=0.05)
    r, c = m.world_to_cell(4.0, 2.2)
    assert m.grid[r, c] == 100
    r, c = m.world_to_cell(1.0, 2.5)
    assert m.grid[r, c] == 0
    r, c = m.world_to_cell(-0.3, 2.5)  # outside the floor outline
    assert m.grid[r, c] == 100
    back = load_map(save_map(m, str(tmp_path / "map")))
    assert map_io.agreement(back, m) == 1.0


def test_world_to_map_cli_writes_files_and_reports_unknown_world(tmp_path, capsys):
    world_file = tmp_path / "w.yaml"
    from advanrobot_sim.world import dump_world
    dump_world(rack_room_world(), str(world_file))
    assert map_io.main(["--world", str(world_file), "--out", str(tmp_path / "out")]) == 0
    assert (tmp_path / "out" / "map.yaml").is_file() and (tmp_path / "out" / "map.pgm").is_file()
    assert map_io.main(["--world", "no_such_world", "--out", str(tmp_path)]) == 2
    assert "unknown world 'no_such_world'" in capsys.readouterr().err


def test_frame_record_beside_the_map_round_trips_and_is_optional(tmp_path):
    """The simulator's record of a saved map's frame in the world (the mapping stand-in's; real nodes ignore it)."""
    basename = str(tmp_path / "zone")
    yaml_path = save_map(_sample_map(), basename)
    assert map_io.read_frame_record(yaml_path) is None   # a map without a record (a world plan, real gmapping's)
    written = map_io.write_frame_record(basename, (0.6, 1.1, 0.4))
    assert written == basename + ".sim_frame.yaml" == map_io.frame_record_path(yaml_path)
    assert map_io.read_frame_record(yaml_path) == pytest.approx((0.6, 1.1, 0.4))
    assert load_map(yaml_path).width == 60   # the map itself is untouched


@pytest.mark.parametrize("text", ["map_frame_in_world: [1, 2]\n", "other: 1\n", "map_frame_in_world: [1, x, 0]\n",
                                  "map_frame_in_world: [.nan, 0, 0]\n", "[unclosed\n"])
def test_a_bad_frame_record_is_refused_naming_the_file(tmp_path, text):
    yaml_path = save_map(_sample_map(), str(tmp_path / "zone"))
    (tmp_path / "zone.sim_frame.yaml").write_text(text)
    with pytest.raises(MapError, match="zone.sim_frame.yaml"):
        map_io.read_frame_record(yaml_path)
