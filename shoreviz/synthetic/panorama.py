"""Synthetic panoramic mirror-camera images of a charted coast from a ship, with ground truth.

Every pixel of the mirror's usable ring is ray-traced (:meth:`MirrorCamera.ray`, the exact
inverse of eq. 21) into the local ENU frame of the true pose, ``supersample`` x
``supersample`` rays per pixel (a box filter: anti-aliased edges without bias). Along the
ray's bearing the scene is, in order of distance:

* the water surface, on a sphere of the Gaussian radius at the shore height (the same
  curvature as the chart points' ENU coordinates, to the millimetre at 3 km), optionally
  with refraction k;
* low piers: line-charted SLCONS buffered to ``pier_width_m``, ``pier_height_m`` high;
* land: LNDARE and polygon SLCONS, a wall rising from the water line to a skyline
  ``land_height_m`` (+ random buildings) above the water;
* the sky above the horizon.

The first border along a bearing comes from :class:`shoreviz.ship.scene.Occluders` at a
bearing step of ``bearing_step_deg`` (interpolated): the rule the chart side uses for
"first over water". Then the clutter (other ships as boxes in the world, sun glint), the
ship's mount (the camera's reflection at the centre, three struts) and its deck near the
rim (written as the mask), the black outside of the mirror rim, sensor noise and JPEG.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import cv2
import numpy as np
import shapely
from shapely.ops import nearest_points

from ..cameras.mirror import MirrorCamera
from ..geo.frames import LocalFrame
from ..io import atomic_write_bytes, atomic_write_text
from ..ship.scene import Occluders, bbox_around, earth_radius_m, horizon_distance_m, polygon_to_local
from ..ship.state import ShipState
from ..sources.chart import read_land, read_structures

__all__ = ["DEMO_CAMERA", "DEMO_ORIGIN", "PanoRenderParams", "SimulatedPanorama", "pick_ship_views",
           "ShipDemoCase", "render_panorama_image", "ship_demo_case", "simulate_panorama", "write_demo_chart"]

DEMO_CAMERA = MirrorCamera(0.0281, 0.0234, 2252.0, 1600, 1600, inner_px=70.0)
"""The example mirror of docs/background/design-notes.md section 7 (a = 28.1 mm, b = 23.4 mm, f = 2252 px)
on a 1600 x 1600 sensor."""

BUILDINGS_MAX_M = 25.0  # the skyline's buildings: up to this much above the land's height


@dataclass(frozen=True)
class PanoRenderParams:
    """How the synthetic panorama looks."""

    clutter: bool = True  # other ships and sun glint
    mount: bool = True  # the camera's reflection, three struts, the deck near the rim (also the mask)
    noise_sigma: float = 4.0
    jpeg_quality: int = 92
    water_grey: float = 55.0  # the mean brightness of the water (the texture varies it by about +-10)
    land_grey: float = 170.0  # ... of the land (+-18)
    supersample: int = 3
    bearing_step_deg: float = 0.004
    land_height_m: float = 35.0  # skyline above the water line (plus buildings up to +25 m)
    pier_width_m: float = 2.0
    pier_height_m: float = 1.5
    refraction_k: float = 0.0
    n_ships: int = 5
    # the chart read around the ship (m); None: as far as the skyline can show over the sea horizon,
    # horizon(camera) + horizon(land_height_m + BUILDINGS_MAX_M) (a 6 km cut-off left the land 6-12 km off
    # out of the image while the chart side sees it to the camera's horizon)
    range_m: float | None = None


@dataclass(frozen=True)
class SimulatedPanorama:
    """A rendered panorama: where it is, the true and the reported pose."""

    image: str
    mask: str | None
    chart: str
    truth: ShipState
    reported: ShipState
    shore_height_m: float
    camera: MirrorCamera
    seed: int

    def _state(self, st: ShipState) -> dict:
        # the camera height both ways: ShipState's height_m is ellipsoidal (locate's and panorama's --height),
        # simulate-panorama's --height is above the water line; a bare "height_m" read as either
        d = st.as_dict()
        h = d.pop("height_m")
        return {**d, "ellipsoidal_height_m": h, "height_above_water_m": h - self.shore_height_m}

    def as_dict(self) -> dict:
        """The ``OUT.truth.json`` content (paths absolute, as the simulation was given them resolved)."""
        return {"image": self.image, "mask": self.mask, "chart": self.chart, "truth": self._state(self.truth),
                "reported": self._state(self.reported), "shore_height_m": self.shore_height_m,
                "camera": asdict(self.camera), "seed": self.seed}


def _interp_periodic(table: np.ndarray, step_rad: float, bearing: np.ndarray) -> np.ndarray:
    """Linear interpolation of a periodic per-bearing table; the nearer bin where either is inf."""
    n = len(table)
    x = np.mod(bearing, 2 * np.pi) / step_rad
    i0 = np.floor(x).astype(np.int64) % n
    i1 = (i0 + 1) % n
    f = x - np.floor(x)
    a, b = table[i0], table[i1]
    with np.errstate(invalid="ignore"):
        lin = a + (b - a) * f
        both = np.isfinite(a) & np.isfinite(b) & (np.abs(a - b) < 0.02 * np.minimum(a, b) + 1.0)
    near = np.where(f < 0.5, a, b)
    return np.where(both, lin, near)


class _World:
    """The scene around the true camera position, in its local frame."""

    def __init__(self, chart: str, truth: ShipState, shore_h: float, p: PanoRenderParams):
        self.frame = LocalFrame(truth.lat_deg, truth.lon_deg, truth.height_m)
        h_c = truth.height_m - shore_h
        far = p.range_m
        if far is None:
            far = (horizon_distance_m(max(h_c, 0.0), truth.lat_deg, p.refraction_k)
                   + horizon_distance_m(p.land_height_m + BUILDINGS_MAX_M, truth.lat_deg, p.refraction_k))
        bbox = bbox_around(self.frame, far)
        land = [polygon_to_local(q, self.frame, shore_h) for q in read_land(chart, bbox=bbox)]
        structs = read_structures(chart, bbox=bbox)
        poly_structs = [shapely.Polygon(f.geometry) for f in structs if f.from_polygon]
        land += [polygon_to_local(q, self.frame, shore_h) for q in poly_structs if q.is_valid and q.area > 0]
        piers: list[shapely.Polygon] = []
        for f in structs:
            if f.from_polygon:
                continue
            ll = np.asarray(f.geometry.coords)[:, :2]
            xy = self.frame.enu_from_geodetic(ll[:, 1], ll[:, 0], shore_h)[:, :2]
            g = shapely.LineString(xy).buffer(p.pier_width_m / 2.0, cap_style="flat")
            piers.extend(q for q in shapely.get_parts(g) if q.area > 0)
        self.land = Occluders(land)
        self.piers = Occluders(piers)
        self.h_c = truth.height_m - shore_h
        self.radius = earth_radius_m(truth.lat_deg)
        step = math.radians(p.bearing_step_deg)
        b = np.arange(int(round(2 * np.pi / step))) * step
        self.step = step
        self.d_land = self.land.first_hit_m(b)
        self.d_pier = self.piers.first_hit_m(b)
        # the skyline: buildings of random heights in 0.3 deg bins
        rng = np.random.default_rng(int(abs(truth.lat_deg * 1e6 + truth.lon_deg * 1e5)) % 2**32)
        self.sky_bins = p.land_height_m + rng.uniform(0, BUILDINGS_MAX_M, 1200) * (rng.random(1200) < 0.6)


def _classes(world: _World, d_enu: np.ndarray, p: PanoRenderParams):
    """Per ray (N, 3 ENU): class 0 sky, 1 water, 2 land, 3 pier; and the distance of what it hits."""
    dx, dy, dz = d_enu[:, 0], d_enu[:, 1], d_enu[:, 2]
    hor = np.hypot(dx, dy)
    bearing = np.arctan2(dx, dy)
    t = dz / np.maximum(hor, 1e-12)  # tan(elevation)
    curv = (1.0 - p.refraction_k) / world.radius
    disc = t * t - 2.0 * curv * world.h_c
    with np.errstate(invalid="ignore", divide="ignore"):
        d_w = np.where((t < 0) & (disc >= 0), 2.0 * world.h_c / (-t + np.sqrt(np.maximum(disc, 0.0))), np.inf)
    d_l = _interp_periodic(world.d_land, world.step, bearing)
    d_p = _interp_periodic(world.d_pier, world.step, bearing)
    cls = np.where(np.isfinite(d_w), 1, 0).astype(np.uint8)
    dist = d_w.copy()

    def wall_top(d, height):
        return d * t <= -world.h_c - 0.5 * curv * d * d + height

    nb = len(world.sky_bins)
    bins = world.sky_bins[(np.mod(bearing, 2 * np.pi) / (2 * np.pi) * nb).astype(int) % nb]
    land = np.isfinite(d_l) & (d_l < d_w) & wall_top(d_l, bins)
    cls[land] = 2
    dist[land] = d_l[land]
    pier = np.isfinite(d_p) & (d_p < np.minimum(d_w, np.where(land, d_l, np.inf))) & wall_top(d_p, p.pier_height_m)
    cls[pier] = 3
    dist[pier] = d_p[pier]
    return cls, dist, bearing, t


def _texture(shape, scale_px: int, rng: np.random.Generator) -> np.ndarray:
    small = rng.standard_normal((max(2, shape[0] // scale_px), max(2, shape[1] // scale_px))).astype(np.float32)
    return cv2.resize(small, (shape[1], shape[0]), interpolation=cv2.INTER_CUBIC)


def render_panorama_image(chart: str | Path, truth: ShipState, camera: MirrorCamera, shore_height_m: float,
                          params: PanoRenderParams = PanoRenderParams(), seed: int = 0,
                          noise_free: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """The panorama (H, W, 3) uint8 BGR of a chart seen from ``truth``, and the mount mask (H, W) bool.

    ``noise_free``: no clutter, noise or texture (for measuring the renderer itself).
    """
    p = params
    rng = np.random.default_rng(seed)
    world = _World(str(chart), truth, shore_height_m, p)
    h, w = camera.height_px, camera.width_px
    ring = camera.ring_mask()
    vv, uu = np.nonzero(ring)
    rot = truth.rotation()  # camera_from_local
    # one ray per pixel, then s x s rays where a neighbour's class differs (the edges)
    d_enu = camera.ray(uu.astype(float), vv.astype(float)) @ rot  # rows of rot are the camera axes in ENU
    cls, _, _, _ = _classes(world, d_enu, p)
    cls_img = np.full((h, w), 255, np.uint8)
    cls_img[vv, uu] = cls
    k = np.ones((3, 3), np.uint8)
    edge = (cv2.dilate(cls_img, k) != cv2.erode(cls_img, k))[vv, uu]
    acc = np.zeros((len(uu), 4), np.float32)  # share of each class per pixel
    acc[np.arange(len(uu)), cls] = 1.0
    s = p.supersample
    if s > 1 and edge.any():
        ie = np.flatnonzero(edge)
        acc[ie] = 0.0
        offs = (np.arange(s) + 0.5) / s - 0.5
        for oy in offs:
            for ox in offs:
                de = camera.ray(uu[ie] + ox, vv[ie] + oy) @ rot
                c, _, _, _ = _classes(world, de, p)
                acc[ie, c] += 1.0 / (s * s)
    # base brightness of each class (texture varies it across the image)
    if noise_free:
        levels = np.array([225.0, 60.0, 175.0, 200.0], np.float32)
        val = acc @ levels
    else:
        tex = _texture((h, w), 24, rng)[vv, uu]
        fine = _texture((h, w), 3, rng)[vv, uu]
        u0, v0 = camera.centre_px
        r = np.hypot(uu - u0, vv - v0) / camera.usable_rim_px
        sky = 215.0 + 20.0 * (1.0 - r) + 3.0 * tex
        water = p.water_grey + 10.0 * tex + 6.0 * fine
        land = p.land_grey + 18.0 * tex + 10.0 * fine
        pier = 200.0 + 5.0 * fine
        val = acc[:, 0] * sky + acc[:, 1] * water + acc[:, 2] * land + acc[:, 3] * pier
    img = np.zeros((h, w), np.float32)
    img[vv, uu] = val
    mask = np.zeros((h, w), bool)
    if not noise_free:
        if p.clutter:
            _ships(img, world, truth, camera, rng, p)
            _glint(img, acc[:, 1], uu, vv, camera, truth, rng)
        if p.mount:
            mask = _mount(img, camera, rng)
        img += rng.normal(0.0, p.noise_sigma, img.shape).astype(np.float32)
    img[~ring & ~mask] = 0.0
    out = np.clip(img, 0, 255).astype(np.uint8)
    colour = cv2.merge([out, np.clip(out * 0.97, 0, 255).astype(np.uint8),
                        np.clip(out * 0.92, 0, 255).astype(np.uint8)])
    return colour, mask


def _ships(img: np.ndarray, world: _World, truth: ShipState, camera: MirrorCamera, rng, p: PanoRenderParams):
    """Other ships: boxes (hull and superstructure) on the water, drawn in the image."""
    rot = truth.rotation()[None]
    placed = 0
    for _ in range(60):
        if placed >= p.n_ships:
            break
        d = rng.uniform(120.0, 2500.0)
        b = rng.uniform(0, 2 * np.pi)
        c = np.array([d * math.sin(b), d * math.cos(b)])
        length, beam = rng.uniform(15, 70), rng.uniform(5, 14)
        if world.land.contains(c[None])[0] or world.land.hidden(c[None], 1.0)[0]:
            continue
        hdg = rng.uniform(0, np.pi)
        ax = np.array([math.sin(hdg), math.cos(hdg)])
        sd = np.array([ax[1], -ax[0]])
        z0 = -world.h_c - d * d / (2 * world.radius)
        for height, frac, grey in ((rng.uniform(3, 6), 1.0, rng.uniform(20, 45)),
                                   (rng.uniform(8, 16), 0.35, rng.uniform(200, 245))):
            corners = []
            for i in (-1, 1):
                for j in (-1, 1):
                    xy = c + i * ax * length * frac / 2 + j * sd * beam / 2
                    for z in (z0, z0 + height):
                        corners.append([xy[0], xy[1], z])
            u, v = camera.project(np.array(corners), rot)
            pts = np.column_stack([u[0], v[0]])
            if not np.isfinite(pts).all():
                break
            hull = cv2.convexHull(np.round(pts * 16).astype(np.int32))
            cv2.fillConvexPoly(img, hull, float(grey), cv2.LINE_AA, 4)
        placed += 1


def _glint(img: np.ndarray, water_share: np.ndarray, uu, vv, camera: MirrorCamera, truth: ShipState, rng):
    """Sun glint: bright speckles on the water about a random sun azimuth."""
    sun = rng.uniform(0, 2 * np.pi)
    u0, v0 = camera.centre_px
    az = np.arctan2(uu - u0, -(vv - v0))  # image azimuth (bow up)
    rel = np.angle(np.exp(1j * (az - (sun - math.radians(truth.heading_deg)))))
    on = (water_share > 0.99) & (np.abs(rel) < math.radians(12)) & (rng.random(len(uu)) < 0.04)
    img[vv[on], uu[on]] = np.minimum(255.0, img[vv[on], uu[on]] + rng.uniform(80, 180, on.sum()))


def _mount(img: np.ndarray, camera: MirrorCamera, rng) -> np.ndarray:
    """The camera's reflection, three struts and the deck at the stern; returns their mask."""
    h, w = img.shape
    m = np.zeros((h, w), np.uint8)
    u0, v0 = camera.centre_px
    c = (int(round(u0)), int(round(v0)))
    rim = camera.usable_rim_px
    cv2.circle(m, c, int(max(camera.inner_px, 0.08 * rim)), 255, -1)
    for a in np.radians([60.0, 180.0, 300.0]) + rng.uniform(-0.1, 0.1):
        end = (int(round(u0 + rim * math.sin(a))), int(round(v0 - rim * math.cos(a))))
        cv2.line(m, c, end, 255, 7)
    cv2.ellipse(m, c, (int(rim), int(rim)), 90.0, -28.0, 28.0, 255, int(0.08 * rim))  # the deck at the stern
    mask = m > 0
    img[mask] = 35.0 + 10.0 * rng.random(int(mask.sum()))
    return mask


def simulate_panorama(out: str | Path, chart: str | Path, truth: ShipState, shore_height_m: float,
                      camera: MirrorCamera = DEMO_CAMERA, heading_error_deg: float = 0.0,
                      position_error_m: tuple[float, float] = (0.0, 0.0),
                      params: PanoRenderParams = PanoRenderParams(), seed: int = 0,
                      chart_name: str | Path | None = None) -> SimulatedPanorama:
    """Render and write ``OUT`` (JPEG), ``OUT.mask.png`` (the mount) and ``OUT.truth.json``.

    ``reported`` = the truth with the heading error and the (east, north) position error
    added: what a gyro compass and a GNSS would have given. The truth file's paths are
    absolute; its chart is ``chart_name`` when given (where the caller puts the chart read
    from ``chart``), else ``chart``. The files are written after the rendering, and the ones
    written are removed when a later one cannot be (no partial set left behind).
    """
    from ..errors import InputError

    if seed < 0:
        raise InputError(f"--seed must be 0 or more, not {seed}")
    if not all(math.isfinite(x) for x in (heading_error_deg, *position_error_m)):
        raise InputError("the heading and position errors must be finite numbers")
    out = Path(out)
    img, mask = render_panorama_image(chart, truth, camera, shore_height_m, params, seed)
    ok, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, params.jpeg_quality])
    if not ok:
        raise RuntimeError("JPEG encoding failed")
    mask_path = out.with_name(out.stem + ".mask.png") if mask.any() else None
    frame = LocalFrame(truth.lat_deg, truth.lon_deg, truth.height_m)
    lat, lon, _ = frame.geodetic_from_enu(np.array([[position_error_m[0], position_error_m[1], 0.0]]))
    reported = replace(truth, lat_deg=float(lat[0]), lon_deg=float(lon[0]),
                       heading_deg=float((truth.heading_deg + heading_error_deg) % 360.0))
    sim = SimulatedPanorama(os.path.abspath(out), os.path.abspath(mask_path) if mask_path else None,
                            os.path.abspath(chart_name if chart_name is not None else chart), truth, reported,
                            shore_height_m, camera, seed)
    files: list[tuple[Path, bytes]] = [(out, buf.tobytes())]
    if mask_path is not None:
        files.append((mask_path, cv2.imencode(".png", mask.astype(np.uint8) * 255)[1].tobytes()))
    files.append((out.with_name(out.stem + ".truth.json"), (json.dumps(sim.as_dict(), indent=2) + "\n").encode()))
    write_all(files)
    return sim


def write_all(files: list[tuple[Path, bytes]]) -> None:
    """Write each (path, data) atomically; when one fails, remove those this call wrote and raise."""
    done: list[Path] = []
    try:
        for path, data in files:
            atomic_write_bytes(path, data)
            done.append(path)
    except BaseException:
        for path in done:
            with contextlib.suppress(OSError):
                path.unlink()
        raise


def pick_ship_views(chart: str | Path, n: int, seed: int = 0, distance_m=(150.0, 3000.0),
                    height_m=(10.0, 25.0), min_visible_deg: float = 20.0) -> list[ShipState]:
    """Ship positions on the water ``distance_m`` off the nearest land, inside the chart's coverage,
    with at least ``min_visible_deg`` of bearings that see land; random heading and camera height."""
    from ..sources.chart import chart_bounds, read_coverage

    rng = np.random.default_rng(seed)
    chart = str(chart)
    bounds = chart_bounds(chart)
    cover = read_coverage(chart)
    cover = cover if cover is not None else shapely.box(*bounds)
    land = shapely.union_all(read_land(chart))
    shapely.prepare(land)
    lat_c = 0.5 * (bounds[1] + bounds[3])
    m_per_deg_lat = 111_320.0
    m_per_deg_lon = 111_320.0 * math.cos(math.radians(lat_c))
    out: list[ShipState] = []
    for _ in range(5000):
        if len(out) >= n:
            break
        lon = rng.uniform(bounds[0], bounds[2])
        lat = rng.uniform(bounds[1], bounds[3])
        pt = shapely.Point(lon, lat)
        if not cover.contains(pt) or land.contains(pt):
            continue
        # distance to land in metres (a local equirectangular scale)
        near = nearest_points(pt, land)[1] if not land.is_empty else None
        if near is None:
            continue
        d = math.hypot((near.x - lon) * m_per_deg_lon, (near.y - lat) * m_per_deg_lat)
        if not (distance_m[0] <= d <= distance_m[1]):
            continue
        # keep the view's coverage edge away: the camera sees ~3 km of coast at most
        edge = cover.boundary.distance(pt)
        if edge * m_per_deg_lat < 800.0:
            continue
        state = ShipState(lat, lon, float(rng.uniform(*height_m)), float(rng.uniform(0, 360)))
        frame = LocalFrame(lat, lon, 0.0)
        polys = [polygon_to_local(q, frame, 0.0) for q in read_land(chart, bbox=bbox_around(frame, 3000.0))]
        occ = Occluders(polys)
        hits = occ.first_hit_m(np.radians(np.arange(0, 360, 1.0)))
        hz = horizon_distance_m(state.height_m, lat)
        if np.count_nonzero(hits < min(3000.0, hz)) < min_visible_deg:
            continue
        out.append(state)
    return out


DEMO_ORIGIN = (54.53, 18.56)
"""The demo bay's origin (off Gdynia, the seed's port): the ship's position."""

_DEMO_LAND_XY = (
    [(-3000, -3000), (-900, -3000), (-700, -1800), (-1000, -900), (-800, -300), (-1100, 300), (-850, 1000),
     (-950, 1800), (-600, 2400), (-3000, 3000)],
    [(200, 2800), (300, 1200), (420, 1150), (520, 1250), (450, 2800)],
    [(1400, -200), (1900, -500), (2300, 0), (2100, 600), (1600, 500)],
    [(-600, -3000), (-500, -1600), (200, -1300), (900, -1700), (1500, -1500), (3000, -2200), (3000, -3000)],
)


def write_demo_chart(path: str | Path, origin: tuple[float, float] = DEMO_ORIGIN) -> tuple[Path, tuple[float, float]]:
    """Write the demo bay (a wiggly mainland, a mole, an island, a south shore) as GeoJSON land
    polygons about ``origin``; returns (path, origin)."""
    frame = LocalFrame(origin[0], origin[1], 0.0)
    feats = []
    for ring in _DEMO_LAND_XY:
        xy = np.asarray(ring + [ring[0]], dtype=float)
        lat, lon, _ = frame.geodetic_from_enu(np.column_stack([xy, np.zeros(len(xy))]))
        feats.append({"type": "Feature", "properties": {"name": "land"},
                      "geometry": {"type": "Polygon", "coordinates": [np.column_stack([lon, lat]).tolist()]}})
    path = Path(path)
    atomic_write_text(path, json.dumps({"type": "FeatureCollection", "features": feats}))
    return path, origin


@dataclass(frozen=True)
class ShipDemoCase:
    """The ``demo --ship`` case: the demo bay, the true state, the errors of the reported one and what is solved.

    The demo solves the heading: the ship's GNSS gives the position to ``position_error_m``
    (a few metres), the compass is off by ``heading_error_deg``. With shores on every side of
    the bay (a mainland to the west, a mole to the north, an island to the east, a south
    shore) the heading is determined: its cost valley is narrow and no other heading fits.
    Solving the position as well is not: in this bay a few metres of position trade
    against a tenth of a degree of heading (``locate`` says ``degenerate``).
    """

    chart: Path
    truth: ShipState
    heading_error_deg: float
    position_error_m: tuple[float, float]
    solve: str = "heading"


def ship_demo_case(path: str | Path, rng: np.random.Generator) -> ShipDemoCase:
    """The demo bay written to ``path`` and a true ship state in it (random heading, camera 12-20 m
    up), a compass error of up to +-5 deg and a GNSS error of up to +-3 m east and north."""
    chart, origin = write_demo_chart(path)
    truth = ShipState(origin[0], origin[1], float(rng.uniform(12, 20)), float(rng.uniform(0, 360)))
    herr = float(rng.uniform(-5, 5))
    perr = (float(rng.uniform(-3, 3)), float(rng.uniform(-3, 3)))
    return ShipDemoCase(chart, truth, herr, perr)
