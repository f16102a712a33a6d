"""Zone detection from the QR code in front of the robot (thesis sections 4.3.3 and 4.4.1).

A QR code hangs at the start of each zone. The operator places the robot in front of it ("adjust the
robot's position for the QR to be inside the red mark", §4.4.1 step 3) and the robot learns which zone it
is in and where it stands. Decoding uses OpenCV's QR detectors; when the first pass fails (blur, a
slanted view, a small code) a second pass tries again on sharpened, binarised and enlarged copies.
"""
import dataclasses
import enum

import cv2
import numpy as np


class DetectStatus(enum.IntEnum):
    """Same codes as advanrobot_msgs/DetectZone."""

    OK = 0
    NO_CODE = 1
    UNKNOWN_PAYLOAD = 2
    OFF_CENTRE = 3
    NO_IMAGE = 4


@dataclasses.dataclass(frozen=True)
class QrReading:
    """A decoded code: payload and its corner points in image pixels (4 x 2, x right, y down)."""

    payload: str
    corners: np.ndarray

    @property
    def centre(self):
        return self.corners.mean(axis=0)


@dataclasses.dataclass(frozen=True)
class Detection:
    status: DetectStatus
    message: str
    zone: object = None            # site.Zone when status is OK or OFF_CENTRE
    payload: str = ""
    offset: tuple = (0.0, 0.0)     # code centre minus image centre, as fractions of width and height


class QrDecoder:
    """Finds and decodes one QR code in an image (grey or BGR uint8 array).

    First pass: OpenCV's QRCodeDetector on the image as it is. Second pass, only when the first fails: sharpened,
    binarised, equalised, denoised and enlarged copies, each tried with QRCodeDetector and with the ArUco-based
    QRCodeDetectorAruco, which finds small and slanted codes the classic detector misses.
    """

    def __init__(self):
        self._detectors = [cv2.QRCodeDetector()]
        if hasattr(cv2, "QRCodeDetectorAruco"):   # OpenCV >= 4.8
            self._detectors.append(cv2.QRCodeDetectorAruco())

    def _try(self, detector, image):
        """(payload or None, corners or None, located)."""
        try:
            payload, points, _ = detector.detectAndDecode(image)
        except cv2.error:
            return None, None, False
        found = points is not None and len(points) > 0
        if payload:
            return payload, np.asarray(points, dtype=float).reshape(-1, 2)[:4], found
        return None, None, found

    def decode(self, image, thorough=True):
        """Returns (QrReading or None, located) where `located` tells a code-like pattern was found.

        thorough=False tries both detectors on the image only (about 10 ms instead of about 0.5 s of CPU for an image
        without a code): for polling the camera, where the next frame comes soon anyway."""
        grey = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
        payload, corners, located = self._try(self._detectors[0], grey)
        if payload:
            return QrReading(payload, corners), True
        variants = self._variants(grey) if thorough else [(1.0, grey)]
        for scale, variant in variants:
            for detector in self._detectors:
                payload, corners, found = self._try(detector, variant)
                if payload:
                    return QrReading(payload, corners / scale), True
                located = located or found
        return None, located

    @staticmethod
    def _variants(grey):
        """Second-pass copies of the image: (scale of the copy, copy)."""
        blurred = cv2.GaussianBlur(grey, (0, 0), 3)
        sharp = cv2.addWeighted(grey, 2.0, blurred, -1.0, 0)      # unsharp mask against blur
        yield 1.0, grey                                            # (the ArUco detector on the original)
        yield 1.0, sharp
        yield 1.0, cv2.threshold(sharp, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)[1]
        yield 1.0, cv2.equalizeHist(grey)
        yield 1.0, cv2.medianBlur(grey, 3)                         # sensor noise breaks the finder patterns
        if max(grey.shape) < 1600:                                 # small codes: too few pixels per module
            yield 2.0, cv2.resize(grey, None, fx=2.0, fy=2.0, interpolation=cv2.INTER_CUBIC)
            yield 2.0, cv2.resize(sharp, None, fx=2.0, fy=2.0, interpolation=cv2.INTER_CUBIC)


class ZoneDetector:
    """Maps the code in an image to a zone of the site, and checks it is centred."""

    def __init__(self, zone_for_payload, max_offset_fraction):
        """zone_for_payload: callable payload -> zone or None; max_offset_fraction: allowed distance of the code
        centre from the image centre, as a fraction of the image width (x) and height (y)."""
        if not 0.0 < max_offset_fraction <= 0.5:
            raise ValueError(f"max_offset_fraction must be in (0, 0.5], got {max_offset_fraction}")
        self._zone_for_payload = zone_for_payload
        self._max_offset = max_offset_fraction
        self._decoder = QrDecoder()

    def detect(self, image, thorough=True):
        if image is None or image.size == 0:
            return Detection(DetectStatus.NO_IMAGE, "no camera image available; check the camera topic")
        reading, _seen = self._decoder.decode(image, thorough)
        if reading is None:
            # OpenCV also "locates" codes in shelf patterns, so a located but undecoded code gets the same answer
            return Detection(DetectStatus.NO_CODE, "no QR code in view; place the robot in front of a zone's QR code, "
                                                   "with the code inside the mark, and hold it still")
        zone = self._zone_for_payload(reading.payload)
        if zone is None:
            return Detection(DetectStatus.UNKNOWN_PAYLOAD,
                             f"QR code '{reading.payload}' names no zone of this site; check the code or the site",
                             payload=reading.payload)
        height, width = image.shape[:2]
        cx, cy = reading.centre
        offset = ((cx - width / 2.0) / width, (cy - height / 2.0) / height)
        if max(abs(offset[0]), abs(offset[1])) > self._max_offset:
            side = ("left" if offset[0] < 0 else "right") if abs(offset[0]) >= abs(offset[1]) else \
                ("up" if offset[1] < 0 else "down")
            return Detection(DetectStatus.OFF_CENTRE,
                             f"zone {zone.name} seen but its code is off-centre ({side}); "
                             "adjust the robot's position so the code is in the middle of the view",
                             zone=zone, payload=reading.payload, offset=offset)
        return Detection(DetectStatus.OK, f"zone {zone.name} detected", zone=zone, payload=reading.payload,
                         offset=offset)
