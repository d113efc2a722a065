"""``locate``: a ship's heading (and position) from one panoramic mirror-camera image.

The visible chart lines (:mod:`shoreviz.ship.scene`) are matched to the image's Canny edges
with the project's generic matcher (:func:`shoreviz.matcher.search.search`,
:func:`shoreviz.matcher.refine.refine`, :mod:`shoreviz.matcher.observability`) on the mirror camera
(:class:`shoreviz.cameras.mirror.MirrorCamera`) and the ship's pose model
(:class:`shoreviz.ship.state.ShipPose`):

1. heading from candidates at +-``sigma_max_deg`` (10 deg), coarse to fine (each finer level moves the kept
   basins by up to its sigma: the answer may lie up to about 2 x ``sigma_max_deg`` off), then refined;
2. with ``solve="heading,position"``: heading, east and north together, the position
   within +-``sigma_max_deg * metres_per_deg`` (100 m), then refined;
3. an answer off the floor of the verdict's cost moved to the floor's centre (:func:`polish`).
4. for the heading, the verdict's cost over the search range: a heading clearly lower (by more than
   the verdict's valley rise) that the search lost is refined and taken (:func:`better_basin`); with the
   position, the same rule at the position stage's start (:func:`start_basin`).

The verdict is the matcher's, the same as ``correct``'s (:mod:`shoreviz.matcher.trust`, docs
background/trust.md): :func:`~shoreviz.matcher.trust.check_search` (``failed`` without edges or
with a poor match, ``no_shoreline`` with too few chart points on the usable ring), then the
trust decision on the ship's pose model: the valley walk (``degenerate`` when the solved
quantities are not pinned down: a single straight shore, a far coast, a flat position basin),
the runner-up basin (``ambiguous``: another heading or position matches almost as well), the
match share and the honest std; the ship's tolerance is its own (``SHIP_TOLERANCE_DEG``).
Two scene rules are the ship's: ``degenerate`` (``near_horizon``) when the coast in view lies
a median < 2 px outside the sea horizon, where the cost is pinned by the wrong edge, and
(``weak_edges``) when the chart line's edges stand less than ``min_edge_contrast`` times above
the image's median gradient, where texture and noise place the water line. Statuses
are :class:`shoreviz.status.Status`; the exit codes are every command's
(:data:`shoreviz.status.EXIT_CODES`: 0 ok and degenerate, 4 ambiguous, 3 no answer); bad
input raises :class:`shoreviz.errors.InputError` (exit 2).

Observers (a recorder) get ``on_setup(setup)``, ``on_edges(edge_map, setup)``,
``on_iteration(iteration, setup)`` and ``on_result(result)``, as for ``correct``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import __version__
from ..cameras.mirror import MirrorCamera
from ..cameras.pose import pixels_at
from ..errors import InputError, PhotoError
from ..geo.frames import wrap_deg
from ..matcher.edges import EdgeMap, decode_photo, edge_map_from_image, line_contrast
from ..matcher.observability import Observability, from_jacobian, observability
from ..matcher.params import TrustParams
from ..matcher.refine import Refinement, inliers, refine
from ..matcher.search import Iteration, search
from ..matcher.threads import blas_on_one_thread
from ..matcher.trust import (
    Cost,
    Trust,
    apply_trust,
    assess_trust,
    check_search,
    valley_rise,
)
from ..status import Status, Warning_
from .params import MIN_POINTS, LocateParams
from .scene import ChartScene, chart_scene, earth_radius_m, read_mask, structure_in_front
from .state import ShipPose, ShipState

__all__ = ["LocateParams", "LocateResult", "LocateSetup", "better_basin", "locate", "polish", "scene_flags",
           "start_basin", "verdict_cost"]


@dataclass(frozen=True, eq=False)
class LocateSetup:
    """The resolved inputs: image, camera, initial state, the chart as seen from it."""

    image: str
    chart: str
    camera: MirrorCamera
    initial: ShipState
    scene: ChartScene
    n_points: int
    n_in_view: int
    mask: np.ndarray | None
    warnings: tuple[Warning_, ...]
    timings_s: dict


@dataclass(frozen=True, eq=False)
class LocateResult:
    """What :func:`locate` found (see the module docstring for the statuses)."""

    setup: LocateSetup
    status: Status
    corrected: ShipState | None
    iterations: tuple[tuple[str, Iteration], ...]  # (stage, iteration)
    warnings: tuple[Warning_, ...]
    timings_s: dict
    params: LocateParams
    edge_map: EdgeMap | None = None
    observability: Observability | None = None
    refinement: Refinement | None = None
    offset_m: tuple[float, float] = (0.0, 0.0)  # corrected position - initial, east and north (local frame)
    trust: Trust | None = None  # valley widths, the runner-up, the honest std (shoreviz/matcher/trust.py)
    # median distance (px) of the visible chart points outside the sea horizon circle (under
    # min_horizon_separation_px the water line merges with the horizon and the skyline: degenerate)
    horizon_separation_px: float | None = None
    # the chart line's edges over the image's median gradient at the answer (matcher.edges.line_contrast;
    # under min_edge_contrast texture and noise place the water line: degenerate); NaN without an answer
    edge_contrast: float = math.nan

    @property
    def exit_code(self) -> int:
        """Every command's exit code of the status (shoreviz.status.EXIT_CODES): 0, 4 ambiguous, 3 no answer."""
        return Status(self.status).exit_code

    @property
    def correction(self) -> dict | None:
        """Corrected - initial: heading (deg, wrapped), east and north (m)."""
        if self.corrected is None:
            return None
        return {"heading_deg": float(wrap_deg(self.corrected.heading_deg - self.setup.initial.heading_deg)),
                "east_m": self.offset_m[0], "north_m": self.offset_m[1]}

    def as_dict(self) -> dict:
        """The JSON report."""
        s = self.setup

        def state(st: ShipState | None):
            return None if st is None else {"heading_deg": st.heading_deg, "lat": st.lat_deg, "lon": st.lon_deg}

        obs = self.observability
        return {
            "image": s.image, "chart": s.chart, "status": str(self.status), "solve": self.params.solve,
            "initial": state(s.initial), "corrected": state(self.corrected), "correction": self.correction,
            "std": obs.std_dict() if obs is not None else None,
            "observability": obs.as_dict() if obs is not None else None,
            "iterations": [{"stage": stage, **it.as_dict()} for stage, it in self.iterations],
            "refinement": self.refinement.as_dict() if self.refinement is not None else None,
            "trust": self.trust.as_dict() if self.trust is not None else None,
            "horizon_separation_px": self.horizon_separation_px,
            "edge_contrast": None if math.isnan(self.edge_contrast) else self.edge_contrast,
            "warnings": [w.as_dict() for w in self.warnings],
            "timings_s": {k: round(v, 4) for k, v in self.timings_s.items()},
            "height_m": s.initial.height_m, "pitch_deg": s.initial.pitch_deg, "roll_deg": s.initial.roll_deg,
            "shore_height_m": s.scene.shore_height_m, "horizon_m": s.scene.horizon_m,
            "camera": s.camera.as_dict(),
            "shoreline": {"features": sorted({ln.feature for ln in s.scene.lines}), "n_points": s.n_points,
                          "n_in_view": s.n_in_view},
            "version": __version__,
        }


def _notify(observers: Sequence[object], method: str, *args) -> None:
    for ob in observers:
        f = getattr(ob, method, None)
        if f is not None:
            f(*args)


def prepare(image: str | Path, chart: str | Path, camera: MirrorCamera, initial: ShipState,
            params: LocateParams = LocateParams()) -> tuple[LocateSetup, np.ndarray]:
    """Decode and check the image, read the chart, decide what is visible: (setup, grey image)."""
    t: dict = {}
    t0 = time.perf_counter()
    grey = decode_photo(image)
    h, w = grey.shape[:2]
    if (w, h) != (camera.width_px, camera.height_px):
        raise PhotoError(f"{image}: image is {w}x{h}, not a panorama of the given size "
                         f"{camera.width_px}x{camera.height_px} (--size)")
    mask = read_mask(params.mask, camera) if params.mask else None
    t["decode"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    reach = params.search.sigma_max_deg * params.metres_per_deg if params.solve_position else 0.0
    pp = dataclasses.replace(params.panorama, reach_m=max(params.panorama.reach_m, 2.0 * reach))
    scene = chart_scene(chart, initial, camera, pp)
    t["chart"] = time.perf_counter() - t0
    if scene.n_visible == 0:
        raise InputError(f"{chart}: no charted coast in view from ({initial.lat_deg:.6f}, {initial.lon_deg:.6f}) "
                         f"within {scene.range_m / 1000:.1f} km (the horizon of a camera "
                         f"{initial.height_m - scene.shore_height_m:.1f} m above the water)")
    pts = scene.points()
    u, v = camera.project(pts.enu_m, initial.rotation()[None])
    inview = camera.in_frame(u[0], v[0])
    if mask is not None:
        from .scene import masked_at

        inview &= ~masked_at(mask, u[0].astype(float), v[0].astype(float))
    return LocateSetup(str(image), str(chart), camera, initial, scene, len(pts), int(inview.sum()), mask,
                       (), t), grey


def _chart_points(setup: LocateSetup, camera: MirrorCamera, params: LocateParams):
    """The chart points to match and their uncertainty (px): a pier's half width at its distance,
    and a coast with a line-charted pier just in front of it moved to the pier's near side."""
    initial = setup.initial
    pts = setup.scene.points()
    points32 = pts.enu_m.astype(np.float32)
    # a pier's half width in pixels at its distance (tangential scale ~ 1 / r_nom per radian): the
    # matcher leaves such uncertain points out of the fine levels and of the refinement
    dist_m = np.maximum(np.hypot(pts.enu_m[:, 0], pts.enu_m[:, 1]), 1.0)
    unc_px = pts.uncertainty_m / dist_m / math.radians(camera.r_nom_deg)
    if params.merge_px > 0:
        # a coast with a line-charted pier just in front of it: the image edge is the pier's, not the coast's
        sep_px, d_front = structure_in_front(setup.scene, camera)
        merged = sep_px <= params.merge_px
        if params.merge_mode == "uncertain":
            unc_px = np.where(merged, np.maximum(unc_px, params.merge_px), unc_px)
        elif merged.any():
            # the point moves along its bearing to the pier's near side (at the shore height; curvature in)
            enu = pts.enu_m.copy()
            f = d_front[merged] / dist_m[merged]
            curv = (1.0 - setup.scene.params.refraction_k) / earth_radius_m(initial.lat_deg)
            enu[merged, 0] *= f
            enu[merged, 1] *= f
            enu[merged, 2] += 0.5 * curv * (dist_m[merged] ** 2 - d_front[merged] ** 2)
            pts = dataclasses.replace(pts, enu_m=enu)
            points32 = pts.enu_m.astype(np.float32)
    return pts, points32, unc_px


def _run_stage(stage: str, pose: ShipPose, start: tuple[float, ...], pts, unc_px, camera: MirrorCamera,
               edge_map: EdgeMap, setup: LocateSetup, params: LocateParams, iterations: list, warnings: list,
               timings: dict, observers: Sequence[object]) -> tuple[list[Iteration], tuple[float, ...],
                                                                     Refinement | None]:
    """One stage's search, then its refinement (kept only if it loses no inliers and stays near), the
    polish and, for the heading alone, the better-basin check."""
    t1 = time.perf_counter()
    its = []
    sp = params.search if stage == "heading" else dataclasses.replace(params.search,
                                                                       keep_best=params.position_keep_best)
    for it in search(pts.enu_m, camera, edge_map, start, sp, uncertainty_px=unc_px, pose=pose):
        iterations.append((stage, it))
        its.append(it)
        _notify(observers, "on_iteration", it, setup)
    timings[f"search_{stage}"] = time.perf_counter() - t1
    answer = its[-1].best
    ref = None
    if params.refine.enabled:
        t1 = time.perf_counter()
        ref = refine(pts.enu_m, camera, edge_map, answer, params.refine, uncertainty_px=unc_px, pose=pose)
        if ref is not None:
            n_grid = inliers(pts.enu_m, camera, edge_map, answer, params.refine, unc_px, pose=pose)
            n_ref = inliers(pts.enu_m, camera, edge_map, ref.solution, params.refine, unc_px, pose=pose)
            shift = np.abs((np.asarray(ref.solution) - np.asarray(answer)) / np.asarray(pose.scale))
            if n_ref >= params.refine.min_inlier_ratio * n_grid and shift.max() <= params.refine.max_shift_deg:
                answer = ref.solution
            else:
                warnings.append(Warning_("refine_rejected", f"{stage}: kept the grid answer (refinement moved "
                                         f"{shift.max():.3f} search units, {n_ref} vs {n_grid} inliers)"))
                ref = None
        timings[f"refine_{stage}"] = time.perf_counter() - t1
    if params.polish:
        t1 = time.perf_counter()
        answer = polish(pts.enu_m, camera, edge_map, answer, its[-1], params.trust, pose)
        timings[f"polish_{stage}"] = time.perf_counter() - t1
    if params.check_better_basin:
        t1 = time.perf_counter()
        check = better_basin if len(answer) == 1 else start_basin
        answer, ref = check(stage, pose, start, tuple(map(float, answer)), ref, pts.enu_m, unc_px, camera,
                            edge_map, its[-1], params, warnings)
        timings[f"better_basin_{stage}"] = time.perf_counter() - t1
    return its, tuple(map(float, answer)), ref


def verdict_cost(points_enu: np.ndarray, camera: MirrorCamera, edge_map: EdgeMap, answer, last: Iteration,
                 trust: TrustParams, pose: ShipPose) -> Cost | None:
    """The verdict's cost about an answer (:class:`~shoreviz.matcher.trust.Cost`, as
    :func:`~shoreviz.matcher.trust.assess_trust` builds it): the chart points in the image at the answer,
    evenly thinned to ``trust.max_points``, at the last level's radius (at least ``trust.min_radius_px``),
    read bilinearly. None with fewer than ``MIN_POINTS`` in the image."""
    pts = np.asarray(points_enu, dtype=np.float32)
    u, v = pixels_at(camera, pose, pts, np.asarray(answer, dtype=float))
    h, w = edge_map.distance_px.shape
    inside = np.flatnonzero(np.isfinite(u) & (u >= 0) & (u <= w - 1) & (v >= 0) & (v <= h - 1))
    if len(inside) < MIN_POINTS:
        return None
    sel = inside[:: max(1, math.ceil(len(inside) / trust.max_points))]
    return Cost(pts[sel], camera, edge_map.distance_px, max(float(last.radius_px), trust.min_radius_px), pose)


def better_basin(stage: str, pose: ShipPose, start: tuple[float, ...], answer: tuple[float, ...],
                 ref: Refinement | None, points_enu: np.ndarray, unc_px, camera: MirrorCamera, edge_map: EdgeMap,
                 last: Iteration, params: LocateParams, warnings: list) -> tuple[tuple[float, ...], Refinement | None]:
    """The heading, or the lowest heading of the verdict's cost over the search's range where that
    lies clearly lower.

    The coarse levels rank headings at radii of tens of pixels, where a coast seen as arcs round the
    horizon scores almost alike at every heading; the basin they keep can lie degrees off a deeper one,
    or be a dip a few hundredths of a degree wide on the flank of a valley whose floor lies lower. The
    verdict's cost (:func:`verdict_cost`) is read every half pixel at the horizon (``r_nom_deg / 2``) over
    the search's range (``start`` +- ``sigma_max_deg``). Its lowest reading, where lower than the answer's
    by more than the verdict's valley rise (:func:`~shoreviz.matcher.trust.valley_rise`, with the matched
    count and match share of the cost's points at the answer: what the valley walk takes for a cost that
    differs), is refined and polished as the answer was, and taken when it stays that much lower. Either
    the answer was not the floor of its own valley (no barrier between the two: the verdict's runner-up
    scan skips such a minimum as the same valley) or another basin is deeper; the verdict then decides
    about the new answer."""
    trust = params.trust
    cost = verdict_cost(points_enu, camera, edge_map, answer, last, trust, pose)
    if cost is None:
        return answer, ref
    scale = float(pose.scale[0])  # heading degrees per search unit (the cost's)
    d = np.nan_to_num(cost.distances(np.array([answer[0] / scale])), nan=np.inf)
    share = float(np.mean(d <= trust.match_radius_px))
    rise = valley_rise(int(np.count_nonzero(d < cost.radius_px)), share, trust)
    s_answer = float(cost(np.array([[answer[0] / scale]]))[0])
    sigma = params.search.sigma_max_deg * scale
    x = start[0] + np.arange(-sigma, sigma + 1e-9, camera.r_nom_deg / 2.0)
    s = cost(x[:, None] / scale)
    j = int(np.argmin(s))
    if not s[j] < s_answer - rise:
        return answer, ref
    found, ref2, s_found = _refined_basin((float(x[j]),), points_enu, unc_px, camera, edge_map, last, params,
                                          pose, cost)
    if not s_found < s_answer - rise:
        return answer, ref
    warnings.append(Warning_("better_basin", (
        f"{stage}: the verdict's cost is lower {wrap_deg(found[0] - answer[0]):+.2f} deg from the search's answer "
        f"({s_answer - s_found:.1f} px^2 lower, > the valley rise {rise:.1f}); the answer is that heading")))
    return found, ref2


def start_basin(stage: str, pose: ShipPose, start: tuple[float, ...], answer: tuple[float, ...],
                ref: Refinement | None, points_enu: np.ndarray, unc_px, camera: MirrorCamera, edge_map: EdgeMap,
                last: Iteration, params: LocateParams, warnings: list) -> tuple[tuple[float, ...], Refinement | None]:
    """The answer of a search over several parameters (the heading and the position), or the basin of its
    start where the search lost it: :func:`better_basin`'s rule at the one pose a scan of three parameters
    can afford, the stage's start (the heading stage's answer at the reported position).

    The coarse levels rank the candidates at radii of tens of pixels and keep a few
    (``position_keep_best``); the start's basin can be dropped there (the reviewer's seed 14 before the
    search's content support: the answer 2.7 deg and 56 m off, its verdict's cost 618 px^2, the start's
    359, the truth's 337; the verdict's runner-up seeds, the levels' best candidates and 1-D scans from the
    answer, never came near it). Where the verdict's cost (:func:`verdict_cost`) at the start is lower than
    the answer's by more than the valley rise, the start is refined and polished as the answer was, and
    taken when it stays that much lower (warning ``better_basin``); the verdict then decides about it."""
    trust = params.trust
    cost = verdict_cost(points_enu, camera, edge_map, answer, last, trust, pose)
    if cost is None:
        return answer, ref
    scale = np.asarray(pose.scale, dtype=float)
    x = np.asarray(answer, dtype=float) / scale
    rise = _rise(cost, x, trust)
    s_answer = float(cost(x[None])[0])
    if not float(cost((np.asarray(start, dtype=float) / scale)[None])[0]) < s_answer - rise:
        return answer, ref
    found, ref2, s_found = _refined_basin(tuple(map(float, start)), points_enu, unc_px, camera, edge_map, last,
                                          params, pose, cost)
    if not s_found < s_answer - rise:
        return answer, ref
    moved = ", ".join(f"{n} {b - a:+.2f} {u}" for n, u, a, b in zip(pose.names, pose.units, answer, found))
    warnings.append(Warning_("better_basin", (
        f"{stage}: the verdict's cost is lower at the stage's start than at the search's answer "
        f"({s_answer - s_found:.1f} px^2 lower after refining it, > the valley rise {rise:.1f}); the answer is the "
        f"start's basin ({moved})")))
    return found, ref2


def _refined_basin(found: tuple[float, ...], points_enu: np.ndarray, unc_px, camera: MirrorCamera, edge_map: EdgeMap,
                   last: Iteration, params: LocateParams, pose: ShipPose,
                   cost: Cost) -> tuple[tuple[float, ...], Refinement | None, float]:
    """Another basin's pose refined (where the refinement stays within ``max_shift_deg`` search units) and
    polished as the answer was (:func:`better_basin`, :func:`start_basin`); with its refinement and its
    verdict's cost."""
    scale = np.asarray(pose.scale, dtype=float)
    ref = refine(points_enu, camera, edge_map, found, params.refine, uncertainty_px=unc_px,
                 pose=pose) if params.refine.enabled else None
    if ref is not None and np.abs((np.asarray(ref.solution) - np.asarray(found)) / scale).max() \
            <= params.refine.max_shift_deg:
        found = tuple(map(float, ref.solution))
    else:
        ref = None
    if params.polish:
        found = polish(points_enu, camera, edge_map, found, last, params.trust, pose)
    return found, ref, float(cost((np.asarray(found, dtype=float) / scale)[None])[0])


def polish(points_enu: np.ndarray, camera: MirrorCamera, edge_map: EdgeMap, answer, last: Iteration,
           trust: TrustParams, pose: ShipPose, min_step_deg: float = 0.0025) -> tuple[float, ...]:
    """The answer, or where it lies off the floor of the verdict's cost, the floor's centre.

    The cost is the verdict's (:func:`verdict_cost`). The heading alone: the cost
    every ``min_step_deg`` (the valley walk's finest offset) over +- the last level's step; its floor is the
    run of offsets about the lowest within the verdict's valley rise of it. An answer on the floor is kept
    (the refinement's sub-pixel answer; the floor's lowest sample is noise where the floor is flat); one off
    it moves to the floor's centre. With the position: a pattern search over the 3^P neighbours, its step
    halved from the last level's half-step down to ``min_step_deg``, and the same rule at its minimum."""
    scale = np.asarray(pose.scale, dtype=float)
    cost = verdict_cost(points_enu, camera, edge_map, answer, last, trust, pose)
    if cost is None:
        return tuple(map(float, answer))
    x = np.asarray(answer, dtype=float) / scale
    s_answer = float(cost(x[None])[0])
    if len(x) == 1:
        t = np.arange(-last.sigma_deg, last.sigma_deg + 1e-9, min_step_deg)
        s = cost(x[0] + t[:, None])
        j = int(np.argmin(s))
        rise = _rise(cost, x + t[j], trust)
        if s_answer <= s[j] + rise:  # on the floor already: the refinement's sub-pixel answer
            return tuple(map(float, answer))
        floor = s <= s[j] + rise
        lo, hi = j, j
        while lo > 0 and floor[lo - 1]:
            lo -= 1
        while hi < len(t) - 1 and floor[hi + 1]:
            hi += 1
        return (float((x[0] + 0.5 * (t[lo] + t[hi])) * scale[0]),)
    grid = np.stack(np.meshgrid(*([np.array([-1.0, 0.0, 1.0])] * len(x)), indexing="ij"), -1).reshape(-1, len(x))
    grid = grid[np.any(grid != 0, axis=1)]
    best, x0 = s_answer, x.copy()
    step = last.sigma_deg / 2.0
    while step >= min_step_deg:
        for _ in range(64):  # downhill at this step until no neighbour is lower
            cs = cost(x[None] + step * grid)
            j = int(np.argmin(cs))
            if not cs[j] < best:
                break
            best, x = float(cs[j]), x + step * grid[j]
        step /= 2.0
    if s_answer <= best + _rise(cost, x, trust):
        x = x0
    return tuple(map(float, x * scale))


def _rise(cost: Cost, x: np.ndarray, trust: TrustParams) -> float:
    """The verdict's valley rise (:func:`~shoreviz.matcher.trust.valley_rise`) at a pose (search units)."""
    d = np.nan_to_num(cost.distances(x), nan=np.inf)
    share = float(np.mean(d <= trust.match_radius_px))
    return valley_rise(int(np.count_nonzero(d < cost.radius_px)), share, trust)


def _observability(its: list[Iteration], line_id, camera: MirrorCamera, answer, ref: Refinement | None,
                   pose: ShipPose, params: LocateParams) -> Observability | None:
    """The normal matrix at the answer, its std from the refinement's least squares where there is one."""
    last = its[-1]
    obs = observability(last.points_enu, line_id, camera, answer, last.found, last.d_min_px, params.observability,
                        grid_step_deg=last.sigma_deg / 2.0, pose=pose)
    if obs is not None and ref is not None:
        lsq = from_jacobian(ref.jacobian, ref.residuals_px, ref.spacing_px, params.observability, 0.0,
                            ref.weights, pose=pose)
        if lsq is not None:
            obs = dataclasses.replace(obs, std=lsq.std, sigma_px=lsq.sigma_px, covariance=lsq.covariance)
    return obs


@blas_on_one_thread()  # the matcher's small products: BLAS's thread pool costs more than it gives
def locate(image: str | Path, chart: str | Path, camera: MirrorCamera, initial: ShipState,
           params: LocateParams = LocateParams(), observers: Sequence[object] = ()) -> LocateResult:
    """Heading (and with ``params.solve = "heading,position"`` the position) of the ship from one panorama.

    The verdict is the matcher's (:mod:`shoreviz.matcher.trust`, as ``correct``'s): the search's
    checks, then the valley walk, the runner-up basin, the match share and the honest std."""
    t_start = time.perf_counter()
    setup, grey = prepare(image, chart, camera, initial, params)
    _notify(observers, "on_setup", setup)
    timings = dict(setup.timings_s)
    warnings = list(setup.warnings)
    if setup.n_in_view < MIN_POINTS:
        warnings.append(Warning_(Status.NO_SHORELINE.value, f"only {setup.n_in_view} visible chart points fall on "
                                 "the usable ring of the mirror (outside the ship mask)"))
        timings["total"] = time.perf_counter() - t_start
        result = LocateResult(setup, Status.NO_SHORELINE, None, (), tuple(warnings), timings, params)
        _notify(observers, "on_result", result)
        return result
    t0 = time.perf_counter()
    valid = camera.ring_mask()
    if setup.mask is not None:
        valid &= ~setup.mask
    edge_map = edge_map_from_image(grey, params.edges, valid=valid, keep_image=params.keep_image)
    timings.update(edge_map.timings_s)
    timings["edges_total"] = time.perf_counter() - t0
    _notify(observers, "on_edges", edge_map, setup)
    pts, points32, unc_px = _chart_points(setup, camera, params)
    iterations: list[tuple[str, Iteration]] = []
    stage = (pts, unc_px, camera, edge_map, setup, params, iterations, warnings, timings, observers)
    pose = ShipPose(False, initial.pitch_deg, initial.roll_deg, params.metres_per_deg)
    its, answer, ref = _run_stage("heading", pose, (initial.heading_deg,), *stage)
    heading_stage = (its, answer)
    start: tuple[float, ...] = (initial.heading_deg,)
    if params.solve_position:
        pose = ShipPose(True, initial.pitch_deg, initial.roll_deg, params.metres_per_deg,
                        params.position_heading_scale)
        start = (answer[0], 0.0, 0.0)
        its, answer, ref = _run_stage("position", pose, start, *stage)
    sp = params.search if not params.solve_position else dataclasses.replace(params.search,
                                                                             keep_best=params.position_keep_best)
    status, more = _check_stages(edge_map, heading_stage, its, start, answer, pose, initial, camera, params)
    warnings.extend(more)
    obs = trust = None
    if status == Status.OK:
        t0 = time.perf_counter()
        obs = _observability(its, pts.line_id, camera, answer, ref, pose, params)
        timings["observability"] = time.perf_counter() - t0
        if params.trust.enabled and obs is not None:
            t0 = time.perf_counter()
            trust = assess_trust(pts.enu_m, unc_px, camera, edge_map, answer, its, obs, sp, params.trust, pose)
            timings["trust"] = time.perf_counter() - t0
        status, obs, warnings = apply_trust(status, obs, trust, answer, warnings, params.trust,
                                            params.observability.min_eigen_ratio)
    status, separation, contrast = _scene_rules(status, warnings, setup, pts.enu_m, edge_map, answer, pose, params)
    corrected = None
    offset = (0.0, 0.0)
    if status.answered:
        lat, lon = initial.lat_deg, initial.lon_deg
        if params.solve_position:
            offset = (float(answer[1]), float(answer[2]))
            la, lo, _ = setup.scene.frame.geodetic_from_enu(np.array([[offset[0], offset[1], 0.0]]))
            lat, lon = float(la[0]), float(lo[0])
        corrected = dataclasses.replace(initial, lat_deg=lat, lon_deg=lon,
                                        heading_deg=float(np.mod(answer[0], 360.0)))
    timings["total"] = time.perf_counter() - t_start
    result = LocateResult(setup, status, corrected, tuple(iterations), tuple(warnings), timings, params, edge_map,
                          obs, ref, offset, trust, separation, contrast)
    _notify(observers, "on_result", result)
    return result


def _check_stages(edge_map: EdgeMap, heading_stage: tuple[list[Iteration], tuple[float, ...]], its: list[Iteration],
                  start: tuple[float, ...], answer, pose: ShipPose, initial: ShipState, camera: MirrorCamera,
                  params: LocateParams) -> tuple[Status, list[Warning_]]:
    """:func:`~shoreviz.matcher.trust.check_search` of the last stage; with the position, each stage's
    ``search_limit`` against its own reach about its own start: the heading stage's about the report, the
    position stage's (+- sigma_max * position_heading_scale in heading) about the heading stage's answer.
    Checked against the report with the position stage's reach, a heading the heading stage had moved by
    4 deg read "at the edge of the search range (+-3.97 deg)" though neither stage had reached its edge."""
    canny = (params.edges.canny_low, params.edges.canny_high)
    status, more = check_search(edge_map, its, start, answer, pose, params.search.sigma_max_deg, camera.r_nom_deg,
                                params.checks, canny)
    if not params.solve_position:
        return status, more
    more = [Warning_(w.code, f"position stage (from the heading stage's {start[0]:.2f} deg and the reported "
                             f"position): {w.message}") if w.code == "search_limit" else w for w in more]
    _, first = check_search(edge_map, heading_stage[0], (initial.heading_deg,), heading_stage[1],
                            ShipPose(False, initial.pitch_deg, initial.roll_deg, params.metres_per_deg),
                            params.search.sigma_max_deg, camera.r_nom_deg, params.checks, canny)
    return status, [Warning_(w.code, f"heading stage: {w.message}") for w in first if w.code == "search_limit"] + more


def scene_flags(separation_px: float, edge_contrast: float, params: LocateParams) -> tuple[str, ...]:
    """The ship's scene rules an answer fails (each makes an answer ``ambiguous``): ``near_horizon``
    (the coast a median under ``min_horizon_separation_px`` outside the sea horizon) and ``weak_edges``
    (the line's edges under ``min_edge_contrast``). NaN (not measured) fails neither."""
    out = []
    if separation_px < params.min_horizon_separation_px:
        out.append("near_horizon")
    if edge_contrast < params.min_edge_contrast:
        out.append("weak_edges")
    return tuple(out)


def _scene_rules(status: Status, warnings: list, setup: LocateSetup, points_enu: np.ndarray, edge_map: EdgeMap,
                 answer, pose: ShipPose, params: LocateParams) -> tuple[Status, float, float]:
    """The ship's scene rules after the verdict: an answer whose coast in view lies near the sea horizon
    gets the warning ``near_horizon``, one whose edges stand too little above the image's texture and noise
    ``weak_edges``, whatever its status; an ``ok`` or ``degenerate`` one becomes ``ambiguous``. Returns the
    status, the horizon separation (px) and the line's edge contrast
    (:func:`~shoreviz.matcher.edges.line_contrast`)."""
    camera = setup.camera
    separation = _horizon_separation_px(setup.scene, camera)
    contrast = math.nan
    if status.answered:
        u, v = pixels_at(camera, pose, np.asarray(points_enu, dtype=np.float32), np.asarray(answer, dtype=float))
        contrast = line_contrast(edge_map, u, v, params.edges)
    # the warnings whatever the status (a drone photo given as a panorama came out `degenerate` at 2.2 times,
    # without weak_edges); only an `ok` answer is demoted
    failed = scene_flags(separation, contrast, params) if status.answered else ()
    if failed and status in (Status.OK, Status.DEGENERATE):
        # ambiguous, not degenerate: the cost is pinned by the wrong edges there, so its valley and std say
        # nothing of the error (simulated: degenerate 1.90 deg off with a std of 0.196, exit 0)
        status = Status.AMBIGUOUS
    if "near_horizon" in failed:
        warnings.append(Warning_("near_horizon", (
            f"the charted coast in view lies a median {separation:.1f} px outside the sea horizon (< "
            f"{params.min_horizon_separation_px:g} px; median distance "
            f"{float(np.median(np.hypot(points_enu[:, 0], points_enu[:, 1]))) / 1000:.1f} km): its water line "
            "merges with the horizon and the skyline, and the match cannot place it reliably")))
    if "weak_edges" in failed:
        warnings.append(Warning_("weak_edges", (
            f"the chart line's edges stand a median {contrast:.1f} times above the image's median gradient "
            f"(< {params.min_edge_contrast:g}): texture and noise decide which parts of the water line are found, "
            "and where, so the match cannot place it reliably")))
    return status, separation, contrast


def _separations_px(enu_m: np.ndarray, scene: ChartScene, camera: MirrorCamera) -> np.ndarray:
    """Radial distance (px) of chart points outside the sea horizon: their apparent depression minus the
    horizon's dip sqrt(2 h (1 - k) / R), at the camera's radial scale near the horizon."""
    h_c = scene.state.height_m - scene.shore_height_m
    k = scene.params.refraction_k
    dip = math.degrees(math.sqrt(2.0 * max(h_c, 0.0) * (1.0 - k) / earth_radius_m(scene.state.lat_deg)))
    dep = np.degrees(np.arctan2(-enu_m[:, 2], np.hypot(enu_m[:, 0], enu_m[:, 1])))
    return (dep - dip) / camera.r_nom_deg


def _horizon_separation_px(scene: ChartScene, camera: MirrorCamera) -> float:
    """Median radial distance (px) of the visible chart points outside the sea horizon."""
    pts = scene.points().enu_m
    if not len(pts):
        return 0.0
    return float(np.median(_separations_px(pts, scene, camera)))
