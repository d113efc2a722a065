"""Coarse-to-fine brute-force search over angle corrections (Algorithm 1 of Naus et al.).

At level i the corrections run from -sigma_i to +sigma_i in steps of sigma_i / 2 for each
of yaw, pitch and roll (5^3 = 125 combinations); the neighbourhood radius is
``l_i = radius_factor * sigma_i / r_nom`` px; sigma halves from ``sigma_max`` while
``sigma_i >= r_nom``.

``method="paper"`` is the literal algorithm: one best candidate per level, points
outside the photo dropped. ``method="robust"`` (the default) changes two things that
measurement on cluttered scenes needed: out-of-frame points get a neutral cost and each
level keeps the ``keep_best`` best candidates (each expanded at the next level).
The search runs on any :class:`~shoreviz.cameras.base.CameraModel` and
:class:`~shoreviz.cameras.base.PoseModel`: the drone's yaw, pitch and roll
(:data:`~shoreviz.cameras.pose.ATTITUDE`, the default) or the ship's heading and position.
A level of sigma deg varies parameter k over +-sigma * ``pose.scale[k]`` (5^P candidates
about each parent); internally every parameter is in *search units* (its value over its
scale), so the lattice, the local models and the steps are the same in every dimension.

It also scores each candidate on at most ``max_points`` chart points, chosen from a fixed
pool of evenly spaced ones among those in view, and, where it is exact to
``local_tol_px`` (checked at every level), computes the candidates' pixels from a
per-point second-order model in the three angles (:func:`local_pixel_model`) instead of
projecting each candidate through the lens: the same score, a fraction of the work.

:func:`search` is a generator of frozen :class:`Iteration` results; observers (a
recorder, a progress bar, a test) consume it. Nothing here imports a UI library.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import numpy as np

from ..cameras.base import CameraModel, PoseModel, in_image
from ..cameras.pose import ATTITUDE, pixels, pixels_at
from .edges import EdgeMap, read_nearest
from .params import SearchParams
from .score import MatchStats, lookup_distance, match_stats, out_of_frame_cost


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
    """One level of the search: its best candidate and the statistics the paper plots.

    The statistics over every chart point at the best candidate (the projected line,
    d_min, n_seeking, n_found, S) are computed on first use, by whoever reads them (the
    recorder, the JSON report, the assessment), not by the search itself.
    """

    index: int  # 1-based, as in the paper's figures
    sigma_deg: float
    radius_px: float
    best: tuple[float, ...]  # the level's best parameters, in the pose's units
    out_cost: float  # cost given to each out-of-frame point at this level
    candidates: np.ndarray = field(repr=False)  # (K, P + 1): the parameters and score of every candidate
    points_enu: np.ndarray = field(repr=False)  # (N, 3) the chart points of this level
    camera: CameraModel = field(repr=False)
    distance_px: np.ndarray = field(repr=False)  # the distance field the level was scored on
    pose: PoseModel = field(default=ATTITUDE, repr=False)

    def value(self, name: str) -> float:
        """The best value of the pose parameter ``name`` (e.g. "yaw")."""
        return float(self.best[self.pose.names.index(name)])

    yaw_deg = property(lambda self: self.value("yaw"))
    pitch_deg = property(lambda self: self.value("pitch"))
    roll_deg = property(lambda self: self.value("roll"))

    @functools.cached_property
    def _line(self) -> tuple[np.ndarray, np.ndarray]:
        return pixels_at(self.camera, self.pose, self.points_enu, self.best)

    @property
    def line_u_px(self) -> np.ndarray:
        """Best candidate's projection (N,), NaN where not imaged."""
        return self._line[0]

    @property
    def line_v_px(self) -> np.ndarray:
        """Best candidate's projection (N,), NaN where not imaged."""
        return self._line[1]

    @functools.cached_property
    def d_min_px(self) -> np.ndarray:
        """(N,) distance to the nearest edge of each projected point, NaN off the photo."""
        return lookup_distance(self.distance_px, *self._line)

    @functools.cached_property
    def found(self) -> np.ndarray:
        """(N,) bool: an edge within the radius."""
        return self.d_min_px < self.radius_px

    @functools.cached_property
    def stats(self) -> MatchStats:
        """The paper's per-iteration statistics at the best candidate."""
        return match_stats(self.d_min_px, self.radius_px, self.out_cost)

    score = property(lambda self: self.stats.score)
    d_min_mean_px = property(lambda self: self.stats.d_min_mean_px)
    d_min_std_px = property(lambda self: self.stats.d_min_std_px)
    n_points = property(lambda self: self.stats.n_points)
    n_seeking = property(lambda self: self.stats.n_seeking)
    n_found = property(lambda self: self.stats.n_found)

    def as_dict(self) -> dict:
        """The JSON form (docs/contracts.md): parameters keyed ``<name>_<unit>``."""
        out: dict = {"index": self.index, "sigma_deg": self.sigma_deg, "radius_px": self.radius_px}
        out.update({f"{n}_{u}": float(b) for n, u, b in zip(self.pose.names, self.pose.units, self.best)})
        out.update({
            "score": self.score, "d_min_mean_px": _finite_or_none(self.d_min_mean_px),
            "d_min_std_px": _finite_or_none(self.d_min_std_px),
            "n_seeking": self.n_seeking, "n_found": self.n_found, "n_candidates": int(len(self.candidates)),
        })
        return out


def _finite_or_none(x: float):
    return float(x) if math.isfinite(x) else None


def _cost_sums(distance_px: np.ndarray, u: np.ndarray, v: np.ndarray, l2: np.float32, out_cost: float) -> np.ndarray:
    """sum over each row of min(d, l)^2 at the pixels (u, v) (K, N); ``out_cost`` off the photo
    and on pixels without image content (negative in the field)."""
    out_cost = float(out_cost)
    if 0.0 <= out_cost <= float(l2):  # read off-photo points as sqrt(out_cost): min(d, l)^2 is then out_cost
        d = read_nearest(distance_px, u, v, off_image=math.sqrt(out_cost))
        n_out = (d < 0).view(np.uint8).sum(axis=-1, dtype=np.int64) if d.min(initial=0.0) < 0 else 0
    else:
        d = read_nearest(distance_px, u, v)  # -1 off the photo
        n_out = (d < 0).view(np.uint8).sum(axis=-1, dtype=np.int64)
    if np.any(n_out):
        np.maximum(d, 0, out=d)  # those enter the sum as 0, then as out_cost each
    d *= d
    np.minimum(d, l2, out=d)
    s = d.sum(axis=-1, dtype=np.float64)
    s += n_out * out_cost
    return s


def score_params(points32: np.ndarray, params: np.ndarray, camera: CameraModel, distance_px: np.ndarray,
                 radius_px: float, out_cost: float, pose: PoseModel = ATTITUDE, chunk: int = 0) -> np.ndarray:
    """S of every parameter vector (K, P) of ``pose`` (its units), in vectorised chunks.

    The distance field is read at the nearest pixel of each projected point
    (:func:`shoreviz.matcher.edges.read_nearest`); off-photo points, and pixels without image
    content, cost the out-of-frame value.
    """
    k = len(params)
    n = max(1, len(points32))
    if chunk <= 0:
        chunk = max(1, int(2_000_000 // n))
    out = np.empty(k)
    l2 = np.float32(radius_px) ** 2
    for s in range(0, k, chunk):
        u, v = pixels(camera, pose, points32, params[s:s + chunk])
        out[s:s + chunk] = _cost_sums(distance_px, u, v, l2, out_cost)
    return out


@functools.lru_cache(maxsize=8)
@functools.cache
def _geometry(p: int) -> tuple[tuple[tuple[int, int], ...], np.ndarray, np.ndarray, np.ndarray]:
    """For P parameters: the pairs (i < j), the probe offsets of the local pixel model (in
    steps: the centre, +-e_k, +-(e_i + e_j)), the 2^P cube corners and the 5^P level offsets.
    Built once per P (every local model asked for them: a third of :func:`local_design`'s time),
    read-only."""
    pairs = tuple(itertools.combinations(range(p), 2))
    eye = np.eye(p)
    probes = np.vstack([np.zeros(p), np.repeat(eye, 2, axis=0) * np.tile([1.0, -1.0], p)[:, None]]
                       + [sgn * (eye[i] + eye[j]) for i, j in pairs for sgn in (1.0, -1.0)])
    corners = np.array(list(itertools.product((-1.0, 1.0), repeat=p)))
    offsets = np.stack(np.meshgrid(*([_STEPS] * p), indexing="ij"), axis=-1).reshape(-1, p)
    for a in (probes, corners, offsets):
        a.flags.writeable = False
    return pairs, probes, corners, offsets


def local_design(offsets: np.ndarray) -> np.ndarray:
    """Rows (1, d_k, d_k^2, d_i d_j) of the local pixel model for offsets d (K, P), search units."""
    o = np.asarray(offsets, dtype=np.float64)
    k, p = o.shape
    pairs = _geometry(p)[0]
    a = np.empty((k, 1 + 2 * p + len(pairs)))  # filled column by column: np.column_stack's values, less overhead
    a[:, 0] = 1.0
    a[:, 1:1 + p] = o
    np.multiply(o, o, out=a[:, 1 + p:1 + 2 * p])
    for c, (i, j) in enumerate(pairs, start=1 + 2 * p):
        np.multiply(o[:, i], o[:, j], out=a[:, c])
    return a.astype(np.float32)


def _local_models(x: np.ndarray, step: float) -> np.ndarray:
    """(..., 1 + 2P + P(P-1)/2, N) coefficients of the second-order Taylor model from pixel
    coordinates (..., 1 + 2P + P(P-1), N) at the probe offsets times ``step`` (central
    differences); NaN for a point that any probe puts behind the camera or beyond the lens model."""
    h = float(step)
    n_probe = x.shape[-2]
    p = next(q for q in range(1, 16) if 1 + 2 * q + q * (q - 1) == n_probe)
    pairs = _geometry(p)[0]
    x0 = x[..., :1, :]
    plus, minus = x[..., 1:1 + 2 * p:2, :], x[..., 2:1 + 2 * p:2, :]
    grad = (plus - minus) * np.float32(0.5 / h)
    half_curv = (plus + minus - 2 * x0) * np.float32(0.5 / (h * h))  # (1/2) d2x/dk2
    parts = [x0, grad, half_curv]
    if pairs:
        i, j = np.array(pairs).T
        pair = (x[..., 1 + 2 * p::2, :] + x[..., 2 + 2 * p::2, :] - 2 * x0) * np.float32(1.0 / (h * h))
        parts.append(pair * np.float32(0.5) - half_curv[..., i, :] - half_curv[..., j, :])  # H_ij
    m = np.concatenate(parts, axis=-2)
    bad = ~np.isfinite(x).all(axis=-2, keepdims=True)
    if bad.any():
        m = np.where(bad, np.float32(np.nan), m)
    return m


def local_pixel_model(points32: np.ndarray, centre, step: float, camera: CameraModel,
                      pose: PoseModel = ATTITUDE) -> tuple[np.ndarray, np.ndarray]:
    """Per-point second-order model of the pixel position near ``centre`` (search units, which
    for the drone are degrees): u = A @ mu, v = A @ mv with A = :func:`local_design` of the offsets
    and mu, mv (M, N), from exact projections at the centre, +-``step`` on each axis and on
    each pair of axes (the search's model, :func:`fit_local_models`, without its check). A
    coordinate that a probe could not give (behind the camera, beyond the lens model) is NaN."""
    models, _ = fit_local_models(points32, np.asarray(centre, dtype=float)[None], step, camera, np.inf, pose)
    return models[0, 0], models[1, 0]


def fit_local_models(points32: np.ndarray, centres: np.ndarray, step: float, camera: CameraModel, tol_px: float,
                     pose: PoseModel = ATTITUDE, with_errors: bool = False):
    """Local pixel models about each centre (Q, P) in search units with the given step,
    (2, Q, M, N), and whether each is within ``tol_px`` of exact projection at the 2^P corners
    of its +-step cube (none of them a probe) for every point those corners put in the photo;
    ``with_errors``: also the squared errors there (Q, corners, N), 0 off the photo, NaN for a
    point the model drops."""
    _, probes, corners, _ = _geometry(centres.shape[1])
    n_probe = len(probes)
    probe = np.concatenate([centres[:, None, :] + step * probes[None],
                            centres[:, None, :] + step * corners[None]], axis=1)  # (Q, probes + corners, P)
    u, v = pixels(camera, pose, points32, probe.reshape(-1, centres.shape[1]) * np.asarray(pose.scale))
    x = np.stack([u, v]).reshape(2, len(centres), len(probe[0]), -1)
    models = _local_models(x[:, :, :n_probe], step)
    exact_c = x[:, :, n_probe:]  # (2, Q, corners, N) the corners, projected exactly
    with np.errstate(invalid="ignore"):
        err2 = ((local_design(step * corners) @ models - exact_c) ** 2).sum(axis=0)  # (Q, corners, N)
        inside = in_image(exact_c[0], exact_c[1], camera.width_px, camera.height_px)
        err2 = np.where(inside, err2, 0.0)  # NaN (a point the model drops) stays where it is in the photo
        good = err2.max(axis=(1, 2)) <= tol_px ** 2  # NaN fails
    if with_errors:
        return models, good, err2
    return models, good


def _score_level(points32, parents, cand, owner, sigma, camera, dist, radius, out_cost, params: SearchParams,
                 pose: PoseModel = ATTITUDE):
    """S of a level's candidates (each within +-sigma of its parent, ``owner``), all in search units.

    Exact projection; or (robust, ``local_model``) from local pixel models
    (:func:`local_pixel_model`) checked by :func:`fit_local_models` at ``local_tol_px``: one
    model about the best parent spanning every candidate when it holds, else one per
    parent (step sigma), else exact projection for that parent's candidates.
    """
    scale = np.asarray(pose.scale)
    if params.method == "robust" and params.content_support and len(points32):
        return _score_on_content(points32, parents, cand, owner, sigma, camera, dist, radius, out_cost, params, pose)
    if params.method != "robust" or not params.local_model or not len(points32):
        return score_params(points32, cand * scale, camera, dist, radius, out_cost, pose)
    parents = np.asarray(parents, dtype=np.float64)
    l2 = np.float32(radius) ** 2
    reach = float(np.abs(cand - parents[0]).max())
    if len(parents) > 1 and reach > sigma:
        models, good = fit_local_models(points32, parents[:1], reach, camera, params.local_tol_px, pose)
        if good[0]:
            a = local_design(cand - parents[0])
            return _cost_sums(dist, a @ models[0, 0], a @ models[1, 0], l2, out_cost)
    models, good = fit_local_models(points32, parents, sigma, camera, params.local_tol_px, pose)
    us, vs, rows = [], [], []
    exact = np.zeros(len(cand), dtype=bool)
    for j in range(len(parents)):
        mine = np.flatnonzero(owner == j)
        if not len(mine):
            continue
        if not good[j]:
            exact[mine] = True
            continue
        a = local_design(cand[mine] - parents[j])
        us.append(a @ models[0, j])  # a point NaN in either coordinate reads as off the photo
        vs.append(a @ models[1, j])
        rows.append(mine)
    s = np.empty(len(cand))
    if rows:
        s[np.concatenate(rows)] = _cost_sums(dist, np.vstack(us), np.vstack(vs), l2, out_cost)
    if exact.any():
        s[exact] = score_params(points32, cand[exact] * scale, camera, dist, radius, out_cost, pose)
    return s


def _score_on_content(points32, parents, cand, owner, sigma, camera, dist, radius, out_cost, params: SearchParams,
                      pose: PoseModel = ATTITUDE) -> np.ndarray:
    """:func:`_score_level` with ``content_support``: S of every candidate over the points that all of
    them put on image content (``min_common_fraction`` of them at least; else over every point, the
    out-of-frame value for those off it). A point that some candidates hide behind a
    mask (or push off the photo) and others do not makes their sums incomparable: the neutral value it
    costs there is the expected cost of a random pose, far above a point near the fit at coarse radii."""
    u, v = _level_pixels(points32, parents, cand, owner, sigma, camera, params, pose)
    d = read_nearest(dist, u, v)  # -1 off the photo, on pixels without content, at NaN (a point the model drops)
    off = d < 0
    l2 = np.float32(radius) ** 2
    out_cost = float(out_cost)
    on_all = ~off.any(axis=0)
    n_on = int(np.count_nonzero(on_all))
    if off.any() and n_on and n_on >= params.min_common_fraction * off.shape[1]:
        d = d[:, on_all]
        off = np.zeros(d.shape, dtype=bool)
    n_out = off.sum(axis=-1, dtype=np.int64)
    np.maximum(d, 0, out=d)
    d *= d
    np.minimum(d, l2, out=d)
    np.copyto(d, 0, where=off)
    return d.sum(axis=-1, dtype=np.float64) + n_out * out_cost


def _level_pixels(points32, parents, cand, owner, sigma, camera, params: SearchParams,
                  pose: PoseModel = ATTITUDE) -> tuple[np.ndarray, np.ndarray]:
    """The pixels (K, N) of a level's candidates as :func:`_score_level` computes them: from the local
    pixel model about the best parent, or about each parent, where exact to ``local_tol_px``, else by
    projection."""
    scale = np.asarray(pose.scale)
    cand = np.asarray(cand, dtype=np.float64)
    if not params.local_model:
        return pixels(camera, pose, points32, cand * scale)
    parents = np.asarray(parents, dtype=np.float64)
    reach = float(np.abs(cand - parents[0]).max())
    if len(parents) > 1 and reach > sigma:
        models, good = fit_local_models(points32, parents[:1], reach, camera, params.local_tol_px, pose)
        if good[0]:
            a = local_design(cand - parents[0])
            return a @ models[0, 0], a @ models[1, 0]
    models, good = fit_local_models(points32, parents, sigma, camera, params.local_tol_px, pose)
    u = np.empty((len(cand), len(points32)), dtype=np.float32)
    v = np.empty_like(u)
    for j in range(len(parents)):
        mine = np.flatnonzero(owner == j)
        if not len(mine):
            continue
        if good[j]:
            a = local_design(cand[mine] - parents[j])
            u[mine], v[mine] = a @ models[0, j], a @ models[1, j]
        else:
            u[mine], v[mine] = pixels(camera, pose, points32, cand[mine] * scale)
    return u, v


def _level_candidates(parents: np.ndarray, offsets: np.ndarray, sigma: float,
                      init: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A level's candidates (search units): each parent's lattice of offsets at step sigma, and
    the parent each comes from (``owner``); where neighbouring parents' candidates coincide on
    the level's lattice, the first is kept."""
    n_par = parents.shape[1]
    cand = (parents[:, None, :] + sigma * offsets[None, :, :]).reshape(-1, n_par)
    owner = np.repeat(np.arange(len(parents)), len(offsets))
    if len(parents) > 1:
        lattice = np.rint((cand - init) / (sigma / 2.0)).astype(np.int64)
        lattice -= lattice.min(axis=0)
        span = lattice.max(axis=0) + 1
        key = lattice[:, 0]
        for k in range(1, n_par):
            key = key * span[k] + lattice[:, k]
        _, first = np.unique(key, return_index=True)
        first = np.sort(first)
        cand, owner = cand[first], owner[first]
    return cand, owner


def _seen_points(u_prev, v_prev, pool_unc, sigma: float, radius: float, camera: CameraModel, s0: int,
                 params: SearchParams) -> np.ndarray | None:
    """Indices of the pool's points a level scores (None: all), from their pixels at the previous best.

    Points that stay outside the photo for every candidate of this level add the same
    out-of-frame cost to all of them: they are left out. With ``common_support`` every
    candidate is scored on the same points: those in the photo for all of them (a shift of up
    to sigma in pitch and roll, a rotation of sigma in yaw - or heading - about the image
    centre), so that no candidate gains by moving chart points that find no edge out of the
    photo, or chart points into it to match clutter. Uncertain points (``2 unc > radius``) are
    left out unless too few certain ones remain.
    """
    w, h, r_nom_deg = camera.width_px, camera.height_px, camera.r_nom_deg
    keep = np.ones(len(u_prev), dtype=bool)
    m = params.unseen_margin * sigma / r_nom_deg
    with np.errstate(invalid="ignore"):
        near = (u_prev > -m) & (u_prev < w + m) & (v_prev > -m) & (v_prev < h + m)
        if params.common_support:
            reach = (math.sqrt(2.0) * sigma / r_nom_deg
                     + math.radians(sigma) * np.hypot(u_prev - w / 2.0, v_prev - h / 2.0))
            common = (u_prev > reach) & (u_prev < w - 1 - reach) & (v_prev > reach) & (v_prev < h - 1 - reach)
            if common.sum() >= max(params.min_common_points / s0, params.min_common_fraction * near.sum()):
                near = common
    if near.any():
        keep &= near
    if pool_unc is not None:
        certain = 2.0 * pool_unc <= radius
        if certain[keep].mean() >= params.min_certain_fraction:
            keep &= certain
    return None if keep.all() else np.flatnonzero(keep)


def _thinned(idx: np.ndarray | None, n_pool: int, radius: float, s0: int, params: SearchParams) -> np.ndarray | None:
    """The robust method's thinning of a level's points (indices into the pool, None: all):
    ``points_per_radius`` per radius and at most ``max_points``."""
    n_level = n_pool if idx is None else len(idx)
    if not n_level:
        return idx
    stride = max(1, int(radius / params.points_per_radius / s0), int(math.ceil(n_level / params.max_points)))
    if stride > 1:
        return np.arange(0, n_level, stride) if idx is None else idx[::stride]
    return idx


_STEPS = np.array([-1.0, -0.5, 0.0, 0.5, 1.0])


def search(points_enu: np.ndarray, camera: CameraModel, edge_map: EdgeMap,
           initial: tuple[float, ...], params: SearchParams = SearchParams(),
           uncertainty_px: np.ndarray | None = None,
           refit: Callable[..., tuple[np.ndarray, np.ndarray] | None] | None = None,
           pose: PoseModel = ATTITUDE) -> Iterator[Iteration]:
    """Run the coarse-to-fine search, yielding one :class:`Iteration` per level.

    ``points_enu``: densified shoreline (N, 3) in the camera's local level frame;
    ``camera``: the camera model whose pixels the edge map is in; ``initial``: the starting
    parameters of ``pose`` (the drone's yaw, pitch, roll in degrees by default).
    ``uncertainty_px``: optional position uncertainty of each point (e.g. the modelled
    sides of a pier of nominal width). With the robust method a point takes part in a
    level only if its uncertainty is below half the level's radius, unless fewer than
    ``min_certain_fraction`` of the points would remain (a scene of piers only).
    ``refit``: optional hook called after each level but the last as
    ``refit(best_params, radius_px, next_radius_px)``; it may return new
    ``(points_enu, uncertainty_px)`` of the same shape (e.g. structure sides moved to
    widths estimated at the best angles, :class:`shoreviz.drone.structures.WidthFit`).
    """
    pts = np.asarray(points_enu, dtype=np.float32)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise ValueError("points_enu must be (N, 3)")
    dist = edge_map.distance_px
    r_nom_deg = camera.r_nom_deg
    scale = np.asarray(pose.scale, dtype=float)
    init = np.asarray(initial, dtype=float) / scale  # search units
    n_par = len(init)
    offsets = _geometry(n_par)[3]
    parents = init[None, :]
    mode = params.out_of_frame_mode
    robust = params.method == "robust"
    # the robust method scores at most max_points per candidate: it selects them from a pool
    # of evenly spaced chart points (pool stride s0), and tracks only the pool between levels
    s0 = max(1, len(pts) // params.pool_points) if robust and params.thin_coarse else 1
    pool = None if s0 == 1 else np.arange(0, len(pts), s0)

    def in_pool(a):
        return a if a is None or pool is None else np.asarray(a)[pool]

    pool_pts, pool_unc = in_pool(pts), in_pool(uncertainty_px)
    masks = robust and params.drop_unseen and len(pts)

    def pool_pixels(at):  # at: search units
        return pixels_at(camera, pose, pool_pts, np.asarray(at, dtype=float) * scale)

    u_prev, v_prev = pool_pixels(init) if masks else (None, None)
    levels = sigma_levels_deg(params.sigma_max_deg, r_nom_deg)
    for i, sigma in enumerate(levels, start=1):
        radius = params.radius_factor * sigma / r_nom_deg
        out_cost = out_of_frame_cost(mode, dist, radius, neutral=edge_map.neutral if mode == "neutral" else None)
        cand, owner = _level_candidates(parents, offsets, sigma, init)
        # indices into the pool of the points scored at this level (None: all)
        idx = (_seen_points(u_prev, v_prev, pool_unc, sigma, radius, camera, s0, params) if masks else None)
        if robust and params.thin_coarse:
            idx = _thinned(idx, len(pool_pts), radius, s0, params)
        level_pts = pool_pts if idx is None else pool_pts[idx]
        s = _score_level(level_pts, parents, cand, owner, sigma, camera, dist, radius, out_cost, params, pose)
        order = np.argsort(s, kind="stable")
        parents = cand[order[: params.n_keep]]
        best = parents[0]
        if masks:
            u_prev, v_prev = pool_pixels(best)
        best_params = tuple(map(float, best * scale))
        yield Iteration(
            index=i, sigma_deg=sigma, radius_px=radius, best=best_params, out_cost=out_cost,
            candidates=np.column_stack([cand * scale, s]), points_enu=pts, camera=camera, distance_px=dist,
            pose=pose,
        )
        if refit is not None and i < len(levels):
            new = refit(best_params, radius, params.radius_factor * levels[i] / r_nom_deg)
            if new is not None:  # structure sides moved by a few px: u_prev still serves the masks
                pts = np.asarray(new[0], dtype=np.float32)
                pool_pts, pool_unc = in_pool(pts), in_pool(new[1])
