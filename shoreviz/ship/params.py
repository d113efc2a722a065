"""What ``locate`` and ``panorama`` can be told, in frozen dataclasses: what to read from the
chart (:class:`PanoramaParams`) and the settings of a location (:class:`LocateParams`).

Like the matcher's parameters (:mod:`shoreviz.matcher.params`), which :class:`LocateParams`
nests with the ship's own values, this module imports the standard library only: the command
line takes its options' defaults from these classes without loading numpy (``shoreviz --help``,
tests/test_cache.py).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..errors import InputError
from ..geo.heights import shore_height_m
from ..matcher.params import CheckParams, EdgeParams, ObservabilityParams, RefineParams, SearchParams, TrustParams

__all__ = ["MAX_SIGMA_DEG", "MIN_POINTS", "SHIP_TOLERANCE_DEG", "SOLVE_CHOICES", "LocateParams", "PanoramaParams"]

SOLVE_CHOICES = ("heading", "heading,position")


@dataclass(frozen=True)
class PanoramaParams:
    """What to read from the chart and how to decide what is visible."""

    shore_height_m: float | None = None
    geoid_height_m: float | None = None
    water_level_m: float = 0.0
    features: tuple[str, ...] | None = None
    refraction_k: float = 0.0
    max_range_m: float | None = None  # None: out to the geometric horizon
    spacing_px: float = 1.0  # densify chart lines to about this spacing in the image
    marks: bool = False  # also read navigation marks (LIGHTS, BCNxxx, BOYxxx)
    frame: str = "geodetic"
    occlusion_tolerance_m: float = 1.0
    reach_m: float = 0.0  # read the chart this much further (a position search moves the camera)
    pier_half_width_m: float = 1.5  # line-charted SLCONS: the image edges lie about this far either side

    def __post_init__(self):
        if not (0.0 <= self.refraction_k < 1.0):
            raise InputError(f"refraction k must be in [0, 1), not {self.refraction_k}")
        if not self.spacing_px > 0:
            raise InputError("the point spacing must be positive")
        if self.max_range_m is not None and not self.max_range_m > 0:
            raise InputError("--max-range must be positive")

    def resolved_shore_height_m(self) -> float:
        """Ellipsoidal height of the shoreline (the water line), from exactly one of the two options."""
        return shore_height_m(self.shore_height_m, self.geoid_height_m, self.water_level_m)


MAX_SIGMA_DEG = 180.0
"""The largest heading search range of locate (``search.sigma_max_deg``): the first level's candidates at
+-sigma_max already cover every heading at 180; beyond, the search only adds levels (--sigma-max 1e6 ran 15+ min)."""

MIN_POINTS = 20
SHIP_TOLERANCE_DEG = 0.15  # TrustParams.tolerance_deg of locate (search deg = heading deg; position: x 10 m)


@dataclass(frozen=True)
class LocateParams:
    """Settings of :func:`shoreviz.ship.locate.locate`. ``sigma_max_deg`` of the search is the heading range (deg);
    the position range is ``sigma_max_deg * metres_per_deg`` metres."""

    panorama: PanoramaParams = field(default_factory=PanoramaParams)
    solve: str = "heading"
    # common_support off: the matcher's common-support box assumes a frame camera (points near the
    # image border leave the photo); the mirror's ring lies well inside the image
    # keep_best 25: a coast seen as an arc round the horizon hardly constrains the heading at the
    # coarse radii (it slides along itself); carrying many basins to the fine levels, where the
    # coast's ends and piers decide, costs little in one dimension (measured: bench_locate)
    # content_support on: the ship's mask (struts, deck) hides chart points at some candidates and not others; each
    # hidden point cost the neutral value (4807 px^2 at the first level's 81 px, against about 1 px^2 for a point
    # near the fit), so the coarse levels ranked candidates by the points they hid and dropped the truth's basin
    # (simulate-panorama --seed 14 US5WA22M, heading,position: 56 m and 2.7 deg off; docs/background/ship.md)
    search: SearchParams = field(default_factory=lambda: SearchParams(sigma_max_deg=10.0, common_support=False,
                                                                      keep_best=25, content_support=True))
    position_keep_best: int = 8  # candidates kept per level of the heading + position search
    position_heading_scale: float = 0.2  # heading range of the position stage: +- sigma_max * this (2 deg)
    edges: EdgeParams = field(default_factory=lambda: EdgeParams(canny_low=60.0, canny_high=120.0))
    refine: RefineParams = field(default_factory=lambda: RefineParams(search_px=1.5))
    observability: ObservabilityParams = field(default_factory=ObservabilityParams)
    metres_per_deg: float = 10.0
    mask: str | None = None  # ship-structure mask PNG (non-zero = ship)
    # the search's checks: the match share at the level nearest 4 px (the arcs have skyline and horizon
    # edges 3-8 px away: the drone's 8 px would count them)
    checks: CheckParams = field(default_factory=lambda: CheckParams(min_points=MIN_POINTS, reference_radius_px=4.0))
    # the one verdict (shoreviz/matcher/trust.py) with the ship's tolerance: the heading valley may be
    # 0.15 deg wide (1.6 px at the mirror's r_nom 0.092 deg; calibrated on bench_locate --seed 11 and 31,
    # docs/background/trust.md); the other thresholds are the drone's. Its valleys are walked to 4 rises: the
    # heading's walk is one batch of offsets either way, and bench_locate.py --redecide --valley-rise re-reads them
    trust: TrustParams = field(default_factory=lambda: TrustParams(tolerance_deg=SHIP_TOLERANCE_DEG, walk_rises=4.0))
    # a scene the match cannot resolve, whatever the cost says: the median chart point must lie this far
    # outside the sea horizon circle, or the water line merges with the horizon and the skyline edges
    # (bench_locate --seed 31, US5MD1MC scene 10: 0.9 px, an answer 0.34 deg off with a narrow valley and
    # 99% matched: the cost is pinned, by the wrong edge)
    min_horizon_separation_px: float = 2.0
    # ... or whose edges stand too little above the image's texture and noise: the median, over the chart line's
    # points at the answer, of the strongest gradient within a pixel over the image's median gradient
    # (matcher.edges.line_contrast). Below it texture and noise decide which parts of the water line Canny finds
    # and where, and the cost's floor moves with them. bench_locate at water / land grey 90 / 120 (20 seeds): 11 of
    # 44 `ok` answers 0.107-0.269 deg off, at 12.8-16.0 times; the scenes at 10-23 times. At 75 / 140: 21-27 times,
    # at the default 55 / 170: 29-42 (docs/background/ship.md, "Weak edges")
    min_edge_contrast: float = 18.0
    # chart points with a line-charted structure less than this far (px, radially) in front of them are
    # given this uncertainty: their image edge may be the structure's (panorama.structure_in_front_px)
    merge_px: float = 3.0
    merge_mode: str = "move"  # "move": to the pier's near side; "uncertain": left out of the fine levels
    # an answer off the floor of the verdict's cost (the truncated distance to the edges at the trust's radius:
    # the refinement's point-to-edge-line least squares can settle ~1 px off it on a coast seen as arcs, its
    # heading resting on the few edges across the bearing) is moved to the floor's centre: a valley walked
    # from off its floor is measured wide (docs/background/ship.md, "The answer on the cost's floor")
    polish: bool = True
    # the search's coarse levels can keep a basin degrees off a deeper one (a coast seen as arcs scores alike at
    # every heading at their radii), or a dip on the flank of a valley whose floor lies lower: after the heading's
    # refinement and polish, the verdict's cost over the whole search range; its lowest reading, where lower than
    # the answer's by more than the verdict's valley rise, is refined and taken (locate.better_basin;
    # bench_locate --n 6 --seed 101 US5WA22M #1: `ok` -0.752 deg -> `ok` -0.024; docs/measurements.md, Session 8)
    check_better_basin: bool = True
    keep_image: bool = False

    def __post_init__(self):
        sigma = self.search.sigma_max_deg
        if not 0.0 < sigma <= MAX_SIGMA_DEG:
            raise InputError(f"--sigma-max must be above 0 and at most {MAX_SIGMA_DEG:g} deg (the first level's "
                             f"headings then span every bearing), not {sigma:g}")
        if self.solve not in SOLVE_CHOICES:
            raise InputError(f"--solve must be one of {', '.join(SOLVE_CHOICES)}, not {self.solve!r}")
        if not self.metres_per_deg > 0:
            raise InputError("metres per degree must be positive")
        if not self.min_edge_contrast >= 0:
            raise InputError(f"the least edge contrast must be 0 or more, not {self.min_edge_contrast}")

    @property
    def solve_position(self) -> bool:
        """Whether the position is solved as well as the heading."""
        return self.solve == "heading,position"
