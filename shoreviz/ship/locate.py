"""``locate``: a ship's heading (and position) from one panoramic mirror-camera image.

The visible chart lines (:mod:`shoreviz.ship.scene`) are matched to the image's Canny edges
with the project's generic matcher (:func:`shoreviz.matcher.search.search`,
:func:`shoreviz.matcher.refine.refine`, :mod:`shoreviz.matcher.observability`) on the mirror camera
(:class:`shoreviz.cameras.mirror.MirrorCamera`) and the ship's pose model
(:class:`shoreviz.ship.state.ShipPose`):

1. heading over +-``sigma_max_deg`` (10 deg), coarse to fine, then refined;
2. with ``solve="heading,position"``: heading, east and north together, the position
   within +-``sigma_max_deg * metres_per_deg`` (100 m), then refined.

Status: ``ok``; ``degenerate`` (an answer, but one direction of the solved quantities is
weakly determined: a single straight shore, far coast - the observability says which);
``ambiguous`` (an answer, but another heading far from it matches almost as well);
``no_shoreline`` (too few chart points on the usable ring); ``failed`` (no edges, poor
match). Exit codes as ``correct``: 0 when an answer is given (ok, degenerate, ambiguous),
3 otherwise; bad input raises :class:`shoreviz.errors.InputError` (exit 2).

Observers (a recorder) get ``on_setup(setup)``, ``on_edges(edge_map, setup)``,
``on_iteration(iteration, setup)`` and ``on_result(result)``, as for ``correct``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import __version__
from ..cameras.mirror import MirrorCamera
from ..errors import InputError, PhotoError
from ..geo.frames import wrap_deg
from ..matcher.edges import EdgeMap, EdgeParams, decode_photo, edge_map_from_image
from ..matcher.observability import Observability, ObservabilityParams, from_jacobian, line_normals, observability
from ..matcher.refine import Refinement, RefineParams, inliers, refine
from ..matcher.search import Iteration, SearchParams, score_params, search, sigma_levels_deg
from ..status import Warning_
from .scene import ChartScene, PanoramaParams, chart_scene, earth_radius_m, read_mask, structure_in_front
from .state import SOLVE_CHOICES, ShipPose, ShipState

__all__ = ["STATUSES", "LocateParams", "LocateResult", "LocateSetup", "locate"]

STATUSES = ("ok", "degenerate", "ambiguous", "no_shoreline", "failed")
MIN_POINTS = 20


@dataclass(frozen=True)
class LocateParams:
    """Settings of :func:`locate`. ``sigma_max_deg`` of the search is the heading range (deg);
    the position range is ``sigma_max_deg * metres_per_deg`` metres."""

    panorama: PanoramaParams = field(default_factory=PanoramaParams)
    solve: str = "heading"
    # common_support off: the matcher's common-support box assumes a frame camera (points near the
    # image border leave the photo); the mirror's ring lies well inside the image
    # keep_best 25: a coast seen as an arc round the horizon hardly constrains the heading at the
    # coarse radii (it slides along itself); carrying many basins to the fine levels, where the
    # coast's ends and piers decide, costs little in one dimension (measured: bench_locate)
    search: SearchParams = field(default_factory=lambda: SearchParams(sigma_max_deg=10.0, common_support=False,
                                                                      keep_best=25))
    position_keep_best: int = 8  # candidates kept per level of the heading + position search
    position_heading_scale: float = 0.2  # heading range of the position stage: +- sigma_max * this (2 deg)
    edges: EdgeParams = field(default_factory=lambda: EdgeParams(canny_low=60.0, canny_high=120.0))
    refine: RefineParams = field(default_factory=lambda: RefineParams(search_px=1.5))
    observability: ObservabilityParams = field(default_factory=ObservabilityParams)
    metres_per_deg: float = 10.0
    mask: str | None = None  # ship-structure mask PNG (non-zero = ship)
    max_position_std_m: float = 2.5  # a solved position with a larger std is flagged degenerate
    probe_offset_m: float = 10.0  # the position is refined again from 4 starts this far off the answer ...
    max_position_spread_m: float = 3.0  # ... and flagged degenerate when they end further apart than this
    ambiguity_ratio: float = 0.9  # a rival heading whose score gain is >= this x the best's: ambiguous
    ambiguity_separation_deg: float = 0.5
    # the median chart point must lie this far outside the sea horizon circle, or the water line merges
    # with the horizon and the skyline edges (calibrated on bench_locate --seed 11, see NOTES-ship.md)
    min_horizon_separation_px: float = 2.0
    ambiguity_radius_px: float = 1.0  # the heading profile's neighbourhood radius (on the points across rotation)
    ambiguity_min_points: int = 60  # fewer points across the rotation: too few to judge (observability speaks)
    # chart points with a line-charted structure less than this far (px, radially) in front of them are
    # given this uncertainty: their image edge may be the structure's (panorama.structure_in_front_px)
    merge_px: float = 3.0
    merge_mode: str = "move"  # "move": to the pier's near side; "uncertain": left out of the fine levels
    check_better_basin: bool = True  # ambiguous when another heading fits the certain points better (at 1 px)
    keep_image: bool = False

    def __post_init__(self):
        if self.solve not in SOLVE_CHOICES:
            raise InputError(f"--solve must be one of {', '.join(SOLVE_CHOICES)}, not {self.solve!r}")
        if not self.metres_per_deg > 0:
            raise InputError("metres per degree must be positive")

    @property
    def solve_position(self) -> bool:
        """Whether the position is solved as well as the heading."""
        return self.solve == "heading,position"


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
    status: str
    corrected: ShipState | None
    iterations: tuple[tuple[str, Iteration], ...]  # (stage, iteration)
    warnings: tuple[Warning_, ...]
    timings_s: dict
    params: LocateParams
    edge_map: EdgeMap | None = None
    observability: Observability | None = None
    refinement: Refinement | None = None
    offset_m: tuple[float, float] = (0.0, 0.0)  # corrected position - initial, east and north (local frame)
    rival_heading_deg: float | None = None
    position_spread_m: float | None = None  # how far refinements from probe starts end from the answer

    @property
    def exit_code(self) -> int:
        """0 when an answer is given (ok, degenerate, ambiguous), 3 otherwise."""
        return 0 if self.status in ("ok", "degenerate", "ambiguous") else 3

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
            "image": s.image, "chart": s.chart, "status": self.status, "solve": self.params.solve,
            "initial": state(s.initial), "corrected": state(self.corrected), "correction": self.correction,
            "std": obs.std_dict() if obs is not None else None,
            "observability": obs.as_dict() if obs is not None else None,
            "iterations": [{"stage": stage, **it.as_dict()} for stage, it in self.iterations],
            "refinement": self.refinement.as_dict() if self.refinement is not None else None,
            "rival_heading_deg": self.rival_heading_deg, "position_spread_m": self.position_spread_m,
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
        from .scene import _masked

        inview &= ~_masked(mask, u[0].astype(float), v[0].astype(float))
    return LocateSetup(str(image), str(chart), camera, initial, scene, len(pts), int(inview.sum()), mask,
                       (), t), grey


def _heading_profile(points32: np.ndarray, camera: MirrorCamera, edge_map: EdgeMap, at: tuple[float, ...],
                     pose: ShipPose, radius_px: float, span_deg: float,
                     step_deg: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """Scores of the answer's points at headings ``at[0] +- span`` (other parameters fixed)."""
    hd = at[0] + np.arange(-span_deg, span_deg + step_deg / 2, step_deg)
    grid = np.tile(np.asarray(at, dtype=float), (len(hd), 1))
    grid[:, 0] = hd
    out_cost = edge_map.neutral(radius_px)
    return hd, score_params(points32, grid, camera, edge_map.distance_px, radius_px, out_cost, pose=pose)


def _across_rotation(points: np.ndarray, line_id: np.ndarray, camera: MirrorCamera, pose: ShipPose,
                     at: tuple[float, ...], min_cos: float = 0.5) -> np.ndarray:
    """(N,) bool: points whose projected chart line runs across the rotation about the image
    centre (|cos| of the angle between the line's normal and the tangential direction >= min_cos).
    A heading change slides the other points along their own line: they cannot tell headings apart."""
    rot, centres = pose.poses(np.asarray([at], dtype=float))
    u, v = camera.project(points, rot, centres)
    u, v = u[0].astype(float), v[0].astype(float)
    nrm = line_normals(u, v, line_id)
    u0, v0 = camera.centre_px
    ru, rv = u - u0, v - v0
    # the tangential direction is (-rv, ru)
    with np.errstate(invalid="ignore", divide="ignore"):
        c = np.abs(nrm[:, 0] * -rv + nrm[:, 1] * ru) / np.hypot(ru, rv)
    return np.nan_to_num(c, nan=0.0) >= min_cos


def _rival(hd: np.ndarray, s: np.ndarray, best_deg: float, neutral_total: float, sep_deg: float,
           ratio: float) -> float | None:
    """A heading >= sep from the best whose score gain over the neutral total is >= ratio x the best's."""
    i_best = int(np.argmin(np.abs(hd - best_deg)))
    gain_best = neutral_total - s[i_best]
    if gain_best <= 0:
        return None
    far = np.abs(hd - best_deg) >= sep_deg
    if not far.any():
        return None
    # local minima only: a rival is a basin of its own, not the flank of the best one
    interior = np.zeros_like(far)
    interior[1:-1] = (s[1:-1] <= s[:-2]) & (s[1:-1] <= s[2:])
    cand = np.flatnonzero(far & interior)
    if not len(cand):
        return None
    j = cand[np.argmin(s[cand])]
    return float(hd[j]) if neutral_total - s[j] >= ratio * gain_best else None


def locate(image: str | Path, chart: str | Path, camera: MirrorCamera, initial: ShipState,
           params: LocateParams = LocateParams(), observers: Sequence[object] = ()) -> LocateResult:
    """Heading (and with ``params.solve = "heading,position"`` the position) of the ship from one panorama."""
    t_start = time.perf_counter()
    setup, grey = prepare(image, chart, camera, initial, params)
    _notify(observers, "on_setup", setup)
    timings = dict(setup.timings_s)
    warnings = list(setup.warnings)
    if setup.n_in_view < MIN_POINTS:
        warnings.append(Warning_("no_shoreline", f"only {setup.n_in_view} visible chart points fall on the usable "
                                 "ring of the mirror (outside the ship mask)"))
        timings["total"] = time.perf_counter() - t_start
        result = LocateResult(setup, "no_shoreline", None, (), tuple(warnings), timings, params)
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
    iterations: list[tuple[str, Iteration]] = []

    def run(stage: str, pose: ShipPose,
            start: tuple[float, ...]) -> tuple[Iteration, tuple[float, ...], Refinement | None]:
        t1 = time.perf_counter()
        last = None
        sp = params.search if stage == "heading" else dataclasses.replace(params.search,
                                                                           keep_best=params.position_keep_best)
        for it in search(pts.enu_m, camera, edge_map, start, sp, uncertainty_px=unc_px, pose=pose):
            iterations.append((stage, it))
            last = it
            _notify(observers, "on_iteration", it, setup)
        timings[f"search_{stage}"] = time.perf_counter() - t1
        assert last is not None
        answer = last.best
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
        return last, tuple(map(float, answer)), ref

    pose_h = ShipPose(False, initial.pitch_deg, initial.roll_deg, params.metres_per_deg)
    last, answer, ref = run("heading", pose_h, (initial.heading_deg,))
    pose = pose_h
    if params.solve_position:
        pose = ShipPose(True, initial.pitch_deg, initial.roll_deg, params.metres_per_deg,
                        params.position_heading_scale)
        last, answer, ref = run("position", pose, (answer[0], 0.0, 0.0))
    status, more = _assess(edge_map, [it for _, it in iterations], params, camera, answer, initial, pose)
    warnings.extend(more)
    spread = None
    if params.solve_position and status == "ok" and params.refine.enabled:
        t0 = time.perf_counter()
        spread = _position_spread(pts.enu_m, unc_px, camera, edge_map, answer, pose, params)
        timings["position_probe"] = time.perf_counter() - t0
    # observability of the solved quantities, at the answer
    t0 = time.perf_counter()
    obs = None
    if status == "ok":
        d = last.d_min_px
        obs = observability(last.points_enu, pts.line_id, camera, answer, last.found, d, params.observability,
                            grid_step_deg=last.sigma_deg / 2.0, pose=pose)
        if obs is not None and ref is not None:
            lsq = from_jacobian(ref.jacobian, ref.residuals_px, ref.spacing_px, params.observability, 0.0,
                                ref.weights, pose=pose)
            if lsq is not None:
                obs = dataclasses.replace(obs, std=lsq.std, sigma_px=lsq.sigma_px)
    timings["observability"] = time.perf_counter() - t0
    rival = None
    if status == "ok":
        if obs is not None and obs.weak:
            status = "degenerate"
            warnings.append(Warning_("weakly_observable", (
                f"this image does not determine {obs.weakest_words}: the smallest eigenvalue of the normal matrix is "
                f"{obs.eigen_ratio:.1e} of the largest (< {params.observability.min_eigen_ratio:g}); std "
                + ", ".join(f"{k} {v:.3g}" for k, v in obs.std_dict().items() if v is not None))))
        elif spread is not None and spread > params.max_position_spread_m:
            status = "degenerate"
            warnings.append(Warning_("weak_position", (
                f"the position is not pinned down: refined again from {params.probe_offset_m:g} m off the answer it "
                f"ends up to {spread:.1f} m away (> {params.max_position_spread_m:g} m); the match cannot tell these "
                "positions apart (a single shore, a far or featureless coast)")))
        elif obs is not None and params.solve_position and max(obs.std[1:]) > params.max_position_std_m:
            status = "degenerate"
            warnings.append(Warning_("weak_position", (
                f"the position is weakly determined along {obs.weakest_words}: std east {obs.std[1]:.2f} m, north "
                f"{obs.std[2]:.2f} m (> {params.max_position_std_m:g} m); a single shore or a far coast fixes "
                "bearings but hardly the range")))
        sep = _horizon_separation_px(setup.scene, camera)
        if sep < params.min_horizon_separation_px and status == "ok":
            status = "degenerate"
            warnings.append(Warning_("near_horizon", (
                f"the charted coast in view lies a median {sep:.1f} px outside the sea horizon (< "
                f"{params.min_horizon_separation_px:g} px; median distance "
                f"{float(np.median(np.hypot(pts.enu_m[:, 0], pts.enu_m[:, 1]))) / 1000:.1f} km): its water line "
                "merges with the horizon and the skyline, and the match cannot place it reliably")))
        # another heading that fits almost as well?
        radius = params.ambiguity_radius_px
        informative = _across_rotation(pts.enu_m, pts.line_id, camera, pose, answer)
        if informative.sum() >= params.ambiguity_min_points:
            sub = points32[informative]
            hd, sc = _heading_profile(sub, camera, edge_map, answer, pose, radius, params.search.sigma_max_deg)
            neutral_total = float(len(sub)) * edge_map.neutral(radius)
            rival = _rival(hd, sc, answer[0], neutral_total, params.ambiguity_separation_deg, params.ambiguity_ratio)
        if rival is None and params.check_better_basin:
            # a heading elsewhere that the certain chart points (those of the fine levels) fit better than the
            # answer: the search lost that basin on the way down, and the answer cannot be trusted
            certain = unc_px <= radius / 2.0
            if certain.sum() >= MIN_POINTS:
                sub = points32[certain]
                hd, sc = _heading_profile(sub, camera, edge_map, answer, pose, radius, params.search.sigma_max_deg)
                rival = _rival(hd, sc, answer[0], float(len(sub)) * edge_map.neutral(radius),
                               params.ambiguity_separation_deg, 1.0)
        if rival is not None and status == "ok":
            status = "ambiguous"
            warnings.append(Warning_("ambiguous", (
                f"heading {float(wrap_deg(rival)):.2f} deg matches almost as well as {float(wrap_deg(answer[0])):.2f}"
                f" deg (score gain >= {params.ambiguity_ratio:g} of the best at {radius:.1f} px): repeated "
                "structures or clutter; check with another image")))
    corrected = None
    offset = (0.0, 0.0)
    if status in ("ok", "degenerate", "ambiguous"):
        lat, lon = initial.lat_deg, initial.lon_deg
        if params.solve_position:
            offset = (float(answer[1]), float(answer[2]))
            la, lo, _ = setup.scene.frame.geodetic_from_enu(np.array([[offset[0], offset[1], 0.0]]))
            lat, lon = float(la[0]), float(lo[0])
        corrected = dataclasses.replace(initial, lat_deg=lat, lon_deg=lon,
                                        heading_deg=float(np.mod(answer[0], 360.0)))
    timings["total"] = time.perf_counter() - t_start
    result = LocateResult(setup, status, corrected, tuple(iterations), tuple(warnings), timings, params, edge_map,
                          obs, ref, offset, rival, spread)
    _notify(observers, "on_result", result)
    return result


def _horizon_separation_px(scene: ChartScene, camera: MirrorCamera) -> float:
    """Median radial distance (px) of the visible chart points outside the sea horizon: their apparent
    depression minus the horizon's dip sqrt(2 h (1 - k) / R), at the camera's radial scale near the horizon."""
    from .scene import earth_radius_m

    pts = scene.points().enu_m
    if not len(pts):
        return 0.0
    h_c = scene.state.height_m - scene.shore_height_m
    k = scene.params.refraction_k
    dip = math.degrees(math.sqrt(2.0 * max(h_c, 0.0) * (1.0 - k) / earth_radius_m(scene.state.lat_deg)))
    dep = np.degrees(np.arctan2(-pts[:, 2], np.hypot(pts[:, 0], pts[:, 1])))
    return float(np.median(dep - dip) / camera.r_nom_deg)


def _position_spread(points: np.ndarray, unc_px: np.ndarray, camera: MirrorCamera, edge_map: EdgeMap,
                     answer: tuple[float, ...], pose: ShipPose, params: LocateParams) -> float | None:
    """Largest distance (m) from the answer of a refinement started ``probe_offset_m`` east, west,
    north or south of it: a flat basin (weak position) lets them stop far apart."""
    d = params.probe_offset_m
    worst = 0.0
    for de, dn in ((d, 0.0), (-d, 0.0), (0.0, d), (0.0, -d)):
        start = (answer[0], answer[1] + de, answer[2] + dn)
        ref = refine(points, camera, edge_map, start, params.refine, uncertainty_px=unc_px, pose=pose)
        if ref is None:
            return None
        worst = max(worst, math.hypot(ref.solution[1] - answer[1], ref.solution[2] - answer[2]))
    return worst


def _assess(edge_map: EdgeMap, its: list[Iteration], params: LocateParams, camera: MirrorCamera,
            answer: tuple[float, ...], initial: ShipState, pose: ShipPose) -> tuple[str, list[Warning_]]:
    """Status before observability: edges found, chart points in view, match quality, search limits."""
    warnings = []
    last = its[-1]
    if edge_map.n_edges == 0:
        return "failed", [Warning_("no_edges", "no edges detected in the image (Canny thresholds "
                                   f"{params.edges.canny_low:g}/{params.edges.canny_high:g})")]
    if last.n_seeking < MIN_POINTS:
        return "failed", [Warning_("no_shoreline", f"the best pose puts only {last.n_seeking} chart points on "
                                   "the usable ring")]
    ref = min(its, key=lambda it: abs(it.radius_px - 4.0))
    frac = ref.n_found / ref.n_seeking if ref.n_seeking else 0.0
    if frac < 0.15:
        return "failed", [Warning_("low_match", f"only {100 * frac:.0f}% of the chart points in view have an "
                                   f"edge within {ref.radius_px:.1f} px at sigma {ref.sigma_deg:.3g} deg")]
    if frac < 0.5:
        warnings.append(Warning_("low_match", f"only {100 * frac:.0f}% of the chart points in view have an edge "
                                 f"within {ref.radius_px:.1f} px: check the chart, heights and image"))
    reach = sum(sigma_levels_deg(params.search.sigma_max_deg, camera.r_nom_deg))
    d_h = float(wrap_deg(answer[0] - initial.heading_deg))
    if abs(d_h) > 0.95 * reach:
        warnings.append(Warning_("search_limit", f"the heading correction {d_h:+.2f} deg is at the edge of the "
                                 f"search range (+-{reach:.2f} deg)"))
    if len(answer) == 3 and math.hypot(answer[1], answer[2]) > 0.95 * reach * params.metres_per_deg:
        warnings.append(Warning_("search_limit", f"the position correction ({answer[1]:+.1f}, {answer[2]:+.1f}) m "
                                 "is at the edge of the search range"))
    return "ok", warnings
