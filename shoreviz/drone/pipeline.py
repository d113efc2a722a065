"""``correct``: one photo, one chart, corrected yaw, pitch and roll (the orchestration only).

The steps run one way: metadata -> camera (:mod:`.resolve`) -> chart view (:mod:`.view`) ->
edges -> search -> assessment (:mod:`.assess`) -> refinement -> observability -> result
(:mod:`.report`). Observers (a progress bar, a recorder, a test's list) get each step's
results; this module never imports a UI library.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Protocol

import numpy as np

from ..cameras import ATTITUDE, FrameCamera, pixels_at
from ..cameras.pose import CameraAxesPose
from ..geo.frames import angles_from_camera_rotation, ats_from_camera, camera_from_ats, camera_from_enu, wrap_deg
from ..geo.projection import ShorePoints
from ..matcher.edges import EdgeMap, prepare_photo
from ..matcher.horizon import HorizonFit, fit_horizon, horizon_disagreement_deg, predicted_horizon_px
from ..matcher.observability import from_jacobian, observability
from ..matcher.refine import inliers, refine
from ..matcher.search import Iteration, search
from ..matcher.threads import blas_on_one_thread
from ..matcher.trust import apply_trust, assess_trust, match_share
from ..sources.metadata import read_metadata
from ..status import Status, Warning_
from ..timing import StageTimer
from .assess import MIN_POINTS_IN_VIEW, assess
from .axes import search_pose
from .params import CorrectParams, Overrides
from .report import CorrectionResult, Setup, difference_deg
from .resolve import camera_at_photo
from .rows import check_row_alias
from .structures import WidthFit
from .view import chart_view, shape_warning


class Observer(Protocol):
    """What :func:`correct` tells an observer, in order. :class:`BaseObserver` ignores all of it."""

    def on_setup(self, setup: Setup) -> None:
        """The inputs are resolved (camera, pose, chart points, shape check)."""

    def on_edges(self, edge_map: EdgeMap, setup: Setup) -> None:
        """The photo's edges and distance field exist."""

    def on_iteration(self, iteration: Iteration, setup: Setup) -> None:
        """One level of the search is done."""

    def on_result(self, result: CorrectionResult) -> None:
        """The run is over (also when no shoreline was in view)."""


class BaseObserver:
    """An :class:`Observer` that does nothing: subclass it and override what you need."""

    def on_setup(self, setup: Setup) -> None:
        """Ignored."""

    def on_edges(self, edge_map: EdgeMap, setup: Setup) -> None:
        """Ignored."""

    def on_iteration(self, iteration: Iteration, setup: Setup) -> None:
        """Ignored."""

    def on_result(self, result: CorrectionResult) -> None:
        """Ignored."""


def prepare(photo: str | Path, chart: str | Path, params: CorrectParams = CorrectParams(),
            overrides: Overrides = Overrides()) -> Setup:
    """Metadata, camera, heights, chart and shoreline points: everything but the photo's pixels."""
    timer = StageTimer()
    with timer("metadata"):
        shore_h = params.resolved_shore_height_m()
        at = camera_at_photo(read_metadata(photo), overrides, shore_h, params.frame)
    with timer("chart"):
        view = chart_view(chart, at.frame, at.camera, at.initial_deg, shore_h, params, source=str(photo))
    warnings = list(at.warnings)
    w = shape_warning(view.shape, params)
    if w is not None:
        warnings.append(w)
    return Setup(photo=str(photo), chart=str(chart), metadata=at.metadata, camera=at.camera, frame=at.frame,
                 initial_deg=at.initial_deg, shore_height_m=shore_h, shoreline=view.shoreline, points=view.points,
                 n_in_view=view.n_in_view, footprint_lonlat=view.footprint_lonlat,
                 structure_model=view.structure_model, shape=view.shape,
                 warnings=tuple(warnings), timings_s=timer.timings_s)


# --------------------------------------------------------------------------- run
@blas_on_one_thread()  # the matcher's small products: BLAS's thread pool costs more than it gives
def correct(photo: str | Path, chart: str | Path, params: CorrectParams = CorrectParams(),
            overrides: Overrides = Overrides(), observers: Sequence[Observer] = ()) -> CorrectionResult:
    """Correct one photo's angles against one chart.

    Each observer (:class:`Observer`: a recorder, a progress bar, a test's list) is told of
    the set-up, the edges, every iteration and the result, in that order.
    """
    t_start = time.perf_counter()
    setup = prepare(photo, chart, params, overrides)
    for ob in observers:  # once: both tries share the set-up
        ob.on_setup(setup)
    pct = params.edges.fallback_percentile
    if pct is None or params.edges.high_percentile is not None or params.search.method != "robust":
        return _match(photo, setup, params, observers, t_start)
    held = _Held()
    first = _match(photo, setup, params, [held], t_start)
    if not edges_missed(first, params):
        return held.release(observers, first)
    t_second = time.perf_counter()
    adapted = dataclasses.replace(params, edges=dataclasses.replace(params.edges, high_percentile=pct))
    held_again = _Held()
    second = _match(photo, setup, adapted, [held_again], t_start)
    # the second answer is kept only when the verdict passes it (`ok`; the first, retried, is not). Not by the
    # match share: each answer is the best on its own edges, and lower thresholds find more edges (on a real
    # beach the texture and the foam), so the second always matches more. A flagged second answer is no
    # better than a flagged (or no) first one: on the real Duck frames they lie 3-10 deg off
    keep, hold = (second, held_again) if second.status == Status.OK else (first, held)
    # both answers read on the second edges, for the message
    before, after = _share_on(first, second, params), _share_on(second, second, params)
    timings = dict(keep.timings_s)
    timings["second_edges"] = time.perf_counter() - t_second  # (within "total")
    keep = dataclasses.replace(keep, warnings=tuple(keep.warnings) + (
        Warning_("edges_adapted", _adapted_message(first, second, keep, before, after, params)),), timings_s=timings)
    return hold.release(observers, keep)


def _adapted_message(first: CorrectionResult, second: CorrectionResult, keep: CorrectionResult, before: float,
                     after: float, params: CorrectParams) -> str:
    """The ``edges_adapted`` warning: why the edges were found again, at what thresholds, which answer is kept."""
    e = params.edges
    if first.status == Status.FAILED:
        why = "the search failed"
    else:
        share = first.trust.match_share if first.trust is not None else 0.0
        why = (f"{100 * share:.0f}% of the chart points at the answer on an edge, fewer than "
               f"{100 * params.trust.min_match_share:.0f}%")
    low, high = (second.edge_map.canny_thresholds if second.edge_map is not None else None) or (0.0, 0.0)
    if second.status == Status.FAILED:
        found = "that search failed too"
    else:
        found = (f"{second.status}; on those edges the first answer matches {100 * before:.0f}% of the chart points, "
                 f"the second {100 * after:.0f}%")
    return (f"the fixed Canny thresholds {e.canny_low:g}/{e.canny_high:g} left the chart line without edges ({why}); "
            f"the edges were found again at thresholds adapted to the photo ({low:.0f}/{high:.0f}: the "
            f"{e.fallback_percentile:g}th percentile of its gradient): {found}; the "
            + ("second answer is kept" if keep is second else
               "first answer is kept (lower --canny-low and --canny-high to use such edges)"))


class _Held:
    """An observer that holds what it is told of a try (its edges and iterations), to tell it to others
    later (:meth:`release`): the observers see only the try that is kept (and the set-up once)."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, tuple]] = []

    def on_setup(self, setup: Setup) -> None:
        """Not held: :func:`correct` tells the set-up before either try."""

    def on_edges(self, edge_map: EdgeMap, setup: Setup) -> None:
        self.calls.append(("on_edges", (edge_map, setup)))

    def on_iteration(self, iteration: Iteration, setup: Setup) -> None:
        self.calls.append(("on_iteration", (iteration, setup)))

    def on_result(self, result: CorrectionResult) -> None:
        """Not held: :meth:`release` tells the final result."""

    def release(self, observers: Sequence[Observer], result: CorrectionResult) -> CorrectionResult:
        for name, args in self.calls:
            for ob in observers:
                getattr(ob, name)(*args)
        for ob in observers:
            ob.on_result(result)
        return result


def edges_missed(result: CorrectionResult, params: CorrectParams) -> bool:
    """Whether the chart line found too few edges: the search failed for want of them (no edges, or
    too few points on one), or fewer than the trust's ``min_match_share`` of the chart points at the
    answer lie on one."""
    if result.status == Status.FAILED:
        return any(w.code in ("no_edges", "low_match") for w in result.warnings)
    return result.trust is not None and result.trust.match_share < params.trust.min_match_share


def _share_on(result: CorrectionResult, other: CorrectionResult, params: CorrectParams) -> float:
    """The share of ``result``'s chart points at its answer with an edge of ``other``'s edge map within
    the trust's match radius (its ``match_share``); 0 without an answer."""
    em = other.edge_map
    if result.status == Status.FAILED or result.corrected_deg is None or result.points is None or em is None:
        return 0.0
    return match_share(result.points.enu_m, em.camera_for(result.setup.camera), result.corrected_deg,
                       em.distance_px, params.trust.match_radius_px)


def _match(photo: str | Path, setup: Setup, params: CorrectParams, observers: Sequence[Observer],
           t_start: float) -> CorrectionResult:
    """:func:`correct` once the set-up is made (and told): the edges, the search, the refinement and the verdict."""
    timer = StageTimer(dict(setup.timings_s))
    timings = timer.timings_s
    warnings = list(setup.warnings)
    if setup.n_in_view < MIN_POINTS_IN_VIEW:
        result = _without_shoreline(photo, setup, params, warnings, timer, t_start)
        for ob in observers:
            ob.on_result(result)
        return result
    edge_map = prepare_photo(photo, setup.camera, params.resolved_edges(), keep_image=params.keep_image)
    timings.update(edge_map.timings_s)
    hz = _horizon(setup, edge_map, params, timer, warnings)  # on the grey photo
    if params.edges.source != "grey":
        with timer("water_edges"):
            edge_map = water_or_grey(setup, edge_map, params, warnings)
    for ob in observers:
        ob.on_edges(edge_map, setup)
    pinhole = edge_map.camera_for(setup.camera)
    gsd = setup.points.spacing_m
    with timer("search"):
        iterations, fit = _search(setup, pinhole, edge_map, params, observers)
    last = iterations[-1]
    points = fit.points()  # the points of the last level
    grid = (float(wrap_deg(last.yaw_deg)), last.pitch_deg, last.roll_deg)
    corrected: tuple[float, float, float] = grid
    status, more = assess(setup, edge_map, iterations, params)
    warnings.extend(more)
    refinement = None
    if params.refine.enabled and status == Status.OK:
        with timer("refine"):
            refinement, points, more = _refine(points, pinhole, edge_map, grid, last.sigma_deg, fit, params)
            warnings.extend(more)
            if refinement is not None:
                corrected = (float(wrap_deg(refinement.solution[0])),) + tuple(refinement.solution[1:])
    with timer("observability"):
        obs = _observability(last, points, pinhole, grid, refinement, params)
    trust = None
    if params.trust.enabled and obs is not None and status == Status.OK:
        with timer("trust"):
            trust = assess_trust(points.enu_m, points.uncertainty_m / gsd, pinhole, edge_map, corrected, iterations,
                                 obs, params.search, params.trust)
            if trust is not None:  # a row of piers half a spacing over, the widths fitted to the gaps
                trust = check_row_alias(setup.structure_model, fit.widths, points.enu_m, pinhole, edge_map,
                                        corrected, trust, gsd, params)
    # the one verdict (shoreviz/matcher/trust.py, as locate's): the trust status, the honest std, the warnings
    status, obs, warnings = apply_trust(status, obs, trust, corrected, warnings, params.trust,
                                        params.observability.min_eigen_ratio)
    if status == Status.OK and setup.shape.straight and setup.shape.length_m > 0:
        status = Status.DEGENERATE  # a straight shoreline: the slide along it is held by its bends alone
        warnings.append(Warning_("weakly_observable", (
            "the shoreline in view is straight (straight_shoreline): the chart line slides along it, and only its "
            "small bends hold the answer there, which a beach, a wet/dry line or haze beside the water line can "
            "shift; the valley is narrow, but the answer may lie degrees along the slide (std not covering it)")))
    warnings = [_in_ats(w, trust, corrected) for w in warnings]
    if trust is not None and (status == Status.DEGENERATE or (status == Status.AMBIGUOUS
                                                              and "wide_valley" in trust.reasons)):
        # (ambiguous with a wide valley: a poor match; along the valley the start says as much as before)
        corrected = keep_start_along_valleys(corrected, setup.initial_deg, trust, warnings,
                                             params.search.sigma_max_deg / 3.0)
    if hz is not None and hz.sharp:
        status, corrected = _with_horizon(hz, setup, status, corrected, params, warnings)
    timings["total"] = time.perf_counter() - t_start
    result = CorrectionResult(setup, status, tuple(iterations), corrected if status != Status.FAILED else None,
                              tuple(warnings), timings, edge_map, params, obs, refinement, points,
                              fit.widths, tuple(fit.history), trust, hz)
    for ob in observers:
        ob.on_result(result)
    return result


def _horizon(setup: Setup, edge_map: EdgeMap, params: CorrectParams, timer: StageTimer,
             warnings: list[Warning_]) -> HorizonFit | None:
    """The sea horizon when it is enabled and predicted in view (its warnings appended), else None."""
    if not (params.horizon.enabled and horizon_in_view(setup, params)):
        return None
    with timer("horizon"):
        hz = sea_horizon(setup, edge_map, params)
    warnings.extend(horizon_warnings(hz))
    return hz


def _without_shoreline(photo: str | Path, setup: Setup, params: CorrectParams, warnings: list[Warning_],
                       timer: StageTimer, t_start: float) -> CorrectionResult:
    """The result when no charted shoreline is in view: ``no_shoreline``, or ``horizon_only`` with the
    tilt and swing of a sharp sea horizon."""
    features = ", ".join(setup.shoreline.requested)
    warnings.append(Warning_("no_shoreline", f"no charted shoreline in view ({setup.n_in_view} chart points "
                             f"in the photo at the initial angles; features {features})"))
    status, corrected, hz, edge_map = Status.NO_SHORELINE, None, None, None
    if params.horizon.enabled and horizon_in_view(setup, params):
        edge_map = prepare_photo(photo, setup.camera, params.resolved_edges(), keep_image=params.keep_image)
        hz = _horizon(setup, edge_map, params, timer, warnings)
        if hz is not None and hz.sharp:
            status, corrected = Status.HORIZON_ONLY, horizon_answer(hz, setup)
    timer.timings_s["total"] = time.perf_counter() - t_start
    return CorrectionResult(setup, status, (), corrected, tuple(warnings), timer.timings_s, edge_map, params,
                            horizon=hz)


def _search(setup: Setup, pinhole: FrameCamera, edge_map: EdgeMap, params: CorrectParams,
            observers: Sequence[Observer]) -> tuple[list[Iteration], WidthFit]:
    """The coarse-to-fine search, the structure widths fitted between its levels; each level told to the observers.

    The search runs in the axes :func:`.axes.search_pose` picks; each level is reported in the paper's angles."""
    gsd = setup.points.spacing_m
    fit = WidthFit(setup.structure_model, pinhole, edge_map.distance_px, gsd, params.widths)
    first = fit.points()
    pose = search_pose(setup.initial_deg, params)
    start: tuple[float, ...] = setup.initial_deg
    refit: Callable = fit
    if isinstance(pose, CameraAxesPose):
        start = (0.0, 0.0, 0.0)

        def refit(best, radius_px, next_radius_px):
            return fit(tuple(pose.attitude(np.asarray(best))[0]), radius_px, next_radius_px)
    iterations = []
    for it in search(first.enu_m, pinhole, edge_map, start, params.search,
                     uncertainty_px=first.uncertainty_m / gsd, refit=refit, pose=pose):
        if isinstance(pose, CameraAxesPose):
            cand = it.candidates
            it = dataclasses.replace(it, best=tuple(map(float, pose.attitude(np.asarray(it.best))[0])),
                                     candidates=np.column_stack([pose.attitude(cand[:, :3]), cand[:, 3:]]),
                                     pose=ATTITUDE)
        iterations.append(it)
        for ob in observers:
            ob.on_iteration(it, setup)
    return iterations, fit


def _observability(last: Iteration, points: ShorePoints, pinhole: FrameCamera, grid, refinement,
                   params: CorrectParams):
    """The observability at the grid answer; with a refinement, its least-squares std and sigma."""
    obs = observability(last.points_enu, points.line_id, pinhole, grid, last.found, last.d_min_px,
                        params.observability, grid_step_deg=last.sigma_deg / 2.0)
    if obs is not None and refinement is not None:
        lsq = from_jacobian(refinement.jacobian, refinement.residuals_px, refinement.spacing_px,
                            params.observability, 0.0, refinement.weights)
        if lsq is not None:
            obs = dataclasses.replace(obs, std=lsq.std, sigma_px=lsq.sigma_px, covariance=lsq.covariance)
    return obs


# --------------------------------------------------------------------------- water/land edges
def keep_start_along_valleys(answer, start, trust, warnings: list[Warning_], prior_std_deg: float
                             ) -> tuple[float, float, float]:
    """Along a valley wider than the tolerance the photo hardly tells one answer from another,
    and the start (the INS) says something too: the answer moves along the valley toward the
    start's value, by the share the two precisions give it (a warning says how far).

    The photo's std along the valley is its half-width (the honest std's rule); the start's is
    ``prior_std_deg``: the answer moves ``hw^2 / (hw^2 + prior^2)`` of the way, all of it (as far
    as the half-width) where the valley is flat to the scan's end. Measured in turns about the
    answer camera's own axes, where a degree is a degree of rotation (the paper's yaw and roll of
    an oblique camera are nearly one turn)."""
    out = (float(answer[0]), float(answer[1]), float(answer[2]))
    for vl in trust.valleys:
        hw = vl.halfwidth_tolerance_deg
        if hw <= trust.tolerance_deg:
            continue
        axes = CameraAxesPose(out)  # type: ignore[arg-type]
        h = 0.01
        along = np.asarray(axes.turns_to(tuple(np.asarray(out) + h * np.asarray(vl.direction)))) / h
        if not np.linalg.norm(along) > 0:
            continue
        along = along / np.linalg.norm(along)
        s = float(np.dot(axes.turns_to(start), along))  # the start's place along the valley, deg of rotation
        share = 1.0 if vl.saturated else hw**2 / (hw**2 + prior_std_deg**2)
        s_kept = float(np.clip(share * s, -hw, hw))
        if abs(s_kept) < 1e-6:
            continue
        a = axes.attitude((s_kept * along)[None])[0]
        out = (float(wrap_deg(a[0])), float(a[1]), float(a[2]))
        how = ("flat to the scan's end" if vl.saturated else
               f"+-{hw:.2f} deg of rotation against the start's +-{prior_std_deg:g}: {100 * share:.0f}% of the way")
        warnings.append(Warning_("start_kept", (
            f"along {vl.words} the photo hardly determines the answer (its valley {how}): the answer moved "
            f"{abs(s_kept):.2f} deg toward the start, which lies {abs(s):.2f} deg along it")))
    return out


def water_or_grey(setup: Setup, edge_map: EdgeMap, params: CorrectParams, warnings: list[Warning_]) -> EdgeMap:
    """The water/land edge map (:mod:`shoreviz.matcher.water`) when the photo shows the land side
    of the chart line decisively at the start, else the grey one (a warning when "water" was asked)."""
    from ..matcher.water import water_edge_map

    cam = edge_map.camera_for(setup.camera)
    pts = setup.points
    u, v = pixels_at(cam, ATTITUDE, pts.enu_m, setup.initial_deg)
    reach_px = max(30.0, params.search.sigma_max_deg * cam.fx_px * np.pi / 180.0)
    water, side = water_edge_map(edge_map.colour, edge_map, u, v, pts.line_id, reach_px,
                                 params.resolved_edges())
    if water is not None:
        return water
    edge_map = dataclasses.replace(edge_map, colour=None, land_side_agreement=side.agreement if side else None)
    if params.edges.source == "water":
        why = ("the photo has no colour" if side is None else
               f"only {side.agreement:.0%} of the line agrees on which side is land")
        warnings.append(Warning_("grey_edges", f"water/land edges not used ({why}): matched to the grey edges"))
    return edge_map


# --------------------------------------------------------------------------- the sea horizon
def horizon_in_view(setup: Setup, params: CorrectParams) -> bool:
    """Whether the predicted horizon lies on the photo, or within the search range of it, at the start."""
    cam = setup.camera.undistorted()
    h = setup.frame.h_m - setup.shore_height_m
    if h <= 0:
        return False
    margin = params.horizon.search_deg * cam.fx_px * np.pi / 180.0
    u, _v = predicted_horizon_px(cam, camera_from_enu(*setup.initial_deg), h, params.horizon.refraction_k, margin)
    return len(u) >= params.horizon.min_profiles


def sea_horizon(setup: Setup, edge_map: EdgeMap, params: CorrectParams) -> HorizonFit | None:
    """The sea horizon near its prediction at the start (:func:`shoreviz.matcher.horizon.fit_horizon`)."""
    cam = edge_map.camera_for(setup.camera)
    grey = edge_map.blurred if edge_map.blurred is not None else edge_map.image
    if grey is None:
        return None
    return fit_horizon(grey, cam, camera_from_enu(*setup.initial_deg), setup.frame.h_m - setup.shore_height_m,
                       cam.fx_px * np.pi / 180.0, params.horizon)


def _in_ats(w: Warning_, trust, corrected) -> Warning_:
    """A weakly_observable warning with its valley read as azimuth / tilt / swing too: for an
    oblique camera the paper's yaw and roll turn nearly the same way (a swing about the optical
    axis shows in both), and the coastal-imaging angles say which rotation is undetermined."""
    if w.code != "weakly_observable" or trust is None or not trust.valleys:
        return w
    wide = max(trust.valleys, key=lambda vl: vl.halfwidth_deg)
    step = 0.1 * np.asarray(wide.direction, dtype=float)
    a0 = np.array(ats_from_camera(camera_from_enu(*corrected)))
    a1 = np.array(ats_from_camera(camera_from_enu(*(np.asarray(corrected, dtype=float) + step))))
    d = (a1 - a0 + 180.0) % 360.0 - 180.0
    n = float(np.linalg.norm(d))
    if not n > 0:
        return w
    parts = [f"{v / n:+.2f} {name}" for v, name in zip(d, ("azimuth", "tilt", "swing")) if abs(v / n) >= 0.1]
    return Warning_(w.code, f"{w.message}; as azimuth / tilt / swing that direction is {' '.join(parts)}")


def _with_horizon(hz: HorizonFit, setup: Setup, status: Status, corrected, params: CorrectParams,
                  warnings: list[Warning_]) -> tuple[Status, tuple[float, float, float]]:
    """The status and answer once a sharp sea horizon has had its say: a shoreline answer that
    disagrees with it, or no shoreline match at all, gives way to the horizon's tilt and swing
    (``horizon_only``, the start's azimuth); an answer that agrees stands."""
    if status == Status.FAILED:
        warnings.append(Warning_("shoreline_not_matched", (
            "the shoreline did not match the photo: tilt and swing come from the sharp sea horizon alone, the "
            "azimuth is the start's")))
        return Status.HORIZON_ONLY, horizon_answer(hz, setup)
    disagree = horizon_check(hz, corrected, params)
    if disagree is None:
        return status, corrected
    warnings.append(disagree)
    return Status.HORIZON_ONLY, horizon_answer(hz, setup)


def horizon_answer(hz: HorizonFit, setup: Setup) -> tuple[float, float, float]:
    """The paper's angles of the start's azimuth with a sharp horizon's tilt and swing (all a
    level horizon fixes: see :func:`shoreviz.matcher.horizon.tilt_swing_between`)."""
    az, _t, _s = ats_from_camera(camera_from_enu(*setup.initial_deg))
    _a, tilt, swing = ats_from_camera(hz.rotation)
    return angles_from_camera_rotation(camera_from_ats(az, tilt, swing))


def horizon_warnings(hz: HorizonFit | None) -> list[Warning_]:
    """A warning when the boundary near the predicted horizon is not a sharp horizon (haze)."""
    if hz is None or hz.sharp:
        return []
    return [Warning_("horizon_not_sharp", (
        f"the sea-sky boundary near the predicted horizon is not a sharp horizon ({hz.reason}): it decides "
        "nothing (a haze edge can lie a degree below the horizon)"))]


def horizon_check(hz: HorizonFit, corrected, params: CorrectParams) -> Warning_ | None:
    """A warning when the shoreline's answer disagrees with a sharp horizon."""
    d_tilt, d_swing = horizon_disagreement_deg(hz, camera_from_enu(*corrected))
    tol_t = params.horizon.agree_tilt_deg + 3.0 * hz.std_deg[0]
    tol_s = params.horizon.agree_swing_deg + 3.0 * hz.std_deg[1]
    if abs(d_tilt) <= tol_t and abs(d_swing) <= tol_s:
        return None
    return Warning_("horizon_disagrees", (
        f"the answer disagrees with the sharp sea horizon by {d_tilt:+.3f} deg in tilt and {d_swing:+.3f} deg in "
        f"swing (tolerance {tol_t:.3f}, {tol_s:.3f}): the shoreline may not be where the chart has it today"))


def _refine(points: ShorePoints, pinhole: FrameCamera, edge_map: EdgeMap, grid, sigma_deg: float, fit: WidthFit,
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
    if ref is not None and fit.update(ref.solution, params.widths.min_tolerance_px):
        moved = fit.points()
        again = refine(moved.enu_m, pinhole, edge_map, ref.solution, params.refine,
                       uncertainty_px=moved.uncertainty_m / gsd)
        if again is not None:
            ref, points = again, moved
    if ref is None:
        return None, points, []
    shift = np.abs(difference_deg(ref.solution, grid))
    unc_px = points.uncertainty_m / gsd
    n_grid = inliers(points.enu_m, pinhole, edge_map, grid, params.refine, unc_px)
    n_ref = inliers(points.enu_m, pinhole, edge_map, ref.solution, params.refine, unc_px)
    if shift.max() <= params.refine.max_shift_deg and n_ref >= params.refine.min_inlier_ratio * n_grid:
        if shift.max() > 2.0 * sigma_deg:
            return ref, points, [Warning_("refine_moved", (
                f"the continuous refinement moved {shift.max():.3f} deg from the grid answer ({n_ref} vs {n_grid} "
                "chart points on an edge within 1 px): the grid search had settled in a neighbouring basin"))]
        return ref, points, []
    return None, points, [Warning_("refine_rejected", (
        f"kept the grid answer: the continuous refinement moved {shift.max():.3f} deg and put {n_ref} chart "
        f"points on an edge (grid: {n_grid})"))]
