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

import copy
import dataclasses
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..cameras.base import CameraModel as Camera
from ..cameras.base import PoseModel
from ..cameras.pose import ATTITUDE, pixels, pixels_at
from ..status import Status, Warning_
from .edges import EdgeMap, remap_flat
from .observability import Observability
from .params import CheckParams, Method, SearchParams, TrustParams
from .score import median
from .search import fit_local_models, local_design, search, sigma_levels_deg


class Space:
    """The pose model's parameters in *search units* (each parameter over its ``scale``: degrees
    for angles at scale 1), where the trust decision works: one rule for every pose model.

    Angle parameters (unit ``deg``) wrap at 360 deg (a period of 360 / scale search units)."""

    def __init__(self, pose: PoseModel):
        self.pose = pose
        self.scale = np.asarray(pose.scale, dtype=float)
        self.period = np.array([360.0 / s if u == "deg" else math.inf for u, s in zip(pose.units, self.scale)])
        self.n = len(self.scale)

    def to_search(self, params) -> np.ndarray:
        """Parameters (..., P) in their units -> search units."""
        return np.asarray(params, dtype=float) / self.scale

    def to_params(self, x) -> np.ndarray:
        """Search units (..., P) -> the parameters' units."""
        return np.asarray(x, dtype=float) * self.scale

    def diff(self, a, b) -> np.ndarray:
        """a - b in search units, angles wrapped to the nearest turn."""
        d = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
        fin = np.isfinite(self.period)
        d[..., fin] -= self.period[fin] * np.round(d[..., fin] / self.period[fin])
        return d

    def keys(self) -> list[str]:
        """JSON keys ``<name>_<unit>`` of the parameters."""
        return [f"{n}_{u}" for n, u in zip(self.pose.names, self.pose.units)]


@dataclass(frozen=True, eq=False)
class Valley:
    """The cost along one direction through the answer."""

    direction: tuple[float, ...]  # unit, in search units (the pose's parameters over their scale)
    words: str
    halfwidth_deg: float  # half the distance between the rise crossings (sigma_max when none is reached)
    saturated: bool  # no rise within the scan on at least one side
    offsets_deg: np.ndarray = field(repr=False)  # (M,) ascending
    cost: np.ndarray = field(repr=False)  # (M,) S at each offset minus S at the answer
    rise: float = 0.0  # the cost rise that marks the valley's edge
    names: tuple[str, ...] = ATTITUDE.names  # the pose's parameter names
    # what one search unit along the direction is worth against the tolerance: the degrees the
    # camera turns (the drone's attitude), 1 for a pose without that measure (the ship's)
    metric: float = 1.0

    @property
    def halfwidth_tolerance_deg(self) -> float:
        """The half-width in the tolerance's measure (degrees of rotation for an attitude)."""
        return self.halfwidth_deg * self.metric

    def as_dict(self) -> dict:
        """The JSON form (docs, ``trust.valleys``)."""
        return {"direction": {f"{n}": float(c) for n, c in zip(self.names, self.direction)}, "words": self.words,
                "halfwidth_deg": float(self.halfwidth_deg), "metric": float(self.metric),
                "halfwidth_tolerance_deg": float(self.halfwidth_tolerance_deg), "saturated": self.saturated,
                "rise": float(self.rise)}


@dataclass(frozen=True, eq=False)
class Ambiguity:
    """The best distinct runner-up basin."""

    runner_up: tuple[float, ...] | None  # the runner-up's parameters, in their units
    runner_up_ratio: float  # matched share of the runner-up / the answer's (0 when none)
    best_share: float  # the answer's matched share 1 - S / (n l^2)
    runner_up_share: float
    displacement_px: float  # median move of the chart line from the answer to the runner-up
    source: str  # "level <i>" or "scan <direction>" or "none"
    n_seeds: int
    keys: tuple[str, ...] = ("yaw_deg", "pitch_deg", "roll_deg")  # the parameters' JSON keys

    @property
    def runner_up_deg(self) -> tuple[float, ...] | None:
        """The runner-up of an all-angle pose (the drone's yaw, pitch, roll), degrees."""
        return self.runner_up

    def as_dict(self) -> dict:
        """The JSON form (docs, ``trust.ambiguity``)."""
        ru = None if self.runner_up is None else dict(zip(self.keys, map(float, self.runner_up)))
        return {"runner_up": ru, "runner_up_ratio": float(self.runner_up_ratio), "best_share": float(self.best_share),
                "runner_up_share": float(self.runner_up_share), "displacement_px": float(self.displacement_px),
                "source": self.source, "n_seeds": self.n_seeds}


@dataclass(frozen=True, eq=False)
class Trust:
    """The trust decision and the measurements it was made from."""

    status: Status  # ok, degenerate or ambiguous
    n_matched: int  # cost points within the radius at the answer
    # "runner_up", "low_match", "halves_disagree" (-> ambiguous), "wide_valley", "wide_std" (-> degenerate)
    reasons: tuple[str, ...]
    tolerance_deg: float
    radius_px: float
    n_points: int
    match_share: float
    match_radius_px: float
    valleys: tuple[Valley, ...]
    ambiguity: Ambiguity
    std: np.ndarray  # (P,) honest std (>= the linearised one), in the parameters' units
    linearised_std: np.ndarray
    pose: PoseModel = ATTITUDE
    timings_s: dict = field(default_factory=dict)  # valley, runner_up_seeds, runner_up_descents
    # a one-parameter pose: each half's lowest cost, as its offset from the answer (parameters' units; halves())
    halves: tuple[float, ...] | None = None

    @property
    def std_deg(self) -> np.ndarray:
        """The std of an all-angle pose (the drone's yaw, pitch, roll), degrees."""
        return self.std

    @property
    def linearised_std_deg(self) -> np.ndarray:
        """The linearised std of an all-angle pose, degrees."""
        return self.linearised_std

    @property
    def valley_halfwidth_deg(self) -> float:
        """The wider of the scanned valleys' half-widths, in the tolerance's measure (degrees of
        rotation for an attitude, search deg otherwise: :attr:`Valley.metric`)."""
        return max((v.halfwidth_tolerance_deg for v in self.valleys), default=0.0)

    def as_dict(self) -> dict:
        """The JSON form (docs, ``trust``)."""
        sp = Space(self.pose)
        return {
            "status": str(self.status), "reasons": list(self.reasons), "tolerance_deg": self.tolerance_deg,
            "tolerance": {k: self.tolerance_deg * float(c) for k, c in zip(sp.keys(), sp.scale)},
            "radius_px": self.radius_px,
            "n_points": self.n_points, "n_matched": self.n_matched, "match_share": float(self.match_share),
            "match_radius_px": self.match_radius_px,
            "valley_halfwidth_deg": float(self.valley_halfwidth_deg),
            "valleys": [v.as_dict() for v in self.valleys],
            "ambiguity": self.ambiguity.as_dict(),
            "std_deg": _std_dict(self.std, sp), "linearised_std_deg": _std_dict(self.linearised_std, sp),
            "timings_s": {k: round(v, 4) for k, v in self.timings_s.items()},
            "halves": None if self.halves is None else [float(h) for h in self.halves],
        }


def _std_dict(s, space: Space) -> dict:
    return {k: (float(x) if math.isfinite(x) else None) for k, x in zip(space.keys(), s)}


def describe(vec, names: tuple[str, ...] = ATTITUDE.names) -> str:
    """A unit combination of the parameters in words (as the observability's)."""
    from .observability import describe as words

    return words(np.asarray(vec, dtype=float), names)


# --------------------------------------------------------------------------- the cost
class Cost:
    """Truncated quadratic cost of poses on a fixed set of chart points, bilinear read.

    Poses are in search units (:class:`Space`): (K, P) or one (P,)."""

    def __init__(self, points_enu: np.ndarray, camera: Camera, distance_px: np.ndarray, radius_px: float,
                 pose: PoseModel = ATTITUDE):
        self.points = np.asarray(points_enu, dtype=np.float32)
        self.camera = camera
        self.pose = pose
        self.scale = np.asarray(pose.scale, dtype=float)
        self.field = np.ascontiguousarray(distance_px, dtype=np.float32)
        self.radius_px = float(radius_px)
        self.n = len(self.points)
        self._pixels_of: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}  # pixels and derivatives at poses
        self._local: _LocalPixels | None = None  # see near()

    def subset(self, points_enu: np.ndarray, radius_px: float) -> Cost:
        """The same cost on other points at another radius."""
        return Cost(points_enu, self.camera, self.field, radius_px, self.pose)

    def pixels(self, x) -> tuple[np.ndarray, np.ndarray]:
        """Pixels (N,) of the cost's points at one pose."""
        return pixels_at(self.camera, self.pose, self.points, np.asarray(x, dtype=float) * self.scale)

    def distances(self, x) -> np.ndarray:
        """(N,) bilinear distance to the nearest edge, NaN off the photo or without content."""
        u, v = self.pixels(x)
        return _bilinear(self.field, u, v)

    def __call__(self, x: np.ndarray, radius_px: float | None = None) -> np.ndarray:
        """S of each pose (K, P) (or one pose (P,)), in chunks of about 2 million pixels."""
        a = np.atleast_2d(np.asarray(x, dtype=float))
        l2 = (self.radius_px if radius_px is None else float(radius_px)) ** 2
        out = np.empty(len(a))
        chunk = max(1, 2_000_000 // max(self.n, 1))
        for s in range(0, len(a), chunk):
            u, v = self._group_pixels(a[s:s + chunk])
            out[s:s + chunk] = self._sums(u, v, l2)
        return out

    def each(self, groups: Sequence[np.ndarray], radius_px: float | None = None) -> list[np.ndarray]:
        """S of each group of poses (K_i, P), as ``[self(g) for g in groups]`` gives it to the bit
        (each group's pixels computed as alone), the field read for all groups in one pass."""
        l2 = (self.radius_px if radius_px is None else float(radius_px)) ** 2
        blocks = [self._group_pixels(np.atleast_2d(np.asarray(g, dtype=float))) for g in groups]
        if not blocks:
            return []
        s = self._sums(np.concatenate([b[0] for b in blocks]), np.concatenate([b[1] for b in blocks]), l2)
        return np.split(s, np.cumsum([len(b[0]) for b in blocks])[:-1])

    def _group_pixels(self, a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pixels (K, N) float32 of poses (K, P): from the local model (:meth:`near`) for the poses
        within its checked reach, the exact projection for the others."""
        near = np.zeros(len(a), dtype=bool)
        if self._local is not None:
            model = self._local
            near = np.abs(a - model.centre).max(axis=1) <= model.reach
            if near.all():  # the walk's poses: the model's own arrays
                return model.pixels(a - model.centre)
        u = np.empty((len(a), self.n), np.float32)
        v = np.empty((len(a), self.n), np.float32)
        if near.any():
            u[near], v[near] = model.pixels(a[near] - model.centre)
        if not near.all():
            far = ~near
            u[far], v[far] = pixels(self.camera, self.pose, self.points, a[far] * self.scale)
        return u, v

    def _sums(self, u: np.ndarray, v: np.ndarray, l2: float) -> np.ndarray:
        """(K,) sum of min(d, l)^2 over the pixels (K, N) (l^2 off the photo or without content).

        The field is read point by point (each point's K pixels in a row: they lie a few pixels
        apart, on the same cache lines), not pose by pose (N pixels spread over the photo), and
        in rows of up to 32000 pixels (:func:`_read_sq`): the same values, read faster."""
        k, n = u.shape
        if k > 1:
            u, v = np.ascontiguousarray(u.T, dtype=np.float32), np.ascontiguousarray(v.T, dtype=np.float32)
            return np.sum(np.ascontiguousarray(_read_sq(self.field, u, v, l2).T), axis=1)
        u, v = np.ascontiguousarray(u, dtype=np.float32), np.ascontiguousarray(v, dtype=np.float32)
        return np.sum(_read_sq(self.field, u, v, l2), axis=1)

    def near(self, centre, reach: float = 0.05, tol_px: float = 1e-3) -> Cost:
        """This cost with the pixels of poses within ``reach`` (search units, each parameter) of
        ``centre`` taken from a per-point second-order model about it (:class:`_LocalPixels`)
        where the model reproduces the exact projection to ``tol_px``; the exact projection
        beyond it, or everywhere when no model holds (the reach is halved up to three times
        before giving up). The valley walk's poses lie within a few hundredths of a degree of
        the answer: their projection (most of its cost) becomes two small matrix products."""
        out = copy.copy(self)
        out._local = _LocalPixels.fit(out, np.asarray(centre, dtype=float), reach, tol_px)
        return out

    def along_each(self, origin, directions, t, radius_px: float | None = None, tol_px: float = 1e-3) -> np.ndarray:
        """(D, T) S at ``origin + t * direction`` for each offset of ``t`` (search units) and each
        of D directions (D, P): 1-D scans.

        The pixels come from a per-point Chebyshev interpolant in t of the exact projection
        (:func:`_scan_pixels`: 9 nodes over the span of ``t``), used where it reproduces the
        exact projection to ``tol_px`` at the points between the nodes and at the ends; the
        exact projection otherwise. The scans' nodes are projected in one batch, their fields
        read in one."""
        t = np.asarray(t, dtype=float)
        o = np.asarray(origin, dtype=float)
        ds = np.atleast_2d(np.asarray(directions, dtype=float))
        uvs = _scan_pixels(self, o, ds, t, tol_px) if len(t) > 24 else [None] * len(ds)
        out = np.empty((len(ds), len(t)))
        fitted = [i for i, uv in enumerate(uvs) if uv is not None]
        for i in range(len(ds)):
            if uvs[i] is None:
                out[i] = self(o[None] + t[:, None] * ds[i][None], radius_px)
        if fitted:
            l2 = (self.radius_px if radius_px is None else float(radius_px)) ** 2
            u = np.concatenate([uvs[i][0] for i in fitted])  # type: ignore[index]
            v = np.concatenate([uvs[i][1] for i in fitted])  # type: ignore[index]
            out[fitted] = self._sums(u, v, l2).reshape(len(fitted), len(t))
        return out

    def share(self, x, radius_px: float | None = None) -> float:
        """Matched share 1 - S / (n l^2) of one pose."""
        r = self.radius_px if radius_px is None else float(radius_px)
        return float(1.0 - self(np.asarray(x, dtype=float)[None], r)[0] / max(self.n * r * r, 1e-12))

    def displacement_px(self, a, b) -> float:
        """Median move (px) of the points in the photo at both poses."""
        return float(self.displacements_px(np.asarray(a, dtype=float)[None], b)[0])

    def _pixels_at(self, b) -> tuple[np.ndarray, np.ndarray]:
        key = tuple(np.asarray(b, dtype=float).tolist())
        if key not in self._pixels_of:  # the answer's, asked for again and again
            self._pixels_of[key] = self.pixels(b)
        return self._pixels_of[key]

    def displacements_px(self, xs: np.ndarray, b) -> np.ndarray:
        """(K,) median move (px) of the points from pose ``b`` to each of K poses."""
        return self._moves(xs, b, None)

    def moves_beyond(self, xs: np.ndarray, b, threshold_px: float) -> np.ndarray:
        """(K,) bool: ``displacements_px(xs, b) > threshold_px``, the same answers; the medians of
        the rows without a NaN are decided by counting (:func:`_median_above`), not computed."""
        return self._moves(xs, b, float(threshold_px))

    def _moves(self, xs: np.ndarray, b, threshold_px: float | None) -> np.ndarray:
        """The median moves (no threshold), or whether each exceeds the threshold."""
        ub, vb = self._pixels_at(b)
        xs = np.atleast_2d(np.asarray(xs, dtype=float))
        out = np.full(len(xs), np.inf)
        beyond = np.ones(len(xs), dtype=bool)
        chunk = max(1, 2_000_000 // max(self.n, 1))
        for s in range(0, len(xs), chunk):
            u, v = pixels(self.camera, self.pose, self.points, xs[s:s + chunk] * self.scale)
            m = _lengths(ub.astype(float)[None] - u, vb.astype(float)[None] - v)
            if np.isfinite(m).all():  # every point imaged at every pose: the rows at once
                if threshold_px is None:
                    out[s:s + len(m)] = median(m, axis=1)
                else:
                    beyond[s:s + len(m)] = _median_above(m, threshold_px)
                continue
            for i in range(len(m)):
                mi = m[i][np.isfinite(m[i])]
                if len(mi):
                    out[s + i] = float(median(mi))
                if threshold_px is not None:
                    beyond[s + i] = out[s + i] > threshold_px  # no point imaged: inf, beyond
        return out if threshold_px is None else beyond

    # the band of a linear estimate of the median move in which the move is projected: below it
    # a pose is not distinct, above it distinct. The estimate is off by the pixels' curvature
    # (about f theta^2 / 2: under 3% for a move of 3 deg) and by its thinned points' median (a
    # few %), far less than the band's 25-33%.
    ESTIMATE_BAND = (0.75, 4.0 / 3.0)

    def first_distinct_each(self, groups: Sequence[np.ndarray], b, threshold_px: float) -> list[int | None]:
        """For each group of poses (in its order), the index of the first whose median move from
        ``b`` exceeds the threshold, None when none does. The move is first estimated
        (:meth:`estimate_band`); outside the band the estimate decides, the poses within it are
        projected, eight of each group at a time (the first is often distinct). The groups'
        estimates go in one batch, and each round's projections of all groups in one: fewer
        calls than group by group."""
        groups = [np.atleast_2d(np.asarray(g, dtype=float)) for g in groups]
        starts = np.cumsum([0] + [len(g) for g in groups])
        out: list[int | None] = [None] * len(groups)
        if not starts[-1]:
            return out
        xs = np.concatenate([g for g in groups if len(g)])
        sure_all, check_all = self.estimate_band(xs, b, threshold_px)
        open_: dict[int, tuple[np.ndarray, int, bool]] = {}  # group -> (poses to project, fallback, any sure)
        for g in range(len(groups)):
            sure = np.flatnonzero(sure_all[starts[g]:starts[g + 1]])
            end = int(sure[0]) if len(sure) else len(groups[g])  # the first pose surely distinct
            open_[g] = (np.flatnonzero(check_all[starts[g]:starts[g] + end]), end, bool(len(sure)))
        step = 0
        while open_:
            batch = {g: c[step:step + 8] for g, (c, _, _) in open_.items()}  # the next eight of each
            idx = np.concatenate([starts[g] + i for g, i in batch.items()])
            far = self.moves_beyond(xs[idx], b, threshold_px) if len(idx) else np.zeros(0, dtype=bool)
            k = 0
            for g, i in batch.items():
                hit = np.flatnonzero(far[k:k + len(i)])
                k += len(i)
                check, end, any_sure = open_[g]
                if len(hit):
                    out[g] = int(i[hit[0]])
                elif step + 8 >= len(check):
                    out[g] = end if any_sure else None
                else:
                    continue
                del open_[g]
            step += 8
        return out

    def estimate_band(self, xs: np.ndarray, b, threshold_px: float) -> tuple[np.ndarray, np.ndarray]:
        """(K,) bool twice: the poses whose median move from ``b``, estimated from the pixels'
        derivatives at ``b``, is above :attr:`ESTIMATE_BAND` times the threshold (surely
        distinct), and those within the band or without an estimate (to be projected)."""
        ju, jv = self._jacobian(b)
        if not ju.shape[1]:  # no derivatives: every pose projected
            return np.zeros(len(xs), dtype=bool), np.ones(len(xs), dtype=bool)
        dx = Space(self.pose).diff(xs, np.asarray(b, dtype=float)[None])
        moves = _lengths(dx @ ju, dx @ jv)
        lo, hi = self.ESTIMATE_BAND
        if not np.isfinite(moves).all():  # a NaN row's median is NaN: projected
            est = median(moves, axis=1)
            sure = np.isfinite(est) & (est > hi * threshold_px)
            return sure, ~sure & ~(est < lo * threshold_px)
        sure = _median_above(moves, hi * threshold_px)
        return sure, ~sure & ~_median_below(moves, lo * threshold_px)

    def _jacobian(self, b, h: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
        """(P, M) pixel derivatives per search unit at ``b`` (central differences) of up to ~250 of
        the points imaged there."""
        key = ("jac",) + tuple(np.asarray(b, dtype=float).tolist())
        if key not in self._pixels_of:
            b = np.asarray(b, dtype=float)
            steps = np.vstack([b + h * e for e in np.eye(len(b))] + [b - h * e for e in np.eye(len(b))])
            u, v = pixels(self.camera, self.pose, self.points, steps * self.scale)
            p = len(b)
            ju = (u[:p].astype(float) - u[p:]) / (2 * h)
            jv = (v[:p].astype(float) - v[p:]) / (2 * h)
            keep = np.flatnonzero(np.isfinite(ju).all(axis=0) & np.isfinite(jv).all(axis=0))
            keep = keep[:: max(1, len(keep) // 250)]  # an estimate: a couple of hundred points tell the median
            self._pixels_of[key] = (ju[:, keep], jv[:, keep])
        return self._pixels_of[key]


def _median_above(a: np.ndarray, x: float) -> np.ndarray:
    """(K,) ``median(a, axis=1) > x`` for finite rows (K, M), by counting: the median of M values
    is above x when more than half of them are (M odd), when M / 2 + 1 are (M even: both middle
    values above, so their mean); for an even M with exactly M / 2 above, the mean of the middle
    two is computed, as :func:`~shoreviz.matcher.score.median` does. The same answers in a
    fraction of a partition's time."""
    m = a.shape[1]
    c = np.count_nonzero(a > x, axis=1)
    out = c > m // 2
    tie = np.flatnonzero(c == m // 2) if m % 2 == 0 else np.zeros(0, dtype=np.intp)
    if len(tie):
        out[tie] = median(a[tie], axis=1) > x
    return out


def _median_below(a: np.ndarray, x: float) -> np.ndarray:
    """(K,) ``median(a, axis=1) < x`` for finite rows (K, M) (see :func:`_median_above`)."""
    m = a.shape[1]
    c = np.count_nonzero(a < x, axis=1)
    out = c > m // 2
    tie = np.flatnonzero(c == m // 2) if m % 2 == 0 else np.zeros(0, dtype=np.intp)
    if len(tie):
        out[tie] = median(a[tie], axis=1) < x
    return out


def _lengths(du: np.ndarray, dv: np.ndarray) -> np.ndarray:
    """|(du, dv)|: np.hypot's value to the last bit or so, in a third less time (pixel moves never
    come near the overflow np.hypot guards against)."""
    out = du * du
    out += dv * dv
    return np.sqrt(out, out=out)


class _LocalPixels:
    """Pixels of a cost's points at poses near a centre from a per-point second-order model
    (the search's :func:`shoreviz.matcher.search.fit_local_models`, fitted on float64 projections
    at +-reach on each axis and each pair of axes), checked against the exact projection at the
    2^P corners of the reach's cube: every point on the photo there within ``tol_px`` (1e-3 px:
    about the float32 rounding of the exact projection itself). A point that a probe cannot
    image (beyond the lens model, in a photo's corner) is projected exactly."""

    def __init__(self, cost: Cost, centre: np.ndarray, reach: float, mu: np.ndarray, mv: np.ndarray,
                 bad: np.ndarray):
        self.cost, self.centre, self.reach = cost, centre, reach
        self.mu, self.mv = mu, mv
        self.bad = np.flatnonzero(bad)

    @classmethod
    def fit(cls, cost: Cost, centre: np.ndarray, reach: float, tol_px: float) -> _LocalPixels | None:
        """The model about ``centre`` over the largest of ``reach``, reach / 2, ... reach / 8 that
        holds, None when none does."""
        if not cost.n:
            return None
        pts = cost.points.astype(np.float64)
        for _ in range(4):
            models, _, err2 = fit_local_models(pts, centre[None], reach, cost.camera, tol_px, cost.pose,
                                               with_errors=True)
            mu, mv = models[0, 0], models[1, 0]
            bad = ~(np.isfinite(mu).all(axis=0) & np.isfinite(mv).all(axis=0))
            err2 = err2[0]
            err2[:, bad] = 0.0
            if not bad.all() and not np.isnan(err2).any() and float(err2.max(initial=0.0)) <= tol_px ** 2:
                return cls(cost, centre, reach, np.nan_to_num(mu).astype(np.float32),
                           np.nan_to_num(mv).astype(np.float32), bad)
            reach /= 2.0
        return None

    def pixels(self, dx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pixels (K, N) float32 at the offsets dx (K, P) from the centre (search units)."""
        a = local_design(dx)
        u, v = a @ self.mu, a @ self.mv
        if len(self.bad):
            c = self.cost
            ub, vb = pixels(c.camera, c.pose, c.points[self.bad], (self.centre[None] + dx) * c.scale)
            u[:, self.bad], v[:, self.bad] = ub, vb
        return u, v


_SCAN_NODES = 9  # Chebyshev nodes of a 1-D scan's interpolant (degree 8)


def _chebyshev_basis(z: np.ndarray, n: int) -> np.ndarray:
    """(len(z), n) Chebyshev polynomials T_0 .. T_{n-1} at z (numpy.polynomial's chebvander, whose
    import the command line does without)."""
    z = np.asarray(z, dtype=np.float64)
    out = np.empty((len(z), n))
    out[:, 0] = 1.0
    if n > 1:
        out[:, 1] = z
    for k in range(2, n):
        out[:, k] = 2.0 * z * out[:, k - 1] - out[:, k - 2]
    return out


def _scan_pixels(cost: Cost, origin: np.ndarray, directions: np.ndarray, t: np.ndarray,
                 tol_px: float) -> list[tuple[np.ndarray, np.ndarray] | None]:
    """For each direction (D, P), pixels (T, N) of the cost's points at ``origin + t * direction``
    from a per-point Chebyshev interpolant of the exact (float64) projection at 9 nodes over
    [min t, max t], checked at the midpoints between the nodes and at both ends: None (project
    exactly) unless every point on the photo there is within ``tol_px``. A point that a node
    cannot image (behind the camera, beyond the lens model) is projected exactly at every
    offset. The nodes and checks of every direction are projected in one batch."""
    lo, hi = float(t.min()), float(t.max())
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    if not half > 0:
        return [None] * len(directions)
    n = _SCAN_NODES
    z = np.cos(np.pi * (np.arange(n) + 0.5) / n)[::-1]  # ascending nodes in (-1, 1)
    zc = np.concatenate([[-1.0], 0.5 * (z[1:] + z[:-1]), [1.0]])  # the checks
    pts = cost.points.astype(np.float64)
    zz = mid + half * np.concatenate([z, zc])
    poses = origin[None, None] + zz[None, :, None] * directions[:, None]  # (D, nodes + checks, P)
    ue_all, ve_all = pixels(cost.camera, cost.pose, pts, poses.reshape(-1, len(origin)) * cost.scale)
    m, k, npt = len(zz), len(directions), len(pts)
    # (nodes + checks, D * N): every direction's points side by side, one solve and one check for all
    ue = np.asarray(ue_all, dtype=np.float64).reshape(k, m, npt).transpose(1, 0, 2).reshape(m, k * npt)
    ve = np.asarray(ve_all, dtype=np.float64).reshape(k, m, npt).transpose(1, 0, 2).reshape(m, k * npt)
    # u and v side by side: one solve and one check product (each column's values as alone)
    coef = np.linalg.solve(_chebyshev_basis(z, n), np.hstack([ue[:n], ve[:n]]))
    coef_u, coef_v = coef[:, :k * npt], coef[:, k * npt:]
    fit = _chebyshev_basis(zc, n) @ coef
    with np.errstate(invalid="ignore"):
        on = cost.camera.in_frame(ue[n:], ve[n:])
        err = np.where(on, np.hypot(fit[:, :k * npt] - ue[n:], fit[:, k * npt:] - ve[n:]), 0.0)
    bad_all = np.asarray(~(np.isfinite(ue[:n]).all(axis=0) & np.isfinite(ve[:n]).all(axis=0)))  # NaN at a node
    err[:, bad_all] = 0.0
    w = _chebyshev_basis((t - mid) / half, n).astype(np.float32)
    out: list[tuple[np.ndarray, np.ndarray] | None] = []
    for i, direction in enumerate(directions):
        cols = slice(i * npt, (i + 1) * npt)
        e = err[:, cols]
        if np.isnan(e).any() or float(e.max(initial=0.0)) > tol_px:
            out.append(None)
            continue
        # evaluated in float32, as the exact projection is computed (its rounding, ~1e-4 px, is far below tol_px)
        u, v = w @ coef_u[:, cols].astype(np.float32), w @ coef_v[:, cols].astype(np.float32)
        bad = bad_all[cols]
        if bad.any():
            ub, vb = pixels(cost.camera, cost.pose, cost.points[bad], (origin[None] + t[:, None] * direction[None])
                            * cost.scale)
            u[:, bad], v[:, bad] = ub, vb
        out.append((u, v))
    return out


def _bilinear(field_px: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Bilinear read of the distance field, NaN off the photo or next to pixels without content."""
    n = len(u)
    if n == 0:
        return np.zeros(0, np.float32)
    h, w = field_px.shape
    u = np.asarray(u, dtype=np.float32)
    v = np.asarray(v, dtype=np.float32)
    inside = (u >= 0) & (v >= 0) & (u <= w - 1) & (v <= h - 1)  # NaN: False
    off = np.float32(-10.0)  # off the photo (NaN included): a coordinate remap reads as the border
    d = _remap(field_px, np.where(inside, u, off), np.where(inside, v, off))
    # a bilinear mix with a negative (no content) pixel is not a distance
    d[~inside | (d < 0)] = np.nan
    return d


def _remap(image: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Bilinear reads of ``image`` at the pixels u, v (float32, C-contiguous, any shape; -1
    beyond the image), in rows OpenCV shares among its threads (:func:`remap_flat`)."""
    import cv2

    return remap_flat(image, u, v, cv2.INTER_LINEAR, -1.0)


def _read_sq(field_px: np.ndarray, u: np.ndarray, v: np.ndarray, l2: float) -> np.ndarray:
    """min(d, l)^2 of the bilinear reads at the pixels u, v (float32, C-contiguous), l^2 off
    the photo or next to pixels without content: the squares of :func:`_bilinear`'s distances,
    NaN as l^2: one boolean mask of the photo's bounds and the content, applied once."""
    h, w = field_px.shape
    shape = u.shape
    u2, v2 = u.reshape(1, -1), v.reshape(1, -1)
    d = _remap(field_px, u2, v2)  # off the photo: read, then replaced
    # a bilinear mix with a pixel without content is no distance; a NaN pixel fails every test
    bad = d >= 0
    if not (u2.size and u2.min() >= 0 and u2.max() <= w - 1 and v2.min() >= 0 and v2.max() <= h - 1):
        bad &= (u2 >= 0) & (u2 <= w - 1) & (v2 >= 0) & (v2 <= h - 1)  # some off the photo (NaN: min and max are)
    np.logical_not(bad, out=bad)
    np.multiply(d, d, out=d)
    lim = np.float32(l2)
    bad |= d > lim  # min(d^2, l^2): np.minimum against a scalar is several times slower than a comparison
    np.copyto(d, lim, where=bad)
    return d.reshape(shape)


# --------------------------------------------------------------------------- valley
def _offsets(sigma_max_deg: float) -> np.ndarray:
    fine = np.arange(0.0025, 0.1, 0.0025)
    mid = np.arange(0.1, 1.0, 0.01)
    far = np.arange(1.0, sigma_max_deg + 1e-9, 0.05 * max(1.0, sigma_max_deg / 3.0))
    pos = np.concatenate([fine, mid, far])
    pos = pos[pos <= sigma_max_deg + 1e-9]
    return np.concatenate([-pos[::-1], [0.0], pos])


def _unit_grid(n: int) -> np.ndarray:
    """(3^n, n) the moves -1, 0, 1 along n directions (the last varying fastest)."""
    if n == 0:
        return np.zeros((1, 0))
    return np.stack(np.meshgrid(*([np.array([-1.0, 0.0, 1.0])] * n), indexing="ij"), -1).reshape(-1, n)


@dataclass(frozen=True, eq=False)
class ValleySpec:
    """One valley to walk: its direction (search units), the directions across it (columns)
    with their steps, and its metric (see :attr:`Valley.metric`)."""

    direction: np.ndarray
    across: np.ndarray | None = None
    across_step_deg: np.ndarray | None = None
    metric: float = 1.0


def valley(cost: Cost, answer, direction, sigma_max_deg: float, rise: float,
           across: np.ndarray | None = None, across_step_deg=None, metric: float = 1.0,
           stop_rises: float = 1.0) -> Valley:
    """Walk the cost's valley along a unit direction (search units) from the answer over
    +-sigma_max in the tolerance's measure (+-sigma_max / ``metric`` search units; see
    :attr:`Valley.metric`).

    At each offset t along ``direction`` the cost is minimised over small moves along the
    ``across`` directions (columns; steps ``across_step_deg``), starting from the previous
    offset's: a valley that bends in parameter space (a straight shore's does) is followed,
    not left. The walk on a side stops once the cost is ``stop_rises`` rises up (1: at the
    first offset past the rise, where the half-width is read; the offsets beyond it cannot
    change it).
    """
    spec = ValleySpec(np.asarray(direction, dtype=float), across,
                      None if across_step_deg is None else np.asarray(across_step_deg, dtype=float), metric)
    return valleys(cost, answer, [spec], sigma_max_deg, rise, stop_rises)[0]


class _Side:
    """One side of one valley's walk (see :func:`valleys`)."""

    def __init__(self, k: int, side: float, d: np.ndarray, pos: np.ndarray, moves_by_h: list[np.ndarray],
                 dim: int):
        self.k, self.side, self.d, self.pos, self.moves_by_h = k, side, d, pos, moves_by_h
        self.o = np.zeros(dim)  # the across moves carried from the previous offset
        self.i = 0  # the next offset
        self.done = not len(pos)


def valleys(cost: Cost, answer, specs, sigma_max_deg: float, rise: float,
            stop_rises: float = 1.0) -> tuple[Valley, ...]:
    """:func:`valley` of each :class:`ValleySpec`. The walks with moves across (both sides of
    every valley) go in step: each offset's grids of all of them in one cost evaluation, each
    walk's moves chosen from its own poses, as a walk alone chooses them (fewer, larger
    evaluations; the same profiles)."""
    ans = np.asarray(answer, dtype=float)
    s0 = float(cost(ans[None])[0])
    limit = max(float(stop_rises), 1.0) * rise
    profs: list[dict[float, float]] = []
    ds, reaches, metrics, sides = [], [], [], []
    for k, spec in enumerate(specs):
        d = np.asarray(spec.direction, dtype=float)
        d = d / np.linalg.norm(d)
        if d[np.argmax(np.abs(d))] < 0:
            d = -d
        metric = float(spec.metric) if np.isfinite(spec.metric) and spec.metric > 0 else 1.0
        reach = sigma_max_deg / metric
        t_all = _offsets(reach)
        pos = t_all[len(t_all) // 2 + 1:]
        prof = {0.0: 0.0}
        profs.append(prof)
        ds.append(d)
        reaches.append(reach)
        metrics.append(metric)
        across = spec.across
        if across is None or across.shape[1] == 0:  # a straight walk: the offsets in batches
            _straight_walk(cost, ans, d, pos, s0, limit, prof)
            continue
        grid = _unit_grid(across.shape[1])
        moves_by_h = [(grid * (h * np.asarray(spec.across_step_deg))[None]) @ across.T for h in (1.0, 0.5)]
        # the half step's grid without its centre: the full step's best, whose cost is known
        moves_by_h[1] = moves_by_h[1][np.any(grid != 0, axis=1)]
        sides += [_Side(k, side, d, pos, moves_by_h, len(ans)) for side in (1.0, -1.0)]
    _walk_in_step(cost, ans, sides, s0, limit, profs)
    out = []
    for k, prof in enumerate(profs):
        t = np.array(sorted(prof))
        s = np.array([prof[x] for x in t])
        hw, saturated = halfwidth(t, s, rise, reaches[k])
        names = tuple(cost.pose.names)
        out.append(Valley(tuple(map(float, ds[k])), describe(ds[k], names), hw, saturated, t, s, float(rise), names,
                          metrics[k]))
    return tuple(out)


def _straight_walk(cost: Cost, ans: np.ndarray, d: np.ndarray, pos: np.ndarray, s0: float, limit: float,
                   prof: dict[float, float]) -> None:
    """Both sides of a walk without moves across: the offsets in batches of 32, up to the first
    offset past ``limit``."""
    for side in (1.0, -1.0):
        for b in range(0, len(pos), 32):
            ts = pos[b:b + 32]
            cs = cost(ans[None] + (side * ts)[:, None] * d[None]) - s0
            up = np.flatnonzero(cs > limit)
            stop = up[0] + 1 if len(up) else len(ts)
            prof.update(zip((side * ts[:stop]).tolist(), cs[:stop].tolist()))
            if len(up):
                break


def _walk_in_step(cost: Cost, ans: np.ndarray, sides: list[_Side], s0: float, limit: float,
                  profs: list[dict[float, float]]) -> None:
    """Walk every side one offset at a time, all of them in each cost evaluation: at each offset
    a side takes the best of its full step's grid, then of its half step's around that. ``cost``:
    a :class:`Cost` (its groups read in one pass, :meth:`Cost.each`) or any callable of poses."""
    each = getattr(cost, "each", None) or (lambda groups: [cost(g) for g in groups])
    while True:
        active = [w for w in sides if not w.done]
        if not active:
            return
        ps = [ans + w.side * w.pos[w.i] * w.d + w.o for w in active]
        best = [np.inf] * len(active)
        for h in range(2):
            moves = [w.moves_by_h[h] for w in active]
            for j, (m, c) in enumerate(zip(moves, each([p[None] + m for p, m in zip(ps, moves)]))):
                i = int(np.argmin(c))
                if c[i] < best[j]:
                    best[j] = float(c[i])
                    ps[j] = ps[j] + m[i]
        for w, p, s_best in zip(active, ps, best):
            t = float(w.pos[w.i])
            w.o = p - (ans + w.side * t * w.d)
            profs[w.k][w.side * t] = s_best - s0
            w.i += 1
            w.done = bool(s_best - s0 > limit) or w.i == len(w.pos)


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
    """Indices of local minima of s: no lower sample within +-window samples."""
    s = np.asarray(s, dtype=float)
    n = len(s)
    pad = np.concatenate([np.full(window, np.inf), np.where(np.isnan(s), np.inf, s), np.full(window, np.inf)])
    lowest = np.lib.stride_tricks.sliding_window_view(pad, 2 * window + 1).min(axis=1)[:n]
    return np.flatnonzero(np.isfinite(s) & (s <= lowest)).astype(int)


def _descend(points_enu, camera: Camera, edge_map: EdgeMap, seed, sigma_deg: float,
             search_params: SearchParams, uncertainty_px, space: Space) -> np.ndarray | None:
    """A short coarse-to-fine search from a seed (search units), starting at ``sigma_deg``."""
    if sigma_deg < camera.r_nom_deg:
        return np.asarray(seed, dtype=float)
    p = SearchParams(method=Method.ROBUST, sigma_max_deg=float(sigma_deg), radius_factor=search_params.radius_factor,
                     keep_best=2, common_support=search_params.common_support,
                     content_support=search_params.content_support)
    last = None
    for it in search(points_enu, camera, edge_map, tuple(map(float, space.to_params(seed))), p,
                     uncertainty_px=uncertainty_px, pose=space.pose):
        last = it
    return None if last is None else space.to_search(last.best)


def _polish(cost: Cost, a, step_deg: float) -> np.ndarray:
    """The best of a 3^P grid around a pose: a grid answer to a fraction of its step."""
    a = np.asarray(a, dtype=float)
    g = _unit_grid(len(a))
    s = cost(a[None] + step_deg * g)
    return a + step_deg * g[int(np.argmin(s))]


def _seeds(cost: Cost, ans: np.ndarray, iterations, eigenvectors: np.ndarray, space: Space,
           search_params: SearchParams, params: TrustParams, distinct: float) -> list[tuple[np.ndarray, float, str]]:
    """Runner-up seeds (search units, the descent's start sigma, where from), deduplicated."""
    camera = cost.camera
    seeds: list[tuple[np.ndarray, float, str]] = []
    # 1. every level's best distinct candidates (the search prunes to keep_best; others survive here)
    levels = [space.to_search(it.candidates[np.argsort(it.candidates[:, -1], kind="stable")[:40], :-1])
              for it in iterations[1:]]
    for it, xs, j in zip(iterations[1:], levels, cost.first_distinct_each(levels, ans, distinct)):
        if j is not None:  # in the order of their scores
            seeds.append((xs[j].copy(), it.sigma_deg / 2.0, f"level {it.index}"))
    # 2. local minima of 1-D scans along the eigen-directions at a moderate radius
    sigma_max = search_params.sigma_max_deg
    step = params.scan_step_px * camera.r_nom_deg
    t = np.arange(-sigma_max, sigma_max + 1e-9, step)
    sub = cost.subset(cost.points[:: max(1, cost.n // params.scan_points)], params.scan_radius_px)
    window = max(1, round(params.scan_radius_px * camera.r_nom_deg / step))
    names = space.pose.names
    ds = (eigenvectors / np.linalg.norm(eigenvectors, axis=0)).T  # (P, P): the unit eigen-directions
    # the local minima of every scan, the deepest first (a stable sort: ties in scan order)
    depth, where, along = [], [], []
    for k, (d, prof) in enumerate(zip(ds, sub.along_each(ans, ds, t))):
        i = _local_minima(t, prof, window)
        depth.append(prof[i])
        where.append(ans[None] + t[i, None] * d[None])
        along.append(np.full(len(i), k))
    order = np.argsort(np.concatenate(depth), kind="stable")
    if len(order):  # the deepest three distinct minima, checked in that order
        poses, scan = np.concatenate(where)[order], np.concatenate(along)[order]
        sure, check = cost.estimate_band(poses, ans, distinct)
        n_scan = 0
        for p, k, is_sure, projected in zip(poses, scan, sure, check):
            if n_scan == 3:
                break
            if is_sure or (projected and cost.moves_beyond(p[None], ans, distinct)[0]):
                src = f"scan {names[int(np.argmax(np.abs(ds[k])))]}-like direction {k}"
                seeds.append((p, 4.0 * camera.r_nom_deg, src))
                n_scan += 1
    # dedupe seeds closer than a few steps to each other
    kept: list[tuple[np.ndarray, float, str]] = []
    for s_ang, sig, src in seeds:
        if not kept or bool((np.abs(space.diff(s_ang[None], np.array([k[0] for k in kept]))).max(axis=1)
                             > 2 * camera.r_nom_deg).all()):
            kept.append((s_ang, sig, src))
    return kept[: params.max_seeds]


def ambiguity(cost: Cost, answer, iterations, eigenvectors: np.ndarray, edge_map: EdgeMap,
              points_enu: np.ndarray, uncertainty_px, search_params: SearchParams, params: TrustParams,
              rise: float, timings_s: dict | None = None) -> Ambiguity:
    """The best distinct runner-up basin (see the module docstring); ``answer`` in search units."""
    space = Space(cost.pose)
    camera = cost.camera
    ans = np.asarray(answer, dtype=float)
    distinct = max(params.distinct_px, params.distinct_radii * cost.radius_px)
    t0 = time.perf_counter()
    kept = _seeds(cost, ans, iterations, eigenvectors, space, search_params, params, distinct)
    t1 = time.perf_counter()
    best_share = cost.share(ans)
    s_ans = cost(ans[None])[0]
    best: tuple = (None, 0.0, 0.0, 0.0, "none")
    for s_ang, sig, src in kept:
        gap = float(np.abs(space.diff(s_ang, ans)).max())
        start = min(sig, gap / 4.0)  # the descent's total reach stays below half the gap
        found = _descend(points_enu, camera, edge_map, s_ang, start, search_params, uncertainty_px, space)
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
            best = (tuple(map(float, space.to_params(end))), ratio, share, disp, src)
    if timings_s is not None:
        timings_s["runner_up_seeds"] = t1 - t0
        timings_s["runner_up_descents"] = time.perf_counter() - t1
    return Ambiguity(best[0], float(best[1]), best_share, float(best[2]), float(best[3]), best[4], len(kept),
                     tuple(space.keys()))


# --------------------------------------------------------------------------- decision
def halves(cost: Cost, ans: np.ndarray, params: TrustParams) -> np.ndarray | None:
    """The lowest cost of each half of the chart line about a one-parameter answer (search units): its
    offset from the answer, per half; None for more parameters, or with ``split_range_deg`` 0.

    A coast seen as arcs round a panorama's horizon slides along itself when the heading turns: the
    heading rests on the few places where the line crosses the bearing (a coast's ends, piers, bays),
    and where one of them is drawn or found off its chart position (a slope behind the water line, a
    low spit, a row of marina piers) the whole answer follows it, in a valley as narrow as a right one.
    The two halves of the line, split by bearing from the camera so that each holds half of the line's
    information about the parameter (each point's: the variance of its truncated cost over the range),
    then put their own lowest cost in different places. Each half's offset is that of the nearest
    heading on its floor (within its own valley rise, :func:`valley_rise`, of its lowest cost): 0 where
    the answer lies on it, so that a half whose floor is flat (noise) does not disagree. Read every
    ``split_step_deg`` over +- ``split_range_deg``."""
    if len(ans) != 1 or not params.split_range_deg > 0:
        return None
    t = np.arange(-params.split_range_deg, params.split_range_deg + 1e-9, params.split_step_deg)
    l2 = cost.radius_px ** 2
    c = np.empty((len(t), cost.n), dtype=np.float32)
    for i, ti in enumerate(t):  # each point's truncated cost along the range (NaN: off the image -> the radius)
        d = np.nan_to_num(cost.distances(ans + ti), nan=cost.radius_px)
        c[i] = np.minimum(d * d, l2)
    info = c.var(axis=0, dtype=np.float64)
    if not info.sum() > 0:
        return None
    east, north = cost.points[:, 0], cost.points[:, 1]
    order = np.argsort(np.arctan2(east, north))
    b = np.arctan2(east, north)[order]
    gaps = np.diff(np.r_[b, b[0] + 2.0 * math.pi])
    order = np.roll(order, -((int(np.argmax(gaps)) + 1) % len(order)))  # the halves start at the widest gap
    cum = np.cumsum(info[order]) / info.sum()
    at = int(np.argmin(np.abs(t)))  # the answer's reading
    d_at = np.nan_to_num(cost.distances(ans), nan=np.inf)
    out = []
    for first in (True, False):
        part = order[cum <= 0.5] if first else order[cum > 0.5]
        if not len(part):
            return None
        s_half = c[:, part].sum(axis=1, dtype=np.float64)
        # the half's floor: within its own valley rise of its lowest (its matched points and share at the answer)
        rise = valley_rise(int(np.count_nonzero(d_at[part] < cost.radius_px)),
                           float(np.mean(d_at[part] <= params.match_radius_px)), params)
        floor = np.flatnonzero(s_half <= s_half.min() + rise)
        out.append(0.0 if s_half[at] <= s_half.min() + rise else float(t[floor[np.argmin(np.abs(t[floor]))]]))
    return np.asarray(out)


def assess_trust(points_enu: np.ndarray, uncertainty_px, camera: Camera, edge_map: EdgeMap, answer,
                 iterations, observability, search_params: SearchParams,
                 params: TrustParams = TrustParams(), pose: PoseModel = ATTITUDE) -> Trust | None:
    """Valley widths, the runner-up and the honest std at the answer; the status they give.

    Any camera model and pose model: ``answer`` is the pose's parameters in their units (the
    drone's yaw, pitch, roll in degrees; the ship's heading, and east and north in metres);
    ``points_enu``: the answer's chart points (structure sides at their final widths);
    ``observability``: the normal matrix at the answer (its eigenvectors, in search units, are
    the scan directions); None when there is none (too few points).
    """
    if observability is None or not iterations:
        return None
    space = Space(pose)
    ans = space.to_search(answer)
    pts = np.asarray(points_enu, dtype=np.float32)
    match_share, inside = _match_share(pts, camera, pose, answer, edge_map.distance_px, params.match_radius_px)
    if inside.sum() < 20:
        return None
    timings: dict = {}
    sel = thinned(np.flatnonzero(inside), params.max_points)
    last = iterations[-1]
    radius = max(float(last.radius_px), params.min_radius_px)
    cost = Cost(pts[sel], camera, edge_map.distance_px, radius, pose)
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
    t0 = time.perf_counter()
    n = space.n
    measure = getattr(pose, "rotation_per_unit", None)  # the attitude's: degrees turned per search unit
    metrics = [measure(answer, evec[:, k]) if measure is not None else 1.0 for k in range(min(2, n))]
    walk = cost.near(ans)  # the walk's poses from a local model of the pixels, where it is exact to 1e-3 px
    specs = [ValleySpec(evec[:, k], evec[:, [i for i in range(n) if i != k]], step[[i for i in range(n) if i != k]],
                        metrics[k]) for k in range(min(2, n))]
    walked = valleys(walk, ans, specs, sigma_max, rise, params.walk_rises)
    timings["valley"] = time.perf_counter() - t0
    barrier = max(n_matched, 1) * params.barrier_rise_px ** 2
    amb = ambiguity(cost, ans, iterations, evec, edge_map, pts, uncertainty_px, search_params, params, barrier,
                    timings)
    lin = np.asarray(observability.std, dtype=float)
    diff = None
    if amb.runner_up is not None:
        diff = space.to_params(space.diff(space.to_search(amb.runner_up), ans))
    split = None
    if space.n == 1:
        t0 = time.perf_counter()
        split = halves(cost, ans, params)
        timings["halves"] = time.perf_counter() - t0
    split_p = None if split is None else tuple(float(h) * float(space.scale[0]) for h in split)
    status, reasons, std = decide([vl.halfwidth_deg for vl in walked], [vl.direction for vl in walked],
                                  amb.runner_up_ratio, diff, match_share, lin, params, tuple(space.scale),
                                  [vl.metric for vl in walked], split_p)
    return Trust(status, n_matched, reasons, params.tolerance_deg, radius, cost.n, match_share, params.match_radius_px,
                 walked, amb, std, lin, pose, timings, split_p)


def match_share(points_enu: np.ndarray, camera: Camera, answer, distance_px: np.ndarray, radius_px: float,
                pose: PoseModel = ATTITUDE) -> float:
    """The share of the chart points in the photo at ``answer`` (the pose's parameters) with an edge
    within ``radius_px`` in the distance field (the trust's ``match_share``); 0 with none in it."""
    share, inside = _match_share(np.asarray(points_enu, dtype=np.float32), camera, pose, answer, distance_px,
                                 radius_px)
    return share if inside.any() else 0.0


def in_photo(pts: np.ndarray, camera: Camera, pose: PoseModel, answer, shape: tuple[int, ...]
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The pixels (u, v) of the points at the answer, and the mask of those in a photo of ``shape``
    (H, W): the points the trust's cost is made of."""
    h, w = shape[:2]
    u, v = pixels_at(camera, pose, pts, np.asarray(answer, dtype=float))
    return u, v, np.isfinite(u) & (u >= 0) & (u <= w - 1) & (v >= 0) & (v <= h - 1)


def thinned(index: np.ndarray, max_points: int) -> np.ndarray:
    """Every k-th of ``index``, evenly, so that at most about ``max_points`` remain."""
    return index[:: max(1, math.ceil(len(index) / max_points))]


def _match_share(pts: np.ndarray, camera: Camera, pose: PoseModel, answer, distance_px: np.ndarray,
                 radius_px: float) -> tuple[float, np.ndarray]:
    """(the match share, the mask of the points in the photo) at the answer."""
    u, v, inside = in_photo(pts, camera, pose, answer, distance_px.shape)
    if not inside.any():
        return 0.0, inside
    d_all = _bilinear(distance_px, u[inside], v[inside])
    return float(np.mean(np.nan_to_num(d_all, nan=np.inf) <= radius_px)), inside


def decide(halfwidths_deg, directions, runner_up_ratio: float, runner_up_diff, match_share: float,
           linearised_std, params: TrustParams = TrustParams(),
           scale: tuple[float, ...] | None = None, metrics=None,
           halves_offsets=None) -> tuple[Status, tuple[str, ...], np.ndarray]:
    """The status, its reasons and the honest std from the measurements (a pure function, so
    that the calibrations can re-decide stored measurements).

    ``halfwidths_deg`` and ``directions`` are in search units; ``runner_up_diff`` (runner-up
    minus answer) and ``linearised_std`` in the parameters' units; ``scale`` the pose model's
    (units per search degree; None: all 1, the drone's angles); ``metrics`` what a search unit
    along each direction is worth against the tolerance (:attr:`Valley.metric`; None: all 1).

    * ``runner_up``: a distinct runner-up with a ratio >= ``ambiguous_ratio`` -> ambiguous
      (unless it lies along a wide valley, within 45 deg of its direction: then degenerate);
    * ``wide_valley``: a valley half-width > ``tolerance_deg`` -> degenerate;
    * ``low_match``: a match share < ``min_match_share`` -> ambiguous (a partial fit may be
      of the wrong thing as a whole), with a wide valley too;
    * ``wide_std``: a parameter's honest std > ``max_std_tolerances`` tolerances (search units)
      -> degenerate, where the answer would be ok otherwise: its own std leaves too little of
      the tolerance;
    * ``halves_disagree``: a one-parameter pose whose chart line's halves (:func:`halves`;
      ``halves_offsets``, each half's nearest heading on its own floor minus the answer, in the
      parameter's units; None: not measured) leave the answer further than the tolerance off a
      half's floor -> ambiguous:
      the answer rests on a part of the line that the rest contradicts. The std is then at least
      the largest offset.

    The std is at least halfwidth / ``rise_sigmas`` along each scanned direction (the
    linearised std is a floor) and, with a runner-up, |difference| / sqrt 2 per parameter.
    """
    lin = np.asarray(linearised_std, dtype=float)
    sc = np.ones(len(lin)) if scale is None else np.asarray(scale, dtype=float)
    reasons = []
    if runner_up_diff is not None and runner_up_ratio >= params.ambiguous_ratio:
        reasons.append("runner_up")
    std = honest_std(lin, halfwidths_deg, [np.asarray(d, dtype=float) * sc for d in directions],
                     runner_up_diff if "runner_up" in reasons else None, params.rise_sigmas)
    if match_share < params.min_match_share:
        reasons.append("low_match")  # most of the chart line finds no edge: a partial fit, maybe of the wrong thing
    if halves_offsets is not None and len(lin) == 1:
        worst = max(abs(float(h)) for h in halves_offsets)
        if worst / sc[0] > params.tolerance_deg:
            reasons.append("halves_disagree")
        std = np.maximum(std, worst) if "halves_disagree" in reasons else std
    ms = [1.0] * len(halfwidths_deg) if metrics is None else [float(m) for m in metrics]
    if max((hw * m for hw, m in zip(halfwidths_deg, ms)), default=0.0) > params.tolerance_deg:
        reasons.append("wide_valley")
    if "runner_up" not in reasons and bool(np.any(std / sc > params.max_std_tolerances * params.tolerance_deg)):
        reasons.append("wide_std")  # (NaN: no; with a runner-up the std covers it, and the answer is not ok)
    along = False  # a runner-up that lies along a wide valley is that valley's other end, not another basin
    if "runner_up" in reasons and "wide_valley" in reasons:
        diff = np.asarray(runner_up_diff, dtype=float) / sc
        for hw, d, m in zip(halfwidths_deg, directions, ms):
            if hw * m > params.tolerance_deg:
                cos = abs(float(np.dot(diff, d))) / max(float(np.linalg.norm(diff) * np.linalg.norm(d)), 1e-12)
                along = along or cos >= 0.7
    if "runner_up" in reasons and not along:
        status = Status.AMBIGUOUS
    elif "halves_disagree" in reasons:
        status = Status.AMBIGUOUS  # the halves' own answers are that far apart: the whole may be wrong
    elif "low_match" in reasons:
        # also with a wide valley: "one combination undetermined" presumes the rest is, and a partial fit
        # (most of the chart line without an edge) may be of the wrong thing as a whole
        status = Status.AMBIGUOUS
    elif "wide_valley" in reasons:
        status = Status.DEGENERATE
    elif "wide_std" in reasons:
        status = Status.DEGENERATE  # only an answer that would be ok otherwise: low_match stays ambiguous
    else:
        status = Status.OK
    return status, tuple(reasons), std


def honest_std(floor, halfwidths, moves, runner_up_diff, rise_sigmas: float) -> np.ndarray:
    """The honest std of some quantities (the pose's parameters, or any linear map of them): at
    least the linearised ``floor``, at least halfwidth / ``rise_sigmas`` times each scanned
    valley's unit ``move`` (the valley direction as a change of those quantities per search
    unit), and, with a runner-up that counts, its difference / sqrt 2."""
    std = np.asarray(floor, dtype=float).copy()
    var = np.zeros(len(std))
    for hw, mv in zip(halfwidths, moves):
        var += (float(hw) / rise_sigmas) ** 2 * np.asarray(mv, dtype=float) ** 2
    std = np.maximum(std, np.sqrt(var))
    if runner_up_diff is not None:
        std = np.maximum(std, np.abs(np.asarray(runner_up_diff, dtype=float)) / math.sqrt(2.0))
    return std


def mapped_std(trust: Trust | None, observability, jac, runner_up_diff, params: TrustParams) -> np.ndarray | None:
    """The honest std of quantities y whose derivatives by the pose's parameters are ``jac`` (Q, P),
    at the answer: the linearised covariance mapped through ``jac`` as the floor, then the trust
    decision's valleys and runner-up (``runner_up_diff``: its y minus the answer's) by the rule of
    :func:`honest_std`. None without a linearised covariance."""
    cov = None if observability is None else observability.covariance
    if cov is None:
        return None
    jac = np.asarray(jac, dtype=float)
    floor = np.sqrt(np.maximum(np.diag(jac @ cov @ jac.T), 0.0))
    if trust is None:
        return floor
    sc = np.asarray(trust.pose.scale, dtype=float)
    moves = [jac @ (np.asarray(v.direction, dtype=float) * sc) for v in trust.valleys]
    ru = runner_up_diff if "runner_up" in trust.reasons else None
    return honest_std(floor, [v.halfwidth_deg for v in trust.valleys], moves, ru, params.rise_sigmas)


def _pose_words(space: Space, x) -> str:
    return ", ".join(f"{n} {float(v):.4f} {u}" for n, u, v in zip(space.pose.names, space.pose.units, x))


def trust_warnings(trust: Trust, answer, observability) -> list[tuple[str, str]]:
    """(code, message) pairs for the trust decision; ``answer`` in the parameters' units."""
    out = []
    space = Space(trust.pose)
    ru = trust.ambiguity.runner_up
    if "runner_up" in trust.reasons and ru is not None:
        r = trust.ambiguity
        out.append((Status.AMBIGUOUS.value, (
            f"a second basin fits almost as well: the answer ({_pose_words(space, answer)}) "
            f"and the runner-up ({_pose_words(space, ru)}, {r.displacement_px:.0f} px "
            f"away, found by {r.source}) match {100 * r.best_share:.0f}% and {100 * r.runner_up_share:.0f}% of "
            f"the chart points at {trust.radius_px:.1f} px (ratio {r.runner_up_ratio:.2f} >= the margin): "
            "the image does not say which is right (a parallel edge, a row of piers)")))
    if "halves_disagree" in trust.reasons and trust.halves is not None:
        name, unit = space.pose.names[0], space.pose.units[0]
        out.append(("halves_disagree", (
            f"the two halves of the chart line (split by bearing, half the {name} information each) have their "
            f"cost's floors {trust.halves[0]:+.3f} and {trust.halves[1]:+.3f} {unit} from the answer (beyond the "
            f"tolerance {trust.tolerance_deg:g}): the answer rests on a part of the line that the rest contradicts "
            "(land behind the water line unlike the chart's, a low spit, a row of piers)")))
    wide = [vl for vl in trust.valleys if vl.halfwidth_tolerance_deg > trust.tolerance_deg]
    if wide:
        vl = wide[0]
        more = " (or more: the scan's end)" if vl.saturated else ""
        std = ", ".join(f"{n} {s:.3g} {u}" for n, u, s in zip(space.pose.names, space.pose.units, trust.std))
        out.append(("weakly_observable", (
            f"this image does not determine {vl.words}: the cost stays within its noise for "
            f"+-{vl.halfwidth_tolerance_deg:.3f} {'deg of rotation' if vl.metric != 1.0 else 'search deg'}{more} "
            f"along it (> the tolerance {trust.tolerance_deg:g}; eigenvalue ratio "
            f"{observability.eigen_ratio:.1e}); the answer is reported but unreliable in that direction "
            f"(std {std})")))
    elif "wide_std" in trust.reasons:
        std = ", ".join(f"{n} {s:.3g} {u}" for n, u, s in zip(space.pose.names, space.pose.units, trust.std))
        out.append(("weakly_observable", (
            f"the answer's own std ({std}) comes too near the tolerance {trust.tolerance_deg:g} for the answer "
            "to be promised within it: the valleys are narrow, but few chart points hold the answer (a small "
            "scene, a short structure), so a small error of the chart moves it")))
    return out


# --------------------------------------------------------------------------- before the trust decision
def check_search(edge_map: EdgeMap, iterations, initial, answer, pose: PoseModel, sigma_max_deg: float,
                 r_nom_deg: float, params: CheckParams = CheckParams(), canny: tuple[float, float] = (0.0, 0.0),
                 what: str = "image") -> tuple[Status, list[Warning_]]:
    """Status (ok or failed) and warnings from a search's trace, for any pose model: edges found,
    chart points in view, the match share at the reference radius, corrections at the search's reach
    (per parameter, in its unit: the reach in search degrees times its scale)."""
    last = iterations[-1]
    if edge_map.n_edges == 0:
        return Status.FAILED, [Warning_("no_edges", f"no edges detected in the {what} (Canny thresholds "
                                        f"{canny[0]:g}/{canny[1]:g})")]
    if last.n_seeking < params.min_points:
        return Status.FAILED, [Warning_(Status.NO_SHORELINE.value,
                                        f"the best pose puts only {last.n_seeking} chart points in view")]
    ref = min(iterations, key=lambda it: abs(it.radius_px - params.reference_radius_px))
    frac = ref.n_found / ref.n_seeking if ref.n_seeking else 0.0
    if frac < params.min_found_share:
        return Status.FAILED, [Warning_("low_match", f"only {100 * frac:.0f}% of the chart points in view have an "
                                        f"edge within {ref.radius_px:.1f} px at sigma {ref.sigma_deg:.3g} deg")]
    warnings = []
    if frac < params.warn_found_share:
        warnings.append(Warning_("low_match", f"only {100 * frac:.0f}% of the chart points in view have an edge "
                                 f"within {ref.radius_px:.1f} px: check the chart, heights and {what}"))
    space = Space(pose)
    reach = sum(sigma_levels_deg(sigma_max_deg, r_nom_deg))
    corr = space.to_params(space.diff(space.to_search(answer), space.to_search(initial)))
    for name, unit, c, sc in zip(pose.names, pose.units, corr, space.scale):
        if abs(c) > params.limit_share * reach * sc:
            warnings.append(Warning_("search_limit", f"the {name} correction {c:+.2f} {unit} is at the edge of the "
                                     f"search range (+-{reach * sc:.2f} {unit}): the error may be larger; raise "
                                     "--sigma-max"))
    return Status.OK, warnings


def apply_trust(status: Status, obs: Observability | None, trust: Trust | None, answer, warnings: list[Warning_],
                params: TrustParams, min_eigen_ratio: float) -> tuple[Status, Observability | None, list[Warning_]]:
    """The result's status, observability (its std the honest one) and warnings after the trust
    decision; without one (too few points) the eigenvalue ratio's verdict. ``status`` is that of
    :func:`check_search` (only ok is changed)."""
    if status != Status.OK or obs is None:
        return status, obs, warnings
    if trust is not None:
        obs = dataclasses.replace(obs, std=trust.std)  # the honest std (the linearised one is a floor)
        warnings = [w for w in warnings if w.code != "low_match"] + [Warning_(c, m) for c, m in trust_warnings(
            trust, answer, obs)]
        if trust.match_share < params.min_match_share:
            warnings.append(Warning_("low_match", (
                f"only {100 * trust.match_share:.0f}% of the chart points in the image at the answer have an "
                f"edge within {trust.match_radius_px:g} px (< {100 * params.min_match_share:.0f}%): check the chart, "
                "the heights and the image")))
        return trust.status, obs, warnings
    if obs.weak:
        std = ", ".join(f"{k} {v:.3g}" for k, v in obs.std_dict().items() if v is not None)
        warnings = warnings + [Warning_("weakly_observable", (
            f"this image does not determine {obs.weakest_words}: the smallest eigenvalue of the normal matrix is "
            f"{obs.eigen_ratio:.1e} of the largest (< {min_eigen_ratio:g}); the answer is reported but one "
            f"combination is unreliable (std {std})"))]
        return Status.DEGENERATE, obs, warnings
    return status, obs, warnings
