"""Colour camera that sees the QR codes marking the zone starts (thesis §4.3.3).

The reference robot has Orbbec Astra Mini RGB-D cameras on top (§4.2.2, Figure 4.4: 60° horizontal
field of view); the mission manager reads the zone's QR code from the colour stream. The simulated
camera renders a plain, noisy scene and, when the robot faces a zone marker within range and angle,
pastes that zone's QR code (made with OpenCV's QR encoder) with the perspective of the view
(cv2.warpPerspective). Only the marker is rendered: what matters downstream is whether the code can
be decoded, which depends on distance, angle and noise as with a real camera. No rospy here.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class CameraConfig:
    width_px: int = 640
    height_px: int = 480
    hfov_rad: float = 1.0471975511965976     # 60°, Astra Mini, Figure 4.4
    rate_hz: float = 2.0
    range_min_m: float = 0.5                 # closer, the marker does not fit the view / is out of focus
    range_max_m: float = 2.5                 # farther, the code is too small to decode reliably
    max_incidence_rad: float = 1.0471975511965976  # 60°: angle between the marker's normal and the line of sight
    marker_size_m: float = 0.45              # side of the printed QR card (code plus quiet zone), about A3
    noise_std: float = 4.0                   # sensor noise, standard deviation in grey levels

    @property
    def fx_px(self):
        return (self.width_px / 2.0) / math.tan(self.hfov_rad / 2.0)

    def intrinsics(self):
        """Pinhole matrix K (3x3) of the optical frame (z forward, x right, y down)."""
        f = self.fx_px
        return np.array([[f, 0.0, self.width_px / 2.0], [0.0, f, self.height_px / 2.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class Marker:
    """A zone's QR marker: payload and pose (x, y [m], yaw [rad]) in the world; either face can be seen."""

    payload: str
    x: float
    y: float
    yaw: float


def zone_markers(zones):
    """Markers of a world's zones: zone.marker, or 1 m ahead of zone.start facing back at the robot."""
    out = []
    for z in zones:
        if z.marker is not None:
            out.append(Marker(z.qr_payload, z.marker.x, z.marker.y, z.marker.yaw))
        else:
            yaw = z.start.yaw
            out.append(Marker(z.qr_payload, z.start.x + math.cos(yaw), z.start.y + math.sin(yaw), yaw + math.pi))
    return out


class Camera:
    """Renders bgr8 frames; `render(x, y, yaw)` of the camera in the world -> (image, visible payload or None)."""

    def __init__(self, config, markers, rng, occluders=None):
        self.config = config
        self.markers = list(markers)
        self.rng = rng
        self.occluders = np.zeros((0, 4)) if occluders is None else np.asarray(occluders, dtype=float).reshape(-1, 4)
        h, w = config.height_px, config.width_px
        self._background = self._make_background(h, w)
        # A small bank of noise frames reused at random: fresh noise per frame costs more than the rest of a step.
        self._noise = [self.rng.normal(0.0, config.noise_std, (h, w, 3)).astype(np.int16) for _ in range(4)]
        self._cards = {}

    @staticmethod
    def _make_background(h, w):
        """A plain indoor scene: a lit wall over a darker floor, with shelf-coloured bands."""
        img = np.empty((h, w, 3), np.uint8)
        rows = np.linspace(0.0, 1.0, h)[:, None]
        img[..., 0] = (170 - 60 * rows).astype(np.uint8)
        img[..., 1] = (175 - 60 * rows).astype(np.uint8)
        img[..., 2] = (180 - 50 * rows).astype(np.uint8)
        for i, x0 in enumerate(range(0, w, w // 5)):
            cv2.rectangle(img, (x0 + 8, h // 6), (x0 + w // 5 - 8, h // 2), (60 + 20 * i, 90, 120 - 10 * i), -1)
        return img

    def _card(self, payload):
        """The printed marker: QR modules, quiet zone and white card, scaled up for sharp warping."""
        if payload not in self._cards:
            code = cv2.QRCodeEncoder.create().encode(payload)
            code = cv2.copyMakeBorder(code, 3, 3, 3, 3, cv2.BORDER_CONSTANT, value=255)
            scale = max(1, 480 // code.shape[0])
            code = cv2.resize(code, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)
            self._cards[payload] = cv2.cvtColor(code, cv2.COLOR_GRAY2BGR)
        return self._cards[payload]

    def _project(self, cam_x, cam_y, cam_yaw, pts):
        """World points (n, 3), z relative to the camera, -> pixel (u, v), or None if any is behind."""
        c, s = math.cos(cam_yaw), math.sin(cam_yaw)
        rel = pts[:, :2] - (cam_x, cam_y)
        fwd = c * rel[:, 0] + s * rel[:, 1]
        left = -s * rel[:, 0] + c * rel[:, 1]
        if (fwd <= 0.05).any():
            return None
        f = self.config.fx_px
        u = self.config.width_px / 2.0 - f * left / fwd
        v = self.config.height_px / 2.0 - f * pts[:, 2] / fwd
        return np.stack([u, v], axis=1).astype(np.float32)

    def _occluded(self, cam_x, cam_y, m, dist):
        if not len(self.occluders):
            return False
        segs = self.occluders
        dx, dy = m.x - cam_x, m.y - cam_y
        px, py = segs[:, 0] - cam_x, segs[:, 1] - cam_y
        ex, ey = segs[:, 2] - segs[:, 0], segs[:, 3] - segs[:, 1]
        denom = dx * ey - dy * ex
        with np.errstate(divide="ignore", invalid="ignore"):
            r = (px * ey - py * ex) / denom
            t = (px * dy - py * dx) / denom
        # r is a fraction of the camera-marker line; a marker hanging on a rack face touches that rack.
        hit = (np.abs(denom) > 1e-12) & (t >= 0) & (t <= 1) & (r > 0) & (r < 1.0 - 0.05 / max(dist, 1e-6))
        return bool(hit.any())

    def visible_marker(self, cam_x, cam_y, cam_yaw):
        """(marker, image corners) of the nearest marker the camera can see, or (None, None)."""
        cfg = self.config
        best = (None, None, math.inf)
        for m in self.markers:
            dx, dy = cam_x - m.x, cam_y - m.y
            dist = math.hypot(dx, dy)
            if not cfg.range_min_m <= dist <= cfg.range_max_m or dist >= best[2]:
                continue
            nx, ny = math.cos(m.yaw), math.sin(m.yaw)
            if nx * dx + ny * dy < 0:   # the code is seen from its other side: use the face towards the camera
                nx, ny = -nx, -ny
            if math.acos(max(-1.0, min(1.0, (nx * dx + ny * dy) / dist))) > cfg.max_incidence_rad:
                continue
            half = cfg.marker_size_m / 2.0
            lx, ly = ny, -nx            # the viewer's left along the marker face
            corners = np.array([[m.x + lx * half, m.y + ly * half, half], [m.x - lx * half, m.y - ly * half, half],
                                [m.x - lx * half, m.y - ly * half, -half], [m.x + lx * half, m.y + ly * half, -half]])
            uv = self._project(cam_x, cam_y, cam_yaw, corners)
            if uv is None or (uv[:, 0] < 0).any() or (uv[:, 0] >= cfg.width_px).any() \
                    or (uv[:, 1] < 0).any() or (uv[:, 1] >= cfg.height_px).any():
                continue
            if self._occluded(cam_x, cam_y, m, dist):
                continue
            best = (m, uv, dist)
        return best[0], best[1]

    def render(self, cam_x, cam_y, cam_yaw):
        """One bgr8 frame (height, width, 3) and the payload of the marker in view (None if none)."""
        cfg = self.config
        img = self._background.copy()
        marker, uv = self.visible_marker(cam_x, cam_y, cam_yaw)
        if marker is not None:
            card = self._card(marker.payload)
            # Shrink the card to about its size in the image first: warping a much larger card aliases the modules.
            side_px = int(max(8.0, np.linalg.norm(uv - np.roll(uv, 1, axis=0), axis=1).max()))
            if side_px < card.shape[0]:
                card = cv2.resize(card, (side_px, side_px), interpolation=cv2.INTER_AREA)
            h, w = card.shape[:2]
            src = np.array([[0, 0], [w, 0], [w, h], [0, h]], np.float32)
            warp = cv2.getPerspectiveTransform(src, uv)
            size = (cfg.width_px, cfg.height_px)
            warped = cv2.warpPerspective(card, warp, size, flags=cv2.INTER_LINEAR)
            mask = cv2.warpPerspective(np.full((h, w), 255, np.uint8), warp, size, flags=cv2.INTER_NEAREST)
            img[mask > 0] = warped[mask > 0]
        noise = self._noise[int(self.rng.integers(len(self._noise)))]
        img = np.clip(img.astype(np.int16) + noise, 0, 255).astype(np.uint8)
        return img, (marker.payload if marker is not None else None)
