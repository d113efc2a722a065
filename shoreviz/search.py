"""Coarse-to-fine brute-force search over angle corrections (Algorithm 1 of Naus et al.).

At level i the corrections run from -sigma_i to +sigma_i in steps of sigma_i / 2 for each
of yaw, pitch and roll (5^3 = 125 combinations); the neighbourhood radius is
``l_i = radius_factor * sigma_i / r_nom`` px; sigma halves from ``sigma_max`` while
``sigma_i >= r_nom``.

``method="paper"`` is the literal algorithm: one best candidate per level, points
outside the photo dropped. ``method="robust"`` (the default) changes two things that
measurement on cluttered scenes needed: out-of-frame points get a neutral cost and each
level keeps the ``keep_best`` best candidates (each expanded at the next level).
It also thins the chart points at coarse levels, where the radius is tens of pixels.

:func:`search` is a generator of frozen :class:`Iteration` results; observers (a
recorder, a progress bar, a test) consume it. Nothing here imports a UI library.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Callable, Iterator

import numpy as np

from .camera import Camera
from .edges import EdgeMap, read_nearest
from .frames import camera_from_enu_batch
from .score import OUT_OF_FRAME, lookup_distance, match_stats, out_of_frame_cost

METHODS = ("robust", "paper")


@dataclass(frozen=True)
class SearchParams:
    method: str = "robust"
    sigma_max_deg: float = 3.0
    radius_factor: float = 0.75
    keep_best: int = 4
    out_of_frame: str | None = None  # None: "neutral" for robust, "drop" for paper
    thin_coarse: bool = True  # robust only: thin chart points where the radius is large
    points_per_radius: float = 8.0  # thinning: keep about this many points per radius length
    max_points: int = 700  # thinning: at most about this many points per candidate (refinement uses all)
    min_certain_fraction: float = 0.3  # see search(): uncertain points at fine levels
    drop_unseen: bool = True  # robust only: leave out points outside the photo for every candidate
    unseen_margin: float = 4.0  # ... judged with this margin, in level steps (sigma / r_nom px)
    common_support: bool = True  # robust only: score the candidates of a level on the points all of them see
    min_common_points: int = 100  # ... when at least this many
    min_common_fraction: float = 0.2  # ... and this share of the points near the photo remain

    def __post_init__(self):
        if self.method not in METHODS:
            raise ValueError(f"method must be one of {METHODS}, not {self.method!r}")
        if not self.sigma_max_deg > 0:
            raise ValueError("sigma_max_deg must be positive")
        if not self.radius_factor > 0:
            raise ValueError("radius_factor must be positive")
        if self.keep_best < 1:
            raise ValueError("keep_best must be >= 1")
        if self.out_of_frame is not None and self.out_of_frame not in OUT_OF_FRAME:
            raise ValueError(f"out_of_frame must be one of {OUT_OF_FRAME}")

    @property
    def out_of_frame_mode(self) -> str:
        if self.out_of_frame is not None:
            return self.out_of_frame
        return "neutral" if self.method == "robust" else "drop"

    @property
    def n_keep(self) -> int:
        return 1 if self.method == "paper" else self.keep_best


def sigma_levels_deg(sigma_max_deg: float, r_nom_deg: float) -> list[float]:
    """sigma_0 = sigma_max, halved while sigma >= r_nom (eq. 17-18)."""
    levels = []
    s = float(sigma_max_deg)
    while s >= r_nom_deg:
        levels.append(s)
        s /= 2.0
    return levels


@dataclass(frozen=True, eq=False)
class Iteration:
    """One level of the search: its best candidate and the statistics the paper plots."""

    index: int  # 1-based, as in the paper's figures
    sigma_deg: float
    radius_px: float
    yaw_deg: float
    pitch_deg: float
    roll_deg: float
    score: float
    d_min_mean_px: float
    d_min_std_px: float
    n_points: int
    n_seeking: int
    n_found: int
    out_cost: float  # cost given to each out-of-frame point at this level
    candidates: np.ndarray = field(repr=False)  # (K, 4): yaw, pitch, roll, score of every candidate
    line_u_px: np.ndarray = field(repr=False)  # best candidate's projection (N,), NaN off-frame
    line_v_px: np.ndarray = field(repr=False)
    found: np.ndarray = field(repr=False)  # (N,) bool: an edge within the radius
    points_enu: np.ndarray = field(repr=False, default=None)  # (N, 3) the chart points of this level

    def as_dict(self) -> dict:
        return {
            "index": self.index, "sigma_deg": self.sigma_deg, "radius_px": self.radius_px,
            "yaw_deg": self.yaw_deg, "pitch_deg": self.pitch_deg, "roll_deg": self.roll_deg,
            "score": self.score, "d_min_mean_px": _finite_or_none(self.d_min_mean_px),
            "d_min_std_px": _finite_or_none(self.d_min_std_px),
            "n_seeking": self.n_seeking, "n_found": self.n_found, "n_candidates": int(len(self.candidates)),
        }


def _finite_or_none(x: float):
    return float(x) if math.isfinite(x) else None


@functools.lru_cache(maxsize=16)
def _fov(camera: Camera) -> tuple[float, float, float, float, float]:
    """Field-of-view box (xmin, xmax, ymin, ymax) and the squared radius up to which the
    radial polynomial is monotonic (beyond it, it folds points back into the image)."""
    xmin, xmax, ymin, ymax = camera.fov_bounds(margin_px=2.0)
    r = np.linspace(0.0, 4.0, 40001)
    r2 = r * r
    rd = r * (1 + r2 * (camera.k1 + r2 * (camera.k2 + r2 * camera.k3)))
    falling = np.flatnonzero(np.diff(rd) <= 0)
    r_mono = r[falling[0]] if len(falling) else r[-1]
    return xmin, xmax, ymin, ymax, float(r_mono) ** 2


def _pixels(points32: np.ndarray, angles_rad: np.ndarray, camera: Camera, cull_box: bool = True):
    """Pixel coordinates (K, N) for K angle triples; NaN behind the camera or outside the
    field of view.

    With a distorted camera, points beyond the radius where the radial polynomial stops
    being monotonic (and, with ``cull_box``, outside the field of view's bounding box) are
    dropped (NaN) *before* distortion (the polynomial would fold them back into the image);
    the others go through the Brown model: the chart is projected into the original photo
    (the paper's conclusion 5) instead of undistorting the image. Without ``cull_box``,
    points outside the box but within the monotonic radius land outside the photo (the
    scorer's case: it only needs to know they are off the photo).
    """
    r = camera_from_enu_batch(angles_rad[:, 0], angles_rad[:, 1], angles_rad[:, 2]).astype(np.float32)
    k = len(r)
    c = (r.reshape(3 * k, 3) @ points32.T).reshape(k, 3, -1)  # one GEMM for all candidates
    c3 = c[:, 2]
    u0, v0 = camera.principal_point_px
    nan = np.float32(np.nan)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        inv = np.reciprocal(c3)
        np.copyto(inv, nan, where=c3 <= 1e-6)
        x = c[:, 0] * inv
        y = c[:, 1] * inv
        np.negative(y, out=y)
        if camera.has_distortion and not camera.image_is_undistorted:
            xmin, xmax, ymin, ymax, r2_mono = _fov(camera)
            k1, k2, k3 = np.float32(camera.k1), np.float32(camera.k2), np.float32(camera.k3)
            p1, p2 = np.float32(camera.p1), np.float32(camera.p2)
            x2 = x * x
            y2 = y * y
            r2 = x2 + y2
            out = r2 > r2_mono
            if cull_box:
                out |= (x < xmin) | (x > xmax) | (y < ymin) | (y > ymax)
            np.copyto(x, nan, where=out)
            radial = r2 * k3
            radial += k2
            radial *= r2
            radial += k1
            radial *= r2
            radial += 1
            xy = x * y
            # xd = x radial + 2 p1 x y + p2 (r2 + 2 x^2); yd = y radial + p1 (r2 + 2 y^2) + 2 p2 x y
            xd = x * radial
            x2 *= 2
            x2 += r2
            x2 *= p2
            xd += x2
            yd = y * radial
            y2 *= 2
            y2 += r2
            y2 *= p1
            yd += y2
            xd += xy * (2 * p1)
            xy *= 2 * p2
            yd += xy
            x, y = xd, yd
        x *= np.float32(camera.fx_px)
        x += np.float32(u0)
        y *= np.float32(camera.fy_px)
        y += np.float32(v0)
    return x, y


def project_angles(points_enu: np.ndarray, yaw_deg: float, pitch_deg: float, roll_deg: float,
                   camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    """Pixels (N,) of local points for one pose (NaN behind the camera or outside the view).

    Pixels of the undistorted image for a pinhole camera (``camera.undistorted()``), of
    the original photo for a camera with distortion.
    """
    a = np.radians(np.array([[yaw_deg, pitch_deg, roll_deg]]))
    u, v = _pixels(np.asarray(points_enu, dtype=np.float32), a, camera)
    return u[0], v[0]


def normal_jacobian(points_enu: np.ndarray, angles_deg, camera: Camera, nx: np.ndarray, ny: np.ndarray,
                    step_deg: float = 1e-3) -> np.ndarray:
    """(N, 3) derivatives, px per degree, of each point's pixel position along the unit normal
    (nx, ny) with respect to yaw, pitch and roll (central differences)."""
    a = np.asarray(angles_deg, dtype=float)
    cols = []
    for k in range(3):
        dp, dm = a.copy(), a.copy()
        dp[k] += step_deg
        dm[k] -= step_deg
        up, vp = project_angles(points_enu, *dp, camera)
        um, vm = project_angles(points_enu, *dm, camera)
        cols.append((nx * (up.astype(float) - um) + ny * (vp.astype(float) - vm)) / (2 * step_deg))
    return np.column_stack(cols)


def score_angles(points32: np.ndarray, angles_deg: np.ndarray, camera: Camera, distance_px: np.ndarray,
                 radius_px: float, out_cost: float, chunk: int = 0) -> np.ndarray:
    """S of every angle triple (K, 3) in degrees, in vectorised chunks (same as score.scores).

    The distance field is read at the nearest pixel of each projected point
    (:func:`shoreviz.edges.read_nearest`); off-photo points, and pixels without image
    content, cost the out-of-frame value.
    """
    k = len(angles_deg)
    n = max(1, len(points32))
    if chunk <= 0:
        chunk = max(1, int(2_000_000 // n))
    out = np.empty(k)
    rad = np.radians(angles_deg)
    l2 = np.float32(radius_px) ** 2
    for s in range(0, k, chunk):
        u, v = _pixels(points32, rad[s:s + chunk], camera, cull_box=False)
        d = read_nearest(distance_px, u, v)
        valid = d >= 0
        d *= d
        np.minimum(d, l2, out=d)
        cost = np.where(valid, d, np.float32(out_cost))
        out[s:s + chunk] = cost.sum(axis=-1, dtype=np.float64)
    return out


_STEPS = np.array([-1.0, -0.5, 0.0, 0.5, 1.0])
_OFFSETS = np.stack(np.meshgrid(_STEPS, _STEPS, _STEPS, indexing="ij"), axis=-1).reshape(-1, 3)


def search(points_enu: np.ndarray, camera: Camera, edge_map: EdgeMap,
           initial_deg: tuple[float, float, float], params: SearchParams = SearchParams(),
           uncertainty_px: np.ndarray | None = None,
           refit: Callable[..., tuple[np.ndarray, np.ndarray] | None] | None = None) -> Iterator[Iteration]:
    """Run the coarse-to-fine search, yielding one :class:`Iteration` per level.

    ``points_enu``: densified shoreline (N, 3) in the camera's local level frame;
    ``camera``: the pinhole camera of the undistorted edge map.
    ``uncertainty_px``: optional position uncertainty of each point (e.g. the modelled
    sides of a pier of nominal width). With the robust method a point takes part in a
    level only if its uncertainty is below half the level's radius, unless fewer than
    ``min_certain_fraction`` of the points would remain (a scene of piers only).
    ``refit``: optional hook called after each level but the last as
    ``refit(best_angles_deg, radius_px, next_radius_px)``; it may return new
    ``(points_enu, uncertainty_px)`` of the same shape (e.g. structure sides moved to
    widths estimated at the best angles, :class:`shoreviz.structures.WidthFit`).
    """
    pts = np.asarray(points_enu, dtype=np.float32)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise ValueError("points_enu must be (N, 3)")
    dist = edge_map.distance_px
    r_nom_deg = camera.r_nom_deg
    init = np.asarray(initial_deg, dtype=float)
    parents = init[None, :]
    mode = params.out_of_frame_mode
    w, h = camera.width_px, camera.height_px
    u_prev, v_prev = project_angles(pts, *init, camera)
    levels = sigma_levels_deg(params.sigma_max_deg, r_nom_deg)
    for i, sigma in enumerate(levels, start=1):
        radius = params.radius_factor * sigma / r_nom_deg
        out_cost = out_of_frame_cost(mode, dist, radius, neutral=edge_map.neutral if mode == "neutral" else None)
        cand = (parents[:, None, :] + sigma * _OFFSETS[None, :, :]).reshape(-1, 3)
        if len(parents) > 1:
            lattice = np.rint((cand - init) / (sigma / 2.0)).astype(np.int64)
            _, first = np.unique(lattice, axis=0, return_index=True)
            cand = cand[np.sort(first)]
        keep = np.ones(len(pts), dtype=bool)
        if params.method == "robust" and params.drop_unseen and len(pts):
            # points that stay outside the photo for every candidate of this level add the same
            # out-of-frame cost to all of them: leave them out (then thin the rest)
            m = params.unseen_margin * sigma / r_nom_deg
            with np.errstate(invalid="ignore"):
                near = (u_prev > -m) & (u_prev < w + m) & (v_prev > -m) & (v_prev < h + m)
                if params.common_support:
                    # score every candidate on the same points: those in the photo for all of
                    # them (a shift of up to sigma in pitch and roll, a rotation of sigma in
                    # yaw about the centre), so that no candidate gains by moving chart points
                    # that find no edge out of the photo, or chart points into it to match clutter
                    reach = (math.sqrt(2.0) * sigma / r_nom_deg
                             + math.radians(sigma) * np.hypot(u_prev - w / 2.0, v_prev - h / 2.0))
                    common = (u_prev > reach) & (u_prev < w - 1 - reach) & (v_prev > reach) & (v_prev < h - 1 - reach)
                    if common.sum() >= max(params.min_common_points, params.min_common_fraction * near.sum()):
                        near = common
            if near.any():
                keep &= near
            if uncertainty_px is not None:
                certain = 2.0 * uncertainty_px <= radius
                if certain[keep].mean() >= params.min_certain_fraction:
                    keep &= certain
        level_pts = pts[keep] if not keep.all() else pts
        if params.method == "robust" and params.thin_coarse and len(level_pts):
            stride = max(1, int(radius / params.points_per_radius),
                         int(math.ceil(len(level_pts) / params.max_points)))
            level_pts = level_pts[::stride]
        s = score_angles(level_pts, cand, camera, dist, radius, out_cost)
        order = np.argsort(s, kind="stable")
        parents = cand[order[: params.n_keep]]
        best = parents[0]
        u, v = project_angles(pts, *best, camera)
        u_prev, v_prev = u, v
        d = lookup_distance(dist, u, v)
        st = match_stats(d, radius, out_cost)
        yield Iteration(
            index=i, sigma_deg=sigma, radius_px=radius,
            yaw_deg=float(best[0]), pitch_deg=float(best[1]), roll_deg=float(best[2]),
            score=st.score, d_min_mean_px=st.d_min_mean_px, d_min_std_px=st.d_min_std_px,
            n_points=st.n_points, n_seeking=st.n_seeking, n_found=st.n_found, out_cost=out_cost,
            candidates=np.column_stack([cand, s]), line_u_px=u, line_v_px=v,
            found=~np.isnan(d) & (d < radius), points_enu=pts,
        )
        if refit is not None and i < len(levels):
            new = refit(tuple(map(float, best)), radius, params.radius_factor * levels[i] / r_nom_deg)
            if new is not None:  # structure sides moved by a few px: u_prev still serves the masks
                pts = np.asarray(new[0], dtype=np.float32)
                uncertainty_px = new[1]
