"""Ship commands: ``panorama`` (the chart as the mirror camera sees it) and ``locate`` (heading and position).

The options' defaults are the ship's parameter dataclasses' (:mod:`shoreviz.ship.params`, imported
without numpy); those of the camera (:class:`~shoreviz.cameras.mirror.MirrorCamera`) and of the
ship's state (:class:`~shoreviz.ship.state.ShipState`: pitch, roll), whose modules load numpy, are
written here and bound to those classes by tests/test_cli_defaults.py.
"""

import dataclasses
import math
from pathlib import Path

import typer
from rich.console import Console

from ..errors import InputError
from ..ship.params import LocateParams, PanoramaParams
from .base import app, err_console, fail, refuse_inputs_as_outputs, write_json
from .options import CannyHigh, CannyLow, NoRecording, option_message, parse_features

SIZE_HELP = "Image size W,H in pixels."
PANORAMA = PanoramaParams()
LOCATE = LocateParams()  # the defaults of locate's options


def parse_pair(value: str | None, flag: str, cast=float):
    """``A,B`` as a pair of numbers (None when not given); InputError naming ``flag`` otherwise."""
    if value is None:
        return None
    try:
        parts = [cast(x) for x in value.split(",")]
    except ValueError:
        raise InputError(f"{flag} must be two numbers 'A,B', not {value!r}") from None
    if len(parts) != 2:
        raise InputError(f"{flag} must be two numbers 'A,B', not {value!r}")
    if not all(math.isfinite(x) for x in parts):  # nan, inf: no option means them; nan passes every range check
        raise InputError(f"{flag} must be two finite numbers 'A,B', not {value!r}")
    return tuple(parts)


def _need(**values):
    missing = [f"--{k.replace('_', '-')}" for k, v in values.items() if v is None]
    if missing:
        raise InputError(f"missing parameters: give {' '.join(missing)}")


def mirror_camera(a, b, f, size, centre, mirror_image, camera_below, rim_px, inner_px, image_size=None):
    """The :class:`~shoreviz.cameras.mirror.MirrorCamera` of the command-line values."""
    from ..cameras.mirror import MirrorCamera

    _need(mirror_a=a, mirror_b=b, focal_px=f)
    wh = parse_pair(size, "--size", int) if size is not None else image_size
    if wh is None:
        raise InputError("missing parameters: give --size W,H")
    cx, cy = parse_pair(centre, "--centre") or (0.0, 0.0)
    try:
        return MirrorCamera(a, b, f, int(wh[0]), int(wh[1]), cx, cy, mirror_image, camera_below, rim_px, inner_px)
    except ValueError as e:
        raise InputError(f"mirror camera: {e}") from None


def ship_state(lat, lon, height, heading, pitch, roll):
    """The ship's reported state (position, camera height, heading, IMU pitch and roll)."""
    from ..ship.state import ShipState

    _need(lat=lat, lon=lon, height=height, heading=heading)
    return ShipState(lat, lon, height, heading % 360.0, pitch, roll)


def _pano_params(base: PanoramaParams, shore_height, geoid_height, water_level, features, refraction, marks):
    p = dataclasses.replace(base, shore_height_m=shore_height, geoid_height_m=geoid_height, water_level_m=water_level,
                            features=parse_features(features), refraction_k=refraction, marks=marks)
    p.resolved_shore_height_m()
    return p


# The options panorama and locate share, defined (and explained in --help) once.
_OPTS = dict(
    pitch=typer.Option(0.0, "--pitch", help="IMU pitch (deg, bow up > 0)."),
    roll=typer.Option(0.0, "--roll", help="IMU roll (deg, starboard down > 0)."),
    shore_height=typer.Option(None, "--shore-height", help="Ellipsoidal height of the water line (m)."),
    geoid_height=typer.Option(None, "--geoid-height", help="Geoid height (m); water line = geoid + water level."),
    water_level=typer.Option(PANORAMA.water_level_m, "--water-level",
                             help="Water level above the geoid (m), with --geoid-height."),
    mirror_a=typer.Option(None, "--mirror-a", help="Mirror semi-axis a (m)."),
    mirror_b=typer.Option(None, "--mirror-b", help="Mirror semi-axis b (m)."),
    focal_px=typer.Option(None, "--focal-px", help="Focal length of the camera at the second focus (px)."),
    centre=typer.Option(None, "--centre", help="Image centre offset cx,cy (px) from W/2,H/2."),
    mirror_image=typer.Option(False, "--mirror-image", help="The camera's image is mirrored (left-right)."),
    camera_below=typer.Option(False, "--camera-below", help="The camera looks up at the mirror (nadir at the centre)."),
    rim_px=typer.Option(None, "--rim-px", help="Image radius of the mirror rim (default: inscribed circle)."),
    inner_px=typer.Option(0.0, "--inner-px", help="Radius of the unusable centre disc (px)."),
    features=typer.Option(None, "--features", help="Chart features (S-57 COALNE,SLCONS default; LNDARE)."),
    refraction=typer.Option(PANORAMA.refraction_k, "--refraction-k", help="Refraction coefficient k (0 = geometric horizon)."),
    mask=typer.Option(None, "--mask", help="Ship-structure mask PNG (non-zero = ship)."),
)


@app.command()
def panorama(
    chart: Path = typer.Option(..., "--chart", help="S-57 cell or OGR vector file."),
    lat: float | None = typer.Option(None, "--lat", help="Ship (camera) latitude (deg)."),
    lon: float | None = typer.Option(None, "--lon", help="Ship longitude (deg)."),
    height: float | None = typer.Option(None, "--height", help="Ellipsoidal height of the mirror's viewpoint (m)."),
    heading: float | None = typer.Option(None, "--heading", help="Heading (deg, clockwise from true north)."),
    pitch: float = _OPTS["pitch"],
    roll: float = _OPTS["roll"],
    shore_height: float | None = _OPTS["shore_height"],
    geoid_height: float | None = _OPTS["geoid_height"],
    water_level: float = _OPTS["water_level"],
    mirror_a: float | None = _OPTS["mirror_a"],
    mirror_b: float | None = _OPTS["mirror_b"],
    focal_px: float | None = _OPTS["focal_px"],
    size: str | None = typer.Option(None, "--size", help=SIZE_HELP),
    centre: str | None = _OPTS["centre"],
    mirror_image: bool = _OPTS["mirror_image"],
    camera_below: bool = _OPTS["camera_below"],
    rim_px: float | None = _OPTS["rim_px"],
    inner_px: float = _OPTS["inner_px"],
    features: str | None = _OPTS["features"],
    marks: bool = typer.Option(PANORAMA.marks, "--marks", help="Also draw navigation marks (LIGHTS, BCNxxx, BOYxxx)."),
    refraction: float = _OPTS["refraction"],
    mask: Path | None = _OPTS["mask"],
    out: Path | None = typer.Option(None, "--out", help="PNG of the panorama (Fig. 5b); <out>.mercator.png gets Fig. 5a."),
    json_out: str | None = typer.Option(None, "--json", help="Write lines (feature, lonlat, uv), xi, gamma to PATH or '-'."),
    recording: Path | None = typer.Option(None, "--recording", help="Rerun recording of both views."),
):
    """Render the chart as the ship's panoramic mirror camera sees it (seed Fig. 5b), and in Mercator (5a)."""
    import cv2

    from ..io import atomic_write_bytes
    from ..ship.render import render_mercator, render_panorama
    from ..ship.scene import chart_scene, read_mask
    from ..ship.scene import panorama as make

    refuse_inputs_as_outputs({"--out": out, "--out (its .mercator.png)": out and out.with_name(out.stem + ".mercator.png"),
                   "--json": json_out, "--recording": recording}, {"chart": chart, "mask": mask})
    cam = mirror_camera(mirror_a, mirror_b, focal_px, size, centre, mirror_image, camera_below, rim_px, inner_px)
    state = ship_state(lat, lon, height, heading, pitch, roll)
    params = _pano_params(PANORAMA, shore_height, geoid_height, water_level, features, refraction, marks)
    m = read_mask(mask, cam) if mask else None
    scene = chart_scene(chart, state, cam, params)
    if scene.n_visible == 0:
        raise InputError(f"{chart}: no charted coast in view from ({state.lat_deg:.6f}, {state.lon_deg:.6f}) within "
                         f"{scene.range_m / 1000:.1f} km")
    pano = make(scene, cam, m)
    img = render_panorama(pano, m)
    merc = render_mercator(scene)
    if out is not None:
        atomic_write_bytes(out, cv2.imencode(".png", img)[1].tobytes())
        atomic_write_bytes(out.with_name(out.stem + ".mercator.png"), cv2.imencode(".png", merc)[1].tobytes())
    if json_out:
        write_json(json_out, pano.as_dict())
    if recording is not None:
        from ..recording.ship import record_panorama

        record_panorama(recording, pano, img, merc)
    con = err_console if json_out == "-" else Console()
    con.print(f"{len(pano.polylines)} visible chart lines ({sum(len(uv) for _, _, uv in pano.polylines)} points), "
              f"{len(pano.marks)} marks; horizon {scene.horizon_m / 1000:.1f} km; xi {cam.xi:.4f}, gamma "
              f"{cam.gamma_px:.1f} px" + (f"; wrote {out}" if out else ""), highlight=False)


def result_table(result, console: Console, truth=None) -> None:
    """A ``locate`` result as people read it: heading and position, initial and corrected, and warnings."""
    from rich.table import Table

    s, c = result.setup.initial, result.corrected
    t = Table(title=f"{Path(result.setup.image).name}: status [bold]{result.status}[/]")
    for col in ("quantity", "initial", "corrected", "correction", "std"):
        t.add_column(col, justify="left" if col == "quantity" else "right")
    if truth is not None:
        t.add_column("true", justify="right")
        t.add_column("error", justify="right")
    std = result.observability.std_dict() if result.observability is not None else {}
    d = result.correction or {}
    rows = [("heading (deg)", s.heading_deg, c.heading_deg if c else None, d.get("heading_deg"), std.get("heading_deg"))]
    if result.params.solve_position:
        rows += [("east (m)", 0.0, d.get("east_m"), d.get("east_m"), std.get("east_m")),
                 ("north (m)", 0.0, d.get("north_m"), d.get("north_m"), std.get("north_m"))]
    for i, (name, a, b, dd, sd) in enumerate(rows):
        row = [name, f"{a:.4f}", "-" if b is None else f"{b:.4f}", "-" if dd is None else f"{dd:+.4f}",
               "-" if sd is None else f"{sd:.4f}"]
        if truth is not None:
            tv = truth[i]
            err = None if b is None else ((b - tv + 180.0) % 360.0 - 180.0 if i == 0 else b - tv)
            row += [f"{tv:.4f}", "-" if err is None else f"{err:+.4f}"]
        t.add_row(*row)
    console.print(t)
    tr = getattr(result, "trust", None)
    if tr is not None:  # the one verdict's measurements (shoreviz/matcher/trust.py)
        console.print(f"trust: valley half-width {tr.valley_halfwidth_deg:.4f} deg (tolerance {tr.tolerance_deg:g}); "
                      f"runner-up ratio {tr.ambiguity.runner_up_ratio:.2f}; match {100 * tr.match_share:.0f}% within "
                      f"{tr.match_radius_px:g} px", highlight=False)
    contrast = getattr(result, "edge_contrast", float("nan"))
    if contrast == contrast:  # not NaN: an answer
        console.print(f"edges: the chart line's {contrast:.1f} times the image's median gradient (at least "
                      f"{result.params.min_edge_contrast:g})", highlight=False)
    for w in result.warnings:
        console.print(f"[bold yellow]warning[/] [{w.code}] {w.message}", highlight=False)
    console.print(f"{len(result.iterations)} iterations, {result.timings_s.get('total', float('nan')):.2f} s",
                  highlight=False)


def run_locate(image, chart, camera, state, params, rec_path):
    """``locate`` with a :class:`ShipRecorder` when ``rec_path`` is set; no partial file on failure."""
    from ..ship.locate import locate

    if rec_path is None:
        return locate(image, chart, camera, state, params)
    from ..recording.ship import ShipRecorder

    recorder = ShipRecorder(rec_path, solve_position=params.solve_position)
    try:
        return locate(image, chart, camera, state, params, observers=[recorder])
    finally:
        recorder.close(keep=False)


@app.command()
def locate(
    image: Path = typer.Argument(..., help="Panoramic mirror-camera image."),
    chart: Path = typer.Option(..., "--chart", help="S-57 cell or OGR vector file."),
    lat: float | None = typer.Option(None, "--lat", help="Reported latitude (deg)."),
    lon: float | None = typer.Option(None, "--lon", help="Reported longitude (deg)."),
    height: float | None = typer.Option(None, "--height", help="Ellipsoidal height of the mirror's viewpoint (m)."),
    heading: float | None = typer.Option(None, "--heading", help="Reported heading (deg, clockwise from north)."),
    pitch: float = _OPTS["pitch"],
    roll: float = _OPTS["roll"],
    shore_height: float | None = _OPTS["shore_height"],
    geoid_height: float | None = _OPTS["geoid_height"],
    water_level: float = _OPTS["water_level"],
    mirror_a: float | None = _OPTS["mirror_a"],
    mirror_b: float | None = _OPTS["mirror_b"],
    focal_px: float | None = _OPTS["focal_px"],
    size: str | None = typer.Option(None, "--size", help=SIZE_HELP + " Default: the image's; checked when given."),
    centre: str | None = _OPTS["centre"],
    mirror_image: bool = _OPTS["mirror_image"],
    camera_below: bool = _OPTS["camera_below"],
    rim_px: float | None = _OPTS["rim_px"],
    inner_px: float = _OPTS["inner_px"],
    mask: Path | None = _OPTS["mask"],
    solve: str = typer.Option(LOCATE.solve, "--solve", help="heading, or heading,position (+-100 m)."),
    sigma_max: float = typer.Option(LOCATE.search.sigma_max_deg, "--sigma-max", help="Heading search range (deg, at most 180): the first level's headings lie within +- this, the answer "
         "within about twice it; position +- 10 m per deg."),
    features: str | None = _OPTS["features"],
    refraction: float = _OPTS["refraction"],
    canny_low: CannyLow = LOCATE.edges.canny_low,
    canny_high: CannyHigh = LOCATE.edges.canny_high,
    json_out: str | None = typer.Option(None, "--json", help="Write the result as JSON to PATH or '-'."),
    recording: Path | None = typer.Option(None, "--recording", help="Rerun recording (default: recordings/<image stem>.rrd)."),
    no_recording: NoRecording = False,
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No table."),
):
    """A ship's heading (and position) from one panoramic image matched to the chart; every iteration recorded."""
    import cv2

    from ..ship.scene import check_image_file

    check_image_file(image)  # missing, a folder, a JPEG cut short: say so
    probe = cv2.imread(str(image), cv2.IMREAD_UNCHANGED)
    if probe is None:
        raise InputError(f"{image}: not a readable image")
    cam = mirror_camera(mirror_a, mirror_b, focal_px, size, centre, mirror_image, camera_below, rim_px, inner_px,
                  image_size=(probe.shape[1], probe.shape[0]))
    del probe
    state = ship_state(lat, lon, height, heading, pitch, roll)
    try:
        search = dataclasses.replace(LOCATE.search, sigma_max_deg=sigma_max)
    except ValueError as e:  # the matcher's own check (a positive range)
        fail(f"--sigma-max {sigma_max:g}: {e}")
    try:
        # the options change these fields of the defaults, the rest stays
        params = dataclasses.replace(
            LOCATE, panorama=_pano_params(LOCATE.panorama, shore_height, geoid_height, water_level, features,
                                          refraction, LOCATE.panorama.marks),
            solve=solve.replace(" ", ""), search=search,
            edges=dataclasses.replace(LOCATE.edges, canny_low=canny_low, canny_high=canny_high),
            mask=str(mask) if mask else None, keep_image=not no_recording)
    except ValueError as e:
        fail(option_message(str(e)))
    rec_path = None if no_recording else (recording or Path("recordings") / f"{image.stem}.rrd")
    refuse_inputs_as_outputs({"--json": json_out, "--recording": rec_path}, {"image": image, "chart": chart, "mask": mask})
    from ..io import remove_orphans_beside

    remove_orphans_beside(rec_path, json_out)
    result = run_locate(image, chart, cam, state, params, rec_path)
    if json_out:
        write_json(json_out, result.as_dict())
    if not quiet:
        con = err_console if json_out == "-" else Console()
        result_table(result, con)
        if rec_path is not None:
            con.print(f"recording: {rec_path}  (open it with: shoreviz view {rec_path})", highlight=False)
    raise typer.Exit(result.exit_code)
