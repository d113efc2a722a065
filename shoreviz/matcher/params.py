"""The matcher's parameters: plain frozen dataclasses, with their defaults, and nothing else.

Each step of the matcher has its settings here: :class:`EdgeParams` (:mod:`.edges`),
:class:`SearchParams` (:mod:`.search`), :class:`RefineParams` (:mod:`.refine`),
:class:`ObservabilityParams` (:mod:`.observability`), :class:`HorizonParams` (:mod:`.horizon`),
:class:`TrustParams` and :class:`CheckParams` (:mod:`.trust`); those modules import them from
here. This module imports the standard library only (no numpy): the command line takes its
options' defaults from these classes, and ``shoreviz --help`` loads typer and rich, nothing else
(tests/test_cache.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum
from typing import TYPE_CHECKING

from ..geo.horizon import DEFAULT_REFRACTION

if TYPE_CHECKING:
    from ..cameras.base import PoseModel

__all__ = [
    "EDGE_SOURCES", "METHODS", "OUT_OF_FRAME", "CheckParams", "EdgeParams", "HorizonParams", "Method",
    "ObservabilityParams", "RefineParams", "SearchParams", "TrustParams",
]


EDGE_SOURCES = ("grey", "water", "auto")


@dataclass(frozen=True)
class EdgeParams:
    """Edge detection settings (the paper's defaults: blur 1, Canny 150/225, Sobel 3)."""

    blur_sigma_px: float = 1.0
    canny_low: float = 150.0
    canny_high: float = 225.0
    sobel_aperture: int = 3
    l2_gradient: bool = False
    # None: the method's default (see CorrectParams.resolved_edges)
    undistort: bool | None = None  # False: edges on the original photo, the chart projected through the lens
    exact_distance: bool | None = None  # False: OpenCV's 5x5 distance mask (<= 2% error, ~1.6x faster)
    # image-adapted thresholds: high = this percentile of the blurred image's gradient magnitude (Canny's
    # L1 Sobel norm), low = low_ratio * high; None keeps canny_low/canny_high
    high_percentile: float | None = None
    low_ratio: float = 0.5
    # the robust method's second try: where the fixed thresholds leave the chart line without edges (the
    # search failed for want of edges, or fewer than the trust's min_match_share of the points at the answer
    # lie on one), the edges are found again at this high_percentile (a photo of low contrast: land and water
    # 25 grey levels apart give Sobel gradients below 150). None: no second try
    fallback_percentile: float | None = 95.0
    # which edges the search matches (see shoreviz/matcher/water.py): "grey" (the paper's Canny),
    # "water" (the red-minus-blue water/land boundary, kept where the colour rises landward;
    # the grey edges when the photo does not show which side is land) or "auto" (water on a
    # colour photo whose land side is decisive, grey otherwise)
    source: str = "grey"
    water_blur_px: float = 3.0
    water_percentile: float = 95.0  # Canny's high threshold: this percentile of |grad R-B|
    water_angle_deg: float = 60.0  # an edge's R-B gradient within this of the landward normal
    water_min_agreement: float = 0.7  # step-weighted share of the line that agrees on the land side
    water_min_votes: int = 20

    def __post_init__(self):
        if self.sobel_aperture not in (3, 5, 7):
            raise ValueError("sobel_aperture must be 3, 5 or 7")
        if not (0 <= self.canny_low <= self.canny_high):
            raise ValueError("Canny thresholds must satisfy 0 <= low <= high")
        if self.blur_sigma_px < 0:
            raise ValueError("blur sigma must be >= 0")
        for pct in (self.high_percentile, self.fallback_percentile):
            if pct is not None and not 50.0 <= pct < 100.0:
                raise ValueError("the Canny percentile must lie in [50, 100)")
        if not 0.0 < self.low_ratio <= 1.0:
            raise ValueError("the low/high threshold ratio must lie in (0, 1]")
        if self.source not in EDGE_SOURCES:
            raise ValueError(f"unknown edge source {self.source!r}: use one of {', '.join(EDGE_SOURCES)}")
        if not 50.0 <= self.water_percentile < 100.0:
            raise ValueError("the water-edge percentile must lie in [50, 100)")
        if not 0.0 < self.water_angle_deg <= 90.0:
            raise ValueError("the water-edge angle must lie in (0, 90] deg")
        if not 0.5 <= self.water_min_agreement <= 1.0:
            raise ValueError("the land-side agreement must lie in [0.5, 1]")


OUT_OF_FRAME = ("neutral", "drop", "max")  # a chart point outside the photo costs: see score.out_of_frame_cost


class Method(StrEnum):
    """The search method: ``robust`` (the default) or ``paper`` (the literal Algorithm 1)."""

    ROBUST = "robust"
    PAPER = "paper"


METHODS = tuple(m.value for m in Method)


@dataclass(frozen=True)
class SearchParams:
    """Settings of the coarse-to-fine search (docs/commands/correct.md and docs/background/method.md)."""

    method: Method = Method.ROBUST
    sigma_max_deg: float = 3.0
    radius_factor: float = 0.75
    keep_best: int = 4
    out_of_frame: str | None = None  # None: "neutral" for robust, "drop" for paper
    thin_coarse: bool = True  # robust only: thin chart points where the radius is large
    points_per_radius: float = 8.0  # thinning: keep about this many points per radius length
    max_points: int = 700  # thinning: at most about this many points per candidate (refinement uses all)
    local_model: bool = True  # robust only: score a level's candidates from a per-point local pixel model
    local_tol_px: float = 0.25  # ... used where it is exact to this (checked at each level), else exact projection
    pool_points: int = 10_000  # thinning: the points are chosen from about this many evenly spaced ones
    min_certain_fraction: float = 0.3  # see search(): uncertain points at fine levels
    drop_unseen: bool = True  # robust only: leave out points outside the photo for every candidate
    unseen_margin: float = 4.0  # ... judged with this margin, in level steps (sigma / r_nom px)
    common_support: bool = True  # robust only: score the candidates of a level on the points all of them see
    min_common_points: int = 100  # ... when at least this many
    min_common_fraction: float = 0.2  # ... and this share of the points near the photo remain
    # robust only: score a level's candidates on the chart points that every one of them puts on image content
    # (off it for any: left out of all, when min_common_fraction of them remain). A point
    # on a pixel without content (the ship's own structure, masked) costs the neutral out-of-frame value, the
    # expected cost of a random pose: at the coarse radii tens to hundreds of times a point near the fit's, so
    # the level ranks its candidates by how many points they hide (the ship: docs/background/ship.md)
    content_support: bool = False

    #: the largest sigma_max_deg: half a turn. A search range beyond it covers every angle twice
    #: (a drone's INS is off by a few degrees, a ship's unknown heading is +-180), while the trust
    #: scans grow with it: --sigma-max 1e6 asked for 79 GiB (180 runs in 0.2 GB, tests/test_faults.py)
    MAX_SIGMA_DEG = 180.0
    #: the largest keep_best: 50 times the drone's default (4; the ship keeps 25). Memory and time grow
    #: with it, about 0.7 MB a candidate (1000 took 0.7 GB on a quarter-size photo; --keep-best 100000
    #: was killed by the OOM killer); no photo needs more candidates kept than that
    MAX_KEEP_BEST = 200

    def __post_init__(self):
        if self.method not in METHODS:
            raise ValueError(f"method must be one of {', '.join(METHODS)}, not {self.method!r}")
        object.__setattr__(self, "method", Method(self.method))
        if not 0 < self.sigma_max_deg <= self.MAX_SIGMA_DEG:
            raise ValueError(f"sigma_max_deg must be above 0 and at most {self.MAX_SIGMA_DEG:g} (deg), "
                             f"not {self.sigma_max_deg:g}")
        if not self.radius_factor > 0:
            raise ValueError(f"radius_factor must be positive, not {self.radius_factor:g}")
        if self.max_points < 1 or self.pool_points < self.max_points:
            raise ValueError("max_points must be >= 1 and pool_points >= max_points")
        if not 1 <= self.keep_best <= self.MAX_KEEP_BEST:
            raise ValueError(f"keep_best must be within 1..{self.MAX_KEEP_BEST}, not {self.keep_best}")
        if self.out_of_frame is not None and self.out_of_frame not in OUT_OF_FRAME:
            raise ValueError(f"out_of_frame must be one of {OUT_OF_FRAME}")

    @property
    def out_of_frame_mode(self) -> str:
        """The out-of-frame rule in force: neutral for robust, drop for paper, unless set."""
        if self.out_of_frame is not None:
            return self.out_of_frame
        return "neutral" if self.method == "robust" else "drop"

    @property
    def n_keep(self) -> int:
        """Candidates kept per level: 1 for the paper method."""
        return 1 if self.method == "paper" else self.keep_best


@dataclass(frozen=True)
class RefineParams:
    """Settings of the continuous refinement (steps and shifts in search units: degrees for the drone)."""

    enabled: bool = True
    max_iterations: int = 12
    search_px: float = 3.0  # association window (the last grid level's radius is ~1 px)
    huber_px: float = 0.75
    subpixel_edges: bool = True
    tolerance_deg: float = 1e-5
    step_deg: float = 1e-3  # finite-difference step of the Jacobian
    min_points: int = 20
    max_uncertainty_px: float = 1.0
    max_shift_deg: float = 1.0  # sanity bound on how far the refinement may move the grid answer
    min_certain_fraction: float = 0.3
    # keep the refined answer if its inliers >= this x the grid answer's (a walk into a wrong basin loses far more)
    min_inlier_ratio: float = 0.99
    max_points: int = 20_000  # evenly thinned beyond this (20k sub-pixel matches fix 3 angles well)


@dataclass(frozen=True)
class ObservabilityParams:
    """The weak-direction rule and the std model (steps in search units: degrees for the drone)."""

    min_eigen_ratio: float = 5e-3  # calibrated: see docs/measurements.md (straight <= 1.2e-3, curved >= 1.4e-2)
    step_deg: float = 1e-3  # finite-difference step of the Jacobian
    min_points: int = 20
    correlation_px: float = 10.0  # residuals of chart points closer than this are not independent
    # a bias common to all edges (blur, JPEG, rendering) does not average out over points:
    # calibrated on simulated scenes with truth (see docs/measurements.md, "std calibration")
    systematic_px: float = 0.04


@dataclass(frozen=True)
class HorizonParams:
    """How the horizon is looked for, and what makes it sharp enough to decide."""

    enabled: bool = True
    refraction_k: float = DEFAULT_REFRACTION
    search_deg: float = 3.0  # +- across the predicted line
    refine_deg: float = 0.3  # +- across the first fit, in the second pass
    blur_deg: float = 0.02
    flank_deg: float = 0.15
    n_profiles: int = 240
    n_candidates: int = 4  # darkening steps per profile the first pass's consensus weighs
    min_profiles: int = 40
    min_contrast: float = 0.08
    min_gradient_per_deg: float = 120.0
    max_residual_iqr_deg: float = 0.1
    # a shoreline answer disagreeing with a sharp horizon by more than this (+ 3 std) is not trusted
    agree_tilt_deg: float = 0.15  # and tilt within 0.11 deg (benchmarks/real_horizon.py)
    agree_swing_deg: float = 0.35  # measured: sharp tower horizons gave swing within 0.33 deg of the GCP truth

    def __post_init__(self):
        if not 0.0 <= self.refraction_k < 1.0:
            raise ValueError(f"--refraction must lie in [0, 1), not {self.refraction_k}")


@dataclass(frozen=True)
class TrustParams:
    """Parameters of the trust decision (calibrated: ``benchmarks/calibrate_trust.py`` for the
    drone, ``benchmarks/bench_locate.py`` for the ship; docs/background/trust.md).

    Angles and offsets ``*_deg`` are in *search degrees* (:class:`shoreviz.matcher.trust.Space`): parameter k of the
    pose model moves by ``x * scale[k]`` in its own unit (deg for an angle at scale 1, metres
    for the ship's position at 10 m per search degree), so one value applies to every pose
    model; :meth:`tolerances` gives the per-parameter tolerance. Costs are in px^2, shares in 0..1."""

    enabled: bool = True
    # degenerate when a valley half-width exceeds this (search deg; --tolerance; per parameter: tolerances())
    tolerance_deg: float = 0.05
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
    # 0.745 (one, flagged), 0.640 and 0.623, a wrong answer's 0.658 - a thin margin, see docs/background/trust.md;
    # the ship's; the drone's is shoreviz.drone.params.DRONE_TRUST (0.6, session 6)
    ambiguous_ratio: float = 0.65
    distinct_px: float = 6.0  # a runner-up is another basin when it moves the chart line by more (median px)
    distinct_radii: float = 4.0  # ... and by more than this many final radii
    min_radius_px: float = 1.5  # the cost's radius: the final level's, at least this
    scan_radius_px: float = 4.0  # the radius of the 1-D scans that look for other basins
    # the scans read the cost every scan_step_px (half their radius: a basin of the radius spans 4 readings)
    # on about scan_points chart points: they only seed the runner-up descents, which use the whole cost
    # (issue 20: 1 px and 600 points before; benchmarks/calibrate_trust.py: the same 76 statuses)
    scan_step_px: float = 2.0
    scan_points: int = 300
    max_points: int = 3000  # chart points of the cost (evenly thinned)
    # the valley walk on a side stops once the cost is this many rises up: 1 (the half-width is read at the
    # first offset past the rise); benchmarks/calibrate_trust.py --walk-rises 4 keeps the profiles that
    # --redecide can re-read at up to 4 times the rise
    walk_rises: float = 1.0
    max_seeds: int = 6  # runner-up seeds descended
    min_match_share: float = 0.5  # low_match below this share ...
    match_radius_px: float = 2.0  # ... of chart points with an edge within this radius at the answer
    # wide_std (-> degenerate) when a parameter's honest std exceeds this many tolerances (search units): an
    # answer whose own std is near the tolerance cannot be promised within it. inf: off (the ship's, not
    # calibrated); the drone's 0.75 (shoreviz.drone.params.DRONE_TRUST; docs/background/trust.md, "New seeds")
    max_std_tolerances: float = math.inf
    # a one-parameter pose (the ship's heading): the chart line split by bearing from the camera into halves of
    # equal information (halves()); each half's lowest cost within +- split_range_deg of the answer, read every
    # split_step_deg, must lie within the tolerance of it, else "halves_disagree" -> ambiguous. 0: off. The range
    # is the one that held the wrong answers of an independent renderer (0.45 deg: docs/background/trust.md)
    split_range_deg: float = 1.0
    split_step_deg: float = 0.01

    def __post_init__(self):
        if not self.tolerance_deg > 0:
            raise ValueError(f"--tolerance must be positive (deg), not {self.tolerance_deg}")
        if not self.max_std_tolerances > 0:
            raise ValueError(f"max_std_tolerances must be positive, not {self.max_std_tolerances}")
        if not self.walk_rises >= 1.0:
            raise ValueError(f"walk_rises must be at least 1 (the half-width is read at the first rise), "
                             f"not {self.walk_rises}")
        if not (self.scan_step_px > 0 and self.scan_points >= 1):
            raise ValueError(f"the runner-up scans need scan_step_px > 0 and scan_points >= 1, not "
                             f"{self.scan_step_px} and {self.scan_points}")

    def tolerances(self, pose: PoseModel) -> dict[str, float]:
        """The tolerance of each parameter in its own unit, keyed ``<name>_<unit>``."""
        return {f"{n}_{u}": self.tolerance_deg * float(sc) for n, u, sc in zip(pose.names, pose.units, pose.scale)}


@dataclass(frozen=True)
class CheckParams:
    """The checks of a search's trace before refinement and trust (:func:`shoreviz.matcher.trust.check_search`)."""

    min_points: int = 20  # fewer chart points in view at the answer: failed (no_shoreline)
    # the match share is read at the level whose radius is nearest this (px): where edge noise does not matter
    reference_radius_px: float = 8.0
    min_found_share: float = 0.15  # failed (low_match) below this share of the points in view with an edge ...
    warn_found_share: float = 0.5  # ... and a low_match warning below this one
    limit_share: float = 0.95  # search_limit when a correction exceeds this share of the search's reach
