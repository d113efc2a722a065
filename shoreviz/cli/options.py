"""Options shared by several commands, defined once (Annotated aliases), and their parsing.

``correct`` and ``batch`` take the same correction options and metadata overrides. Each is
declared here once, as an Annotated alias, and the aliases are gathered in two option
groups, :class:`CorrectionOptions` and :class:`OverrideOptions`: a command takes a group
as one parameter and :func:`grouped` spreads it into the group's options on the command
line (their names, help and defaults unchanged) and gathers them back into the group when
the command runs. A new correction option is one alias, one field of the group and one
keyword of :func:`correct_inputs`.

A field's default is its parameter dataclass's (:mod:`shoreviz.drone.params`,
:mod:`shoreviz.matcher.params`: plain dataclasses, imported without numpy), read from the
class, not restated; a default of None means "not given" (the library resolves it).
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, Optional, get_type_hints

import typer

from ..drone.params import DRONE_TRUST, CorrectParams, Overrides, WidthParams
from ..errors import InputError
from ..matcher.params import EdgeParams, HorizonParams, RefineParams, SearchParams

Chart = Annotated[Path, typer.Option("--chart", help="S-57 cell (.000; updates beside it are applied) or any OGR vector file of shoreline lines / land polygons.")]
ShoreHeight = Annotated[Optional[float], typer.Option("--shore-height", help="Ellipsoidal height (m) of the charted shoreline.")]
GeoidHeight = Annotated[Optional[float], typer.Option("--geoid-height", help="Geoid height (m) at the site; shoreline = geoid + water level.")]
WaterLevel = Annotated[float, typer.Option("--water-level", help="Water level above the geoid (m), with --geoid-height.")]
JsonOut = Annotated[Optional[str], typer.Option("--json", help="Write the result as JSON to PATH, or '-' for stdout.")]
Features = Annotated[Optional[str], typer.Option("--features", help="Comma-separated shoreline features: S-57 COALNE,SLCONS (default) or LNDARE (land border without cell edges); layer names for other files.")]
MethodOpt = Annotated[str, typer.Option("--method", help="robust (default) or paper (the literal Algorithm 1).")]
SigmaMax = Annotated[float, typer.Option("--sigma-max", help="Largest expected angle error (deg): the first search level.")]
RadiusFactor = Annotated[float, typer.Option("--radius-factor", help="Neighbourhood radius l = factor * sigma / r_nom (eq. 17).")]
KeepBest = Annotated[int, typer.Option("--keep-best", help="Candidates kept per level (robust method).")]
StructuresOpt = Annotated[str, typer.Option("--structures", help="Line-charted piers and breakwaters off the land border: two-sided (their two sides, at the chart's HORWID or a width estimated from the photo) or centre (the charted line, as the paper).")]
NominalWidths = Annotated[bool, typer.Option("--nominal-widths", help="Two-sided structures at the nominal width of their CATSLC instead of a width estimated from the photo.")]
Frame = Annotated[str, typer.Option("--frame", help="Local level frame: geodetic (ellipsoid normal) or geocentric (the paper's eq. 3-5).")]
Lat = Annotated[Optional[float], typer.Option("--lat", help="Camera latitude (deg), overrides the metadata.")]
Lon = Annotated[Optional[float], typer.Option("--lon", help="Camera longitude (deg).")]
Alt = Annotated[Optional[float], typer.Option("--alt", help="Camera height (m): ellipsoidal, or in the sea-level datum of --shore-height (AHD, NAVD88) when both are given in it (see --height-datum).")]
Poses = Annotated[Optional[Path], typer.Option("--poses", help="Pose file (CSV): per photo name, lat_deg, lon_deg, a height column (alt_m or height_<datum>_m) and angles (yaw/pitch/roll in the paper's or DJI's convention, or azimuth/tilt/swing); for photos without DJI XMP. The flags above win over it. See docs/formats/poses.md.")]
HeightDatum = Annotated[Optional[str], typer.Option("--height-datum", help="The datum of --alt and --shore-height (e.g. ahd, navd88, ellipsoidal): a camera height known to be in another datum (an RTK fix's ellipsoidal AbsoluteAltitude, a pose file's height_<datum>_m) is an error.")]
Yaw = Annotated[Optional[float], typer.Option("--yaw", help="Yaw (deg): azimuth of image-up.")]
Pitch = Annotated[Optional[float], typer.Option("--pitch", help="Pitch (deg), paper convention: 0 = nadir (DJI gimbal pitch + 90).")]
Roll = Annotated[Optional[float], typer.Option("--roll", help="Roll (deg), > 0 = right side down.")]
CameraFile = Annotated[Optional[Path], typer.Option("--camera", help="Camera file: JSON with fx, fy, cx, cy, k1, k2, p1, p2, k3 (and width, height), where cx, cy are offsets from the image centre (DJI DewarpData's form) unless a \"convention\" key says \"opencv\" (absolute pixels); an OpenSfM/ODM cameras.json; an orthority interior YAML; or a DewarpData string. See docs/formats/camera.md.")]
BlurSigma = Annotated[float, typer.Option("--blur-sigma", help="Gaussian blur sigma (px) before Canny.")]
CannyLow = Annotated[float, typer.Option("--canny-low", help="Canny hysteresis: low threshold.")]
CannyHigh = Annotated[float, typer.Option("--canny-high", help="Canny hysteresis: high threshold.")]
SobelAperture = Annotated[int, typer.Option("--sobel-aperture", help="Sobel kernel size used by Canny (3, 5 or 7).")]
NoRecording = Annotated[bool, typer.Option("--no-recording", help="Do not write a recording.")]
RecordAll = Annotated[bool, typer.Option("--record-all-candidates", help="Also record the projected line of every candidate (large files; deep debugging).")]
NoRefine = Annotated[bool, typer.Option("--no-refine", help="Keep the pure brute-force answer (no continuous refinement).")]
Refraction = Annotated[float, typer.Option("--refraction", help="Refraction coefficient k of the line of sight to the sea horizon (its dip: sqrt(2 h (1 - k) / R)); 0.13 is the standard atmosphere's, 0 the geometric horizon.")]
Tolerance = Annotated[float, typer.Option("--tolerance", help="Status degenerate when the cost's valley along a combination of the angles is wider than +-this (deg); see shoreviz/matcher/trust.py.")]
EdgesOpt = Annotated[str, typer.Option("--edges", help="The edges the chart line is matched to: grey (the paper's Canny on the grey photo), water (the red-minus-blue water/land boundary of a colour photo, kept where the colour rises landward: real beaches, where grey Canny finds buildings and foam; grey edges with a warning when the photo does not show which side is land) or auto (water when the photo shows it decisively, grey otherwise).")]
SearchAxesOpt = Annotated[str, typer.Option("--search-axes", help="The axes the robust search turns the camera about: paper (yaw, pitch, roll), camera (the start camera's own axes: tilt, pan, swing about the optical axis) or auto (camera axes when the optical axis is more than 45 deg from the nadir, where the paper's yaw and roll are nearly one rotation and a search level reaches only a quarter of its step of swing). Results are reported in the paper's angles either way. The default stays paper: on the shared real beach frames the camera axes reach a swing the survey line prefers and the ground control does not (docs/real-photos.md).")]
AdaptEdges = Annotated[bool, typer.Option("--adapt-edges/--no-adapt-edges", help="Robust method: where the fixed Canny thresholds leave the chart line without edges (a photo of low contrast), find them again at thresholds adapted to the photo and match again (warning edges_adapted).")]
Undistort = Annotated[Optional[bool], typer.Option("--undistort/--no-undistort", help="Undistort the photo before edge detection (default for --method paper) or project the chart through the lens (default for robust).")]


#: The correction options of the parameter dataclasses' fields, as their ValueErrors name them
#: (``sigma_max_deg must be ...``): :func:`option_message` puts the option a user typed in their place.
FIELD_OPTIONS = {"sigma_max_deg": "--sigma-max", "keep_best": "--keep-best", "radius_factor": "--radius-factor",
                 "method": "--method", "sobel_aperture": "--sobel-aperture", "blur sigma": "--blur-sigma",
                 "Canny thresholds": "--canny-low and --canny-high"}


def option_message(message: str, options: dict[str, str] = FIELD_OPTIONS) -> str:
    """A parameter dataclass's error message with the field it begins with named as its option."""
    for field, option in options.items():
        if message.startswith(field + " "):
            return option + message[len(field):]
    return message


def parse_features(value: str | None) -> tuple[str, ...] | None:
    """``--features A,B`` as a tuple of names (None: the chart's default)."""
    if value is None:
        return None
    names = tuple(v.strip() for v in value.split(",") if v.strip())
    if not names:
        raise InputError("--features needs at least one name")
    return names


def overrides(lat: float | None, lon: float | None, alt: float | None, yaw: float | None, pitch: float | None,
              roll: float | None, camera: Path | None, poses: Path | None = None,
              height_datum: str | None = None) -> Overrides:
    """The metadata overrides given on the command line (the pose file is read here: a bad one is an
    error before anything runs)."""
    if poses is not None:
        from ..sources.poses import read_poses

        read_poses(poses)
    return Overrides(lat_deg=lat, lon_deg=lon, alt_m=alt, yaw_deg=yaw, pitch_deg=pitch, roll_deg=roll,
                     camera_file=str(camera) if camera else None, poses_file=str(poses) if poses else None,
                     height_datum=height_datum.strip().lower() if height_datum else None)


def correct_inputs(*, shore_height: float | None, geoid_height: float | None, water_level: float,
                   features: str | None, method: str, sigma_max: float, radius_factor: float, keep_best: int,
                   structures: str, nominal_widths: bool, frame: str, blur_sigma: float, canny_low: float,
                   canny_high: float, sobel_aperture: int, undistort: bool | None, no_refine: bool,
                   keep_image: bool, tolerance: float, refraction: float, edges: str, search_axes: str,
                   adapt_edges: bool = True, canny_percentile: float | None = None) -> CorrectParams:
    """:class:`CorrectParams` from the values of the correction options; InputError on a bad one.
    ``canny_percentile`` (no option; benchmarks/real_photos.py's ``--args``): image-adapted Canny
    thresholds (``EdgeParams.high_percentile``)."""
    try:
        params = CorrectParams(
            shore_height_m=shore_height, geoid_height_m=geoid_height, water_level_m=water_level,
            features=parse_features(features), frame=frame, structures=structures,  # type: ignore[arg-type]
            search=SearchParams(method=method, sigma_max_deg=sigma_max, radius_factor=radius_factor,  # type: ignore[arg-type]
                                keep_best=keep_best),
            edges=EdgeParams(blur_sigma_px=blur_sigma, canny_low=canny_low, canny_high=canny_high,
                             sobel_aperture=sobel_aperture, undistort=undistort, high_percentile=canny_percentile,
                             source=edges,
                             fallback_percentile=EdgeParams.fallback_percentile if adapt_edges else None),
            refine=RefineParams(enabled=not no_refine),
            trust=dataclasses.replace(DRONE_TRUST, tolerance_deg=tolerance),
            horizon=HorizonParams(refraction_k=refraction),
            widths=WidthParams(estimate=not nominal_widths),
            keep_image=keep_image,
            search_axes=search_axes,
        )
    except InputError:
        raise
    except ValueError as e:
        raise InputError(option_message(str(e))) from None
    params.resolved_shore_height_m()
    return params


@dataclasses.dataclass(frozen=True)
class CorrectionOptions:
    """The correction options of ``correct`` and ``batch`` (an option group, see :func:`grouped`)."""

    shore_height: ShoreHeight = None
    geoid_height: GeoidHeight = None
    water_level: WaterLevel = CorrectParams.water_level_m
    features: Features = None
    method: MethodOpt = SearchParams.method.value
    sigma_max: SigmaMax = SearchParams.sigma_max_deg
    radius_factor: RadiusFactor = SearchParams.radius_factor
    keep_best: KeepBest = SearchParams.keep_best
    structures: StructuresOpt = CorrectParams.structures.value
    nominal_widths: NominalWidths = not WidthParams.estimate
    frame: Frame = CorrectParams.frame
    blur_sigma: BlurSigma = EdgeParams.blur_sigma_px
    canny_low: CannyLow = EdgeParams.canny_low
    canny_high: CannyHigh = EdgeParams.canny_high
    sobel_aperture: SobelAperture = EdgeParams.sobel_aperture
    no_refine: NoRefine = not RefineParams.enabled
    undistort: Undistort = EdgeParams.undistort
    adapt_edges: AdaptEdges = EdgeParams.fallback_percentile is not None
    tolerance: Tolerance = DRONE_TRUST.tolerance_deg
    refraction: Refraction = HorizonParams.refraction_k
    edges: EdgesOpt = EdgeParams.source
    search_axes: SearchAxesOpt = CorrectParams.search_axes

    def params(self, keep_image: bool) -> CorrectParams:
        """:class:`CorrectParams` of these values (InputError on a bad one)."""
        return correct_inputs(**dataclasses.asdict(self), keep_image=keep_image)


@dataclasses.dataclass(frozen=True)
class OverrideOptions:
    """The metadata overrides of ``correct`` and ``batch`` (an option group, see :func:`grouped`)."""

    lat: Lat = None
    lon: Lon = None
    alt: Alt = None
    yaw: Yaw = None
    pitch: Pitch = None
    roll: Roll = None
    camera: CameraFile = None
    poses: Poses = None
    height_datum: HeightDatum = None

    def overrides(self) -> Overrides:
        """The :class:`Overrides` these values give (the pose file is read here)."""
        return overrides(self.lat, self.lon, self.alt, self.yaw, self.pitch, self.roll, self.camera, self.poses,
                         self.height_datum)


GROUPS = (CorrectionOptions, OverrideOptions)


def grouped(command: Callable[..., Any]) -> Callable[..., Any]:
    """A command whose parameters annotated with an option group (:data:`GROUPS`) take the
    group's options: typer sees each field of the group as an option of its own (the
    field's Annotated alias and default), the command gets the group's dataclass."""
    hints = get_type_hints(command, include_extras=True)
    groups: dict[str, type] = {}
    params: list[inspect.Parameter] = []
    for p in inspect.signature(command).parameters.values():
        cls = hints.get(p.name)
        if cls in GROUPS:
            groups[p.name] = cls
            field_hints = get_type_hints(cls, include_extras=True)
            params += [inspect.Parameter(f.name, inspect.Parameter.KEYWORD_ONLY, annotation=field_hints[f.name],
                                         default=f.default) for f in dataclasses.fields(cls)]
        else:  # keyword-only, all of them: typer passes keywords, and defaults may then come in any order
            params.append(p.replace(annotation=hints.get(p.name, p.annotation), kind=inspect.Parameter.KEYWORD_ONLY))

    @functools.wraps(command)
    def run(**values):
        for name, cls in groups.items():
            values[name] = cls(**{f.name: values.pop(f.name, f.default) for f in dataclasses.fields(cls)})
        return command(**values)

    run.__signature__ = inspect.Signature(params)  # type: ignore[attr-defined]
    run.__annotations__ = {p.name: p.annotation for p in params}
    return run
