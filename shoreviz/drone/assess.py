"""The verdict on a drone search: did it find the shoreline, how well did it match, did it hit a
limit (:func:`shoreviz.matcher.trust.check_search`, the same checks as the ship's), and a
warning when few chart points are in view."""

from __future__ import annotations

from ..cameras.pose import CameraAxesPose
from ..matcher.edges import EdgeMap
from ..matcher.params import CheckParams
from ..matcher.search import Iteration
from ..matcher.trust import check_search
from ..status import Status, Warning_
from .axes import search_pose
from .params import CorrectParams
from .report import Setup

MIN_POINTS_IN_VIEW = 20
CHECKS = CheckParams(min_points=MIN_POINTS_IN_VIEW, reference_radius_px=8.0)  # ~8 px: edge noise does not matter
FEW_POINTS = 200  # a few_points warning below this many chart points in view


def assess(setup: Setup, edge_map: EdgeMap, its: list[Iteration], params: CorrectParams
           ) -> tuple[Status, list[Warning_]]:
    """Status and warnings from the search's trace (before refinement and observability)."""
    last = its[-1]
    pose = search_pose(setup.initial_deg, params)  # the reach is checked in the axes the search ran in
    initial, answer = setup.initial_deg, last.best
    if isinstance(pose, CameraAxesPose):
        initial, answer = (0.0, 0.0, 0.0), pose.turns_to(last.best)
    status, warnings = check_search(edge_map, its, initial, answer, pose, params.search.sigma_max_deg,
                                    setup.camera.r_nom_deg, CHECKS,
                                    edge_map.canny_thresholds or (params.edges.canny_low, params.edges.canny_high),
                                    what="photo")
    if status == Status.OK and last.n_seeking < FEW_POINTS:
        warnings.insert(len(warnings) - sum(w.code == "search_limit" for w in warnings),
                        Warning_("few_points", f"only {last.n_seeking} chart points in view"))
    return status, warnings
