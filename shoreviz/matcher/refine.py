"""Continuous refinement after the grid search: sub-pixel, not quantised to the last step.

The brute force stops at the camera's angular resolution, with an answer on a grid of
step sigma_last / 2. From there a damped Gauss-Newton (Levenberg-Marquardt) fit minimises
the robust (Huber) sum of squared *point-to-edge-line* distances:

* each chart point in the photo is associated with the nearest Canny edge pixel within
  ``search_px`` (re-associated at every iteration);
* that edge pixel is moved to sub-pixel precision along its gradient by a parabola through
  the gradient magnitudes at the pixel and its two neighbours across the edge (the
  classic sub-pixel Canny refinement), and gives the local edge normal n;
* the residual is r = n . (u - e), its Jacobian n . du/d(parameters) (yaw, pitch, roll for
  the drone; any :class:`~shoreviz.cameras.base.PoseModel`).

The normal matrix and residuals of the last iteration give the standard deviations
(shared with :mod:`shoreviz.matcher.observability`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..cameras.base import CameraModel, PoseModel, in_image
from ..cameras.pose import ATTITUDE, normal_jacobian, pixels_at
from .edges import EdgeMap
from .params import RefineParams
from .score import median

# quantised gradient directions (du, dv) for the parabola: 0, 45, 90, 135 deg
_DIRS = np.array([[1, 0], [1, 1], [0, 1], [-1, 1]])


@dataclass(frozen=True, eq=False)
class Refinement:
    """The refined parameters (in the pose's units) and the last iteration's normal equations."""

    start: tuple[float, ...]
    solution: tuple[float, ...]
    n_iterations: int
    n_points: int
    rms_px: float
    converged: bool
    jacobian: np.ndarray  # (n, P) of the last iteration, px per unit of each parameter
    residuals_px: np.ndarray  # (n,)
    weights: np.ndarray  # (n,) Huber weights
    spacing_px: float
    pose: PoseModel = ATTITUDE

    def as_dict(self) -> dict:
        """The JSON form: the start keyed ``<name>_<unit>``, iterations, points, rms, convergence."""
        keys = [f"{n}_{u}" for n, u in zip(self.pose.names, self.pose.units)]
        return {"start": dict(zip(keys, map(float, self.start))),
                "n_iterations": self.n_iterations, "n_points": self.n_points, "rms_px": self.rms_px,
                "converged": self.converged}


def _window(r: int) -> np.ndarray:
    o = np.arange(-r, r + 1)
    dv, du = np.meshgrid(o, o, indexing="ij")
    off = np.column_stack([du.ravel(), dv.ravel()])
    return off[np.argsort(np.hypot(off[:, 0], off[:, 1]), kind="stable")]


class _Edges:
    """Sub-pixel positions and normals of edge pixels, computed on demand and cached."""

    def __init__(self, edge_map: EdgeMap, subpixel: bool):
        self.edges = edge_map.edges
        b = edge_map.blurred
        self.img = b  # read at the few pixels the fit needs, in float32 there (not a 20 MP copy per fit)
        self.subpixel = subpixel and self.img is not None
        self.h, self.w = self.edges.shape
        self.cache: dict[int, tuple[float, float, float, float]] = {}

    def _sobel(self, u, v):
        """Sobel gradients at integer pixels (u, v) (arrays), from the blurred image."""
        im = self.img
        u = np.clip(u, 1, self.w - 2)
        v = np.clip(v, 1, self.h - 2)
        a = lambda du, dv: im[v + dv, u + du].astype(np.float32)  # noqa: E731
        gx = (a(1, -1) + 2 * a(1, 0) + a(1, 1)) - (a(-1, -1) + 2 * a(-1, 0) + a(-1, 1))
        gy = (a(-1, 1) + 2 * a(0, 1) + a(1, 1)) - (a(-1, -1) + 2 * a(0, -1) + a(1, -1))
        return gx, gy

    def locate(self, eu: np.ndarray, ev: np.ndarray):
        """(x, y, nx, ny) of edge pixels (integer arrays): sub-pixel position and unit normal."""
        if self.img is None:
            n = np.full(len(eu), np.nan)
            return eu.astype(float), ev.astype(float), n, n
        u = np.clip(eu, 2, self.w - 3)
        v = np.clip(ev, 2, self.h - 3)
        gx, gy = self._sobel(u, v)
        mag = np.hypot(gx, gy)
        with np.errstate(invalid="ignore", divide="ignore"):
            nx, ny = gx / mag, gy / mag
        x, y = eu.astype(float), ev.astype(float)
        if self.subpixel:
            ang = np.nan_to_num((np.degrees(np.arctan2(ny, nx)) + 180.0) % 180.0)  # no gradient: any direction
            k = (np.rint(ang / 45.0).astype(int)) % 4
            d = _DIRS[k]
            gxp, gyp = self._sobel(u + d[:, 0], v + d[:, 1])
            gxm, gym = self._sobel(u - d[:, 0], v - d[:, 1])
            mp, mm = np.hypot(gxp, gyp), np.hypot(gxm, gym)
            den = mm - 2 * mag + mp
            with np.errstate(invalid="ignore", divide="ignore"):
                t = np.where(den < 0, 0.5 * (mm - mp) / den, 0.0)
            t = np.clip(np.nan_to_num(t), -0.5, 0.5)
            # move along the quantised direction, then keep only the part along the normal
            off = t[:, None] * d
            along = off[:, 0] * nx + off[:, 1] * ny
            x = x + np.nan_to_num(along * nx)
            y = y + np.nan_to_num(along * ny)
        return x, y, nx, ny


def _associate(edges: _Edges, u: np.ndarray, v: np.ndarray, window: np.ndarray, search_px: float,
               distance_px: np.ndarray):
    """Nearest edge pixel (integer u, v) within the window of each point, or -1.

    Points whose distance-field value exceeds the window have no candidate and are
    skipped; the others stop at the first (nearest) offset that hits an edge pixel.
    """
    n = len(u)
    ui = np.rint(u).astype(np.int64)
    vi = np.rint(v).astype(np.int64)
    best_u = np.full(n, -1, np.int64)
    best_v = np.full(n, -1, np.int64)
    pending = np.flatnonzero(distance_px[vi, ui] <= search_px + 0.5)
    h, w = edges.h, edges.w
    for du, dv in window:
        if not len(pending):
            break
        cu, cv = ui[pending] + du, vi[pending] + dv
        ok = (cu >= 0) & (cu < w) & (cv >= 0) & (cv < h)
        hit = np.zeros(len(pending), bool)
        hit[ok] = edges.edges[cv[ok], cu[ok]] > 0
        sel = pending[hit]
        best_u[sel], best_v[sel] = cu[hit], cv[hit]
        pending = pending[~hit]
    return best_u, best_v


def _certain(points_enu, uncertainty_px, params: RefineParams):
    """The points the fit uses: without the uncertain ones (nominal pier sides) when enough
    remain, evenly thinned to at most ``max_points``."""
    if uncertainty_px is not None and len(uncertainty_px):
        certain = uncertainty_px <= params.max_uncertainty_px
        if certain.mean() >= params.min_certain_fraction:
            points_enu = points_enu[certain]
    stride = max(1, int(np.ceil(len(points_enu) / params.max_points)))
    return points_enu[::stride]


def inliers(points_enu: np.ndarray, camera: CameraModel, edge_map: EdgeMap, at,
            params: RefineParams = RefineParams(), uncertainty_px: np.ndarray | None = None,
            tol_px: float = 1.0, pose: PoseModel = ATTITUDE) -> int:
    """Number of (certain) chart points within ``tol_px`` of a sub-pixel edge line at the
    parameters ``at``: the yardstick for choosing between the grid answer and the refined one."""
    edges = _Edges(edge_map, params.subpixel_edges)
    pts = np.asarray(_certain(points_enu, uncertainty_px, params), dtype=np.float32)
    u, v = pixels_at(camera, pose, pts, at)
    inside = np.flatnonzero(in_image(u, v, edges.w, edges.h, margin_px=-1.0))
    eu, ev = _associate(edges, u[inside], v[inside], _window(int(np.ceil(params.search_px))), params.search_px,
                        edge_map.distance_px)
    m = eu >= 0
    if not m.any():
        return 0
    ex, ey, nx, ny = edges.locate(eu[m], ev[m])
    idx = inside[m]
    r = nx * (u[idx] - ex) + ny * (v[idx] - ey)
    return int(np.count_nonzero(np.abs(np.nan_to_num(r, nan=np.inf)) < tol_px))


def refine(points_enu: np.ndarray, camera: CameraModel, edge_map: EdgeMap, start,
           params: RefineParams = RefineParams(), uncertainty_px: np.ndarray | None = None,
           pose: PoseModel = ATTITUDE) -> Refinement | None:
    """Levenberg-Marquardt on point-to-edge-line distances from ``start`` (parameters of
    ``pose``); None if too few matches.

    Points whose position is uncertain by more than ``max_uncertainty_px`` (the modelled
    sides of a pier of nominal width) are left out, unless fewer than
    ``min_certain_fraction`` of the points would remain.
    """
    points_enu = _certain(points_enu, uncertainty_px, params)
    edges = _Edges(edge_map, params.subpixel_edges)
    window = _window(int(np.ceil(params.search_px)))
    a = np.asarray(start, dtype=float).copy()
    n_par = len(a)
    scale = np.asarray(pose.scale, dtype=float)
    pts = np.asarray(points_enu, dtype=np.float32)
    lam = 1e-3
    converged = False
    jac = res = wts = None
    spacing = 1.0
    it = 0
    prev_cost = np.inf
    for it in range(1, params.max_iterations + 1):  # noqa: B007 (the count is reported)
        u, v = pixels_at(camera, pose, pts, a)
        idx = np.flatnonzero(in_image(u, v, edges.w, edges.h, margin_px=-1.0))
        eu, ev = _associate(edges, u[idx], v[idx], window, params.search_px, edge_map.distance_px)
        m = eu >= 0
        idx, eu, ev = idx[m], eu[m], ev[m]
        if len(idx) < params.min_points:
            return None
        ex, ey, nx, ny = edges.locate(eu, ev)
        good = np.isfinite(nx)
        idx, ex, ey, nx, ny = idx[good], ex[good], ey[good], nx[good], ny[good]
        r = nx * (u[idx] - ex) + ny * (v[idx] - ey)
        J = normal_jacobian(camera, pose, pts[idx], a, nx, ny, params.step_deg)
        ok = np.all(np.isfinite(J), axis=1) & np.isfinite(r)
        J, r = J[ok], r[ok]
        if len(r) < params.min_points:
            return None
        ar = np.abs(r)
        wt = np.where(ar <= params.huber_px, 1.0, params.huber_px / np.maximum(ar, 1e-12))
        cost = float(np.sum(wt * r * r))
        jac, res, wts = J, r, wt
        uu, vv = u[idx][ok], v[idx][ok]
        spacing = float(median(np.hypot(np.diff(uu), np.diff(vv)))) if len(uu) > 2 else 1.0
        A = J.T @ (J * wt[:, None])
        g = J.T @ (wt * r)
        if cost > prev_cost * (1 + 1e-9):
            lam *= 10.0
        else:
            lam = max(lam / 3.0, 1e-6)
        prev_cost = min(prev_cost, cost)
        step = -np.linalg.solve(A + lam * np.trace(A) / n_par * np.eye(n_par) + 1e-12 * np.eye(n_par), g)
        a = a + step
        if np.max(np.abs(step) / scale) < params.tolerance_deg:
            converged = True
            break
    assert jac is not None and res is not None and wts is not None  # the loop ran at least once
    rms = float(np.sqrt(np.sum(wts * res * res) / max(np.sum(wts), 1e-12)))
    return Refinement(start=tuple(map(float, start)), solution=tuple(map(float, a)), n_iterations=it,
                      n_points=int(len(res)), rms_px=rms, converged=converged, jacobian=jac, residuals_px=res,
                      weights=wts, spacing_px=spacing, pose=pose)
