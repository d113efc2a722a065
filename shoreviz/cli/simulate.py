"""The synthetic-scene commands: simulate, simulate-panorama (one image with known truth) and demo (the embedded default).

The only commands that import :mod:`shoreviz.synthetic` (a test fixture, outside the library).
"""

import math
from pathlib import Path
from typing import Annotated, Optional

import typer
from rich.console import Console

from .base import app, fail, refuse_inputs_as_outputs, write_json
from .drone import angle_table, run_recorded
from .ship import SIZE_HELP, mirror_camera, parse_pair, result_table, run_locate, ship_state

#: the files ``demo --out`` (and ``demo --ship --out``) keeps in its folder, the chart first
DEMO_FILES = ("demo_harbour.geojson", "demo_photo.jpg", "demo_photo.json")
SHIP_DEMO_FILES = ("demo_bay.geojson", "demo_panorama.jpg", "demo_panorama.mask.png", "demo_panorama.truth.json",
                   "demo_panorama.json")


def check_seed(seed: int) -> None:
    """A random seed is a non-negative integer (numpy's generators refuse others with a traceback)."""
    if seed < 0:
        fail(f"--seed must be a non-negative integer, not {seed}")


def make_folder(folder: Path, option: str, first: str) -> None:
    """Create the output folder ``folder`` (``option``'s): exit 2 when a file is in its place, the
    one-line OutputError (exit 5) naming the folder and ``first``, the file it was to get, when it
    cannot be created."""
    if folder.exists() and not folder.is_dir():
        fail(f"{folder}: {option} names a file, not a folder; give a folder (new or existing) to keep the files in")
    from ..io import output_error

    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise output_error(e, folder / first) from e


@app.command()
def simulate(
    out: Annotated[Path, typer.Argument(help="JPEG to write (a <name>.truth.json is written beside it).")],
    chart: Annotated[Optional[Path], typer.Option("--chart", help="S-57 cell to render (LNDARE land, SLCONS structures); default: the built-in demo harbour.")] = None,
    lat: Annotated[Optional[float], typer.Option("--lat", help="Camera latitude (deg); default: the demo harbour.")] = None,
    lon: Annotated[Optional[float], typer.Option("--lon", help="Camera longitude (deg).")] = None,
    height: Annotated[float, typer.Option("--height", help="Height of the camera above the shoreline (m).")] = 100.0,
    shore_height: Annotated[Optional[float], typer.Option("--shore-height", help="Ellipsoidal height of the shoreline (m); default 29.27 for the demo, 0 for a chart.")] = None,
    yaw: Annotated[float, typer.Option("--yaw", help="True yaw (deg).")] = 0.0,
    pitch: Annotated[float, typer.Option("--pitch", help="True pitch (deg), paper convention: 0 = nadir.")] = 0.0,
    roll: Annotated[float, typer.Option("--roll", help="True roll (deg).")] = 0.0,
    ins_error: Annotated[str, typer.Option("--ins-error", help="Yaw,pitch,roll errors (deg) added to the angles written in the XMP.")] = "1.0,-0.5,0.5",
    dewarped: Annotated[bool, typer.Option("--dewarped", help="Write an already undistorted photo (DewarpFlag = 1).")] = False,
    clutter: Annotated[bool, typer.Option("--clutter/--no-clutter", help="Buildings, ships, glint and noise.")] = True,
    seed: Annotated[int, typer.Option("--seed", help="Random seed of the clutter.")] = 0,
) -> None:
    """Render a synthetic DJI photo of a chart with known true angles."""
    if not height > 0:
        fail(f"--height must be above 0 (m above the shoreline), not {height}")
    check_seed(seed)
    refuse_inputs_as_outputs({"OUT": out, "OUT's .truth.json": out.with_suffix(".truth.json")}, {"chart": chart})
    from ..synthetic import Pose, RenderParams, scene_for, simulate_photo

    try:
        err = tuple(float(x) for x in ins_error.split(","))
        if len(err) != 3:
            raise ValueError
    except ValueError:
        fail(f"--ins-error must be three numbers 'yaw,pitch,roll', not {ins_error!r}")
    try:
        scene, lat, lon, sh = scene_for(chart, lat, lon, shore_height)
    except ValueError as e:
        fail(str(e))
    truth = Pose(lat, lon, sh + height, yaw, pitch, roll)
    sp = simulate_photo(out, scene, truth, err, dewarp_flag=int(dewarped),
                        params=RenderParams(clutter=clutter), seed=seed)
    truth_path = out.with_suffix(".truth.json")
    write_json(str(truth_path), sp.as_dict())
    Console().print(f"wrote {out} and {truth_path}")


@app.command()
def demo(
    out: Annotated[Optional[Path], typer.Option("--out", help="Folder to keep the generated chart and photo (default: a temporary folder).")] = None,
    seed: Annotated[int, typer.Option("--seed", help="Random seed of the scene's clutter and INS errors.")] = 7,
    recording: Annotated[Path, typer.Option("--recording", help="Rerun recording to leave.")] = Path("recordings") / "demo.rrd",
    no_recording: Annotated[bool, typer.Option("--no-recording", help="Do not write a recording.")] = False,
    ship: Annotated[bool, typer.Option("--ship", help="The ship case: a generated bay, a mirror panorama, its heading located (recording demo_ship.rrd beside --recording).")] = False,
) -> None:
    """Generate a harbour chart and a photo of it, correct the photo, print true vs corrected angles."""
    from ..drone.params import CorrectParams
    from ..drone.resolve import Overrides
    from ..synthetic import demo_case

    check_seed(seed)
    rec_path = None if no_recording else (recording.with_name("demo_ship.rrd") if ship else recording)
    names = SHIP_DEMO_FILES if ship else DEMO_FILES
    if out is not None and out.exists() and not out.is_dir():
        fail(f"{out}: --out names a file, not a folder; give a folder (new or existing) to keep the files in")
    refuse_inputs_as_outputs({"--recording": rec_path,
                              **({} if out is None else {f"--out's {n}": out / n for n in names})}, {})
    if ship:
        raise typer.Exit(run_ship_demo(out, seed, rec_path))
    console = Console()
    import tempfile

    with tempfile.TemporaryDirectory(prefix="shoreviz-demo-") as tmp:
        folder = Path(tmp) if out is None else out
        make_folder(folder, "--out", names[0])
        console.print("rendering a 5472 x 3648 photo of a generated harbour ...")
        case = demo_case(folder, seed)
        e = case.ins_error_deg
        console.print(f"INS errors yaw {e[0]:+.3f}, pitch {e[1]:+.3f}, roll {e[2]:+.3f} deg; shoreviz correct "
                      f"{case.photo_path.name} --chart {case.chart_path.name} --geoid-height {case.geoid_height_m}")
        params = CorrectParams(geoid_height_m=case.geoid_height_m, keep_image=rec_path is not None)
        result = run_recorded(case.photo_path, case.chart_path, params, Overrides(), rec_path)
        angle_table(result, console, truth=case.truth.angles())
        if rec_path is not None:
            console.print(f"recording: {rec_path}  (open it with: shoreviz view {rec_path}, or add --web)",
                          highlight=False)
        if out is not None:
            write_json(str(folder / "demo_photo.json"), result.as_dict())
            console.print(f"kept the chart, photo and result in {folder}")
    raise typer.Exit(result.exit_code)


SIM_MAX_SIDE_PX = 4096
"""simulate-panorama's largest image side (px): its ray tracer holds about 125 bytes per pixel at once (measured:
0.42 GB at 1600 x 1600, 1.39 GB at 3200 x 3200), 2.2 GB at 4096; a 20000 x 20000 image was killed for memory."""

PANO_SUFFIXES = (".jpg", ".jpeg")


@app.command("simulate-panorama")
def simulate_panorama_cmd(
    out: Path = typer.Argument(..., help="JPEG to write, named .jpg or .jpeg (OUT.truth.json, OUT.mask.png beside "
                                         "it; without --chart also OUT.chart.geojson, the demo bay)."),
    chart: Path | None = typer.Option(None, "--chart", help="S-57 cell or OGR file to render (default: the demo bay)."),
    lat: float | None = typer.Option(None, "--lat", help="Ship (camera) latitude (deg; default: the demo bay's)."),
    lon: float | None = typer.Option(None, "--lon", help="Ship longitude (deg)."),
    height: float = typer.Option(15.0, "--height", help="Camera height above the water line (m), not ellipsoidal as "
                                                     "locate's --height: that is this plus --shore-height."),
    heading: float = typer.Option(0.0, "--heading", help="True heading (deg, clockwise from north)."),
    pitch: float = typer.Option(0.0, "--pitch", help="IMU pitch (deg, bow up > 0)."),
    roll: float = typer.Option(0.0, "--roll", help="IMU roll (deg, starboard down > 0)."),
    shore_height: float = typer.Option(0.0, "--shore-height", help="Ellipsoidal height of the water line (m)."),
    heading_error: float = typer.Option(2.0, "--heading-error", help="Error (deg) added to the reported heading."),
    position_error: str = typer.Option("0,0", "--position-error", help="Error E,N (m) added to the reported position."),
    mirror_a: float = typer.Option(0.0281, "--mirror-a", help="Mirror semi-axis a (m)."),
    mirror_b: float = typer.Option(0.0234, "--mirror-b", help="Mirror semi-axis b (m)."),
    focal_px: float = typer.Option(2252.0, "--focal-px", help="Focal length of the camera at the second focus (px)."),
    size: str = typer.Option("1600,1600", "--size", help=SIZE_HELP + f" At most {SIM_MAX_SIDE_PX} a side."),
    inner_px: float = typer.Option(70.0, "--inner-px", help="Radius of the centre disc the camera's own image hides (px)."),
    clutter: bool = typer.Option(True, "--clutter/--no-clutter", help="Other ships and sun glint."),
    seed: int = typer.Option(0, "--seed", help="Random seed (0 or more)."),
):
    """Render a synthetic panoramic mirror-camera image of a charted coast, with its truth."""
    import tempfile

    from ..errors import InputError
    from ..ship.scene import PanoramaParams, chart_scene
    from ..synthetic.panorama import PanoRenderParams, simulate_panorama, write_all, write_demo_chart

    refuse_inputs_as_outputs({"OUT": out}, {"chart": chart})  # a folder, or the chart, named as OUT: said first
    if out.suffix.lower() not in PANO_SUFFIXES:
        fail(f"{out}: OUT must be named .jpg or .jpeg (simulate-panorama writes a JPEG), not {out.suffix or 'no suffix'}")
    check_seed(seed)
    if not height > 0:
        fail(f"--height must be above 0 (m above the water line), not {height:g}")
    side = parse_pair(size, "--size", int)
    if max(side) > SIM_MAX_SIDE_PX:
        fail(f"--size {size}: simulate-panorama renders at most {SIM_MAX_SIDE_PX} px a side (its ray tracer needs "
             f"about 125 bytes per pixel)")
    err = parse_pair(position_error, "--position-error")
    if not math.isfinite(heading_error):
        fail(f"--heading-error must be a finite number, not {heading_error}")
    side_files = {"OUT's .truth.json": out.with_name(out.stem + ".truth.json"),
                  "OUT's .mask.png": out.with_name(out.stem + ".mask.png")}
    demo_chart = out.with_name(out.stem + ".chart.geojson") if chart is None else None
    if demo_chart is not None:
        side_files["OUT's .chart.geojson"] = demo_chart
    refuse_inputs_as_outputs({"OUT": out, **side_files}, {"chart": chart})
    cam = mirror_camera(mirror_a, mirror_b, focal_px, size, None, False, False, None, inner_px)
    with tempfile.TemporaryDirectory(prefix="shoreviz-simpano-") as tmp:
        render_chart: Path
        if chart is not None:
            render_chart = chart
        else:  # the demo bay, written beside OUT only when the panorama is
            render_chart, origin = write_demo_chart(Path(tmp) / "demo.chart.geojson")
            lat = origin[0] if lat is None else lat
            lon = origin[1] if lon is None else lon
        state = ship_state(lat, lon, shore_height + height, heading, pitch, roll)
        # the scenes locate refuses (on land, off the chart, no coast in view), refused before rendering
        scene = chart_scene(render_chart, state, cam, PanoramaParams(shore_height_m=shore_height))
        if scene.n_visible == 0:
            raise InputError(f"{render_chart if chart is not None else 'the demo bay'}: no charted coast in view from "
                             f"({state.lat_deg:.6f}, {state.lon_deg:.6f}) within {scene.range_m / 1000:.1f} km")
        sim = simulate_panorama(out, render_chart, state, shore_height, cam, heading_error, err,
                                PanoRenderParams(clutter=clutter), seed=seed, chart_name=demo_chart)
        if demo_chart is not None:
            try:
                write_all([(demo_chart, Path(render_chart).read_bytes())])
            except BaseException:
                for p in (out, *side_files.values()):
                    p.unlink(missing_ok=True)
                raise
    r = sim.reported
    truth_file, mask_file = side_files["OUT's .truth.json"], side_files["OUT's .mask.png"]
    Console().print(f"wrote {out}, {truth_file}{', ' + str(mask_file) if sim.mask else ''}"
                    f"{', ' + str(demo_chart) if demo_chart else ''}; reported heading {r.heading_deg:.3f}, "
                    f"lat {r.lat_deg:.7f}, lon {r.lon_deg:.7f}", highlight=False)


def run_ship_demo(out: Path | None, seed: int, recording: Path | None) -> int:
    """``shoreviz demo --ship``: a generated bay, a simulated panorama, its heading located."""
    import numpy as np

    from ..ship.locate import LocateParams
    from ..ship.scene import PanoramaParams
    from ..synthetic.panorama import DEMO_CAMERA, ship_demo_case, simulate_panorama

    console = Console()
    tmp = None
    if out is None:
        import tempfile

        tmp = tempfile.TemporaryDirectory(prefix="shoreviz-ship-demo-")
        folder = Path(tmp.name)
    else:
        folder = out
        make_folder(folder, "--out", SHIP_DEMO_FILES[0])
    try:
        case = ship_demo_case(folder / "demo_bay.geojson", np.random.default_rng(seed))
        chart, truth, herr, perr = case.chart, case.truth, case.heading_error_deg, case.position_error_m
        image = folder / "demo_panorama.jpg"
        console.print(f"rendering a {DEMO_CAMERA.width_px} x {DEMO_CAMERA.height_px} mirror panorama of a generated "
                      f"bay; reported heading off by {herr:+.2f} deg, position by ({perr[0]:+.1f}, {perr[1]:+.1f}) m")
        sim = simulate_panorama(image, chart, truth, 0.0, DEMO_CAMERA, herr, perr, seed=seed)
        console.print(f"shoreviz locate {image.name} --chart {chart.name} --solve {case.solve} ...", highlight=False)
        params = LocateParams(panorama=PanoramaParams(shore_height_m=0.0), solve=case.solve, mask=sim.mask,
                              keep_image=recording is not None)
        result = run_locate(image, chart, DEMO_CAMERA, sim.reported, params, recording)
        true_off = (-perr[0], -perr[1])
        result_table(result, console, truth=(truth.heading_deg, *true_off))
        if recording is not None:
            console.print(f"recording: {recording}  (open it with: shoreviz view {recording})", highlight=False)
        if out is not None:
            write_json(str(folder / "demo_panorama.json"), result.as_dict())
            console.print(f"kept the chart, image and result in {folder}", highlight=False)
        return result.exit_code
    finally:
        if tmp is not None:
            tmp.cleanup()
