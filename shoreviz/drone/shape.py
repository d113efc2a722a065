"""Shape check (before matching): is the charted shoreline in view too straight to trust?

A chart line can slide along a straight shoreline, leaving one combination of yaw, pitch
and roll undetermined while the score looks good (the paper's photo 5, section 3.4). The
paper proposes checking the shape first, by the deviations from the Ramer-Douglas-Peucker
simplification or by the internal energy of an active contour (Kass et al. 1988).

Measures, on the part of the shoreline inside the photo's footprint at the initial angles
(ground metres in the camera's local level frame):

* each line is first resampled at a fixed ground step (``resample_px`` pixels), so that
  nothing depends on how densely the chart was digitised;
* RDP simplification with a tolerance of ``tolerance_px`` pixels in ground metres; the
  integral, mean and maximum of the deviations from it; the number of significant bends
  (simplified vertices turning the line by at least ``bend_deg``);
* snake internal energy, normalised by length: continuity = sum over simplified segments of
  (segment length / total length)^2 (1 for one straight segment, small for many), and
  curvature = L * integral of kappa^2 ds on the resampled line smoothed at
  ``curvature_scale_m`` (Gaussian), so that a polyline's vertices do not count as kinks
  (0 for straight lines, theta^2 for a circular arc turning by theta);
* direction spread (the rule's measure): the eigenvalue ratio lambda2 / lambda1 of the
  length-weighted tensor of the simplified segments' normals. 0 when every segment is
  parallel (the line can slide), 1 for a circle or two equal perpendicular arms.

Rule (calibrated on simulated straight and curved scenes, see docs/measurements.md): the shoreline is
flagged ``straight`` when the direction spread is below ``straight_spread``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import LineString

from .params import ShapeParams


@dataclass(frozen=True, eq=False)
class ShapeReport:
    """How straight the charted shoreline in view is: RDP bends, snake energy, direction spread."""

    length_m: float
    tolerance_m: float
    n_lines: int
    n_vertices: int  # of the simplified lines
    n_bends: int
    deviation_integral_m2: float
    deviation_mean_m: float
    deviation_max_m: float
    snake_continuity: float
    snake_curvature: float
    direction_spread: float
    main_direction_deg: float  # azimuth (clockwise from north, 0-180) of the dominant direction
    straight: bool  # the verdict (False when there is no line to judge: length_m == 0)
    simplified_enu: tuple = field(default=(), repr=False)  # (M, 2) arrays, local metres

    def as_dict(self) -> dict:
        """The JSON form."""
        return {
            "length_m": self.length_m, "tolerance_m": self.tolerance_m, "n_lines": self.n_lines,
            "n_vertices": self.n_vertices, "n_bends": self.n_bends,
            "deviation_integral_m2": self.deviation_integral_m2, "deviation_mean_m": self.deviation_mean_m,
            "deviation_max_m": self.deviation_max_m, "snake_continuity": self.snake_continuity,
            "snake_curvature": self.snake_curvature, "direction_spread": self.direction_spread,
            "main_direction_deg": self.main_direction_deg if math.isfinite(self.main_direction_deg) else None,
            "straight": self.straight,
        }


def _resample(line: LineString, step: float) -> np.ndarray:
    n = max(2, int(math.ceil(line.length / step)) + 1)
    d = np.linspace(0.0, line.length, n)
    return shapely.get_coordinates(shapely.line_interpolate_point(line, d))


def _smooth(pts: np.ndarray, sigma: float) -> np.ndarray:
    """Gaussian smoothing of a polyline's coordinates (sigma in samples)."""
    if sigma < 0.5 or len(pts) < 3:
        return pts
    r = int(math.ceil(3 * sigma))
    k = np.exp(-0.5 * (np.arange(-r, r + 1) / sigma) ** 2)
    k /= k.sum()
    r = min(r, len(pts) - 1)
    # odd reflection about the end points keeps straight lines straight and evenly spaced
    pad = np.vstack([2 * pts[0] - pts[r:0:-1], pts, 2 * pts[-1] - pts[-2:-r - 2:-1]])
    return np.column_stack([np.convolve(pad[:, i], k, mode="valid") for i in range(2)])


def check_shape(lines_xy, footprint, gsd_m: float, params: ShapeParams = ShapeParams()) -> ShapeReport:
    """Shape measures of the shoreline ``lines_xy`` ((M, 2+) local metres) inside ``footprint``.

    ``footprint`` is a shapely polygon in the same local metres (or None for no clipping).
    """
    tol = max(params.tolerance_px * gsd_m, params.min_tolerance_m)
    step = max(params.resample_px * gsd_m, tol / 4.0)
    parts = []
    for xy in lines_xy:
        xy = np.asarray(xy, dtype=float)[:, :2]
        if len(xy) < 2:
            continue
        g = LineString(xy)
        if footprint is not None:
            g = g.intersection(footprint)
        for p in getattr(g, "geoms", [g]):
            if p.geom_type == "LineString" and p.length > 2 * step:
                parts.append(p)
    if not parts:
        return ShapeReport(0.0, tol, 0, 0, 0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, float("nan"), False, ())
    total = sum(p.length for p in parts)
    dev_int = dev_max = 0.0
    curv = 0.0
    seg_len, seg_nrm = [], []
    n_vert = n_bends = 0
    simplified = []
    cos_bend = math.cos(math.radians(params.bend_deg))
    for p in parts:
        pts = _resample(p, step)
        rs = LineString(pts)
        simp = shapely.simplify(rs, tol, preserve_topology=False)
        sxy = shapely.get_coordinates(simp)
        simplified.append(sxy)
        d = shapely.distance(shapely.points(pts), simp)
        h = rs.length / (len(pts) - 1)
        dev_int += float(d.sum() * h)
        dev_max = max(dev_max, float(d.max()))
        sm = _smooth(pts, params.curvature_scale_m / h)
        if len(sm) >= 3:
            dd = sm[:-2] - 2 * sm[1:-1] + sm[2:]
            curv += float((dd**2).sum() / h**3)
        seg = np.diff(sxy, axis=0)
        ln = np.hypot(seg[:, 0], seg[:, 1])
        keep = ln > 0
        seg, ln = seg[keep], ln[keep]
        seg_len.append(ln)
        seg_nrm.append(np.column_stack([-seg[:, 1], seg[:, 0]]) / ln[:, None])
        n_vert += len(sxy)
        if len(seg) >= 2:
            t = seg / ln[:, None]
            cosang = np.sum(t[:-1] * t[1:], axis=1)
            n_bends += int(np.count_nonzero(cosang < cos_bend))
    ln = np.concatenate(seg_len)
    nr = np.concatenate(seg_nrm)
    tensor = (nr * ln[:, None]).T @ nr / ln.sum()
    ev, evec = np.linalg.eigh(tensor)
    spread = float(max(ev[0], 0.0) / ev[1]) if ev[1] > 0 else 0.0
    normal = evec[:, 1]  # dominant normal; the dominant direction is its tangent
    main_dir = math.degrees(math.atan2(-normal[1], normal[0])) % 180.0  # azimuth of (-n_y, n_x)
    continuity = float(np.sum((ln / ln.sum()) ** 2))
    return ShapeReport(
        length_m=float(total), tolerance_m=float(tol), n_lines=len(parts), n_vertices=int(n_vert),
        n_bends=int(n_bends), deviation_integral_m2=dev_int, deviation_mean_m=dev_int / total,
        deviation_max_m=dev_max, snake_continuity=continuity, snake_curvature=float(curv * total),
        direction_spread=spread, main_direction_deg=float(main_dir),
        straight=bool(spread < params.straight_spread), simplified_enu=tuple(simplified),
    )
