"""The parameters of a correction (``shoreviz correct``'s options), in one frozen dataclass."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from ..errors import InputError
from ..geo.frames import FRAMES
from ..geo.heights import shore_height_m
from ..matcher.edges import EdgeParams
from ..matcher.horizon import HorizonParams
from ..matcher.observability import ObservabilityParams
from ..matcher.refine import RefineParams
from ..matcher.search import SearchParams
from ..matcher.trust import TrustParams
from .shape import ShapeParams
from .structures import STRUCTURE_MODELS, Structures, WidthParams

# The drone's runner-up margin: with the renders deterministic (session 6), the calibration's one
# wrong answer with a distinct runner-up (#69, a pier row, 0.108 deg off) reads 0.649, between right
# answers' 0.624 and 0.641; the ratio does not separate them, so the drone takes the safe side and
# flags all three (docs/background/trust.md). The ship keeps TrustParams' 0.65 (its own calibration).
DRONE_TRUST = TrustParams(ambiguous_ratio=0.6)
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
