"""Pictures of the chart scene: the seed's Fig. 5b (the chart as the mirror camera sees it)
and Fig. 5a (the plain Mercator view). Library code: images are numpy arrays (BGR)."""

from __future__ import annotations

import math

import cv2
import numpy as np

from ..geo.frames import WGS84_A_M
from .scene import ChartScene, Panorama, visible_runs

__all__ = ["render_mercator", "render_panorama"]


FEATURE_COLOURS = {"COALNE": (40, 40, 40), "SLCONS": (0, 0, 200), "LNDARE": (30, 90, 140)}
MARK_COLOURS = {"LIGHTS": (200, 0, 200), "BCN": (0, 140, 0), "BOY": (0, 140, 255)}


def _mark_colour(feature: str) -> tuple[int, int, int]:
    for k, c in MARK_COLOURS.items():
        if feature.startswith(k):
            return c
    return (0, 0, 0)


def render_panorama(pano: Panorama, mask: np.ndarray | None = None, thickness: int = 2) -> np.ndarray:
    """The chart image of the seed's Fig. 5b (BGR): the usable ring, the horizon circle, the
    bow mark and north, the visible lines by feature, the marks as dots."""
    cam = pano.camera
    w, h = cam.width_px, cam.height_px
    img = np.full((h, w, 3), 70, np.uint8)
    u0, v0 = cam.centre_px
    sh = 4
    c = (round(u0 * 16), round(v0 * 16))
    cv2.circle(img, c, round(cam.usable_rim_px * 16), (255, 255, 255), -1, cv2.LINE_AA, sh)
    if cam.inner_px > 0:
        cv2.circle(img, c, round(cam.inner_px * 16), (70, 70, 70), -1, cv2.LINE_AA, sh)
    if mask is not None:
        img[mask] = (150, 150, 150)
    cv2.circle(img, c, round(cam.horizon_radius_px * 16), (200, 170, 120), 1, cv2.LINE_AA, sh)
    # bow: straight up; north: the direction of a far point due north
    rot = pano.scene.state.rotation()[None]
    nu, nv = cam.project(np.array([[0.0, 1e5, 0.0]]), rot)
    if np.isfinite(nu[0, 0]):
        d = np.array([nu[0, 0] - u0, nv[0, 0] - v0])
        d /= max(np.linalg.norm(d), 1e-9)
        p = (u0 + d * cam.horizon_radius_px * 0.85).astype(int)
        cv2.putText(img, "N", (int(p[0]) - 8, int(p[1]) + 8), cv2.FONT_HERSHEY_SIMPLEX, 0.8, (0, 0, 160), 2,
                    cv2.LINE_AA)
    cv2.line(img, (int(u0), int(v0 - cam.horizon_radius_px * 0.7)), (int(u0), int(v0 - cam.horizon_radius_px * 0.95)),
             (0, 0, 0), 2, cv2.LINE_AA)
    for feature, _ll, uv in pano.polylines:
        pts = np.round(uv * 16).astype(np.int32).reshape(-1, 1, 2)
        cv2.polylines(img, [pts], False, FEATURE_COLOURS.get(feature, (0, 0, 0)), thickness, cv2.LINE_AA, sh)
    for m, (uu, vv) in pano.marks:
        cv2.circle(img, (round(uu * 16), round(vv * 16)), 5 * 16, _mark_colour(m.feature), -1, cv2.LINE_AA, sh)
    return img


def _mercator(lon, lat):
    lon = np.radians(np.asarray(lon, dtype=float))
    lat = np.radians(np.asarray(lat, dtype=float))
    return WGS84_A_M * lon, WGS84_A_M * np.log(np.tan(np.pi / 4 + lat / 2))


def render_mercator(scene: ChartScene, size_px: int = 900, radius_m: float | None = None) -> np.ndarray:
    """The plain Mercator view of the seed's Fig. 5a (BGR), north up, centred on the ship: land,
    chart lines (grey where the camera cannot see them), marks, the ship and its heading."""
    r = radius_m if radius_m is not None else min(scene.range_m, 3000.0)
    img = np.full((size_px, size_px, 3), 235, np.uint8)
    x0, y0 = _mercator(scene.state.lon_deg, scene.state.lat_deg)
    k = 1.0 / math.cos(math.radians(scene.state.lat_deg))  # Mercator scale factor
    s = size_px / (2.0 * r * k)

    def px(lon, lat):
        x, y = _mercator(lon, lat)
        return np.column_stack([(x - x0) * s + size_px / 2, size_px / 2 - (y - y0) * s])

    for poly in scene.land_lonlat:
        rings = [np.asarray(poly.exterior.coords)] + [np.asarray(i.coords) for i in poly.interiors]
        pts = [np.round(px(rr[:, 0], rr[:, 1]) * 16).astype(np.int32) for rr in rings]
        cv2.fillPoly(img, pts[:1], (150, 200, 225), cv2.LINE_AA, 4)
        if len(pts) > 1:
            cv2.fillPoly(img, pts[1:], (235, 235, 235), cv2.LINE_AA, 4)
    for ln in scene.lines:
        p = np.round(px(ln.lonlat[:, 0], ln.lonlat[:, 1]) * 16).astype(np.int32)
        cv2.polylines(img, [p.reshape(-1, 1, 2)], False, (170, 170, 170), 1, cv2.LINE_AA, 4)
        for a, b in visible_runs(ln.visible):
            if b - a >= 2:
                cv2.polylines(img, [p[a:b].reshape(-1, 1, 2)], False, FEATURE_COLOURS.get(ln.feature, (0, 0, 0)),
                              2, cv2.LINE_AA, 4)
    for m in scene.marks:
        q = px(*m.lonlat)[0]
        cv2.circle(img, (int(q[0]), int(q[1])), 4, _mark_colour(m.feature) if m.visible else (160, 160, 160), -1,
                   cv2.LINE_AA)
    c = np.array([size_px / 2, size_px / 2])
    hdg = math.radians(scene.state.heading_deg)
    fwd = np.array([math.sin(hdg), -math.cos(hdg)])
    side = np.array([fwd[1], -fwd[0]])
    tri = np.array([c + 14 * fwd, c - 8 * fwd + 7 * side, c - 8 * fwd - 7 * side])
    cv2.fillPoly(img, [np.round(tri * 16).astype(np.int32)], (0, 0, 220), cv2.LINE_AA, 4)
    cv2.line(img, tuple(c.astype(int)), tuple((c + 60 * fwd).astype(int)), (0, 0, 220), 1, cv2.LINE_AA)
    bar_m = 10.0 ** math.floor(math.log10(r / 2))
    cv2.line(img, (20, size_px - 20), (20 + int(bar_m * s * k), size_px - 20), (0, 0, 0), 2)
    cv2.putText(img, f"{bar_m:g} m", (20, size_px - 28), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(img, "N", (size_px - 30, 30), cv2.FONT_HERSHEY_SIMPLEX, 0.8, (0, 0, 0), 2, cv2.LINE_AA)
    return img
