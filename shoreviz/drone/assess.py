"""The verdict on a search: did it find the shoreline, how well did it match, did it hit a limit."""

from __future__ import annotations

from ..matcher.edges import EdgeMap
from ..matcher.search import Iteration, sigma_levels_deg
from ..status import Status, Warning_
from .params import CorrectParams
from .report import Setup, difference_deg

MIN_POINTS_IN_VIEW = 20


def assess(setup: Setup, edge_map: EdgeMap, its: list[Iteration], params: CorrectParams
           ) -> tuple[Status, list[Warning_]]:
    """Status and warnings from the search's trace (before refinement and observability)."""
    warnings = []
    last = its[-1]
    if edge_map.n_edges == 0:
        return Status.FAILED, [Warning_("no_edges", "no edges detected in the photo (Canny thresholds "
                                   f"{params.edges.canny_low:g}/{params.edges.canny_high:g})")]
    if last.n_seeking < MIN_POINTS_IN_VIEW:
        return Status.FAILED, [Warning_("no_shoreline",
                                        f"the best pose puts only {last.n_seeking} chart points in view")]
    # match quality at a radius where edge position noise does not matter (~8 px)
    ref = min(its, key=lambda it: abs(it.radius_px - 8.0))
    ref_frac = ref.n_found / ref.n_seeking if ref.n_seeking else 0.0
    if ref_frac < 0.15:
        return Status.FAILED, [Warning_("low_match", f"only {100 * ref_frac:.0f}% of the chart points in view have an "
                                   f"edge within {ref.radius_px:.0f} px at sigma {ref.sigma_deg:.3g} deg")]
    if ref_frac < 0.5:
        warnings.append(Warning_("low_match", f"only {100 * ref_frac:.0f}% of the chart points in view have an edge "
                                 f"within {ref.radius_px:.0f} px: check the chart, heights and photo"))
    if last.n_seeking < 200:
        warnings.append(Warning_("few_points", f"only {last.n_seeking} chart points in view"))
    reach = sum(sigma_levels_deg(params.search.sigma_max_deg, setup.camera.r_nom_deg))
    corr = difference_deg((last.yaw_deg, last.pitch_deg, last.roll_deg), setup.initial_deg)
    for name, c in zip(("yaw", "pitch", "roll"), corr):
        if abs(c) > 0.95 * reach:
            warnings.append(Warning_("search_limit", f"the {name} correction {c:+.2f} deg is at the edge of the "
                                     f"search range (+-{reach:.2f} deg): the error may be larger; raise --sigma-max"))
    return Status.OK, warnings
