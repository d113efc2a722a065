"""The ENC as a ship's panoramic mirror camera sees it ("dynamic hyperboloidal mapping",
seed ``001_b7e01fb8f44be958.txt``, its Fig. 5b), and the plain Mercator view (Fig. 5a).

What the camera can see (docs/background/design-notes.md section 7):

* Chart lines (COALNE + SLCONS by default, see :mod:`shoreviz.sources.chart`) are put at the
  shore height on the WGS84 ellipsoid and expressed in the geodetic ENU frame of the
  camera (:class:`shoreviz.geo.frames.LocalFrame`): Earth curvature is in (a point d metres
  away lies d^2 / 2R below the local level). Optional refraction k lifts it by
  k d^2 / 2R.
* Points beyond the geometric horizon ``sqrt(2 R h / (1 - k))`` (h = camera height above
  the water line) are hidden.
* Along each bearing only what is first over water is visible: a point is hidden when
  the line of sight from the camera to it (in the horizontal plane, stopped
  ``occlusion_tolerance_m`` short of it) crosses the border of a land polygon (LNDARE)
  or of a polygon shore construction. The far shore of a bay is seen, a coast behind a
  peninsula is not. Line-charted piers do not hide anything (they are low and thin).
* A mask of the ship's own structure (a PNG, non-zero = ship) hides what lies behind it.

This module is library code: no UI, no rerun; images are numpy arrays (BGR).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
import shapely

from ..cameras.mirror import MirrorCamera
from ..errors import ChartError, InputError, PhotoError
from ..geo.frames import WGS84_A_M, WGS84_E2, LocalFrame
from ..geo.projection import ShorePoints
from ..sources.chart import (
    S57_OPEN_OPTIONS,
    chart_bounds,
    is_s57,
    read_land,
    read_shoreline,
    read_structures,
)
from .params import PanoramaParams
from .state import ShipState

__all__ = [
    "MARK_PREFIXES", "ChartLine", "ChartScene", "Mark", "Occluders", "Panorama", "PanoramaParams",
    "chart_scene", "earth_radius_m", "horizon_distance_m", "masked_at", "panorama", "read_mask", "visible_runs",
]

MARK_PREFIXES = ("LIGHTS", "BCN", "BOY")
"""S-57 point layers drawn as navigation marks: LIGHTS and every BCNxxx / BOYxxx class."""


def earth_radius_m(lat_deg: float) -> float:
    """Gaussian mean radius of curvature sqrt(M N) of WGS84 at a latitude."""
    s2 = math.sin(math.radians(lat_deg)) ** 2
    n = WGS84_A_M / math.sqrt(1.0 - WGS84_E2 * s2)
    m = WGS84_A_M * (1.0 - WGS84_E2) / (1.0 - WGS84_E2 * s2) ** 1.5
    return math.sqrt(m * n)


def horizon_distance_m(height_above_water_m: float, lat_deg: float, refraction_k: float = 0.0) -> float:
    """Distance of the geometric (k = 0) or refracted horizon: sqrt(2 R h / (1 - k))."""
    if height_above_water_m <= 0:
        return 0.0
    return math.sqrt(2.0 * earth_radius_m(lat_deg) * height_above_water_m / (1.0 - refraction_k))


# --------------------------------------------------------------------------- occlusion
class Occluders:
    """Borders of the land polygons in the local horizontal plane, for lines of sight.

    The border segments are indexed by bearing (from the camera at the origin, in bins of
    ``bin_deg``): a line of sight meets only the segments of its bin, and the meeting point
    of each is computed exactly. ``hidden(p)`` asks whether the sight line from the camera to
    each point, stopped ``tol`` short of it, crosses a border; ``first_hit_m`` gives the
    distance of the first border along bearings (the renderer's "where the land starts").
    """

    def __init__(self, polygons_xy: list[shapely.Polygon], bin_deg: float = 0.02):
        self.polygons = [p for p in polygons_xy if p is not None and not p.is_empty and p.area > 0]
        segs = []
        for p in self.polygons:
            for ring in (p.exterior, *p.interiors):
                c = np.asarray(ring.coords)[:, :2]
                if len(c) >= 2:
                    segs.append(np.stack([c[:-1], c[1:]], axis=1))
        self.segments = np.concatenate(segs) if segs else np.zeros((0, 2, 2))
        self.union = shapely.union_all(self.polygons) if self.polygons else shapely.Polygon()
        shapely.prepare(self.union)
        self._n_bins = round(360.0 / bin_deg)
        self._index(self.segments)

    def _index(self, s: np.ndarray) -> None:
        nb = self._n_bins
        w = 2 * np.pi / nb
        if len(s) == 0:
            self._offsets = np.zeros(nb + 1, np.int64)
            self._order = np.zeros(0, np.int64)
            return
        b1 = np.arctan2(s[:, 0, 0], s[:, 0, 1])
        b2 = np.arctan2(s[:, 1, 0], s[:, 1, 1])
        db = np.arctan2(np.sin(b2 - b1), np.cos(b2 - b1))
        lo = np.minimum(b1, b1 + db)
        hi = np.maximum(b1, b1 + db)
        first = np.floor(lo / w).astype(np.int64)
        count = np.floor(hi / w).astype(np.int64) - first + 1
        seg = np.repeat(np.arange(len(s)), count)
        bins = (np.repeat(first, count) + np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)) % nb
        order = np.argsort(bins, kind="stable")
        self._order = seg[order]
        self._offsets = np.concatenate([[0], np.cumsum(np.bincount(bins, minlength=nb))])

    def _hits(self, bearing: np.ndarray, chunk: int = 2_000_000) -> tuple[np.ndarray, np.ndarray]:
        """(ray index, distance) of every crossing of the rays (bearings) with a border segment."""
        nb = self._n_bins
        b = np.floor(np.mod(bearing, 2 * np.pi) / (2 * np.pi / nb)).astype(np.int64) % nb
        start, stop = self._offsets[b], self._offsets[b + 1]
        count = stop - start
        rays, dists = [], []
        # process rays in groups whose candidate lists fit in ``chunk`` pairs
        cum = np.cumsum(count)
        edges: list[int] = (np.searchsorted(cum, np.arange(chunk, cum[-1] + chunk, chunk)).tolist()
                            if len(cum) and cum[-1] else [])
        lo = 0
        for hi in [*edges, len(b)]:
            hi = min(int(hi) + 1, len(b))
            if hi <= lo:
                continue
            c = count[lo:hi]
            ray = np.repeat(np.arange(lo, hi), c)
            k = np.repeat(start[lo:hi], c) + np.arange(c.sum()) - np.repeat(np.cumsum(c) - c, c)
            s = self.segments[self._order[k]]
            r = np.stack([np.sin(bearing[ray]), np.cos(bearing[ray])], -1)
            p, e = s[:, 0], s[:, 1] - s[:, 0]
            den = r[:, 0] * e[:, 1] - r[:, 1] * e[:, 0]
            with np.errstate(divide="ignore", invalid="ignore"):
                t = (p[:, 0] * e[:, 1] - p[:, 1] * e[:, 0]) / den
                u = (p[:, 0] * r[:, 1] - p[:, 1] * r[:, 0]) / den
            ok = (np.abs(den) > 1e-12) & (u >= 0.0) & (u <= 1.0) & (t > 0.0)
            rays.append(ray[ok])
            dists.append(t[ok])
            lo = hi
        if not rays:
            return np.zeros(0, np.int64), np.zeros(0)
        return np.concatenate(rays), np.concatenate(dists)

    def contains(self, xy) -> np.ndarray:
        """True where points (N, 2) lie on land."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        if self.union.is_empty:
            return np.zeros(len(xy), bool)
        return shapely.contains_xy(self.union, xy[:, 0], xy[:, 1])

    def hidden(self, xy: np.ndarray, tol_m: float = 1.0) -> np.ndarray:
        """(N,) bool: the line of sight from the camera (the origin) to each point crosses land first."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        out = np.zeros(len(xy), bool)
        if len(self.segments) == 0 or len(xy) == 0:
            return out
        dist = np.hypot(xy[:, 0], xy[:, 1])
        ray, t = self._hits(np.arctan2(xy[:, 0], xy[:, 1]))
        out[ray[t < dist[ray] - tol_m]] = True
        return out

    def first_hit_m(self, bearings_rad: np.ndarray) -> np.ndarray:
        """Distance (m) to the first land border along each bearing (clockwise from north); inf if none."""
        b = np.asarray(bearings_rad, dtype=float).reshape(-1)
        out = np.full(len(b), np.inf)
        if len(self.segments) == 0:
            return out
        ray, t = self._hits(b)
        np.minimum.at(out, ray, t)
        return out


# --------------------------------------------------------------------------- the scene
@dataclass(frozen=True, eq=False)
class ChartLine:
    """One chart line, densified: lon/lat and local coordinates of its points, and which are visible."""

    feature: str
    lonlat: np.ndarray  # (M, 2)
    enu_m: np.ndarray  # (M, 3) local, with curvature (and refraction) in
    visible: np.ndarray  # (M,) bool: within the horizon and first over water
    beyond_horizon: np.ndarray  # (M,) bool
    uncertainty_m: float = 0.0  # where the image edge may lie off the line: a pier's half width


@dataclass(frozen=True, eq=False)
class Mark:
    """A navigation mark (point object): S-57 class, name, position."""

    feature: str
    name: str | None
    lonlat: tuple[float, float]
    enu_m: np.ndarray  # (3,)
    visible: bool


@dataclass(frozen=True, eq=False)
class ChartScene:
    """The chart around one camera position: lines with their visibility, land, marks."""

    chart: str
    state: ShipState
    frame: LocalFrame
    shore_height_m: float
    horizon_m: float
    range_m: float
    lines: tuple[ChartLine, ...]
    occluders: Occluders
    land_lonlat: tuple[shapely.Polygon, ...]
    marks: tuple[Mark, ...] = ()
    params: PanoramaParams = field(default_factory=PanoramaParams)

    def points(self) -> ShorePoints:
        """The visible chart points (local metres) with their line index, for the matcher."""
        pts = [ln.enu_m[ln.visible] for ln in self.lines]
        ids = [np.full(int(ln.visible.sum()), i, np.int32) for i, ln in enumerate(self.lines)]
        if not pts:
            return ShorePoints(np.zeros((0, 3)), np.zeros(0, np.int32), 1.0, np.zeros(0))
        enu = np.vstack(pts)
        unc = np.concatenate([np.full(int(ln.visible.sum()), ln.uncertainty_m) for ln in self.lines])
        return ShorePoints(enu, np.concatenate(ids), 1.0, unc)

    @property
    def n_visible(self) -> int:
        """Number of visible chart points."""
        return int(sum(int(ln.visible.sum()) for ln in self.lines))


def bbox_around(frame: LocalFrame, radius_m: float) -> tuple[float, float, float, float]:
    corners = np.array([[-radius_m, -radius_m, 0.0], [radius_m, -radius_m, 0.0],
                        [radius_m, radius_m, 0.0], [-radius_m, radius_m, 0.0]])
    lat, lon, _ = frame.geodetic_from_enu(corners)
    return float(lon.min()), float(lat.min()), float(lon.max()), float(lat.max())


def polygon_to_local(polygon: shapely.Polygon, frame: LocalFrame, h: float) -> shapely.Polygon:
    def ring(r):
        c = np.asarray(r.coords)[:, :2]
        return frame.enu_from_geodetic(c[:, 1], c[:, 0], h)[:, :2]

    return shapely.Polygon(ring(polygon.exterior), [ring(i) for i in polygon.interiors])


def _refract(enu: np.ndarray, k: float, radius_m: float) -> np.ndarray:
    if k == 0.0:
        return enu
    out = enu.copy()
    out[:, 2] += k * (enu[:, 0] ** 2 + enu[:, 1] ** 2) / (2.0 * radius_m)
    return out


def _densify_line(lonlat: np.ndarray, frame: LocalFrame, h: float, rad_per_px: float, spacing_px: float,
                  min_step_m: float = 0.2) -> tuple[np.ndarray, np.ndarray]:
    """Points along a lon/lat polyline about ``spacing_px`` apart in the image (the step of each
    segment scales with its nearest distance to the camera); chart vertices kept."""
    enu = frame.enu_from_geodetic(lonlat[:, 1], lonlat[:, 0], h)
    p, q = enu[:-1, :2], enu[1:, :2]
    e = q - p
    length = np.hypot(e[:, 0], e[:, 1])
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.clip(-(p * e).sum(1) / np.maximum(length**2, 1e-12), 0.0, 1.0)
    near = np.hypot(*(p + e * t[:, None]).T)
    step = np.maximum(min_step_m, near * rad_per_px * spacing_px)
    n = np.maximum(1, np.ceil(length / step).astype(int))
    seg = np.repeat(np.arange(len(n)), n)
    tt = (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)) / np.repeat(n, n)
    ll = lonlat[seg] + (lonlat[seg + 1] - lonlat[seg]) * tt[:, None]
    ll = np.vstack([ll, lonlat[-1:]])
    return ll, frame.enu_from_geodetic(ll[:, 1], ll[:, 0], h)


def _read_marks(chart: str, bbox, frame: LocalFrame, h: float) -> list[tuple[str, str | None, float, float, float]]:
    """(class, name, lon, lat, height above the water line) of the navigation marks in the bbox."""
    if not is_s57(chart):
        return []
    import pyogrio  # the marks are read from the cell itself (not kept in the parsed-chart cache)
    import pyogrio.raw

    out = []
    for name, _gtype in pyogrio.list_layers(chart):
        name = str(name)
        if not name.startswith(MARK_PREFIXES):
            continue
        try:
            info = pyogrio.read_info(chart, layer=name, **S57_OPEN_OPTIONS)
            fields = {str(f) for f in info["fields"]}
            cols = [c for c in ("OBJNAM", "HEIGHT") if c in fields]
            meta, _f, wkb, values = pyogrio.raw.read(chart, layer=name, columns=cols, bbox=bbox,
                                                     **S57_OPEN_OPTIONS)
        except Exception as exc:
            raise ChartError(f"{chart}: cannot read layer {name} ({' '.join(str(exc).split())})") from exc
        if wkb is None:
            continue
        vals = dict(zip((str(f) for f in meta["fields"]), values, strict=False))
        for i, g in enumerate(shapely.from_wkb(wkb)):
            if g is None or g.is_empty:
                continue
            for pt in shapely.get_parts(g):
                if shapely.get_type_id(pt) != 0:
                    continue
                objnam = vals.get("OBJNAM")
                nm = objnam[i] if objnam is not None and objnam[i] else None
                hv = vals.get("HEIGHT")
                height = float(hv[i]) if hv is not None and hv[i] is not None and np.isfinite(float(hv[i])) else 2.0
                out.append((name, nm, float(pt.x), float(pt.y), height))
    return out


def chart_scene(chart: str | Path, state: ShipState, camera: MirrorCamera,
                params: PanoramaParams = PanoramaParams()) -> ChartScene:
    """Read the chart around the ship and decide which chart points the camera can see.

    Raises :class:`InputError` for a camera not above the water line, a position off
    the chart or on land.
    """
    chart = str(chart)
    shore_h = params.resolved_shore_height_m()
    h_c = state.height_m - shore_h
    if h_c <= 0.5:
        raise InputError(f"camera height {state.height_m:.2f} m is not above the water line ({shore_h:.2f} m)")
    frame = LocalFrame(state.lat_deg, state.lon_deg, state.height_m, params.frame)
    radius = earth_radius_m(state.lat_deg)
    horizon = horizon_distance_m(h_c, state.lat_deg, params.refraction_k)
    rng = min(horizon, params.max_range_m) if params.max_range_m is not None else horizon
    cb = chart_bounds(chart)
    if not (cb[0] <= state.lon_deg <= cb[2] and cb[1] <= state.lat_deg <= cb[3]):
        raise ChartError(f"the ship's position ({state.lat_deg:.6f}, {state.lon_deg:.6f}) lies outside the chart "
                         f"{Path(chart).name} (lon {cb[0]:.4f}..{cb[2]:.4f}, lat {cb[1]:.4f}..{cb[3]:.4f})")
    bbox = bbox_around(frame, rng + params.reach_m + 10.0)
    shoreline = read_shoreline(chart, features=params.features, bbox=bbox)
    land = read_land(chart, bbox=bbox)
    structures = [shapely.Polygon(f.geometry) for f in read_structures(chart, bbox=bbox) if f.from_polygon]
    solid = land + [s for s in structures if s.is_valid and s.area > 0]
    occ_polys = [polygon_to_local(p, frame, shore_h) for p in solid]
    occluders = Occluders(occ_polys)
    if occluders.contains([[0.0, 0.0]])[0]:
        raise InputError(f"{chart}: the ship's position ({state.lat_deg:.6f}, {state.lon_deg:.6f}) is on land")
    rad_per_px = math.radians(camera.r_nom_deg)
    lines = []
    for f in shoreline.features:
        ll = np.asarray(f.geometry.coords)[:, :2]
        if len(ll) < 2:
            continue
        ll, enu = _densify_line(ll, frame, shore_h, rad_per_px, params.spacing_px)
        d = np.hypot(enu[:, 0], enu[:, 1])
        beyond = d > horizon
        vis = (~beyond) & (d <= rng)
        if vis.any():
            vis[vis] = ~occluders.hidden(enu[vis, :2], params.occlusion_tolerance_m)
        # a pier charted as one line shows as two edges, its sides (docs/background/design-notes.md section 4)
        unc = params.pier_half_width_m if (f.feature == "SLCONS" and not f.from_polygon) else 0.0
        lines.append(ChartLine(f.feature, ll, _refract(enu, params.refraction_k, radius), vis, beyond, unc))
    marks = []
    if params.marks:
        for cls, nm, lon, lat, hgt in _read_marks(chart, bbox, frame, shore_h):
            enu = frame.enu_from_geodetic(lat, lon, shore_h + hgt).reshape(3)
            d = float(np.hypot(enu[0], enu[1]))
            far = horizon + horizon_distance_m(hgt, state.lat_deg, params.refraction_k)
            vis = d <= min(far, rng) and not occluders.hidden(enu[None, :2], params.occlusion_tolerance_m)[0]
            marks.append(Mark(cls, nm, (lon, lat), _refract(enu[None], params.refraction_k, radius)[0], bool(vis)))
    return ChartScene(chart, state, frame, shore_h, horizon, rng, tuple(lines), occluders, tuple(land),
                      tuple(marks), params)


# --------------------------------------------------------------------------- the panorama
def check_image_file(path: str | Path, what: str = "image") -> None:
    """PhotoError naming ``path`` when it does not exist, is not a file, or is a JPEG cut short (OpenCV decodes a
    truncated JPEG into grey rows below the cut, and says nothing)."""
    from ..sources.metadata import SOI, SOS, jpeg_segments

    p = Path(path)
    if not p.exists():
        raise PhotoError(f"{p}: no such {what} file")
    if not p.is_file():
        raise PhotoError(f"{p}: the {what} is not a file")
    try:
        data = p.read_bytes()
    except OSError as e:
        raise PhotoError(f"{p}: cannot read the {what} ({e.strerror or e})") from None
    if data.startswith(SOI):
        segments = list(jpeg_segments(data, str(p)))
        sos_end = next((e for m, _, e in segments if m == SOS), None)
        if sos_end is None or data.find(b"\xff\xd9", sos_end) < 0:
            raise PhotoError(f"{p}: truncated JPEG (no end-of-image marker): not a complete {what}")


def read_mask(path: str | Path, camera: MirrorCamera) -> np.ndarray:
    """A ship-structure mask PNG (non-zero = ship) as (H, W) bool, checked against the camera's size."""
    check_image_file(path, "mask")
    img = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    if img is None:
        raise PhotoError(f"{path}: not a readable mask image")
    if img.shape != (camera.height_px, camera.width_px):
        raise PhotoError(f"{path}: mask is {img.shape[1]}x{img.shape[0]} but the panorama is "
                         f"{camera.width_px}x{camera.height_px}")
    return img > 0


@dataclass(frozen=True, eq=False)
class Panorama:
    """The visible chart lines as pixels of the mirror camera at the ship's state."""

    scene: ChartScene
    camera: MirrorCamera
    polylines: tuple[tuple[str, np.ndarray, np.ndarray], ...]  # (feature, lonlat (M, 2), uv (M, 2))
    marks: tuple[tuple[Mark, tuple[float, float]], ...]

    def as_dict(self) -> dict:
        """JSON: ``lines`` (feature, lonlat, uv), ``marks``, ``xi``, ``gamma`` and the set-up."""
        return {
            "chart": self.scene.chart,
            "ship": self.scene.state.as_dict(),
            "shore_height_m": self.scene.shore_height_m,
            "horizon_m": self.scene.horizon_m,
            "refraction_k": self.scene.params.refraction_k,
            "xi": self.camera.xi,
            "gamma": self.camera.gamma_px,
            "camera": self.camera.as_dict(),
            "lines": [{"feature": f, "lonlat": np.round(ll, 9).tolist(), "uv": np.round(uv, 4).tolist()}
                      for f, ll, uv in self.polylines],
            "marks": [{"feature": m.feature, "name": m.name, "lonlat": list(m.lonlat), "uv": [round(u, 4), round(v, 4)]}
                      for m, (u, v) in self.marks],
        }


def visible_runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, stop) index runs where mask is True."""
    if not mask.any():
        return []
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1), strict=True))


def panorama(scene: ChartScene, camera: MirrorCamera, mask: np.ndarray | None = None) -> Panorama:
    """Project the scene's visible lines and marks; split the lines where they are hidden,
    off the usable ring or behind the ship mask."""
    rot = scene.state.rotation()[None]
    polylines = []
    for ln in scene.lines:
        if not ln.visible.any():
            continue
        u, v = camera.project(ln.enu_m, rot)
        u, v = u[0].astype(float), v[0].astype(float)
        ok = ln.visible & camera.in_frame(u, v)
        if mask is not None:
            ok &= ~masked_at(mask, u, v)
        for a, b in visible_runs(ok):
            if b - a >= 2:
                polylines.append((ln.feature, ln.lonlat[a:b], np.column_stack([u[a:b], v[a:b]])))
    marks = []
    for m in scene.marks:
        if not m.visible:
            continue
        u, v = camera.project(m.enu_m[None], rot)
        uu, vv = float(u[0, 0]), float(v[0, 0])
        if camera.in_frame(np.array([uu]), np.array([vv]))[0] and not (
                mask is not None and masked_at(mask, np.array([uu]), np.array([vv]))[0]):
            marks.append((m, (uu, vv)))
    return Panorama(scene, camera, tuple(polylines), tuple(marks))


def masked_at(mask: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Whether the mask (H, W) bool is set at the nearest pixel of each (u, v); NaN reads pixel (0, 0)."""
    h, w = mask.shape
    with np.errstate(invalid="ignore"):
        iu = np.clip(np.nan_to_num(np.rint(u), nan=0).astype(int), 0, w - 1)
        iv = np.clip(np.nan_to_num(np.rint(v), nan=0).astype(int), 0, h - 1)
    return mask[iv, iu]


def structure_in_front_px(scene: ChartScene, camera: MirrorCamera) -> np.ndarray:
    """(N,) for each visible chart point (in :meth:`ChartScene.points` order): how far (px, radially
    in the image, at the camera's nominal radial scale) the first line-charted structure (a pier
    charted as one line, taken ``pier_half_width_m`` either side) in front of it along its bearing
    lies outside it; inf where none is in front.

    Line-charted piers hide nothing (they are low and thin), but seen nearly edge-on near the
    horizon a pier a little in front of a coast stands in the image right below that coast's water
    line: its top and its near side merge with the coast into one band, and the band's edge with
    the water is the pier's, up to this far off the coast's charted line."""
    return structure_in_front(scene, camera)[0]


def structure_in_front(scene: ChartScene, camera: MirrorCamera) -> tuple[np.ndarray, np.ndarray]:
    """(sep_px, distance_m), each (N,) for the visible chart points: :func:`structure_in_front_px`
    and the horizontal distance (m) of that structure's near side along the point's bearing (inf
    where none is in front)."""
    pts = scene.points().enu_m
    out = np.full(len(pts), np.inf)
    dist = np.full(len(pts), np.inf)
    xy_lines = [ln.enu_m[:, :2] for ln in scene.lines if ln.feature == "SLCONS" and ln.uncertainty_m > 0]
    if not len(pts) or not xy_lines:
        return out, dist
    hw = max(scene.params.pier_half_width_m, 0.1)
    polys: list[shapely.Polygon] = []
    for xy in xy_lines:
        if len(xy) >= 2:
            g = shapely.LineString(xy).buffer(hw, cap_style="flat")
            polys.extend(q for q in shapely.get_parts(g) if q.area > 0)
    if not polys:
        return out, dist
    d_pt = np.hypot(pts[:, 0], pts[:, 1])
    d_s = Occluders(polys).first_hit_m(np.arctan2(pts[:, 0], pts[:, 1]))
    front = np.isfinite(d_s) & (d_s < d_pt - 2.0 * hw - scene.params.occlusion_tolerance_m)
    h_c = scene.state.height_m - scene.shore_height_m
    k = scene.params.refraction_k
    curv = (1.0 - k) / earth_radius_m(scene.state.lat_deg)

    def depression_deg(d: np.ndarray) -> np.ndarray:
        return np.degrees(np.arctan2(h_c + 0.5 * curv * d * d, d))

    out[front] = (depression_deg(d_s[front]) - depression_deg(d_pt[front])) / camera.r_nom_deg
    dist[front] = d_s[front]
    return out, dist
