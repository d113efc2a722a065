"""What the drone's commands can be told, in frozen dataclasses: a correction's parameters
(``correct``'s options), the metadata overrides and ``batch``'s options.

:class:`CorrectParams` nests each step's own parameters: the matcher's
(:mod:`shoreviz.matcher.params`) and the drone's own, here (:class:`WidthParams` of
:mod:`.structures`, :class:`ShapeParams` of :mod:`.shape`). Like the matcher's, this module
imports the standard library only: the command line takes its options' defaults from these
classes without loading numpy (``shoreviz --help``, tests/test_cache.py).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from enum import StrEnum

from ..errors import InputError
from ..geo.heights import shore_height_m
from ..matcher.params import EdgeParams, HorizonParams, ObservabilityParams, RefineParams, SearchParams, TrustParams

__all__ = [
    "DRONE_TRUST", "EXECUTORS", "STRUCTURE_MODELS", "BatchOptions", "CorrectParams", "Overrides", "ShapeParams",
    "Structures", "WidthParams",
]


class Structures(StrEnum):
    """How line-charted structures standing out into the water are modelled."""

    TWO_SIDED = "two-sided"  # their two sides, at HORWID or a width estimated from the photo
    CENTRE = "centre"  # the charted line, as the paper


STRUCTURE_MODELS = tuple(m.value for m in Structures)


@dataclass(frozen=True)
class WidthParams:
    """Settings of the width estimation from the photo."""

    estimate: bool = True  # estimate widths from the photo (else nominal / chart widths)
    min_support: float = 0.5  # fraction of side samples in view with an edge within the tolerance
    min_samples: int = 12  # centre samples in view, on each side, needed for an estimate
    max_samples: int = 80  # centre samples used per structure
    min_tolerance_px: float = 3.0  # the finest scoring tolerance (edges of real structures are not lines)
    steps_per_tolerance: float = 4.0  # width-grid step = tolerance / this (half-width, px)
    coarse_tolerance_px: float = 16.0  # the scan over all widths runs at least at this tolerance
    near_best: float = 0.05  # ... and takes the narrowest minimum within this x tol^2 of the best

    def __post_init__(self):
        if not 0.0 < self.min_support <= 1.0:
            raise ValueError("min_support must be in (0, 1]")
        if self.min_tolerance_px <= 0 or self.steps_per_tolerance <= 0 or self.coarse_tolerance_px <= 0:
            raise ValueError("width tolerances and steps must be positive")


@dataclass(frozen=True)
class ShapeParams:
    """Settings of the shape check (RDP tolerance, straightness threshold)."""

    tolerance_px: float = 6.0  # RDP tolerance, in pixels at nadir (converted to metres by the GSD)
    min_tolerance_m: float = 0.2
    resample_px: float = 4.0
    bend_deg: float = 15.0
    curvature_scale_m: float = 5.0  # Gaussian smoothing before the curvature term
    straight_spread: float = 0.03  # calibrated: see docs/measurements.md, "Shape check and observability calibration"


# The drone's runner-up margin: with the renders deterministic (session 6), the calibration's one
# wrong answer with a distinct runner-up (#69, a pier row, 0.108 deg off) reads 0.649, between right
# answers' 0.624 and 0.641; the ratio does not separate them, so the drone takes the safe side and
# flags all three (docs/background/trust.md). The ship keeps TrustParams' 0.65 (its own calibration).
# And an honest std above 0.75 tolerances is degenerate (session 12): seeds 5 and 7 of calibrate_trust left
# two pier rows ok 0.114 deg off with stds of 0.039 and 0.044 deg; the largest right ok std of seeds 0, 5
# and 7 is 0.034 (docs/background/trust.md, "New seeds"). The ship's stays off (not calibrated).
DRONE_TRUST = TrustParams(ambiguous_ratio=0.6, max_std_tolerances=0.75)
SEARCH_AXES = ("auto", "paper", "camera")


@dataclass(frozen=True)
class CorrectParams:
    """Everything ``correct`` can be told; each step's own parameters nested."""

    shore_height_m: float | None = None  # ellipsoidal height of the charted shoreline
    geoid_height_m: float | None = None  # or: geoid height ...
    water_level_m: float = 0.0  # ... plus the water level above the geoid
    features: tuple[str, ...] | None = None  # None: the chart's default shoreline
    frame: str = "geodetic"
    search: SearchParams = field(default_factory=SearchParams)
    edges: EdgeParams = field(default_factory=EdgeParams)
    structures: Structures = Structures.TWO_SIDED  # line-charted piers (see structures.py)
    widths: WidthParams = field(default_factory=WidthParams)  # estimating their widths from the photo
    shape: ShapeParams = field(default_factory=ShapeParams)
    refine: RefineParams = field(default_factory=RefineParams)
    observability: ObservabilityParams = field(default_factory=ObservabilityParams)
    horizon: HorizonParams = field(default_factory=HorizonParams)  # the sea horizon (matcher/horizon.py)
    trust: TrustParams = field(default_factory=lambda: DRONE_TRUST)  # the trust decision (matcher/trust.py)
    keep_image: bool = False  # keep the undistorted photo in the result (for display)
    # the search's axes (drone/axes.py): "paper" (yaw, pitch, roll), "camera" (turns about the start
    # camera's own axes) or "auto" (camera axes beyond this tilt from the nadir). "paper" by default:
    # on the Narrabeen frames the camera axes reach the survey line's biased swing (docs/real-photos.md)
    search_axes: str = "paper"
    camera_axes_from_tilt_deg: float = 45.0

    def __post_init__(self):
        from ..geo.frames import FRAMES  # (with numpy) when parameters are made, not when the CLI reads defaults

        if self.frame not in FRAMES:
            raise InputError(f"--frame must be one of {', '.join(FRAMES)}, not {self.frame!r}")
        if self.structures not in STRUCTURE_MODELS:
            raise InputError(f"--structures must be one of {', '.join(STRUCTURE_MODELS)}, not {self.structures!r}")
        object.__setattr__(self, "structures", Structures(self.structures))
        if self.search_axes not in SEARCH_AXES:
            raise InputError(f"--search-axes must be one of {', '.join(SEARCH_AXES)}, not {self.search_axes!r}")

    def resolved_edges(self) -> EdgeParams:
        """Edge parameters with the method's defaults: the paper undistorts the photo and uses
        exact distances; the robust method projects the chart through the lens instead and
        uses OpenCV's 5x5 distance mask (<= 2% error)."""
        paper = self.search.method == "paper"
        e = self.edges
        return dataclasses.replace(
            e, undistort=paper if e.undistort is None else e.undistort,
            exact_distance=paper if e.exact_distance is None else e.exact_distance)

    def resolved_shore_height_m(self) -> float:
        """The shoreline's ellipsoidal height from --shore-height or --geoid-height (+ water level)."""
        return shore_height_m(self.shore_height_m, self.geoid_height_m, self.water_level_m,
                              why="1 m of error scales the projected line by ~1% at 100 m")


@dataclass(frozen=True)
class Overrides:
    """Values given on the command line; they win over the photo's metadata.

    Angles use the paper's convention (pitch 0 = nadir); see docs/conventions.md.
    """

    lat_deg: float | None = None
    lon_deg: float | None = None
    alt_m: float | None = None
    yaw_deg: float | None = None
    pitch_deg: float | None = None
    roll_deg: float | None = None
    camera_file: str | None = None
    poses_file: str | None = None  # --poses: per-photo position and angles (below the flags, above the XMP)
    height_datum: str | None = None  # --height-datum: the datum of --alt and --shore-height, e.g. "ahd"

    #: the range of each angle (deg): a pitch or roll beyond a half turn, or a yaw beyond a full one,
    #: is a typing slip, not a camera's attitude
    ANGLE_LIMITS_DEG = {"yaw": 360.0, "pitch": 180.0, "roll": 180.0}

    def __post_init__(self) -> None:
        import math

        for name, limit in self.ANGLE_LIMITS_DEG.items():
            v = getattr(self, f"{name}_deg")
            if v is not None and not (math.isfinite(v) and -limit <= v <= limit):
                raise InputError(f"--{name} {v:g}: out of range (the {name} is in -{limit:g}..{limit:g} deg, "
                                 f"the paper's convention: pitch 0 = nadir)")


EXECUTORS = ("process", "dask")


@dataclass(frozen=True)
class BatchOptions:
    """What ``batch`` was asked: charts, output folder, correction options, recording, parallelism."""

    charts: str
    out_dir: str
    params: CorrectParams
    overrides: Overrides = Overrides()
    record: bool = True
    record_all_candidates: bool = False
    jobs: int = 1
    executor: str = "process"
    scheduler: str | None = None
    wait: bool = False  # another run holds DIR: wait for it (or stop with FolderBusyError)

    def __post_init__(self):
        if self.jobs < 1:
            raise InputError(f"--jobs must be at least 1, not {self.jobs}")
        if self.executor not in EXECUTORS:
            raise InputError(f"--executor must be one of {', '.join(EXECUTORS)}, not {self.executor!r}")
        if (self.executor == "dask") != (self.scheduler is not None):
            raise InputError("--executor dask and --scheduler ADDRESS go together")
