"""``correct``: one photo, one chart, corrected yaw, pitch and roll.

The steps run one way: metadata -> camera -> chart -> frames -> projection -> edges ->
search -> result. Observers (a progress bar, a recorder, a test's list) get each step's
results; this module never imports a UI library.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np
import shapely

from . import __version__
from .camera import Camera, parse_dewarp_data, read_camera_file
from .chart import Shoreline, chart_bounds, read_land, read_shoreline
from .edges import EdgeMap, EdgeParams, prepare_photo
from .errors import ChartError, InputError, MetadataError
from .frames import FRAMES, LocalFrame, camera_from_enu_batch, dji_from_paper, paper_from_dji, wrap_deg
from .metadata import PhotoMetadata, read_metadata
from .projection import ShorePoints, ground_sample_distance_m, lines_to_enu
from .observability import Observability, ObservabilityParams, from_jacobian, observability
from .refine import RefineParams, Refinement, inliers, refine
from .search import Iteration, SearchParams, project_angles, search, sigma_levels_deg
from .shape import ShapeParams, ShapeReport, check_shape
from .structures import STRUCTURE_MODELS, StructureModel, StructureWidth, WidthFit, WidthParams, model_structures
from .trust import Trust, TrustParams, assess_trust, trust_warnings

MIN_POINTS_IN_VIEW = 20


@dataclass(frozen=True)
class Overrides:
    """Values given on the command line; they win over the photo's metadata.

    Angles use the paper's convention (pitch 0 = nadir); see README.
    """

    lat_deg: float | None = None
    lon_deg: float | None = None
    alt_m: float | None = None
    yaw_deg: float | None = None
    pitch_deg: float | None = None
    roll_deg: float | None = None
    camera_file: str | None = None


@dataclass(frozen=True)
class CorrectParams:
    shore_height_m: float | None = None  # ellipsoidal height of the charted shoreline
    geoid_height_m: float | None = None  # or: geoid height ...
    water_level_m: float = 0.0  # ... plus the water level above the geoid
    features: tuple[str, ...] | None = None  # None: the chart's default shoreline
    frame: str = "geodetic"
    search: SearchParams = field(default_factory=SearchParams)
    edges: EdgeParams = field(default_factory=EdgeParams)
    structures: str = "two-sided"  # line-charted piers: "two-sided" or "centre" (see structures.py)
    widths: WidthParams = field(default_factory=WidthParams)  # estimating their widths from the photo
    shape: ShapeParams = field(default_factory=ShapeParams)
    refine: RefineParams = field(default_factory=RefineParams)
    observability: ObservabilityParams = field(default_factory=ObservabilityParams)
    trust: TrustParams = field(default_factory=TrustParams)  # the trust decision (shoreviz/trust.py)
    keep_image: bool = False  # keep the undistorted photo in the result (for display)

    def __post_init__(self):
        if self.frame not in FRAMES:
            raise InputError(f"--frame must be one of {', '.join(FRAMES)}, not {self.frame!r}")
        if self.structures not in STRUCTURE_MODELS:
            raise InputError(f"--structures must be one of {', '.join(STRUCTURE_MODELS)}, not {self.structures!r}")

    def resolved_edges(self) -> EdgeParams:
        """Edge parameters with the method's defaults: the paper undistorts the photo and uses
        exact distances; the robust method projects the chart through the lens instead and
        uses OpenCV's 5x5 distance mask (<= 2% error)."""
        paper = self.search.method == "paper"
        e = self.edges
        return dataclasses.replace(
            e, undistort=paper if e.undistort is None else e.undistort,
            exact_distance=paper if e.exact_distance is None else e.exact_distance)

    def resolved_shore_height_m(self) -> float:
        if self.shore_height_m is not None and self.geoid_height_m is not None:
            raise InputError("give either --shore-height or --geoid-height, not both")
        if self.shore_height_m is not None:
            return float(self.shore_height_m)
        if self.geoid_height_m is not None:
            return float(self.geoid_height_m) + float(self.water_level_m)
        raise InputError(
            "the shoreline's ellipsoidal height is required: give --shore-height M, or "
            "--geoid-height M [--water-level M] (1 m of error scales the projected line by ~1% at 100 m)")


@dataclass(frozen=True)
class Warning_:
    code: str
    message: str

    def as_dict(self) -> dict:
        return {"code": self.code, "message": self.message}


@dataclass(frozen=True)
class Setup:
    """Everything the search needs, resolved from the inputs."""

    photo: str
    chart: str
    metadata: PhotoMetadata
    camera: Camera
    frame: LocalFrame
    initial_deg: tuple[float, float, float]
    shore_height_m: float
    shoreline: Shoreline
    points: ShorePoints  # at the initial (chart or nominal) structure widths
    n_in_view: int
    footprint_lonlat: np.ndarray  # (M, 2) ground polygon at the initial angles
    structure_model: StructureModel
    shape: ShapeReport
    warnings: tuple[Warning_, ...]
    timings_s: dict


@dataclass(frozen=True, eq=False)
class CorrectionResult:
    setup: Setup
    status: str
    iterations: tuple[Iteration, ...]
    corrected_deg: tuple[float, float, float] | None
    warnings: tuple[Warning_, ...]
    timings_s: dict
    edge_map: EdgeMap | None = None
    params: CorrectParams | None = None
    observability: Observability | None = None
    refinement: Refinement | None = None
    points: ShorePoints | None = None  # the chart points of the answer (structure sides at their final widths)
    structures: tuple[StructureWidth, ...] = ()  # final structure widths
    width_history: tuple[tuple[StructureWidth, ...], ...] = ()  # widths after each estimate
    trust: Trust | None = None  # valley widths, the runner-up, the honest std (shoreviz/trust.py)

    @property
    def correction_deg(self) -> tuple[float, float, float] | None:
        if self.corrected_deg is None:
            return None
        return _difference(self.corrected_deg, self.setup.initial_deg)

    @property
    def exit_code(self) -> int:
        if self.status == "ambiguous":
            return 4  # a correction was computed, but a second basin fits almost as well
        return 0 if self.status in ("ok", "degenerate") else 3

    def as_dict(self) -> dict:
        s = self.setup
        out = {
            "photo": s.photo,
            "chart": s.chart,
            "status": self.status,
            "initial": _angles(s.initial_deg),
            "corrected": _angles(self.corrected_deg),
            "correction": _angles(self.correction_deg),
            "corrected_gimbal": _angles(dji_from_paper(*self.corrected_deg) if self.corrected_deg else None),
            "iterations": [it.as_dict() for it in self.iterations],
            "warnings": [w.as_dict() for w in self.warnings],
            "timings_s": {k: round(v, 4) for k, v in self.timings_s.items()},
            "position": {"lat_deg": s.frame.lat_deg, "lon_deg": s.frame.lon_deg, "alt_m": s.frame.h_m},
            "shore_height_m": s.shore_height_m,
            "camera": {"width_px": s.camera.width_px, "height_px": s.camera.height_px,
                       "fx_px": s.camera.fx_px, "fy_px": s.camera.fy_px, "cx_px": s.camera.cx_px,
                       "cy_px": s.camera.cy_px, "r_nom_deg": s.camera.r_nom_deg,
                       "image_is_undistorted": s.camera.image_is_undistorted},
            "shoreline": {"features": list(s.shoreline.requested), "n_lines": len(s.shoreline.features),
                          "n_points": len(s.points), "n_in_view": s.n_in_view,
                          "spacing_m": s.points.spacing_m, "structure_model": self.params.structures
                          if self.params else None},
            "structures": [w.as_dict() for w in self.structures],
            "shape": s.shape.as_dict(),
            "std_deg": self.observability.std_dict() if self.observability else None,
            "observability": self.observability.as_dict() if self.observability else None,
            "refinement": self.refinement.as_dict() if self.refinement else None,
            "trust": self.trust.as_dict() if self.trust else None,
            "method": self.params.search.method if self.params else None,
            "version": __version__,
        }
        return out


def _angles(a):
    if a is None:
        return None
    return {"yaw_deg": float(a[0]), "pitch_deg": float(a[1]), "roll_deg": float(a[2])}


def _difference(a, b):
    return (float(wrap_deg(a[0] - b[0])), float(a[1] - b[1]), float(a[2] - b[2]))


# --------------------------------------------------------------------------- set-up
def resolve_pose(meta: PhotoMetadata, ov: Overrides) -> tuple[tuple[float, float, float],
                                                              tuple[float, float, float], list[Warning_]]:
    """((lat, lon, alt), (yaw, pitch, roll) in the paper's convention, warnings)."""
    name = meta.path
    warnings: list[Warning_] = []

    missing: list[tuple[str, str]] = []

    def need(value, field_name, flag):
        if value is None:
            missing.append((field_name, flag))
            return float("nan")
        return float(value)

    lat = ov.lat_deg if ov.lat_deg is not None else meta.lat_deg
    lon = ov.lon_deg if ov.lon_deg is not None else meta.lon_deg
    alt = ov.alt_m if ov.alt_m is not None else meta.alt_m
    lat = need(lat, "latitude (GpsLatitude)", "--lat")
    lon = need(lon, "longitude (GpsLongtitude)", "--lon")
    alt = need(alt, "altitude (AbsoluteAltitude)", "--alt")
    gy, gp, gr = meta.gimbal_yaw_deg, meta.gimbal_pitch_deg, meta.gimbal_roll_deg
    if None not in (gy, gp, gr):
        yaw, pitch, roll, flipped = paper_from_dji(gy, gp, gr)
        if flipped:
            warnings.append(Warning_("gimbal_flipped", f"gimbal roll {gr:+.2f} deg reported with the yaw turned "
                                     f"half round; normalised to yaw {yaw:.2f}, pitch {pitch:.2f}, roll {roll:.2f}"))
    else:
        yaw = pitch = roll = None
    yaw = ov.yaw_deg if ov.yaw_deg is not None else yaw
    pitch = ov.pitch_deg if ov.pitch_deg is not None else pitch
    roll = ov.roll_deg if ov.roll_deg is not None else roll
    yaw = need(yaw, "yaw (GimbalYawDegree)", "--yaw")
    pitch = need(pitch, "pitch (GimbalPitchDegree)", "--pitch (paper convention: 0 = nadir)")
    roll = need(roll, "roll (GimbalRollDegree)", "--roll")
    if missing:
        raise MetadataError(f"{name}: no {', '.join(m[0] for m in missing)} in the photo's metadata; "
                            f"give {' '.join(m[1] for m in missing)}")
    if not (-90 <= lat <= 90 and -180 <= lon <= 180):
        raise MetadataError(f"{name}: position out of range (lat {lat}, lon {lon})")
    if meta.rtk_flag is not None and meta.rtk_flag != 50 and ov.lat_deg is None:
        warnings.append(Warning_("no_rtk_fix", f"RtkFlag = {meta.rtk_flag} (50 = fixed): the position may be "
                                 "metres off, which no angle correction can absorb"))
    return (lat, lon, alt), (float(wrap_deg(yaw)), pitch, roll), warnings


def resolve_camera(meta: PhotoMetadata, ov: Overrides) -> Camera:
    name = meta.path
    kw: dict = {}
    if meta.dewarp_data:
        kw.update(parse_dewarp_data(meta.dewarp_data, source=f"{name}: DewarpData"))
    elif meta.calibrated_focal_length_px:
        f = meta.calibrated_focal_length_px
        kw.update(fx_px=f, fy_px=f)
        if meta.width_px and meta.calibrated_optical_center_x_px is not None:
            kw["cx_px"] = meta.calibrated_optical_center_x_px - meta.width_px / 2.0
        if meta.height_px and meta.calibrated_optical_center_y_px is not None:
            kw["cy_px"] = meta.calibrated_optical_center_y_px - meta.height_px / 2.0
    if ov.camera_file:
        kw.update(read_camera_file(ov.camera_file))
    if "fx_px" not in kw:
        raise MetadataError(f"{name}: no camera calibration (DewarpData) in the photo's metadata; "
                            "give one with --camera FILE (JSON with fx, fy, cx, cy, k1, k2, p1, p2, k3)")
    kw.setdefault("width_px", meta.width_px)
    kw.setdefault("height_px", meta.height_px)
    if kw["width_px"] is None or kw["height_px"] is None:
        raise MetadataError(f"{name}: image size unknown; give width and height in the --camera file")
    if meta.width_px and (kw["width_px"], kw["height_px"]) != (meta.width_px, meta.height_px):
        raise MetadataError(f"{name}: image is {meta.width_px}x{meta.height_px} but the camera file is for "
                            f"{kw['width_px']}x{kw['height_px']}")
    if meta.dewarp_flag == 1:
        kw["image_is_undistorted"] = True
    return Camera(**kw)


def footprint_enu(camera: Camera, angles_deg, dz_m: float, margin_deg: float = 0.0,
                  max_range_m: float = 2000.0) -> np.ndarray:
    """Ground points (M, 2) where rays through the image border meet the plane z = dz_m.

    With ``margin_deg`` the rays of every pose within +-margin of each angle are taken,
    so the result bounds what the search can bring into view.
    """
    w, h = camera.width_px, camera.height_px
    t = np.linspace(0, 1, 9)
    us = np.concatenate([t * w, np.full(9, w), (1 - t) * w, np.zeros(9)])
    vs = np.concatenate([np.zeros(9), t * h, np.full(9, h), (1 - t) * h])
    x, y = camera.normalized_from_pixel(us, vs, undistort=not camera.image_is_undistorted)
    rays_cam = np.stack([x, -y, np.ones_like(x)], axis=0)  # camera frame (right, up, axis)
    offs = np.array([-1.0, 0.0, 1.0]) * margin_deg if margin_deg > 0 else np.array([0.0])
    grid = np.stack(np.meshgrid(offs, offs, offs, indexing="ij"), -1).reshape(-1, 3) + np.asarray(angles_deg)
    rs = camera_from_enu_batch(*np.radians(grid).T)
    pts = []
    for r in rs:
        d = r.T @ rays_cam  # ENU directions
        dz = d[2]
        s = np.where(dz < -1e-9, dz_m / np.where(dz < -1e-9, dz, -1.0), np.inf)
        horiz = np.hypot(d[0], d[1])
        s = np.minimum(s, max_range_m / np.maximum(horiz, 1e-9))
        pts.append((d[:2] * s).T)
    return np.vstack(pts)


@dataclass(frozen=True, eq=False)
class ChartView:
    """The chart as seen from one camera position at the initial angles."""

    shoreline: Shoreline
    points: ShorePoints
    structure_model: StructureModel
    n_in_view: int
    footprint_enu: np.ndarray  # (M, 2) ground polygon at the initial angles, local metres
    footprint_lonlat: np.ndarray
    shape: ShapeReport


def chart_view(chart: str | Path, frame: LocalFrame, camera: Camera, initial_deg, shore_h: float,
               params: "CorrectParams", source: str = "photo") -> ChartView:
    """Read the shoreline near the footprint, model structures, densify, check the shape."""
    dz = shore_h - frame.h_m
    reach_deg = 2.0 * params.search.sigma_max_deg
    region = footprint_enu(camera, initial_deg, dz, margin_deg=reach_deg)
    lo, hi = region.min(axis=0) - 10.0, region.max(axis=0) + 10.0
    corners = np.array([[lo[0], lo[1], dz], [hi[0], lo[1], dz], [hi[0], hi[1], dz], [lo[0], hi[1], dz]])
    clat, clon, _ = frame.geodetic_from_enu(corners)
    bbox = (float(clon.min()), float(clat.min()), float(clon.max()), float(clat.max()))
    cb = chart_bounds(chart)
    if bbox[2] < cb[0] or bbox[0] > cb[2] or bbox[3] < cb[1] or bbox[1] > cb[3]:
        raise ChartError(f"{source}: the camera position ({frame.lat_deg:.6f}, {frame.lon_deg:.6f}) lies outside "
                         f"the chart {Path(chart).name} (lon {cb[0]:.4f}..{cb[2]:.4f}, lat {cb[1]:.4f}..{cb[3]:.4f})")
    shoreline = read_shoreline(chart, features=params.features, bbox=bbox)
    lines = lines_to_enu(shoreline.lines, frame, shore_h)
    borders = []
    if params.structures != "centre" and shoreline.features:
        rings = [r for poly in read_land(chart, bbox=bbox) for r in (poly.exterior, *poly.interiors)]
        borders = [shapely.LineString(e[:, :2]) for e in lines_to_enu(rings, frame, shore_h)]
    gsd = ground_sample_distance_m(camera, dz)

    def inside(p):
        return (p[:, 0] >= lo[0]) & (p[:, 0] <= hi[0]) & (p[:, 1] >= lo[1]) & (p[:, 1] <= hi[1])

    model = model_structures(shoreline.features, lines, borders, gsd, params.structures, keep=inside)
    points = model.points()
    u, v = project_angles(points.enu_m, *initial_deg, camera.undistorted())
    n_in_view = int(np.count_nonzero((u >= 0) & (u < camera.width_px) & (v >= 0) & (v < camera.height_px)))
    fp = footprint_enu(camera, initial_deg, dz)
    fp_lat, fp_lon, _ = frame.geodetic_from_enu(np.column_stack([fp, np.full(len(fp), dz)]))
    shape = check_shape(lines, shapely.Polygon(fp).convex_hull, gsd, params.shape)
    return ChartView(shoreline, points, model, n_in_view, fp, np.column_stack([fp_lon, fp_lat]), shape)


def shape_warning(shape: ShapeReport, params: "CorrectParams") -> Warning_ | None:
    if shape.length_m == 0 or not shape.straight:
        return None
    return Warning_("straight_shoreline",
                    f"the charted shoreline in view is nearly straight (direction spread {shape.direction_spread:.4f} "
                    f"< {params.shape.straight_spread:g}, main direction {shape.main_direction_deg:.0f} deg from "
                    f"north, {shape.n_bends} bends): the chart line can slide along it and one combination of the "
                    "angles may not be determined")


def plan_view(chart: str | Path, photo: str | Path | None = None, params: CorrectParams = CorrectParams(),
              overrides: Overrides = Overrides()) -> tuple[ChartView, LocalFrame, Camera, tuple]:
    """The chart view (with its shape check) of a photo, or of a planned pose with no photo.

    Without a photo every value comes from ``overrides``; the camera defaults to the
    paper's FC6310R when no --camera file is given.
    """
    from .camera import FC6310R
    from .metadata import PhotoMetadata

    if photo is not None:
        meta = read_metadata(photo)
    else:
        meta = PhotoMetadata(path="(planned pose)", width_px=None, height_px=None)
    (lat, lon, alt), initial, _ = resolve_pose(meta, overrides)
    if photo is None and overrides.camera_file is None:
        camera = FC6310R
    else:
        camera = resolve_camera(meta, overrides)
    shore_h = params.resolved_shore_height_m()
    if alt <= shore_h + 1.0:
        raise MetadataError(f"{meta.path}: camera altitude {alt:.2f} m is not above the shoreline height {shore_h:.2f} m")
    frame = LocalFrame(lat, lon, alt, params.frame)
    return chart_view(chart, frame, camera, initial, shore_h, params, source=meta.path), frame, camera, initial


def prepare(photo: str | Path, chart: str | Path, params: CorrectParams = CorrectParams(),
            overrides: Overrides = Overrides()) -> Setup:
    """Metadata, camera, heights, chart and shoreline points: everything but the photo's pixels."""
    timings = {}
    t0 = time.perf_counter()
    meta = read_metadata(photo)
    (lat, lon, alt), initial, warnings = resolve_pose(meta, overrides)
    camera = resolve_camera(meta, overrides)
    shore_h = params.resolved_shore_height_m()
    if alt <= shore_h + 1.0:
        raise MetadataError(f"{photo}: camera altitude {alt:.2f} m is not above the shoreline height "
                            f"{shore_h:.2f} m; check AbsoluteAltitude (barometric on non-RTK models) or give --alt")
    frame = LocalFrame(lat, lon, alt, params.frame)
    timings["metadata"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    view = chart_view(chart, frame, camera, initial, shore_h, params, source=str(photo))
    timings["chart"] = time.perf_counter() - t0
    w = shape_warning(view.shape, params)
    if w is not None:
        warnings.append(w)
    return Setup(photo=str(photo), chart=str(chart), metadata=meta, camera=camera, frame=frame,
                 initial_deg=initial, shore_height_m=shore_h, shoreline=view.shoreline, points=view.points,
                 n_in_view=view.n_in_view, footprint_lonlat=view.footprint_lonlat,
                 structure_model=view.structure_model, shape=view.shape,
                 warnings=tuple(warnings), timings_s=timings)


# --------------------------------------------------------------------------- run
def _notify(observers, method: str, *args):
    for ob in observers:
        f = getattr(ob, method, None)
        if f is not None:
            f(*args)


def correct(photo: str | Path, chart: str | Path, params: CorrectParams = CorrectParams(),
            overrides: Overrides = Overrides(), observers: Sequence[object] = ()) -> CorrectionResult:
    """Correct one photo's angles against one chart.

    Observers may define ``on_setup(setup)``, ``on_edges(edge_map, setup)``,
    ``on_iteration(iteration, setup)`` and ``on_result(result)``.
    """
    t_start = time.perf_counter()
    setup = prepare(photo, chart, params, overrides)
    _notify(observers, "on_setup", setup)
    timings = dict(setup.timings_s)
    warnings = list(setup.warnings)
    if setup.n_in_view < MIN_POINTS_IN_VIEW:
        warnings.append(Warning_("no_shoreline", f"no charted shoreline in view ({setup.n_in_view} chart points "
                                 f"in the photo at the initial angles; features {', '.join(setup.shoreline.requested)})"))
        timings["total"] = time.perf_counter() - t_start
        result = CorrectionResult(setup, "no_shoreline", (), None, tuple(warnings), timings, None, params)
        _notify(observers, "on_result", result)
        return result
    edge_map = prepare_photo(photo, setup.camera, params.resolved_edges(), keep_image=params.keep_image)
    timings.update(edge_map.timings_s)
    _notify(observers, "on_edges", edge_map, setup)
    t0 = time.perf_counter()
    iterations = []
    pinhole = edge_map.camera_for(setup.camera)
    gsd = setup.points.spacing_m
    fit = WidthFit(setup.structure_model, pinhole, edge_map.distance_px, gsd, params.widths)
    first = fit.points()
    for it in search(first.enu_m, pinhole, edge_map, setup.initial_deg, params.search,
                     uncertainty_px=first.uncertainty_m / gsd, refit=fit):
        iterations.append(it)
        _notify(observers, "on_iteration", it, setup)
    timings["search"] = time.perf_counter() - t0
    last = iterations[-1]
    points = fit.points()  # the points of the last level
    grid = (float(wrap_deg(last.yaw_deg)), last.pitch_deg, last.roll_deg)
    corrected = grid
    status, more = _assess(setup, edge_map, iterations, params)
    warnings.extend(more)
    refinement = None
    if params.refine.enabled and status == "ok":
        t0 = time.perf_counter()
        refinement, points, more = _refine(points, pinhole, edge_map, grid, last.sigma_deg, fit, params)
        warnings.extend(more)
        if refinement is not None:
            corrected = (float(wrap_deg(refinement.angles_deg[0])),) + tuple(refinement.angles_deg[1:])
        timings["refine"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    obs = observability(last.points_enu, points.line_id, pinhole, grid, last.found, last.d_min_px,
                        params.observability, grid_step_deg=last.sigma_deg / 2.0)
    if obs is not None and refinement is not None:
        lsq = from_jacobian(refinement.jacobian, refinement.residuals_px, refinement.spacing_px,
                            params.observability, 0.0, refinement.weights)
        if lsq is not None:
            obs = dataclasses.replace(obs, std_deg=lsq.std_deg, sigma_px=lsq.sigma_px)
    timings["observability"] = time.perf_counter() - t0
    trust = None
    if params.trust.enabled and obs is not None and status == "ok":
        t0 = time.perf_counter()
        trust = assess_trust(points.enu_m, points.uncertainty_m / gsd, pinhole, edge_map, corrected, iterations,
                             obs, params.search, params.trust)
        timings["trust"] = time.perf_counter() - t0
    if trust is not None:
        status = trust.status
        obs = dataclasses.replace(obs, std_deg=trust.std_deg)  # the honest std (the linearised one is a floor)
        warnings = [w for w in warnings if w.code != "low_match"] + [Warning_(c, m) for c, m in trust_warnings(
            trust, corrected, obs)]
        if trust.match_share < params.trust.min_match_share:
            warnings.append(Warning_("low_match", (
                f"only {100 * trust.match_share:.0f}% of the chart points in the photo at the answer have a Canny edge "
                f"within {trust.match_radius_px:g} px (< {100 * params.trust.min_match_share:.0f}%): check the chart, "
                "the heights and the photo")))
    elif obs is not None and obs.weak and status == "ok":
        status = "degenerate"
        std = obs.std_deg
        warnings.append(Warning_("weakly_observable", (
            f"this photo does not determine {obs.weakest_words}: the smallest eigenvalue of the normal matrix is "
            f"{obs.eigen_ratio:.1e} of the largest (< {params.observability.min_eigen_ratio:g}); the corrected angles "
            f"are reported but one combination of them is unreliable (std yaw {std[0]:.3g}, pitch {std[1]:.3g}, "
            f"roll {std[2]:.3g} deg)")))
    timings["total"] = time.perf_counter() - t_start
    result = CorrectionResult(setup, status, tuple(iterations), corrected if status != "failed" else None,
                              tuple(warnings), timings, edge_map, params, obs, refinement, points,
                              fit.widths, tuple(fit.history), trust)
    _notify(observers, "on_result", result)
    return result


def _refine(points: ShorePoints, pinhole: Camera, edge_map: EdgeMap, grid, sigma_deg: float, fit: WidthFit,
            params: CorrectParams):
    """The continuous refinement from the grid answer, with the structure widths re-estimated
    at the refined angles (and the angles refined once more if a width moved).

    Returns (refinement or None, the points of the answer, warnings). The refined answer is
    kept only if it puts at least as many chart points on an edge line (within 1 px) as the
    grid answer: the refinement uses sub-pixel edges and can walk out of a wrong grid basin;
    it must not walk away from a right one.
    """
    gsd = points.spacing_m
    ref = refine(points.enu_m, pinhole, edge_map, grid, params.refine, uncertainty_px=points.uncertainty_m / gsd)
    if ref is not None and fit.update(ref.angles_deg, params.widths.min_tolerance_px):
        moved = fit.points()
        again = refine(moved.enu_m, pinhole, edge_map, ref.angles_deg, params.refine,
                       uncertainty_px=moved.uncertainty_m / gsd)
        if again is not None:
            ref, points = again, moved
    if ref is None:
        return None, points, []
    shift = np.abs(_difference(ref.angles_deg, grid))
    unc_px = points.uncertainty_m / gsd
    n_grid = inliers(points.enu_m, pinhole, edge_map, grid, params.refine, unc_px)
    n_ref = inliers(points.enu_m, pinhole, edge_map, ref.angles_deg, params.refine, unc_px)
    if shift.max() <= params.refine.max_shift_deg and n_ref >= params.refine.min_inlier_ratio * n_grid:
        if shift.max() > 2.0 * sigma_deg:
            return ref, points, [Warning_("refine_moved", (
                f"the continuous refinement moved {shift.max():.3f} deg from the grid answer ({n_ref} vs {n_grid} "
                "chart points on an edge within 1 px): the grid search had settled in a neighbouring basin"))]
        return ref, points, []
    return None, points, [Warning_("refine_rejected", (
        f"kept the grid answer: the continuous refinement moved {shift.max():.3f} deg and put {n_ref} chart "
        f"points on an edge (grid: {n_grid})"))]


def _assess(setup: Setup, edge_map: EdgeMap, its: list[Iteration], params: CorrectParams):
    """Status and warnings from the search's trace."""
    warnings = []
    last = its[-1]
    if edge_map.n_edges == 0:
        return "failed", [Warning_("no_edges", "no edges detected in the photo (Canny thresholds "
                                   f"{params.edges.canny_low:g}/{params.edges.canny_high:g})")]
    if last.n_seeking < MIN_POINTS_IN_VIEW:
        return "failed", [Warning_("no_shoreline", f"the best pose puts only {last.n_seeking} chart points in view")]
    # match quality at a radius where edge position noise does not matter (~8 px)
    ref = min(its, key=lambda it: abs(it.radius_px - 8.0))
    ref_frac = ref.n_found / ref.n_seeking if ref.n_seeking else 0.0
    if ref_frac < 0.15:
        return "failed", [Warning_("low_match", f"only {100 * ref_frac:.0f}% of the chart points in view have an "
                                   f"edge within {ref.radius_px:.0f} px at sigma {ref.sigma_deg:.3g} deg")]
    if ref_frac < 0.5:
        warnings.append(Warning_("low_match", f"only {100 * ref_frac:.0f}% of the chart points in view have an edge "
                                 f"within {ref.radius_px:.0f} px: check the chart, heights and photo"))
    if last.n_seeking < 200:
        warnings.append(Warning_("few_points", f"only {last.n_seeking} chart points in view"))
    reach = sum(sigma_levels_deg(params.search.sigma_max_deg, setup.camera.r_nom_deg))
    corr = _difference((last.yaw_deg, last.pitch_deg, last.roll_deg), setup.initial_deg)
    for name, c in zip(("yaw", "pitch", "roll"), corr):
        if abs(c) > 0.95 * reach:
            warnings.append(Warning_("search_limit", f"the {name} correction {c:+.2f} deg is at the edge of the "
                                     f"search range (+-{reach:.2f} deg): the error may be larger; raise --sigma-max"))
    return "ok", warnings
