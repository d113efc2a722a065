"""Synthetic drone photos of a charted harbour, with ground truth.

The renderer draws land, water and structures of a scene in the camera's undistorted
(pinhole) geometry on a canvas that covers the whole field of view, then warps it
through the Brown distortion to the photo's pixels, adds the clutter real harbours have
(buildings, containers, moored ships, sun glint, sensor noise, JPEG compression), and
writes a JPEG with DJI XMP carrying INS-perturbed angles. Scenes come from a real S-57
cell (LNDARE land polygons, SLCONS structures) or from :func:`demo_scene`, a small
harbour (quays, piers, a breakwater) generated here so the demo needs no data.

Simplification (documented): everything is drawn on the plane of the shoreline height,
so buildings and ships have no relief displacement.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, replace
from pathlib import Path

import cv2
import numpy as np
import shapely
from shapely.geometry import LineString, Polygon, box
from shapely.ops import unary_union

from ..cameras import ATTITUDE, FC6310R, FrameCamera, in_image, pixels, pixels_at
from ..drone.structures import is_two_sided
from ..geo.frames import LocalFrame, camera_from_enu, dji_from_paper
from ..io import atomic_write_bytes
from .xmp import insert_xmp


@dataclass(frozen=True)
class Pose:
    """Camera position (WGS84, ellipsoidal height) and attitude (paper convention)."""

    lat_deg: float
    lon_deg: float
    alt_m: float
    yaw_deg: float
    pitch_deg: float
    roll_deg: float

    def angles(self) -> tuple[float, float, float]:
        """(yaw, pitch, roll) in degrees, paper convention."""
        return self.yaw_deg, self.pitch_deg, self.roll_deg

    def with_angles(self, yaw_deg, pitch_deg, roll_deg) -> Pose:
        """The same position with other angles."""
        return replace(self, yaw_deg=float(yaw_deg), pitch_deg=float(pitch_deg), roll_deg=float(roll_deg))


@dataclass(frozen=True)
class Structure:
    """A shore structure: a line drawn at ``width_m`` or a polygon (lon/lat)."""

    geometry: object
    width_m: float = 0.0
    kind: str = "pier"
    name: str | None = None  # the chart feature's LNAM (to compare estimated widths with)


@dataclass(frozen=True)
class Scene:
    """Land, structures and water of a synthetic harbour, at one shoreline height."""

    land: tuple  # shapely Polygons, lon/lat
    structures: tuple = ()
    shore_height_m: float = 0.0  # ellipsoidal height of the water line
    name: str = "scene"


@dataclass(frozen=True)
class RenderParams:
    """Settings of the synthetic photo renderer (clutter, noise, JPEG quality, boats)."""

    clutter: bool = True
    noise_sigma: float = 4.0
    jpeg_quality: int = 92
    land_grey: tuple = (150, 185)  # range of land brightness
    water_grey: tuple = (45, 75)
    max_ground_range_m: float = 600.0
    boats_alongside: bool = True  # (with clutter) boats moored 0.3-1.5 m off piers and quays
    blur_sigma_px: float = 0.6  # (with clutter) Gaussian blur of the photo: the lens and the motion


@dataclass(frozen=True)
class SimulatedPhoto:
    """A rendered photo on disk, with its true and reported poses."""

    path: str
    truth: Pose
    reported: Pose
    camera: FrameCamera
    shore_height_m: float
    dewarp_flag: int

    def as_dict(self) -> dict:
        """The truth JSON written beside the photo."""
        t, r = self.truth, self.reported
        return {
            "photo": self.path, "shore_height_m": self.shore_height_m, "dewarp_flag": self.dewarp_flag,
            "truth": {"lat_deg": t.lat_deg, "lon_deg": t.lon_deg, "alt_m": t.alt_m, "yaw_deg": t.yaw_deg,
                      "pitch_deg": t.pitch_deg, "roll_deg": t.roll_deg},
            "reported": {"yaw_deg": r.yaw_deg, "pitch_deg": r.pitch_deg, "roll_deg": r.roll_deg},
        }


# --------------------------------------------------------------------------- geometry
def _to_enu(geom, frame: LocalFrame, height_m: float):
    """A lon/lat shapely geometry in local metres (x East, y North) at ``height_m``."""

    def f(coords):
        e = frame.enu_from_geodetic(coords[:, 1], coords[:, 0], height_m)
        return e[:, :2]

    return shapely.transform(geom, f)


def _canvas(camera: FrameCamera, margin_px: int = 8):
    """Pinhole canvas covering the distorted photo's field of view: (size, offset)."""
    if camera.has_distortion and not camera.image_is_undistorted:
        xmin, xmax, ymin, ymax = camera.fov_bounds(margin_px=4.0)
    else:
        w, h = camera.width_px, camera.height_px
        (u0, v0) = camera.principal_point_px
        xmin, xmax = (-1 - u0) / camera.fx_px, (w - u0) / camera.fx_px
        ymin, ymax = (-1 - v0) / camera.fy_px, (h - v0) / camera.fy_px
    u0, v0 = camera.principal_point_px
    umin = u0 + camera.fx_px * xmin - margin_px
    vmin = v0 + camera.fy_px * ymin - margin_px
    umax = u0 + camera.fx_px * xmax + margin_px
    vmax = v0 + camera.fy_px * ymax + margin_px
    ox, oy = math.floor(umin), math.floor(vmin)
    size = (int(math.ceil(umax) - ox + 1), int(math.ceil(vmax) - oy + 1))
    return size, (ox, oy)


AA_BIAS_PX = 0.6


class _Painter:
    """Draws ground-plane (ENU metre) polygons onto the pinhole canvas."""

    SHIFT = 3

    def __init__(self, camera: FrameCamera, r_cam: np.ndarray, dz_m: float, size, offset):
        self.camera, self.r, self.dz = camera, r_cam, dz_m
        self.size, self.offset = size, offset
        self.img = np.zeros((size[1], size[0], 3), np.uint8)

    def px(self, xy: np.ndarray) -> np.ndarray:
        p = np.column_stack([xy[:, 0], xy[:, 1], np.full(len(xy), self.dz)])
        c = self.r @ p.T
        u0, v0 = self.camera.principal_point_px
        u = u0 + self.camera.fx_px * c[0] / c[2] - self.offset[0]
        v = v0 - self.camera.fy_px * c[1] / c[2] - self.offset[1]
        return np.column_stack([u, v])

    def fill(self, geom, color, img=None):
        """Fill ground polygons, shrunk by AA_BIAS_PX in pixel space: OpenCV's fillPoly
        includes boundary pixels, which grows every polygon by ~0.6-0.7 px (measured with
        the sub-pixel edge detector), a bias real photos do not have."""
        img = self.img if img is None else img
        polys = []
        for g in getattr(geom, "geoms", [geom]):
            if g.is_empty or not isinstance(g, Polygon):
                continue
            rings = [self.px(np.asarray(r.coords)[:, :2]) for r in [g.exterior, *g.interiors]]
            pg = Polygon(rings[0], rings[1:]).buffer(-AA_BIAS_PX, join_style="mitre", mitre_limit=4.0)
            for q in getattr(pg, "geoms", [pg]):
                if q.is_empty or not isinstance(q, Polygon):
                    continue
                for ring in [q.exterior, *q.interiors]:
                    polys.append(np.round(np.asarray(ring.coords) * (1 << self.SHIFT)).astype(np.int32))
        if polys:
            cv2.fillPoly(img, polys, color, lineType=cv2.LINE_AA, shift=self.SHIFT)


def _noise_field(shape, scale_px: int, rng: np.random.Generator) -> np.ndarray:
    """Smooth random field in [-1, 1] of the given (h, w) shape."""
    h, w = shape
    sh, sw = max(2, h // scale_px), max(2, w // scale_px)
    small = rng.standard_normal((sh, sw)).astype(np.float32)
    big = cv2.resize(small, (w, h), interpolation=cv2.INTER_CUBIC)
    return np.clip(big / 2.5, -1, 1)


def _ship(center, length, width, heading_rad):
    l2, w2 = length / 2, width / 2
    pts = np.array([[-l2, -w2], [l2 - width, -w2], [l2, 0], [l2 - width, w2], [-l2, w2]])
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    rot = pts @ np.array([[c, s], [-s, c]])
    return Polygon(rot + np.asarray(center))


def _rect(center, a, b, heading_rad):
    pts = np.array([[-a / 2, -b / 2], [a / 2, -b / 2], [a / 2, b / 2], [-a / 2, b / 2]])
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    return Polygon(pts @ np.array([[c, s], [-s, c]]) + np.asarray(center))


def _random_points_in(geom, n, rng):
    if geom.is_empty or geom.area <= 0:
        return []
    minx, miny, maxx, maxy = geom.bounds
    out = []
    tries = 0
    prepared = shapely.prepared.prep(geom)
    while len(out) < n and tries < n * 30:
        tries += 1
        p = shapely.Point(rng.uniform(minx, maxx), rng.uniform(miny, maxy))
        if prepared.contains(p):
            out.append((p.x, p.y))
    return out


# --------------------------------------------------------------------------- rendering
def render(scene: Scene, camera: FrameCamera, pose: Pose, params: RenderParams = RenderParams(),
           rng: np.random.Generator | None = None) -> np.ndarray:
    """Render the scene as seen by ``camera`` at ``pose``: a BGR image of the photo's size."""
    rng = np.random.default_rng(0) if rng is None else rng
    frame = LocalFrame(pose.lat_deg, pose.lon_deg, pose.alt_m)
    dz = scene.shore_height_m - pose.alt_m
    if dz >= 0:
        raise ValueError("camera must be above the shoreline")
    r = camera_from_enu(*pose.angles())
    size, offset = _canvas(camera)
    painter = _Painter(camera, r, dz, size, offset)
    # ground region seen by the canvas (clip geometry to it, in metres)
    rng_m = min(params.max_ground_range_m, abs(dz) * 6)
    region = box(-rng_m, -rng_m, rng_m, rng_m)
    land = unary_union([_to_enu(g, frame, scene.shore_height_m) for g in scene.land]).intersection(region)
    structs = []
    for s in scene.structures:
        g = _to_enu(s.geometry, frame, scene.shore_height_m)
        line = g.geom_type in ("LineString", "MultiLineString")
        if line:
            g = g.buffer(max(s.width_m, 0.3) / 2, cap_style="flat", join_style="mitre")
        g = g.intersection(region)
        if not g.is_empty:
            structs.append((g, "line" if line else "polygon"))
    h, w = size[1], size[0]
    # water base
    wg = rng.uniform(*params.water_grey)
    water = np.empty((h, w, 3), np.float32)
    tint = np.array([1.15, 1.0, 0.75], np.float32) * wg  # BGR: bluish
    water[:] = tint
    if params.clutter:
        water += (_noise_field((h, w), 400, rng) * 10)[..., None]
    painter.img[:] = np.clip(water, 0, 255).astype(np.uint8)
    del water
    # land mask and texture
    mask = np.zeros((h, w), np.uint8)
    painter.fill(land, 255, img=mask)
    lg = rng.uniform(*params.land_grey)
    land_img = np.empty((h, w, 3), np.float32)
    land_img[:] = np.array([0.85, 1.0, 1.05], np.float32) * lg
    if params.clutter:
        land_img += (_noise_field((h, w), 300, rng) * 18)[..., None]
    a = (mask.astype(np.float32) / 255.0)[..., None]
    painter.img[:] = np.clip(painter.img * (1 - a) + land_img * a, 0, 255).astype(np.uint8)
    del land_img, a, mask
    for g, _kind in structs:
        grey = rng.uniform(140, 200)
        painter.fill(g, (grey * 0.95, grey, grey))
    if params.clutter:
        axis = r[2]
        centre = axis[:2] * (dz / axis[2]) if axis[2] < -1e-6 else np.zeros(2)
        half = 0.9 * abs(dz)
        view = box(centre[0] - half, centre[1] - half, centre[0] + half, centre[1] + half)
        _clutter(painter, land, structs, rng, region, view, params.boats_alongside)
    out = _warp_to_photo(painter.img, camera, offset)
    if params.clutter and params.blur_sigma_px > 0:
        out = cv2.GaussianBlur(out, (0, 0), params.blur_sigma_px)
    if params.noise_sigma > 0:
        noise = np.empty(out.shape, np.int16)
        # OpenCV's generator is the process's (per thread), carried from one render to the next: seeded
        # from this render's own, the same scene and seed give the same photo whatever was rendered before
        cv2.setRNGSeed(int(rng.integers(1, 2**31 - 1)))
        cv2.randn(noise, 0, params.noise_sigma)  # type: ignore[call-overload]
        out = np.clip(out.astype(np.int16) + noise, 0, 255).astype(np.uint8)
    return out


def _berth(line, gap_lo: float, gap_hi: float, free, rng: np.random.Generator):
    """A ship moored along ``line`` with its side ``gap_lo``-``gap_hi`` m off it, inside
    ``free`` water: (polygon, beam m), or (None, 0) when this try does not fit."""
    t = rng.uniform(0, line.length)
    p = line.interpolate(t)
    q = line.interpolate(min(line.length, t + 1.0))
    if p.distance(q) < 0.5:
        return None, 0.0
    head = math.atan2(q.y - p.y, q.x - p.x)
    length, beam = rng.uniform(6, 25), rng.uniform(2.5, 6)
    gap = rng.uniform(gap_lo, gap_hi) + beam / 2
    for side in (1, -1):
        ship = _ship((p.x - side * gap * math.sin(head), p.y + side * gap * math.cos(head)), length, beam, head)
        if free.contains(ship):
            return ship, beam
    return None, 0.0


def _clutter(painter: _Painter, land, structs, rng: np.random.Generator, region, view, alongside: bool = True):
    """Buildings, roads and containers on land, moored and free ships and sun glint on water
    (placed inside ``view``, the ground area around the photo's centre)."""
    solid = unary_union([land] + [g for g, _ in structs])
    inland = land.buffer(-4.0).intersection(view)
    # roads: long darker strips
    for x, y in _random_points_in(inland, int(rng.integers(1, 4)), rng):
        road = _rect((x, y), rng.uniform(60, 200), rng.uniform(5, 9), rng.uniform(0, math.pi))
        road = road.intersection(land.buffer(-3.0))
        grey = rng.uniform(70, 110)
        painter.fill(road, (grey, grey, grey))
    # buildings
    for x, y in _random_points_in(inland, int(rng.integers(8, 20)), rng):
        b = _rect((x, y), rng.uniform(8, 30), rng.uniform(6, 20), rng.uniform(0, math.pi))
        b = b.intersection(land.buffer(-1.0))
        grey = rng.uniform(60, 230)
        painter.fill(b, (grey, grey * rng.uniform(0.9, 1.1), grey * rng.uniform(0.85, 1.1)))
        # roof ridge
        painter.fill(b.buffer(-1.5), (grey * 0.8, grey * 0.8, grey * 0.8))
    # container rows
    for x, y in _random_points_in(inland, int(rng.integers(1, 4)), rng):
        head = rng.uniform(0, math.pi)
        c, s = math.cos(head), math.sin(head)
        for k in range(int(rng.integers(3, 9))):
            cx, cy = x + k * 2.7 * -s, y + k * 2.7 * c
            b = _rect((cx, cy), 6.1, 2.4, head)
            if land.buffer(-1.0).contains(b):
                col = [int(v) for v in rng.integers(30, 230, 3)]
                painter.fill(b, col)
    # on pier decks: sheds, carts, bollards (inner edges the width search must see past)
    for g, kind in structs:
        if kind != "line":
            continue
        deck = g.buffer(-0.3).intersection(view)
        for x, y in _random_points_in(deck, int(rng.integers(0, 4)), rng):
            b = _rect((x, y), rng.uniform(0.5, 3.0), rng.uniform(0.5, 2.0), rng.uniform(0, math.pi)).intersection(deck)
            grey = rng.uniform(40, 240)
            painter.fill(b, (grey, grey, grey))
    # ships: moored alongside piers and quays (fenders: 0.3-1.5 m off), some a few metres
    # off the shore, some free
    water = region.difference(solid)
    shore = solid.boundary.intersection(view)
    piers = unary_union([g.boundary for g, kind in structs if kind == "line"]).intersection(view)
    berths = []
    if alongside and not piers.is_empty:
        berths += [(piers, 0.3, 1.5)] * int(rng.integers(3, 10))
    if not shore.is_empty:
        berths += ([(shore, 0.3, 1.5)] * int(rng.integers(1, 4)) * alongside
                   + [(shore, 2.0, 6.0)] * int(rng.integers(1, 4)))
    free = water.buffer(-0.2)
    for line, gap_lo, gap_hi in berths:
        for _ in range(6):  # a few tries: harbours are crowded
            ship, beam = _berth(line, gap_lo, gap_hi, free, rng)
            if ship is not None:
                grey = rng.uniform(170, 250)
                painter.fill(ship, (grey, grey, grey))
                painter.fill(ship.buffer(-0.3 * beam), (grey * 0.6, grey * 0.6, grey * 0.65))
                free = free.difference(ship.buffer(0.3))
                break
    for x, y in _random_points_in(water.buffer(-10).intersection(view), int(rng.integers(0, 3)), rng):
        ship = _ship((x, y), rng.uniform(6, 20), rng.uniform(2.5, 5), rng.uniform(0, 2 * math.pi))
        if free.contains(ship):
            grey = rng.uniform(150, 250)
            painter.fill(ship, (grey, grey, grey))
    # sun glint: a patch of bright specks on the water
    for x, y in _random_points_in(water.buffer(-3).intersection(view), 1, rng):
        for _ in range(int(rng.integers(40, 160))):
            dx, dy = rng.normal(0, 8, 2)
            r = rng.uniform(0.08, 0.5)
            spot = shapely.Point(x + dx, y + dy).buffer(r, quad_segs=4)
            if water.contains(spot):
                painter.fill(spot, (255, 255, 255))


def _warp_to_photo(canvas: np.ndarray, camera: FrameCamera, offset, grid_px: int = 16) -> np.ndarray:
    """Resample the pinhole canvas to the (distorted) photo's pixels."""
    w, h = camera.width_px, camera.height_px
    if not camera.has_distortion or camera.image_is_undistorted:
        ox, oy = offset
        return np.ascontiguousarray(canvas[-oy:-oy + h, -ox:-ox + w])
    gu = np.arange(0, w + grid_px, grid_px, dtype=np.float64)
    gv = np.arange(0, h + grid_px, grid_px, dtype=np.float64)
    uu, vv = np.meshgrid(gu, gv)
    x, y = camera.normalized_from_pixel(uu, vv, undistort=True)
    u0, v0 = camera.principal_point_px
    cu = (u0 + camera.fx_px * x - offset[0]).astype(np.float32)
    cv = (v0 + camera.fy_px * y - offset[1]).astype(np.float32)
    fu, fv = np.meshgrid(np.arange(w, dtype=np.float32) / grid_px, np.arange(h, dtype=np.float32) / grid_px)
    map_x = cv2.remap(cu, fu, fv, cv2.INTER_LINEAR)
    map_y = cv2.remap(cv, fu, fv, cv2.INTER_LINEAR)
    return cv2.remap(canvas, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)


# --------------------------------------------------------------------------- writing
def dji_tags(camera: FrameCamera, reported: Pose, shore_height_m: float, dewarp_flag: int = 0) -> dict[str, str]:
    """The drone-dji XMP tags of a reported pose (as a DJI camera writes them)."""
    gy, gp, gr = dji_from_paper(*reported.angles())
    return {
        "GpsLatitude": f"{reported.lat_deg:+.9f}",
        "GpsLongtitude": f"{reported.lon_deg:+.9f}",
        "AbsoluteAltitude": f"{reported.alt_m:+.3f}",
        "RelativeAltitude": f"{reported.alt_m - shore_height_m:+.3f}",
        "GimbalYawDegree": f"{gy:+.4f}",
        "GimbalPitchDegree": f"{gp:+.4f}",
        "GimbalRollDegree": f"{gr:+.4f}",
        "FlightYawDegree": f"{gy:+.4f}",
        "FlightPitchDegree": "+0.00",
        "FlightRollDegree": "+0.00",
        "RtkFlag": "50",
        "RtkStdLon": "0.01", "RtkStdLat": "0.01", "RtkStdHgt": "0.02",
        "DewarpData": (f"2024-01-01;{camera.fx_px},{camera.fy_px},{camera.cx_px},{camera.cy_px},"
                       f"{camera.k1},{camera.k2},{camera.p1},{camera.p2},{camera.k3}"),
        "DewarpFlag": str(int(dewarp_flag)),
        "CalibratedFocalLength": f"{camera.focal_px:.3f}",
        "CalibratedOpticalCenterX": f"{camera.principal_point_px[0]:.3f}",
        "CalibratedOpticalCenterY": f"{camera.principal_point_px[1]:.3f}",
    }


def write_photo(path, image: np.ndarray, camera: FrameCamera, reported: Pose, shore_height_m: float,
                dewarp_flag: int = 0, quality: int = 92) -> None:
    """Encode an image as JPEG with DJI XMP and write it atomically."""
    ok, buf = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise RuntimeError("JPEG encoding failed")
    data = insert_xmp(buf.tobytes(), dji_tags(camera, reported, shore_height_m, dewarp_flag),
                      make="DJI", model="FC6310R")
    atomic_write_bytes(path, data)


def simulate_photo(path, scene: Scene, truth: Pose, ins_error_deg=(0.0, 0.0, 0.0),
                   camera: FrameCamera = FC6310R, dewarp_flag: int = 0, params: RenderParams = RenderParams(),
                   seed: int = 0) -> SimulatedPhoto:
    """Render ``scene`` at the true pose and write a DJI JPEG whose angles carry INS errors."""
    rng = np.random.default_rng(seed)
    cam = camera.undistorted() if dewarp_flag else camera
    img = render(scene, cam, truth, params, rng)
    reported = truth.with_angles(*(np.asarray(truth.angles()) + np.asarray(ins_error_deg)))
    write_photo(path, img, camera, reported, scene.shore_height_m, dewarp_flag, params.jpeg_quality)
    return SimulatedPhoto(str(path), truth, reported, camera, scene.shore_height_m, dewarp_flag)


# --------------------------------------------------------------------------- scenes
DEMO_ORIGIN = (54.5336, 18.5468)  # a made-up harbour off Gdynia (the paper's site)
DEMO_GEOID_HEIGHT_M = 29.27


def demo_scene(lat_deg: float = DEMO_ORIGIN[0], lon_deg: float = DEMO_ORIGIN[1],
               shore_height_m: float = DEMO_GEOID_HEIGHT_M) -> tuple[Scene, list]:
    """A small harbour: quays with corners, two piers and a bent breakwater.

    Returns the scene (for rendering) and the charted shoreline as a list of
    (geometry lon/lat, properties) pairs: the land border (coastline and quay faces),
    the piers as lines (as ENCs chart them) and the breakwater outline.
    """
    frame = LocalFrame(lat_deg, lon_deg, shore_height_m)
    land_xy = [(-300, -300), (-300, 40), (-120, 40), (-95, 22), (-60, 25), (-40, 5), (-10, 8),
               (-10, -30), (25, -30), (25, -12), (60, -12), (75, -40), (110, -48), (140, -35),
               (300, -60), (300, -300)]
    piers = [[(-70, 24), (-70, 75)], [(40, -12), (40, 30), (55, 45)]]
    breakwater = [(-40, 130), (60, 120), (150, 70)]

    def lonlat(xy):
        xy = np.asarray(xy, dtype=float)
        lat, lon, _ = frame.geodetic_from_enu(np.column_stack([xy, np.zeros(len(xy))]))
        return np.column_stack([lon, lat])

    land = Polygon(lonlat(land_xy))
    bw_poly = LineString(breakwater).buffer(4.0, cap_style="round", join_style="mitre")
    bw_lonlat = Polygon(lonlat(np.asarray(bw_poly.exterior.coords)))
    scene = Scene(
        land=(land,),
        structures=tuple(Structure(LineString(lonlat(p)), 3.4, "pier") for p in piers)
        + (Structure(bw_lonlat, 0.0, "breakwater"),),
        shore_height_m=shore_height_m, name="demo harbour",
    )
    border = LineString(lonlat(land_xy[1:-1]))
    chart: list[tuple[LineString, dict[str, object]]] = [(border, {"kind": "coastline"})]
    chart += [(LineString(lonlat(p)), {"kind": "pier", "CATSLC": 4}) for p in piers]
    chart += [(LineString(bw_lonlat.exterior.coords), {"kind": "breakwater"})]
    return scene, chart


def write_geojson(path, features) -> None:
    """Write (geometry, properties) pairs as a GeoJSON FeatureCollection (atomically)."""
    fc = {"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": props, "geometry": shapely.geometry.mapping(g)} for g, props in features]}
    atomic_write_bytes(path, json.dumps(fc).encode())


# Widths (m) real structures of each CATSLC have, for the simulator (deliberately not the
# matcher's nominal widths: a harbour's piers are whatever they are).
SIM_WIDTH_RANGE_M = {1: (4.0, 10.0), 2: (1.5, 4.0), 3: (5.0, 10.0), 4: (1.5, 5.0), 5: (3.0, 8.0),
                     7: (1.5, 4.0), 11: (1.5, 4.0), 12: (3.0, 8.0), 13: (3.0, 8.0), 14: (1.5, 2.5), 17: (3.0, 8.0)}
SIM_DEFAULT_WIDTH_RANGE_M = (1.5, 6.0)
SIM_FACE_WIDTH_M = 0.5  # faces off the land border (sea walls, rip rap): drawn as a thin wall


def _structure_kinds(chart_path, bbox=None) -> list:
    """(feature, kind) of the cell's SLCONS in ``bbox``; kind is "polygon", "border" (a quay
    face on the land border), "two-sided" (standing out into the water) or "face" (a sea
    wall or rip rap off the border)."""
    from ..sources.chart import read_land, read_structures

    land = read_land(chart_path, bbox=bbox)
    border = (unary_union(land) if land else Polygon()).boundary.buffer(1e-5)  # ~1 m
    out = []
    for f in read_structures(chart_path, bbox=bbox):
        g = f.geometry
        if f.from_polygon:
            kind = "polygon"
        elif g.length == 0 or (not border.is_empty and g.intersection(border).length / g.length > 0.5):
            kind = "border"
        else:
            kind = "two-sided" if is_two_sided(f) else "face"
        out.append((f, kind))
    return out


def two_sided_lines(chart_path, bbox=None) -> list:
    """The cell's line structures that stand out into the water (off the land border)."""
    return [f for f, kind in _structure_kinds(chart_path, bbox) if kind == "two-sided"]


def scene_from_chart(chart_path, bbox, shore_height_m: float, seed: int = 0) -> Scene:
    """A renderable scene from an S-57 cell: LNDARE polygons and SLCONS structures in ``bbox``.

    SLCONS lines lying on the land border (quay faces) are part of the land; other lines
    standing out into the water (piers, jetties, breakwaters, groins) are drawn with a
    width drawn uniformly within :data:`SIM_WIDTH_RANGE_M` for their CATSLC; faces off the
    border (sea walls, rip rap) as thin walls; polygon structures as polygons.
    """
    from ..sources.chart import read_land

    rng = np.random.default_rng(seed)
    structs: list = []
    widths: dict = {}
    for f, kind in _structure_kinds(chart_path, bbox):
        g, name, cat = f.geometry, f.attributes.get("LNAM"), f.attributes.get("CATSLC")
        if kind == "polygon":
            structs.append(Structure(Polygon(g.coords) if g.is_ring else g.buffer(1e-5), 0.0, "structure", name))
        elif kind == "two-sided":
            lo, hi = SIM_WIDTH_RANGE_M.get(cat, SIM_DEFAULT_WIDTH_RANGE_M)
            w = widths.setdefault(name, float(rng.uniform(lo, hi))) if name else float(rng.uniform(lo, hi))
            structs.append(Structure(g, w, f"CATSLC={cat}", name))  # one width for all parts of a feature
        elif kind == "face":
            structs.append(Structure(g, SIM_FACE_WIDTH_M, f"CATSLC={cat}", name))
    return Scene(land=tuple(read_land(chart_path, bbox=bbox)), structures=tuple(structs),
                 shore_height_m=shore_height_m, name=Path(chart_path).name)


def pick_views(chart_path, n: int, seed: int = 0, height_range_m=(80.0, 120.0), tilt_max_deg: float = 5.0,
               shore_height_m: float = 0.0, camera: FrameCamera = FC6310R, min_spread: float = 0.12,
               max_tries: int = 400, min_structures: int = 0, min_structure_m: float = 20.0) -> list[Pose]:
    """True poses over an S-57 cell whose view holds a well-spread, non-straight shoreline.

    Candidates are drawn above random points of the charted coastline (COALNE) inside
    the cell's coverage, with random yaw, tilt and height; a view is kept when the chart
    points in the photo spread over at least ``min_spread`` of the image height in their
    weakest direction (a straight shore does not: that case is the shape check's, not
    the correction's) and land covers 10-90% of the footprint.

    Harbour views (``min_structures`` > 0) are drawn above line structures standing out
    into the water instead, and kept when at least ``min_structures`` of them have
    ``min_structure_m`` (or all of their length) in the footprint; land may then cover
    5-95% of it.
    """
    from ..geo.projection import densify, lines_to_enu
    from ..sources.chart import read_coverage, read_land, read_shoreline

    rng = np.random.default_rng(seed)
    sh = read_shoreline(chart_path)
    coverage = read_coverage(chart_path)
    coast = [f.geometry for f in sh.features if f.feature == "COALNE"] or list(sh.lines)
    if min_structures > 0:
        coast = [f.geometry for f in two_sided_lines(chart_path)]
        if not coast:
            return []
        pier_tree = shapely.STRtree(coast)
    tree = shapely.STRtree(list(sh.lines))
    lengths = np.array([g.length for g in coast])
    poses: list[Pose] = []
    for _ in range(max_tries):
        if len(poses) >= n:
            break
        g = coast[int(rng.choice(len(coast), p=lengths / lengths.sum()))]
        p = g.interpolate(rng.uniform(0, g.length))
        if coverage is not None and not coverage.buffer(-0.002).contains(p):
            continue
        hgt = rng.uniform(*height_range_m)
        pose = Pose(p.y + rng.normal(0, 15.0) / 111_000.0, p.x + rng.normal(0, 15.0) / 80_000.0,
                    shore_height_m + hgt, rng.uniform(-180, 180), rng.uniform(-tilt_max_deg, tilt_max_deg),
                    rng.uniform(-tilt_max_deg, tilt_max_deg))
        frame = LocalFrame(pose.lat_deg, pose.lon_deg, pose.alt_m)
        d = 2.0 * hgt / 111_000.0
        near = box(pose.lon_deg - 2 * d, pose.lat_deg - d, pose.lon_deg + 2 * d, pose.lat_deg + d)
        lines = [sh.lines[i].intersection(near) for i in tree.query(near)]
        lines = [ln for g2 in lines for ln in getattr(g2, "geoms", [g2]) if ln.geom_type == "LineString"]
        pts = densify(lines_to_enu(lines, frame, shore_height_m), 0.5)
        if len(pts) < 50:
            continue
        u, v = pixels(camera.undistorted(), ATTITUDE, pts.enu_m, np.array(pose.angles()))
        valid = in_image(u[0], v[0], camera.width_px, camera.height_px)
        uv = np.column_stack([u[0][valid], v[0][valid]])
        if len(uv) < 200:
            continue
        ev = np.linalg.eigvalsh(np.cov(uv.T))
        if math.sqrt(max(ev[0], 0.0)) < min_spread * camera.height_px:
            continue
        fp = _view_polygon(camera, pose, shore_height_m, frame)
        land = read_land(chart_path, bbox=fp.bounds)
        if not land:
            continue
        frac = unary_union(land).intersection(fp).area / fp.area
        if not (0.05 <= frac <= 0.95 if min_structures else 0.1 <= frac <= 0.9):
            continue
        if min_structures:
            fp_m = _to_enu(fp, frame, shore_height_m)
            n_seen = 0
            for k in pier_tree.query(fp):
                g = _to_enu(coast[k], frame, shore_height_m)
                seen = g.intersection(fp_m).length
                n_seen += seen >= min(min_structure_m, 0.99 * g.length)
            if n_seen < min_structures:
                continue
        poses.append(pose)
    return poses


def _view_polygon(camera: FrameCamera, pose: Pose, shore_height_m: float, frame: LocalFrame):
    """The photo's ground footprint as a lon/lat polygon."""
    from ..drone.view import footprint_enu

    dz = shore_height_m - pose.alt_m
    fp = footprint_enu(camera, pose.angles(), dz)
    lat, lon, _ = frame.geodetic_from_enu(np.column_stack([fp, np.full(len(fp), dz)]))
    return Polygon(np.column_stack([lon, lat])).buffer(0)


def straight_scene(lat_deg: float, lon_deg: float, azimuth_deg: float, kind: str = "quay",
                   offset_m: float = 0.0, width_m: float = 8.0, shore_height_m: float = 0.0,
                   half_length_m: float = 600.0, jitter_m: float = 0.15, vertex_step_m: float = 10.0,
                   seed: int = 0, scene_jitter_m: float = 0.0) -> tuple[Scene, list]:
    """A straight quay (land on one side of a straight line) or breakwater filling the view.

    ``scene_jitter_m`` adds perpendicular noise of its own to the drawn scene only: the real
    face then differs from its charted line, as it does on a real chart.

    The line runs through the point ``offset_m`` to the right of the origin, at
    ``azimuth_deg`` from north, digitised every ``vertex_step_m`` with ``jitter_m`` of
    perpendicular noise (chart and scene alike, as a real charted quay face). Returns the
    scene and its chart as (geometry, properties) pairs: the quay face, or the breakwater's
    outline.
    """
    rng = np.random.default_rng(seed)
    frame = LocalFrame(lat_deg, lon_deg, shore_height_m)
    a = math.radians(azimuth_deg)
    t = np.array([math.sin(a), math.cos(a)])  # along the line (E, N)
    n = np.array([t[1], -t[0]])  # to its right
    c = n * offset_m
    L = half_length_m

    def lonlat(xy):
        xy = np.asarray(xy, dtype=float)
        lat, lon, _ = frame.geodetic_from_enu(np.column_stack([xy, np.zeros(len(xy))]))
        return np.column_stack([lon, lat])

    s = np.arange(-L, L + vertex_step_m / 2, vertex_step_m)

    def side(off):
        return c + s[:, None] * t + (off + rng.normal(0, jitter_m, len(s)))[:, None] * n

    srng = np.random.default_rng(seed + 7919)

    def drawn(xy):  # the scene's own deviation from the chart
        return xy + srng.normal(0, scene_jitter_m, len(xy))[:, None] * n if scene_jitter_m > 0 else xy

    if kind == "quay":
        face = side(0.0)
        f2 = drawn(face)
        land = Polygon(lonlat(np.vstack([f2, [f2[-1] - L * n, f2[0] - L * n]])))
        scene = Scene(land=(land,), shore_height_m=shore_height_m, name="straight quay")
        return scene, [(LineString(lonlat(face)), {"kind": "quay"})]
    if kind == "breakwater":
        h = width_m / 2
        ring = np.vstack([side(-h), side(h)[::-1]])
        poly = Polygon(lonlat(drawn(ring)))
        scene = Scene(land=(), structures=(Structure(poly, 0.0, "breakwater"),), shore_height_m=shore_height_m,
                      name="straight breakwater")
        return scene, [(LineString(np.vstack([lonlat(ring), lonlat(ring[:1])])), {"kind": "breakwater"})]
    raise ValueError(f"kind must be 'quay' or 'breakwater', not {kind!r}")


def simulate_chart_views(chart_path, poses, folder, seed: int = 0, ins_error_max_deg=(2.0, 1.0, 1.0),
                         shore_height_m: float = 0.0, params: RenderParams = RenderParams(),
                         half_size_deg: float = 0.01) -> list[tuple[SimulatedPhoto, Scene]]:
    """One photo per true pose over an S-57 cell, with INS errors drawn uniformly within
    +-``ins_error_max_deg`` (yaw, pitch, roll); photos named ``<cell>_<k>.jpg`` in ``folder``."""
    rng = np.random.default_rng(seed)
    out = []
    for k, pose in enumerate(poses):
        d = half_size_deg
        scene = scene_from_chart(chart_path, (pose.lon_deg - 2 * d, pose.lat_deg - d, pose.lon_deg + 2 * d,
                                              pose.lat_deg + d), shore_height_m, seed=seed + k)
        err = tuple(float(rng.uniform(-m, m)) for m in ins_error_max_deg)
        path = Path(folder) / f"{Path(chart_path).stem}_{k}.jpg"
        out.append((simulate_photo(path, scene, pose, err, params=params, seed=seed + k), scene))
    return out


def structures_in_view(scene: Scene, pose: Pose, camera: FrameCamera = FC6310R, min_in_view: float = 0.0) -> dict:
    """{LNAM: (true width m, wholly in view)} of the scene's line structures that have at
    least ``min_in_view`` of their outline inside the photo at ``pose`` (a feature of several
    parts is wholly in view when all its parts are)."""

    frame = LocalFrame(pose.lat_deg, pose.lon_deg, pose.alt_m)
    dz = scene.shore_height_m - pose.alt_m
    out: dict = {}
    for s in scene.structures:
        if s.name is None or s.geometry.geom_type not in ("LineString", "MultiLineString") or s.width_m <= 0.5:
            continue
        g = _to_enu(s.geometry, frame, scene.shore_height_m).buffer(s.width_m / 2, cap_style="flat")
        xy = np.asarray(g.exterior.segmentize(1.0).coords) if g.geom_type == "Polygon" else np.zeros((0, 2))
        if not len(xy):
            continue
        u, v = pixels_at(camera, ATTITUDE, np.column_stack([xy, np.full(len(xy), dz)]), pose.angles())
        inside = np.isfinite(u) & (u >= 0) & (u <= camera.width_px - 1) & (v >= 0) & (v <= camera.height_px - 1)
        if inside.mean() > min_in_view or (min_in_view == 0.0 and inside.any()):
            whole = bool(inside.all()) and out.get(s.name, (0.0, True))[1]  # every part of the feature
            out[s.name] = (s.width_m, whole)
    return out


def simulate_flight_photo(args) -> tuple[float, float, float]:
    """One photo of a simulated flight, for a process pool: ``args`` is (chart, true pose,
    INS error (yaw, pitch, roll), path, seed); the scene is the chart around the view (the
    footprint is ~250 m across). Returns the true angles."""
    chart, pose, err, path, seed = args
    d = 0.003
    scene = scene_from_chart(chart, (pose.lon_deg - 1.5 * d, pose.lat_deg - d, pose.lon_deg + 1.5 * d,
                                     pose.lat_deg + d), 0.0, seed=seed)
    return simulate_photo(path, scene, pose, err, seed=seed).truth.angles()


# --------------------------------------------------------------------------- trust scenes (issue 13)
def _local_lonlat(frame: LocalFrame):
    def lonlat(xy):
        xy = np.asarray(xy, dtype=float)
        lat, lon, _ = frame.geodetic_from_enu(np.column_stack([xy, np.zeros(len(xy))]))
        return np.column_stack([lon, lat])

    return lonlat


def _quay_face(rng: np.random.Generator, c, t, n, half_length_m: float, jitter_m: float, vertex_step_m: float):
    s = np.arange(-half_length_m, half_length_m + vertex_step_m / 2, vertex_step_m)
    return c + s[:, None] * t + rng.normal(0, jitter_m, len(s))[:, None] * n


def quay_harbour_scene(lat_deg: float, lon_deg: float, azimuth_deg: float, kind: str = "parallel",
                       gap_m: float = 5.0, structure_width_m: float = 3.0, n_piers: int = 3,
                       pier_spacing_m: float = 30.0, pier_length_m: float = 40.0, pier_width_m: float = 3.0,
                       shore_height_m: float = 0.0, half_length_m: float = 600.0, jitter_m: float = 0.15,
                       vertex_step_m: float = 10.0, seed: int = 0, scene_jitter_m: float = 0.0) -> tuple[Scene, list]:
    """A straight quay with line-charted structures in the water: the harbour cases a
    chart line can snap onto the wrong edge in.

    ``kind="parallel"``: a long structure (a pontoon, a floating breakwater) charted as a
    line parallel to the quay, its near side ``gap_m`` off the quay face,
    ``structure_width_m`` wide, 120-200 m long and ending 0-30 m past the origin, and
    ``n_piers`` piers standing out from the quay beyond that end (the first 15-30 m past
    it), ``pier_spacing_m`` apart. ``kind="pier_row"``: a row of ``n_piers`` equal piers at
    the pier spacing (shifting the chart by one spacing along the quay matches all but
    one). The quay runs through the origin at ``azimuth_deg`` from north, land on its left;
    piers are charted as SLCONS-like lines (CATSLC 4, with LNAM), drawn at their widths.
    ``scene_jitter_m``: perpendicular noise of the drawn quay face only (chart != reality).
    Returns the scene and its chart as (geometry, properties) pairs.
    """
    if kind not in ("parallel", "pier_row"):
        raise ValueError(f"kind must be 'parallel' or 'pier_row', not {kind!r}")
    rng = np.random.default_rng(seed)
    frame = LocalFrame(lat_deg, lon_deg, shore_height_m)
    lonlat = _local_lonlat(frame)
    a = math.radians(azimuth_deg)
    t = np.array([math.sin(a), math.cos(a)])  # along the quay (E, N)
    n = np.array([t[1], -t[0]])  # to its right: the water
    c = np.zeros(2)
    L = half_length_m
    face = _quay_face(rng, c, t, n, L, jitter_m, vertex_step_m)
    drawn = face + rng.normal(0, scene_jitter_m, len(face))[:, None] * n if scene_jitter_m > 0 else face
    land = Polygon(lonlat(np.vstack([drawn, [drawn[-1] - L * n, drawn[0] - L * n]])))
    chart: list = [(LineString(lonlat(face)), {"kind": "quay"})]
    structs = []

    def line(p0, p1, width, name):
        g = LineString(lonlat(np.array([p0, p1])))
        structs.append(Structure(g, float(width), "pier", name))
        chart.append((g, {"kind": "pier", "CATSLC": 4, "LNAM": name}))

    if kind == "parallel":
        length = rng.uniform(120.0, 200.0)
        s0 = -length + rng.uniform(0.0, 30.0)  # the structure ends 0-30 m past the origin, the piers beyond
        off = gap_m + structure_width_m / 2.0
        line(c + s0 * t + off * n, c + (s0 + length) * t + off * n, structure_width_m, "PARALLEL")
        first = s0 + length + rng.uniform(15.0, 30.0)
        piers = [first + k * pier_spacing_m for k in range(n_piers)]
    else:
        first = -0.5 * (n_piers - 1) * pier_spacing_m + rng.uniform(-0.3, 0.3) * pier_spacing_m
        piers = [first + k * pier_spacing_m for k in range(n_piers)]
    for k, s in enumerate(piers):
        line(c + s * t, c + s * t + pier_length_m * n, pier_width_m, f"PIER{k}")
    scene = Scene(land=(land,), structures=tuple(structs), shore_height_m=shore_height_m,
                  name=f"quay harbour ({kind})")
    return scene, chart


def curved_shore_scene(lat_deg: float, lon_deg: float, azimuth_deg: float, radius_m: float = 500.0,
                       wave_m: float = 0.0, wavelength_m: float = 120.0, shore_height_m: float = 0.0,
                       half_length_m: float = 600.0, jitter_m: float = 0.15, vertex_step_m: float = 10.0,
                       seed: int = 0, scene_jitter_m: float = 0.0) -> tuple[Scene, list]:
    """A gently curved shore through the origin: an arc of ``radius_m`` (curving towards the
    land; the sign of the radius picks the side) with an optional undulation of amplitude
    ``wave_m`` and wavelength ``wavelength_m``, digitised every ``vertex_step_m`` with
    ``jitter_m`` of noise (chart and scene alike). Land lies on the left of the line running
    at ``azimuth_deg``; ``scene_jitter_m`` is noise of the drawn shore only (chart != reality).
    Returns the scene and its chart (the shoreline)."""
    rng = np.random.default_rng(seed)
    frame = LocalFrame(lat_deg, lon_deg, shore_height_m)
    lonlat = _local_lonlat(frame)
    a = math.radians(azimuth_deg)
    t = np.array([math.sin(a), math.cos(a)])
    n = np.array([t[1], -t[0]])
    s = np.arange(-half_length_m, half_length_m + vertex_step_m / 2, vertex_step_m)
    r = float(radius_m)
    sag = r - np.sign(r) * np.sqrt(np.maximum(r * r - s * s, 0.0)) if abs(r) > half_length_m else s * s / (2 * r)
    off = -sag + wave_m * np.sin(2 * math.pi * s / wavelength_m + rng.uniform(0, 2 * math.pi))
    off = off + rng.normal(0, jitter_m, len(s))
    face = s[:, None] * t + off[:, None] * n
    far = half_length_m + abs(off).max()
    drawn = face + rng.normal(0, scene_jitter_m, len(face))[:, None] * n if scene_jitter_m > 0 else face
    land = Polygon(lonlat(np.vstack([drawn, [drawn[-1] - far * n, drawn[0] - far * n]]))).buffer(0)
    scene = Scene(land=(land,), shore_height_m=shore_height_m, name="curved shore")
    return scene, [(LineString(lonlat(face)), {"kind": "coastline"})]
