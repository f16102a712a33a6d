"""The laser-vs-map layout check behind the remapping suggestion."""
import math

import cv2
import numpy as np
import yaml

from mission_manager.layout import LayoutCheck, OccupancyMap, disagreement, scan_endpoints


def _room(tmp_path, size_m=6.0, resolution=0.05):
    """A square room with walls, free inside, saved in map_server format."""
    n = int(size_m / resolution)
    img = np.full((n, n), 254, np.uint8)
    img[:3, :] = img[-3:, :] = img[:, :3] = img[:, -3:] = 0
    cv2.imwrite(str(tmp_path / "map.pgm"), img)
    (tmp_path / "map.yaml").write_text(yaml.safe_dump({"image": "map.pgm", "resolution": resolution,
                                                       "origin": [0.0, 0.0, 0.0], "negate": 0,
                                                       "occupied_thresh": 0.65, "free_thresh": 0.196}))
    return OccupancyMap.from_yaml(str(tmp_path / "map.yaml"))


def _ranges_in_room(pose, angles, size_m=6.0, box=None):
    """Ray-cast a square room (and an optional box (x0, y0, x1, y1) the map does not have)."""
    out = []
    for a in angles:
        dx, dy = math.cos(pose[2] + a), math.sin(pose[2] + a)
        best = np.inf
        for step in np.arange(0.05, 10.0, 0.01):
            x, y = pose[0] + dx * step, pose[1] + dy * step
            wall = x <= 0.15 or y <= 0.15 or x >= size_m - 0.15 or y >= size_m - 0.15
            inbox = box is not None and box[0] <= x <= box[2] and box[1] <= y <= box[3]
            if wall or inbox:
                best = step
                break
        out.append(best)
    return out


def test_map_cells_follow_map_server_conventions(tmp_path):
    room = _room(tmp_path)
    rows, cols, inside = room.cells(np.array([[0.06, 0.06], [3.0, 3.0], [-1.0, 1.0]]))
    assert list(inside) == [True, True, False]
    assert room.occupied[rows[0], cols[0]] and not room.occupied[rows[1], cols[1]]
    assert room.distance_m[rows[1], cols[1]] > 2.5


def test_scan_of_the_mapped_room_agrees_and_a_new_box_does_not(tmp_path):
    room = _room(tmp_path)
    pose = (3.0, 3.0, 0.0)
    angles = np.linspace(-math.pi, math.pi, 90, endpoint=False)
    same = scan_endpoints(pose, -math.pi, 2 * math.pi / 90, _ranges_in_room(pose, angles), 0.05, 8.0)
    assert disagreement(room, same, 0.3)[0] < 0.05
    box = (3.8, 2.0, 4.4, 4.0)   # a new shelf 0.8 m in front of the robot
    changed = _ranges_in_room(pose, angles, box=box)
    fraction, used = disagreement(room, scan_endpoints(pose, -math.pi, 2 * math.pi / 90, changed, 0.05, 8.0), 0.3)
    assert used == 90 and 0.15 < fraction < 0.5


def test_layout_check_averages_scans_and_ignores_unusable_ones(tmp_path):
    room = _room(tmp_path)
    check = LayoutCheck(room, tolerance_m=0.3, min_points=20)
    assert check.mean() is None
    angles = np.linspace(-math.pi, math.pi, 90, endpoint=False)
    pose = (3.0, 3.0, 0.0)
    check.add_scan(pose, -math.pi, 2 * math.pi / 90, _ranges_in_room(pose, angles), 0.05, 8.0)
    check.add_scan(pose, -math.pi, 2 * math.pi / 90, [np.inf] * 90, 0.05, 8.0)  # nothing in range: not used
    check.add_scan((math.nan, 0.0, 0.0), -math.pi, 0.1, [1.0] * 90, 0.05, 8.0)
    assert check.scans == 1 and check.mean() < 0.05
