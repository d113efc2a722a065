"""Trust: may this answer be believed? Decided after the match, from the cost itself.

The eigenvalue ratio and the linearised std of :mod:`shoreviz.matcher.observability` describe the
cost *at* the answer. They cannot see a second basin a structure-width away (a chart line
snapped onto the neighbouring parallel edge), nor a valley that stays flat for degrees (a
straight shore). This module measures both on the cost:

* **Cost.** The truncated quadratic of the search, sum of min(d, l)^2 over a fixed set of
  chart points (those in the photo at the answer, evenly thinned), with the distance field
  read *bilinearly* (the nearest-pixel read of the search is piecewise constant below a
  pixel) at the final level's radius (at least ``min_radius_px``). A point off the photo
  costs l^2, as one with no edge.
* **Valley.** Along the weakest direction of the normal matrix and the next one, the cost is
  scanned over +-sigma_max. The half-width is half the distance between the first offsets,
  on either side, at which the cost has risen by ``n_matched * valley_rise_px^2``: as much
  as if every chart point matched at the answer had moved by ``valley_rise_px`` (rms). In
  a quadratic valley that is valley_rise_px over the direction's rms sensitivity (px/deg);
  in a flat one it is as wide as the flat part. ``degenerate`` is decided by that width
  against the tolerance, not by the eigenvalue ratio.
* **Ambiguity.** The best *distinct* runner-up basin: seeds are the best candidates of every
  search level that move the chart line by more than ``distinct_px`` (median over the
  points), and the local minima of 1-D cost scans along the three eigen-directions over
  +-sigma_max (a parallel edge lies along a well-observed direction). Each seed is descended
  by a short coarse-to-fine search that cannot reach back to the answer, polished, and kept
  if it is still distinct and a barrier separates it from the answer. Both are scored on the
  same points at the same radius; ``runner_up_ratio`` is the runner-up's matched share
  (1 - S / (n l^2)) over the answer's. A ratio at or above ``ambiguous_ratio`` is
  ``ambiguous``.
* **Honest std.** Along each scanned direction the std is at least half-width /
  ``rise_sigmas`` (1: the valley counts as +-1 std; the linearised std is a floor); an
  ambiguous answer's std also covers the runner-up (|difference| / sqrt 2 per angle: the rms error of a 50/50 choice).
* **Match.** ``match_share``: the share of the chart points in the photo at the answer (the
  answer's points, structure sides at their final widths) whose nearest Canny edge lies
  within ``match_radius_px``.

Thresholds are calibrated with ``benchmarks/calibrate_trust.py`` (see docs/background/trust.md,
"How the thresholds were set").
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from ..cameras.base import CameraModel as Camera
from ..cameras.pose import ATTITUDE, pixels, pixels_at
from ..geo.frames import wrap_deg
from .edges import EdgeMap
from .search import Method, SearchParams, search

NAMES = ("yaw", "pitch", "roll")
STATUSES = ("ok", "degenerate", "ambiguous")


@dataclass(frozen=True)
class TrustParams:
    """Parameters of the trust decision (calibrated: ``benchmarks/calibrate_trust.py``)."""

    enabled: bool = True
    tolerance_deg: float = 0.05  # degenerate when the valley half-width exceeds this (--tolerance)
    # the valley's edge: where the cost has risen as much as if every matched point had moved by this
    # (rms, px), about the common edge bias of observability's systematic floor (0.04 px); calibrated in
    # benchmarks/calibrate_trust.py (0.06 flags right answers on straight quays charted exactly, 0.03-0.05 none)
    valley_rise_px: float = 0.05
    # ... plus this per unmatched chart point (see valley_rise); benchmarks/calibrate_trust.py: 0 leaves two
    # wrong answers (gently curved shores drawn off their charted line) ok, 0.05-0.2 none
    unmatched_rise_px2: float = 0.1
    barrier_rise_px: float = 0.2  # a runner-up is another basin when the straight path to it rises by this much more
    # the valley's half-width counts as this many std (the honest std's lower bound); calibrated against truth
    # in benchmarks/calibrate_trust.py: 2 left not-ok errors within 2 std only 60% of the time, 1 gives 84%
    rise_sigmas: float = 1.0
    # a runner-up whose matched share is at least this fraction of the answer's makes the answer ambiguous;
    # calibrated in benchmarks/calibrate_trust.py (2026-12-15): the right answers' distinct runner-ups reached
    # 0.745 (one, flagged), 0.640 and 0.623, a wrong answer's 0.658 - a thin margin, see docs/background/trust.md
    ambiguous_ratio: float = 0.65
    distinct_px: float = 6.0  # a runner-up is another basin when it moves the chart line by more (median px)
    distinct_radii: float = 4.0  # ... and by more than this many final radii
    min_radius_px: float = 1.5  # the cost's radius: the final level's, at least this
    scan_radius_px: float = 4.0  # the radius of the 1-D scans that look for other basins
    max_points: int = 3000  # chart points of the cost (evenly thinned)
    max_seeds: int = 6  # runner-up seeds descended
    min_match_share: float = 0.5  # low_match below this share ...
    match_radius_px: float = 2.0  # ... of chart points with an edge within this radius at the answer

    def __post_init__(self):
        if not self.tolerance_deg > 0:
            raise ValueError(f"--tolerance must be positive (deg), not {self.tolerance_deg}")


@dataclass(frozen=True, eq=False)
class Valley:
    """The cost along one direction through the answer."""

    direction: tuple[float, ...]  # unit, (yaw, pitch, roll)
    words: str
    halfwidth_deg: float  # half the distance between the rise crossings (sigma_max when none is reached)
    saturated: bool  # no rise within the scan on at least one side
    offsets_deg: np.ndarray = field(repr=False)  # (M,) ascending
    cost: np.ndarray = field(repr=False)  # (M,) S at each offset minus S at the answer
    rise: float = 0.0  # the cost rise that marks the valley's edge

    def as_dict(self) -> dict:
        """The JSON form (README, ``trust.valleys``)."""
        return {"direction": {f"{n}": float(c) for n, c in zip(NAMES, self.direction)}, "words": self.words,
                "halfwidth_deg": float(self.halfwidth_deg), "saturated": self.saturated, "rise": float(self.rise)}


@dataclass(frozen=True, eq=False)
class Ambiguity:
    """The best distinct runner-up basin."""

    runner_up_deg: tuple[float, ...] | None
    runner_up_ratio: float  # matched share of the runner-up / the answer's (0 when none)
    best_share: float  # the answer's matched share 1 - S / (n l^2)
    runner_up_share: float
    displacement_px: float  # median move of the chart line from the answer to the runner-up
    source: str  # "level <i>" or "scan <direction>" or "none"
    n_seeds: int

    def as_dict(self) -> dict:
        """The JSON form (README, ``trust.ambiguity``)."""
        ru = None if self.runner_up_deg is None else dict(zip(("yaw_deg", "pitch_deg", "roll_deg"),
                                                              map(float, self.runner_up_deg)))
        return {"runner_up": ru, "runner_up_ratio": float(self.runner_up_ratio), "best_share": float(self.best_share),
                "runner_up_share": float(self.runner_up_share), "displacement_px": float(self.displacement_px),
                "source": self.source, "n_seeds": self.n_seeds}


@dataclass(frozen=True, eq=False)
class Trust:
    """The trust decision and the measurements it was made from."""

    status: str  # "ok", "degenerate" or "ambiguous"
    n_matched: int  # cost points within the radius at the answer
    reasons: tuple[str, ...]  # "runner_up", "low_match" (-> ambiguous), "wide_valley" (-> degenerate)
    tolerance_deg: float
    radius_px: float
    n_points: int
    match_share: float
    match_radius_px: float
    valleys: tuple[Valley, ...]
    ambiguity: Ambiguity
    std_deg: np.ndarray  # (3,) honest std (>= the linearised one)
    linearised_std_deg: np.ndarray

    @property
    def valley_halfwidth_deg(self) -> float:
        """The wider of the scanned valleys' half-widths (deg)."""
        return max((v.halfwidth_deg for v in self.valleys), default=0.0)

    def as_dict(self) -> dict:
        """The JSON form (README, ``trust``)."""
        return {
            "status": self.status, "reasons": list(self.reasons), "tolerance_deg": self.tolerance_deg,
            "radius_px": self.radius_px,
            "n_points": self.n_points, "n_matched": self.n_matched, "match_share": float(self.match_share),
            "match_radius_px": self.match_radius_px,
            "valley_halfwidth_deg": float(self.valley_halfwidth_deg),
            "valleys": [v.as_dict() for v in self.valleys],
            "ambiguity": self.ambiguity.as_dict(),
            "std_deg": _std_dict(self.std_deg), "linearised_std_deg": _std_dict(self.linearised_std_deg),
        }


def _std_dict(s) -> dict:
    return {f"{n}_deg": (float(x) if math.isfinite(x) else None) for n, x in zip(NAMES, s)}


def describe(vec) -> str:
    """A unit combination of (yaw, pitch, roll) in words (as the observability's)."""
    from .observability import describe as words

    return words(np.asarray(vec, dtype=float))


# --------------------------------------------------------------------------- the cost
class Cost:
    """Truncated quadratic cost of poses on a fixed set of chart points, bilinear read."""

    def __init__(self, points_enu: np.ndarray, camera: Camera, distance_px: np.ndarray, radius_px: float):
        self.points = np.asarray(points_enu, dtype=np.float32)
        self.camera = camera
        self.field = np.ascontiguousarray(distance_px, dtype=np.float32)
        self.radius_px = float(radius_px)
        self.n = len(self.points)

    def pixels(self, angles_deg) -> tuple[np.ndarray, np.ndarray]:
        """Pixels (N,) of the cost's points at one pose."""
        return pixels_at(self.camera, ATTITUDE, self.points, np.asarray(angles_deg, dtype=float))

    def distances(self, angles_deg) -> np.ndarray:
        """(N,) bilinear distance to the nearest edge, NaN off the photo or without content."""
        u, v = self.pixels(angles_deg)
        d = _bilinear(self.field, u, v)
        return d

    def __call__(self, angles_deg: np.ndarray, radius_px: float | None = None) -> np.ndarray:
        """S of each pose (K, 3) (or one pose (3,))."""
        a = np.atleast_2d(np.asarray(angles_deg, dtype=float))
        l2 = (self.radius_px if radius_px is None else float(radius_px)) ** 2
        out = np.empty(len(a))
        chunk = max(1, 2_000_000 // max(self.n, 1))
        for s in range(0, len(a), chunk):
            u, v = pixels(self.camera, ATTITUDE, self.points, a[s:s + chunk])
            d = _bilinear(self.field, u.reshape(-1), v.reshape(-1)).reshape(u.shape)
            out[s:s + chunk] = np.sum(np.where(np.isfinite(d), np.minimum(d * d, l2), l2), axis=1)
        return out

    def share(self, angles_deg, radius_px: float | None = None) -> float:
        """Matched share 1 - S / (n l^2) of one pose."""
        r = self.radius_px if radius_px is None else float(radius_px)
        return float(1.0 - self(np.asarray(angles_deg, dtype=float)[None], r)[0] / max(self.n * r * r, 1e-12))

    def displacement_px(self, a_deg, b_deg) -> float:
        """Median move (px) of the points in the photo at both poses."""
        ua, va = self.pixels(a_deg)
        ub, vb = self.pixels(b_deg)
        m = np.hypot(ub.astype(float) - ua, vb.astype(float) - va)
        m = m[np.isfinite(m)]
        return float(np.median(m)) if len(m) else float("inf")


def _bilinear(field_px: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Bilinear read of the distance field, NaN off the photo or next to pixels without content."""
    n = len(u)
    if n == 0:
        return np.zeros(0, np.float32)
    cols = min(n, 30000)
    rows = -(-n // cols)
    uu = np.full(rows * cols, -10.0, np.float32)
    vv = np.full(rows * cols, -10.0, np.float32)
    uu[:n] = np.nan_to_num(u, nan=-10.0)
    vv[:n] = np.nan_to_num(v, nan=-10.0)
    d = cv2.remap(field_px, uu.reshape(rows, cols), vv.reshape(rows, cols), cv2.INTER_LINEAR,
                  borderMode=cv2.BORDER_CONSTANT, borderValue=-1.0).reshape(-1)[:n]
    h, w = field_px.shape
    bad = ~np.isfinite(u) | ~np.isfinite(v) | (u < 0) | (v < 0) | (u > w - 1) | (v > h - 1) | (d < 0)
    # a bilinear mix with a negative (no content) pixel is not a distance
    return np.where(bad, np.nan, d).astype(np.float32)


# --------------------------------------------------------------------------- valley
def _offsets(sigma_max_deg: float) -> np.ndarray:
    fine = np.arange(0.0025, 0.1, 0.0025)
    mid = np.arange(0.1, 1.0, 0.01)
    far = np.arange(1.0, sigma_max_deg + 1e-9, 0.05)
    pos = np.concatenate([fine, mid, far])
    pos = pos[pos <= sigma_max_deg + 1e-9]
    return np.concatenate([-pos[::-1], [0.0], pos])


def _spacing_px(cost: Cost, angles) -> float:
    u, v = cost.pixels(angles)
    ok = np.isfinite(u)
    u, v = u[ok].astype(float), v[ok].astype(float)
    return float(np.median(np.hypot(np.diff(u), np.diff(v)))) if len(u) > 2 else 1.0


def valley(cost: Cost, answer_deg, direction, sigma_max_deg: float, rise: float,
           across: np.ndarray | None = None, across_step_deg=None) -> Valley:
    """Walk the cost's valley along a unit direction from the answer over +-sigma_max.

    At each offset t along ``direction`` the cost is minimised over small moves along the
    two ``across`` directions (columns; steps ``across_step_deg``), starting from the
    previous offset's: a valley that bends in angle space (a straight shore's does) is
    followed, not left. The walk on a side stops once the cost is 4 rises up.
    """
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    if d[np.argmax(np.abs(d))] < 0:
        d = -d
    ans = np.asarray(answer_deg, dtype=float)
    t_all = _offsets(sigma_max_deg)
    mid = len(t_all) // 2
    pos = t_all[mid + 1:]
    s0 = float(cost(ans[None])[0])
    prof = {0.0: 0.0}
    grid = None
    if across is not None:
        g = np.stack(np.meshgrid([-1.0, 0.0, 1.0], [-1.0, 0.0, 1.0], indexing="ij"), -1).reshape(-1, 2)
        grid = g
    for side in (1.0, -1.0):
        o = np.zeros(3)
        for t in pos:
            p = ans + side * t * d + o
            if grid is None or across is None:
                c = float(cost(p[None])[0])
            else:
                best_c = np.inf
                for h in (1.0, 0.5):
                    moves = (grid * (h * np.asarray(across_step_deg))[None]) @ across.T
                    cs = cost(p[None] + moves)
                    j = int(np.argmin(cs))
                    if cs[j] < best_c:
                        best_c = float(cs[j])
                        p = p + moves[j]
                c = best_c
                o = p - (ans + side * t * d)
            prof[side * t] = c - s0
            if c - s0 > 4.0 * rise:
                break
    t = np.array(sorted(prof))
    s = np.array([prof[x] for x in t])
    hw, saturated = halfwidth(t, s, rise, sigma_max_deg)
    return Valley(tuple(map(float, d)), describe(d), hw, saturated, t, s, float(rise))


def valley_rise(n_matched: int, match_share: float, params: TrustParams) -> float:
    """The cost rise that marks a valley's edge: ``n_matched * valley_rise_px^2`` (every
    matched point moved by valley_rise_px), plus ``unmatched_rise_px2`` for each chart point
    that finds no edge (estimated from the match share: n_matched (1 - m) / m). Unmatched
    points are a pool of noise: as the pose moves, clutter enters and leaves their radius,
    so where the chart fits the photo poorly, small rises of the cost are not evidence."""
    m = min(max(float(match_share), 0.05), 1.0)
    n = max(int(n_matched), 1)
    return n * params.valley_rise_px ** 2 + n * (1.0 - m) / m * params.unmatched_rise_px2


def halfwidth(t: np.ndarray, s: np.ndarray, rise: float, sigma_max_deg: float) -> tuple[float, bool]:
    """Half the distance between the first offsets either side of 0 where the profile s(t)
    (ascending t, s(0) = 0) exceeds ``rise`` (linearly interpolated; sigma_max on a side
    where it never does), and whether a side never did."""
    t = np.asarray(t, dtype=float)
    s = np.asarray(s, dtype=float)
    mid = int(np.flatnonzero(t == 0.0)[0])
    over = s > rise
    right = np.flatnonzero(over[mid:])
    left = np.flatnonzero(over[:mid + 1][::-1])
    saturated = not (len(right) and len(left))

    def crossing(idx, side):
        if not len(idx):
            return float(sigma_max_deg)
        j = mid + side * int(idx[0])
        jp = j - side
        a0, a1 = s[jp], s[j]
        f = (rise - a0) / (a1 - a0) if a1 > a0 else 1.0
        return float(abs(t[jp] + f * (t[j] - t[jp])))

    return 0.5 * (crossing(right, 1) + crossing(left, -1)), saturated


# --------------------------------------------------------------------------- runner-up
def _local_minima(t: np.ndarray, s: np.ndarray, window: int) -> np.ndarray:
    """Indices of strict local minima of s within +-window samples."""
    out = []
    for i in range(len(s)):
        lo, hi = max(0, i - window), min(len(s), i + window + 1)
        if s[i] <= s[lo:hi].min() and np.isfinite(s[i]):
            out.append(i)
    return np.array(out, dtype=int)


def _descend(points_enu, camera: Camera, edge_map: EdgeMap, seed_deg, sigma_deg: float,
             search_params: SearchParams, uncertainty_px) -> tuple[float, ...] | None:
    """A short coarse-to-fine search from a seed, starting at ``sigma_deg``."""
    if sigma_deg < camera.r_nom_deg:
        return tuple(map(float, seed_deg))
    p = SearchParams(method=Method.ROBUST, sigma_max_deg=float(sigma_deg), radius_factor=search_params.radius_factor,
                     keep_best=2, common_support=search_params.common_support)
    last = None
    for it in search(points_enu, camera, edge_map, tuple(map(float, seed_deg)), p, uncertainty_px=uncertainty_px):
        last = it
    return None if last is None else tuple(map(float, last.best))


def _polish(cost: Cost, a_deg, step_deg: float) -> np.ndarray:
    """The best of a 3^3 grid around a pose: a grid answer to a fraction of its step."""
    a = np.asarray(a_deg, dtype=float)
    g = np.stack(np.meshgrid(*([np.array([-1.0, 0.0, 1.0])] * 3), indexing="ij"), -1).reshape(-1, 3)
    s = cost(a[None] + step_deg * g)
    return a + step_deg * g[int(np.argmin(s))]


def _angle_gap(a, b) -> float:
    d = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    d[0] = float(wrap_deg(d[0]))
    return float(np.abs(d).max())


def ambiguity(cost: Cost, answer_deg, iterations, eigenvectors: np.ndarray, camera: Camera, edge_map: EdgeMap,
              points_enu: np.ndarray, uncertainty_px, search_params: SearchParams, params: TrustParams,
              rise: float) -> Ambiguity:
    """The best distinct runner-up basin (see the module docstring)."""
    ans = np.asarray(answer_deg, dtype=float)
    distinct = max(params.distinct_px, params.distinct_radii * cost.radius_px)
    seeds: list[tuple[np.ndarray, float, str]] = []  # (angles, start sigma, source)
    # 1. every level's best distinct candidates (the search prunes to keep_best; others survive here)
    for it in iterations[1:]:
        c = it.candidates
        order = np.argsort(c[:, 3], kind="stable")[:40]
        for j in order:
            if cost.displacement_px(c[j, :3], ans) > distinct:
                seeds.append((c[j, :3].copy(), it.sigma_deg / 2.0, f"level {it.index}"))
                break
    # 2. local minima of 1-D scans along the eigen-directions at a moderate radius
    sigma_max = search_params.sigma_max_deg
    step = camera.r_nom_deg  # about a pixel
    t = np.arange(-sigma_max, sigma_max + 1e-9, step)
    sub = Cost(cost.points[:: max(1, cost.n // 600)], cost.camera, cost.field, params.scan_radius_px)
    window = max(1, round(params.scan_radius_px * camera.r_nom_deg / step))
    scan_seeds = []
    for k in range(3):
        d = eigenvectors[:, k] / np.linalg.norm(eigenvectors[:, k])
        poses = ans[None] + t[:, None] * d[None]
        s = sub(poses)
        for i in _local_minima(t, s, window):
            if cost.displacement_px(poses[i], ans) > distinct:
                scan_seeds.append((s[i], poses[i], f"scan {NAMES[int(np.argmax(np.abs(d)))]}-like direction {k}"))
    scan_seeds.sort(key=lambda x: x[0])
    for _, p, src in scan_seeds[:3]:
        seeds.append((p, 4.0 * camera.r_nom_deg, src))
    # dedupe seeds closer than a few steps to each other
    kept: list[tuple[np.ndarray, float, str]] = []
    for s_ang, sig, src in seeds:
        if all(_angle_gap(s_ang, k[0]) > 2 * camera.r_nom_deg for k in kept):
            kept.append((s_ang, sig, src))
    kept = kept[: params.max_seeds]
    best_share = cost.share(ans)
    s_ans = cost(ans[None])[0]
    best: tuple = (None, 0.0, 0.0, 0.0, "none")
    for s_ang, sig, src in kept:
        gap = _angle_gap(s_ang, ans)
        start = min(sig, gap / 4.0)  # the descent's total reach stays below half the gap
        found = _descend(points_enu, camera, edge_map, s_ang, start, search_params, uncertainty_px)
        if found is None:
            continue
        end = _polish(cost, found, camera.r_nom_deg / 4.0)
        disp = cost.displacement_px(end, ans)
        if disp <= distinct:
            continue
        # a barrier on the straight path from the answer: otherwise it is the same valley
        path = ans[None] + np.linspace(0.0, 1.0, 17)[1:-1, None] * (end - ans)[None]
        s_end = cost(end[None])[0]
        if cost(path).max() <= max(s_end, s_ans) + rise:
            continue
        share = cost.share(end)
        ratio = share / best_share if best_share > 0 else 0.0
        if ratio > best[1]:
            best = (tuple(map(float, end)), ratio, share, disp, src)
    return Ambiguity(best[0], float(best[1]), best_share, float(best[2]), float(best[3]), best[4], len(kept))


# --------------------------------------------------------------------------- decision
def assess_trust(points_enu: np.ndarray, uncertainty_px, camera: Camera, edge_map: EdgeMap, answer_deg,
                 iterations, observability, search_params: SearchParams,
                 params: TrustParams = TrustParams()) -> Trust | None:
    """Valley widths, the runner-up and the honest std at the answer; the status they give.

    ``points_enu``: the answer's chart points (structure sides at their final widths);
    ``observability``: the normal matrix at the answer (its eigenvectors are the scan
    directions, its sigma the noise level); None when there is none (too few points).
    """
    if observability is None or not iterations:
        return None
    ans = np.asarray(answer_deg, dtype=float)
    pts = np.asarray(points_enu, dtype=np.float32)
    h, w = edge_map.distance_px.shape
    u, v = pixels_at(camera, ATTITUDE, pts, ans)
    inside = np.isfinite(u) & (u >= 0) & (u <= w - 1) & (v >= 0) & (v <= h - 1)
    if inside.sum() < 20:
        return None
    # match share at the answer: the answer's points in the photo with an edge within match_radius_px
    d_all = _bilinear(edge_map.distance_px, u[inside], v[inside])
    match_share = float(np.mean(np.nan_to_num(d_all, nan=np.inf) <= params.match_radius_px))
    sel = np.flatnonzero(inside)
    sel = sel[:: max(1, math.ceil(len(sel) / params.max_points))]
    last = iterations[-1]
    radius = max(float(last.radius_px), params.min_radius_px)
    cost = Cost(pts[sel], camera, edge_map.distance_px, radius)
    # the cost rise that marks a valley's edge: the matched points moved by valley_rise_px rms
    # (for a point within the radius, min(d, l)^2 grows by the square of its move)
    d0 = cost.distances(ans)
    n_matched = int(np.count_nonzero(np.nan_to_num(d0, nan=np.inf) < radius))
    rise = valley_rise(n_matched, match_share, params)
    evec = np.asarray(observability.eigenvectors, dtype=float)
    sigma_max = search_params.sigma_max_deg
    # steps across the valley: what moves the matched points by about 0.5 px along each other direction
    sens = np.sqrt(np.maximum(np.asarray(observability.eigenvalues, dtype=float), 1e-12)
                   / max(observability.n_points, 1))
    step = np.minimum(0.5 / sens, 0.05)
    valleys = tuple(valley(cost, ans, evec[:, k], sigma_max, rise, across=evec[:, [i for i in range(3) if i != k]],
                           across_step_deg=step[[i for i in range(3) if i != k]]) for k in (0, 1))
    barrier = max(n_matched, 1) * params.barrier_rise_px ** 2
    amb = ambiguity(cost, ans, iterations, evec, camera, edge_map, pts, uncertainty_px, search_params, params,
                    barrier)
    lin = np.asarray(observability.std_deg, dtype=float)
    diff = None
    if amb.runner_up_deg is not None:
        diff = np.asarray(amb.runner_up_deg) - ans
        diff[0] = float(wrap_deg(diff[0]))
    status, reasons, std = decide([vl.halfwidth_deg for vl in valleys], [vl.direction for vl in valleys],
                                  amb.runner_up_ratio, diff, match_share, lin, params)
    return Trust(status, n_matched, reasons, params.tolerance_deg, radius, cost.n, match_share, params.match_radius_px,
                 valleys, amb, std, lin)


def decide(halfwidths_deg, directions, runner_up_ratio: float, runner_up_diff_deg, match_share: float,
           linearised_std_deg, params: TrustParams = TrustParams()) -> tuple[str, tuple[str, ...], np.ndarray]:
    """The status, its reasons and the honest std from the measurements (a pure function, so
    that ``benchmarks/calibrate_trust.py`` can re-decide stored measurements).

    * ``runner_up``: a distinct runner-up with a ratio >= ``ambiguous_ratio`` -> ambiguous
      (unless it lies along a wide valley, within 45 deg of its direction: then degenerate);
    * ``wide_valley``: a valley half-width > ``tolerance_deg`` -> degenerate;
    * ``low_match``: a match share < ``min_match_share`` -> ambiguous (a partial fit may be
      of the wrong thing), or degenerate with a wide valley.

    The std is at least halfwidth / ``rise_sigmas`` along each scanned direction (the
    linearised std is a floor) and, with a runner-up, |difference| / sqrt 2 per angle.
    """
    lin = np.asarray(linearised_std_deg, dtype=float)
    var = np.zeros(len(lin))
    for hw, d in zip(halfwidths_deg, directions):
        var += (float(hw) / params.rise_sigmas) ** 2 * np.asarray(d, dtype=float) ** 2
    std = np.maximum(lin, np.sqrt(var))
    reasons = []
    if runner_up_diff_deg is not None and runner_up_ratio >= params.ambiguous_ratio:
        reasons.append("runner_up")
        std = np.maximum(std, np.abs(np.asarray(runner_up_diff_deg, dtype=float)) / math.sqrt(2.0))
    if match_share < params.min_match_share:
        reasons.append("low_match")  # most of the chart line finds no edge: a partial fit, maybe of the wrong thing
    if max(halfwidths_deg, default=0.0) > params.tolerance_deg:
        reasons.append("wide_valley")
    along = False  # a runner-up that lies along a wide valley is that valley's other end, not another basin
    if "runner_up" in reasons and "wide_valley" in reasons:
        diff = np.asarray(runner_up_diff_deg, dtype=float)
        for hw, d in zip(halfwidths_deg, directions):
            if hw > params.tolerance_deg:
                cos = abs(float(np.dot(diff, d))) / max(float(np.linalg.norm(diff) * np.linalg.norm(d)), 1e-12)
                along = along or cos >= 0.7
    if "runner_up" in reasons and not along:
        status = "ambiguous"
    elif "wide_valley" in reasons:
        status = "degenerate"  # also with a poor match: the valley says which combination is undetermined
    elif "low_match" in reasons:
        status = "ambiguous"
    else:
        status = "ok"
    return status, tuple(reasons), std


def trust_warnings(trust: Trust, answer_deg, observability) -> list[tuple[str, str]]:
    """(code, message) pairs for the trust decision."""
    out = []
    a = answer_deg
    ru = trust.ambiguity.runner_up_deg
    if "runner_up" in trust.reasons and ru is not None:
        r = trust.ambiguity
        out.append(("ambiguous", (
            f"a second basin fits almost as well: the answer (yaw {a[0]:.4f}, pitch {a[1]:.4f}, roll {a[2]:.4f} deg) "
            f"and the runner-up (yaw {ru[0]:.4f}, pitch {ru[1]:.4f}, roll {ru[2]:.4f} deg, {r.displacement_px:.0f} px "
            f"away, found by {r.source}) match {100 * r.best_share:.0f}% and {100 * r.runner_up_share:.0f}% of "
            f"the chart points at {trust.radius_px:.1f} px (ratio {r.runner_up_ratio:.2f} >= the margin): "
            "the photo does not say which is right (a parallel edge, a row of piers)")))
    wide = [vl for vl in trust.valleys if vl.halfwidth_deg > trust.tolerance_deg]
    if wide:
        vl = wide[0]
        std = trust.std_deg
        more = " (or more: the scan's end)" if vl.saturated else ""
        out.append(("weakly_observable", (
            f"this photo does not determine {vl.words}: the cost stays within its noise for +-{vl.halfwidth_deg:.3f} "
            f"deg{more} along it (> the tolerance {trust.tolerance_deg:g} deg; eigenvalue ratio "
            f"{observability.eigen_ratio:.1e}); the corrected angles are reported but unreliable in that direction "
            f"(std yaw {std[0]:.3g}, pitch {std[1]:.3g}, roll {std[2]:.3g} deg)")))
    return out
