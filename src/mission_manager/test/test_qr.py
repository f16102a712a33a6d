"""QR zone detection on rendered images (cv2.QRCodeEncoder), thesis §4.4.1 steps 3-5."""
import types

import cv2
import numpy as np
import pytest

from mission_manager.mock import render_qr
from mission_manager.qr import DetectStatus, QrDecoder, ZoneDetector

PAYLOAD = "ADVANROBOT:test_store:zone_2"


@pytest.fixture
def detector():
    zones = {PAYLOAD: types.SimpleNamespace(name="zone_2")}
    return ZoneDetector(zones.get, max_offset_fraction=0.2)


@pytest.mark.parametrize("kwargs", [{}, {"angle_deg": 30.0}, {"angle_deg": 80.0}, {"blur_sigma": 1.5},
                                    {"blur_sigma": 3.0}, {"blur_sigma": 3.0, "angle_deg": 20.0},
                                    {"centre": (0.4, 0.6)}])
def test_centred_code_gives_the_zone(detector, kwargs):
    d = detector.detect(render_qr(PAYLOAD, **kwargs))
    assert d.status == DetectStatus.OK, d.message
    assert d.zone.name == "zone_2" and d.payload == PAYLOAD


def test_the_second_pass_is_what_reads_a_blurred_code():
    image = render_qr(PAYLOAD, blur_sigma=3.0)
    first_pass, _, _ = cv2.QRCodeDetector().detectAndDecode(image)
    assert first_pass == ""  # the plain detector fails on this blur ...
    reading, _ = QrDecoder().decode(image)
    assert reading is not None and reading.payload == PAYLOAD  # ... and the preprocessing recovers it


def test_the_quick_pass_reads_a_clean_code_only(detector):
    assert detector.detect(render_qr(PAYLOAD, angle_deg=30.0), thorough=False).status == DetectStatus.OK
    blurred = render_qr(PAYLOAD, code_px=120, blur_sigma=2.0)
    assert detector.detect(blurred, thorough=False).status == DetectStatus.NO_CODE
    assert detector.detect(blurred).status == DetectStatus.OK


def test_bgr_images_work_too(detector):
    bgr = cv2.cvtColor(render_qr(PAYLOAD, angle_deg=45.0), cv2.COLOR_GRAY2BGR)
    assert detector.detect(bgr).status == DetectStatus.OK


@pytest.mark.parametrize(("centre", "side"), [((0.2, 0.5), "left"), ((0.8, 0.5), "right"), ((0.5, 0.25), "up")])
def test_off_centre_code_asks_to_adjust_the_robot(centre, side):
    zones = {PAYLOAD: types.SimpleNamespace(name="zone_2")}
    detector = ZoneDetector(zones.get, max_offset_fraction=0.15)
    d = detector.detect(render_qr(PAYLOAD, code_px=120, centre=centre))
    assert d.status == DetectStatus.OFF_CENTRE, d.message
    assert d.zone.name == "zone_2"
    assert "adjust the robot's position" in d.message and f"({side})" in d.message


def test_unknown_payload(detector):
    d = detector.detect(render_qr("SOMEONE ELSE'S CODE"))
    assert d.status == DetectStatus.UNKNOWN_PAYLOAD
    assert d.zone is None and d.payload == "SOMEONE ELSE'S CODE"
    assert "names no zone" in d.message


def test_no_code_in_view(detector):
    d = detector.detect(render_qr(""))
    assert d.status == DetectStatus.NO_CODE and "no QR code in view" in d.message
    noise = np.random.default_rng(1).integers(0, 255, (480, 640), dtype=np.uint8)
    assert detector.detect(noise).status == DetectStatus.NO_CODE


def test_no_image(detector):
    assert detector.detect(None).status == DetectStatus.NO_IMAGE
    assert detector.detect(np.zeros((0, 0), np.uint8)).status == DetectStatus.NO_IMAGE


def test_bad_offset_parameter_is_refused():
    with pytest.raises(ValueError, match="max_offset_fraction"):
        ZoneDetector({}.get, 0.0)
