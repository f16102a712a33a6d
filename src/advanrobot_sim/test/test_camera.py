"""Camera: the image of a zone marker decodes to the zone's payload with cv2.QRCodeDetector; others do not."""
import math

import cv2
import numpy as np
import pytest

from advanrobot_sim.camera import Camera, CameraConfig, Marker, zone_markers
from advanrobot_sim.world import Pose2D, Zone

PAYLOAD = "ADVANROBOT:demo_store:zone_1"


def decode(img):
    text, _points, _code = cv2.QRCodeDetector().detectAndDecode(img)
    return text


@pytest.fixture
def camera():
    return Camera(CameraConfig(), [Marker(PAYLOAD, 1.0, 0.0, math.pi)], np.random.default_rng(5))


@pytest.mark.parametrize("pose", [(0.0, 0.0, 0.0), (-0.5, 0.0, 0.0), (0.0, 0.3, -0.2), (-0.3, -0.4, 0.25)])
def test_marker_in_view_decodes_to_the_payload(camera, pose):
    img, payload = camera.render(*pose)
    assert img.shape == (480, 640, 3) and img.dtype == np.uint8
    assert payload == PAYLOAD
    assert decode(img) == PAYLOAD


@pytest.mark.parametrize("pose", [(0.0, 0.0, 1.2), (0.0, 0.0, math.pi), (-3.0, 0.0, 0.0), (0.8, 0.0, 0.0),
                                  (1.0, 2.0, -math.pi / 2 + 0.1)])
def test_no_marker_in_view_gives_a_plain_image(camera, pose):
    img, payload = camera.render(*pose)
    assert payload is None
    assert decode(img) == ""


def test_marker_seen_at_a_grazing_angle_is_not_rendered(camera):
    # From (1.3, 1.4) the marker's face at x = 1 is seen at about 78° from its normal.
    _img, payload = camera.render(0.7, 1.4, -math.atan2(1.4, 0.3))
    assert payload is None


def test_occluded_marker_is_not_rendered():
    wall = np.array([[0.5, -1.0, 0.5, 1.0]])
    cam = Camera(CameraConfig(), [Marker(PAYLOAD, 1.0, 0.0, math.pi)], np.random.default_rng(5), occluders=wall)
    assert cam.render(0.0, 0.0, 0.0)[1] is None


def test_images_are_noisy(camera):
    a, _ = camera.render(0.0, 0.0, 2.0)
    diffs = [np.abs(camera.render(0.0, 0.0, 2.0)[0].astype(int) - a).mean() for _ in range(6)]
    assert max(diffs) > 1.0


def test_zone_marker_defaults_to_one_metre_ahead_of_the_start():
    z = Zone("z", "P", start=Pose2D(2.0, 1.0, math.pi / 2), end=Pose2D(2.0, 5.0, math.pi / 2))
    (m,) = zone_markers([z])
    assert (m.x, m.y) == pytest.approx((2.0, 2.0))
    z2 = Zone("z", "P", start=Pose2D(0, 0, 0), end=Pose2D(1, 0, 0), marker=Pose2D(0.7, 0.1, math.pi))
    assert zone_markers([z2])[0].x == pytest.approx(0.7)
