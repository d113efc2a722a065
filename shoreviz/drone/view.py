"""The chart as one camera sees it: the ray-cast footprint, the shoreline in view, its shape.

Used by ``correct`` (at the photo's initial angles), by ``check-shape`` (a planned pose,
no photo) and by the chart catalogue (which cell covers a photo).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely

from ..cameras import ATTITUDE, FrameCamera, in_image, pixels_at
from ..errors import ChartError
from ..geo.frames import LocalFrame, camera_from_enu_batch
from ..geo.projection import ShorePoints, ground_sample_distance_m, lines_to_enu
from ..sources.chart import Shoreline, chart_bounds, read_land, read_shoreline
from ..sources.metadata import PhotoMetadata, read_metadata
from ..status import Warning_
from .params import CorrectParams, Overrides
from .resolve import PLANNING_CAMERA, camera_at_photo
from .shape import ShapeReport, check_shape
from .structures import StructureModel, model_structures


def footprint_enu(camera: FrameCamera, angles_deg, dz_m: float, margin_deg: float = 0.0,
                  max_range_m: float = 2000.0) -> np.ndarray:
    """Ground points (M, 2) where rays through the image border meet the plane z = dz_m (local metres).

    With ``margin_deg`` the rays of every pose within +-margin of each angle are taken,
    so the result bounds what the search can bring into view.
    """
    w, h = camera.width_px, camera.height_px
    t = np.linspace(0, 1, 9)
    us = np.concatenate([t * w, np.full(9, w), (1 - t) * w, np.zeros(9)])
    vs = np.concatenate([np.zeros(9), t * h, np.full(9, h), (1 - t) * h])
    rays_cam = camera.ray(us, vs).T  # camera frame (right, up, axis)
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


def chart_view(chart: str | Path, frame: LocalFrame, camera: FrameCamera, initial_deg, shore_h: float,
               params: CorrectParams, source: str = "photo") -> ChartView:
    """Read the shoreline near the footprint, model structures, densify, check the shape."""
    dz = shore_h - frame.h_m
    reach_deg = 2.0 * params.search.sigma_max_deg
    region = footprint_enu(camera, initial_deg, dz, margin_deg=reach_deg)
    lo, hi = region.min(axis=0) - 10.0, region.max(axis=0) + 10.0
    corners = np.array([[lo[0], lo[1], dz], [hi[0], lo[1], dz], [hi[0], hi[1], dz], [lo[0], hi[1], dz]])
    clat, clon, _ = frame.geodetic_from_enu(corners, closed_form=True)  # no pyproj import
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
    u, v = pixels_at(camera.undistorted(), ATTITUDE, points.enu_m, initial_deg)
    n_in_view = int(np.count_nonzero(in_image(u, v, camera.width_px, camera.height_px)))
    fp = footprint_enu(camera, initial_deg, dz)
    fp_lat, fp_lon, _ = frame.geodetic_from_enu(np.column_stack([fp, np.full(len(fp), dz)]), closed_form=True)
    shape = check_shape(lines, shapely.Polygon(fp).convex_hull, gsd, params.shape)
    return ChartView(shoreline, points, model, n_in_view, fp, np.column_stack([fp_lon, fp_lat]), shape)


def shape_warning(shape: ShapeReport, params: CorrectParams) -> Warning_ | None:
    """The ``straight_shoreline`` warning when the shape check finds the shoreline in view straight."""
    if shape.length_m == 0 or not shape.straight:
        return None
    return Warning_("straight_shoreline",
                    f"the charted shoreline in view is nearly straight (direction spread {shape.direction_spread:.4f} "
                    f"< {params.shape.straight_spread:g}, main direction {shape.main_direction_deg:.0f} deg from "
                    f"north, {shape.n_bends} bends): the chart line can slide along it and one combination of the "
                    "angles may not be determined")


def plan_view(chart: str | Path, photo: str | Path | None = None, params: CorrectParams = CorrectParams(),
              overrides: Overrides = Overrides()) -> tuple[ChartView, LocalFrame, FrameCamera, tuple]:
    """The chart view (with its shape check) of a photo, or of a planned pose with no photo.

    Without a photo every value comes from ``overrides``; the camera defaults to the
    paper's FC6310R when no --camera file is given.
    """
    if photo is not None:
        meta = read_metadata(photo)
    else:
        meta = PhotoMetadata(path="(planned pose)", width_px=None, height_px=None)
    shore_h = params.resolved_shore_height_m()
    at = camera_at_photo(meta, overrides, shore_h, params.frame, PLANNING_CAMERA if photo is None else None)
    view = chart_view(chart, at.frame, at.camera, at.initial_deg, shore_h, params, source=meta.path)
    return view, at.frame, at.camera, at.initial_deg


@dataclass(frozen=True, eq=False)
class PlanShape:
    """The shape check of a photo's or a planned pose's view (``shoreviz check-shape``)."""

    photo: str | None
    chart: str
    frame: LocalFrame
    initial_deg: tuple[float, float, float]
    shape: ShapeReport
    threshold: float
    warning: Warning_ | None

    def as_dict(self) -> dict:
        """The JSON of ``check-shape --json``."""
        return {"photo": self.photo, "chart": self.chart,
                "position": {"lat_deg": self.frame.lat_deg, "lon_deg": self.frame.lon_deg, "alt_m": self.frame.h_m},
                "angles": dict(zip(("yaw_deg", "pitch_deg", "roll_deg"), self.initial_deg)),
                "shape": self.shape.as_dict(), "threshold": self.threshold,
                "warnings": [self.warning.as_dict()] if self.warning else []}


def plan_shape(chart: str | Path, photo: str | Path | None = None, params: CorrectParams = CorrectParams(),
               overrides: Overrides = Overrides()) -> PlanShape:
    """The shape check before any photo exists (or of a photo's initial view): see :func:`plan_view`."""
    view, frame, _, initial = plan_view(chart, photo, params, overrides)
    return PlanShape(str(photo) if photo else None, str(chart), frame, initial, view.shape,
                     params.shape.straight_spread, shape_warning(view.shape, params))
