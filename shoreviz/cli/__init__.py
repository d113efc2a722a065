"""The ``shoreviz`` command line: thin wrappers over the library functions."""

from __future__ import annotations

import inspect
import json
import sys
import tempfile
from collections import Counter
from pathlib import Path
from typing import Optional

import typer
from rich.console import Console
from rich.markup import escape
from rich.progress import ProgressColumn
from rich.table import Table
from rich.text import Text

from ..errors import InputError, ShorevizError

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="Correct a drone camera's yaw, pitch and roll by matching an ENC shoreline to the photo's edges.")

err_console = Console(stderr=True)


def _fail(message: str, code: int = 2):
    err_console.print(f"[bold red]shoreviz: error:[/] {escape(message)}", highlight=False, soft_wrap=True)
    raise typer.Exit(code)


def _features(value: Optional[str]):
    if value is None:
        return None
    names = tuple(v.strip() for v in value.split(",") if v.strip())
    if not names:
        raise InputError("--features needs at least one name")
    return names


def _write_json(path: str, data: dict):
    text = json.dumps(data, indent=2, allow_nan=False)
    if path == "-":
        sys.stdout.write(text + "\n")
        return
    from ..io import atomic_write_bytes

    atomic_write_bytes(path, (text + "\n").encode())


def _angle_table(result, console: Console, truth=None):
    t = Table(title=f"{Path(result.setup.photo).name}: status [bold]{result.status}[/]")
    t.add_column("angle")
    t.add_column("initial (deg)", justify="right")
    t.add_column("corrected (deg)", justify="right")
    t.add_column("correction (deg)", justify="right")
    if truth is not None:
        t.add_column("true (deg)", justify="right")
        t.add_column("error (deg)", justify="right")
    corr, dlt = result.corrected_deg, result.correction_deg
    for i, name in enumerate(("yaw", "pitch", "roll")):
        row = [name, f"{result.setup.initial_deg[i]:.4f}",
               f"{corr[i]:.4f}" if corr else "-", f"{dlt[i]:+.4f}" if dlt else "-"]
        if truth is not None:
            from ..frames import wrap_deg

            row += [f"{float(wrap_deg(truth[i])) if i == 0 else truth[i]:.4f}", f"{float(wrap_deg(corr[i] - truth[i])):+.4f}" if corr else "-"]
        t.add_row(*row)
    console.print(t)
    if result.iterations:
        last = result.iterations[-1]
        console.print(f"{len(result.iterations)} iterations (sigma {result.iterations[0].sigma_deg:g} -> "
                      f"{last.sigma_deg:.4g} deg, radius {last.radius_px:.2f} px); last: {last.n_found} of "
                      f"{last.n_seeking} chart points found, mean d_min {last.d_min_mean_px:.2f} px; "
                      f"{result.timings_s.get('total', float('nan')):.2f} s", highlight=False)
    if result.observability is not None:
        sd = result.observability.std_deg
        console.print("std (deg): " + ", ".join(f"{n} {s:.4f}" for n, s in zip(("yaw", "pitch", "roll"), sd)),
                      highlight=False)
    seen = [w for w in result.structures if w.in_view]
    if seen:
        by = {src: sum(w.source == src for w in seen) for src in ("photo", "chart", "nominal")}
        shown = ", ".join(f"{w.width_m:.2f} m {w.source}" for w in seen[:6]) + (" ..." if len(seen) > 6 else "")
        console.print(f"structures in view: {len(seen)} two-sided ({', '.join(f'{n} {k}' for k, n in by.items() if n)}"
                      f"): {shown}", highlight=False)
    if result.status == "degenerate":
        from rich.panel import Panel

        console.print(Panel("[bold]DEGENERATE[/]: one combination of the angles is not determined by this photo; "
                            "the corrected angles above are unreliable in that direction (see the warnings).",
                            style="bold red"))
    for w in result.warnings:
        console.print(f"[bold yellow]warning[/] [{w.code}] {w.message}", highlight=False)


@app.command()
def correct(
    photo: Path = typer.Argument(..., help="Drone photo (JPEG with DJI XMP, or give the values below)."),
    chart: Path = typer.Option(..., "--chart", help="S-57 cell (.000; updates beside it are applied) or any OGR vector file of shoreline lines / land polygons."),
    shore_height: Optional[float] = typer.Option(None, "--shore-height", help="Ellipsoidal height (m) of the charted shoreline."),
    geoid_height: Optional[float] = typer.Option(None, "--geoid-height", help="Geoid height (m) at the site; shoreline = geoid + water level."),
    water_level: float = typer.Option(0.0, "--water-level", help="Water level above the geoid (m), with --geoid-height."),
    json_out: Optional[str] = typer.Option(None, "--json", help="Write the result as JSON to PATH, or '-' for stdout."),
    features: Optional[str] = typer.Option(None, "--features", help="Comma-separated shoreline features: S-57 COALNE,SLCONS (default) or LNDARE (land border without cell edges); layer names for other files."),
    method: str = typer.Option("robust", "--method", help="robust (default) or paper (the literal Algorithm 1)."),
    sigma_max: float = typer.Option(3.0, "--sigma-max", help="Largest expected angle error (deg): the first search level."),
    radius_factor: float = typer.Option(0.75, "--radius-factor", help="Neighbourhood radius l = factor * sigma / r_nom (eq. 17)."),
    keep_best: int = typer.Option(4, "--keep-best", help="Candidates kept per level (robust method)."),
    structures: str = typer.Option("two-sided", "--structures", help="Line-charted piers and breakwaters off the land border: two-sided (their two sides, at the chart's HORWID or a width estimated from the photo) or centre (the charted line, as the paper)."),
    nominal_widths: bool = typer.Option(False, "--nominal-widths", help="Two-sided structures at the nominal width of their CATSLC instead of a width estimated from the photo."),
    frame: str = typer.Option("geodetic", "--frame", help="Local level frame: geodetic (ellipsoid normal) or geocentric (the paper's eq. 3-5)."),
    lat: Optional[float] = typer.Option(None, "--lat", help="Camera latitude (deg), overrides the metadata."),
    lon: Optional[float] = typer.Option(None, "--lon", help="Camera longitude (deg)."),
    alt: Optional[float] = typer.Option(None, "--alt", help="Camera ellipsoidal height (m)."),
    yaw: Optional[float] = typer.Option(None, "--yaw", help="Yaw (deg): azimuth of image-up."),
    pitch: Optional[float] = typer.Option(None, "--pitch", help="Pitch (deg), paper convention: 0 = nadir (DJI gimbal pitch + 90)."),
    roll: Optional[float] = typer.Option(None, "--roll", help="Roll (deg), > 0 = right side down."),
    camera: Optional[Path] = typer.Option(None, "--camera", help="Camera file: JSON with fx, fy, cx, cy, k1, k2, p1, p2, k3 (and width, height), or a DewarpData string."),
    blur_sigma: float = typer.Option(1.0, "--blur-sigma", help="Gaussian blur sigma (px) before Canny."),
    canny_low: float = typer.Option(150.0, "--canny-low"),
    canny_high: float = typer.Option(225.0, "--canny-high"),
    sobel_aperture: int = typer.Option(3, "--sobel-aperture", help="Sobel kernel size used by Canny (3, 5 or 7)."),
    recording: Optional[Path] = typer.Option(None, "--recording", help="Rerun recording to write (default: recordings/<photo stem>.rrd)."),
    no_recording: bool = typer.Option(False, "--no-recording", help="Do not write a recording."),
    record_all_candidates: bool = typer.Option(False, "--record-all-candidates", help="Also record the projected line of every candidate (large files; deep debugging)."),
    no_refine: bool = typer.Option(False, "--no-refine", help="Keep the pure brute-force answer (no continuous refinement)."),
    undistort: Optional[bool] = typer.Option(None, "--undistort/--no-undistort", help="Undistort the photo before edge detection (default for --method paper) or project the chart through the lens (default for robust)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No table."),
):
    """Correct one photo's yaw, pitch and roll against a chart; record every iteration to Rerun."""
    params, ov = _correct_inputs(locals())
    rec_path = None if no_recording else (recording or Path("recordings") / f"{photo.stem}.rrd")
    result = _run_recorded(photo, chart, params, ov, rec_path, record_all_candidates)
    if json_out:
        _write_json(json_out, result.as_dict())
    if not quiet:
        con = err_console if json_out == "-" else Console()
        _angle_table(result, con)
        if rec_path is not None:
            con.print(f"recording: {rec_path}  (open it with: shoreviz view {rec_path})", highlight=False)
    raise typer.Exit(result.exit_code)


def _correct_inputs(o: dict):
    """(CorrectParams, Overrides) from the values of ``correct``'s options, by parameter name."""
    from ..edges import EdgeParams
    from ..pipeline import CorrectParams, Overrides
    from ..refine import RefineParams
    from ..search import SearchParams
    from ..structures import WidthParams

    try:
        params = CorrectParams(
            shore_height_m=o["shore_height"], geoid_height_m=o["geoid_height"], water_level_m=o["water_level"],
            features=_features(o["features"]), frame=o["frame"], structures=o["structures"],
            search=SearchParams(method=o["method"], sigma_max_deg=o["sigma_max"], radius_factor=o["radius_factor"],
                                keep_best=o["keep_best"]),
            edges=EdgeParams(blur_sigma_px=o["blur_sigma"], canny_low=o["canny_low"], canny_high=o["canny_high"],
                             sobel_aperture=o["sobel_aperture"], undistort=o["undistort"]),
            refine=RefineParams(enabled=not o["no_refine"]),
            widths=WidthParams(estimate=not o["nominal_widths"]),
        )
    except ValueError as e:
        _fail(str(e))
    params.resolved_shore_height_m()
    ov = Overrides(lat_deg=o["lat"], lon_deg=o["lon"], alt_m=o["alt"], yaw_deg=o["yaw"], pitch_deg=o["pitch"],
                   roll_deg=o["roll"], camera_file=str(o["camera"]) if o["camera"] else None)
    return params, ov


def _run_recorded(photo, chart, params, overrides, rec_path, record_all_candidates=False):
    """Run ``correct`` with a Recorder observer when ``rec_path`` is set; no partial file on failure."""
    from ..pipeline import correct as run

    if rec_path is None:
        return run(photo, chart, params, overrides)
    from ..recording import Recorder

    recorder = Recorder(rec_path, record_all_candidates=record_all_candidates)
    try:
        return run(photo, chart, params, overrides, observers=[recorder])
    finally:
        recorder.close(keep=False)  # no-op when the run finished (the file is already in place)


@app.command()
def view(
    path: Path = typer.Argument(..., help="Recording (.rrd) written by correct or demo."),
    web: bool = typer.Option(False, "--web", help="Serve the web viewer on localhost and print its address."),
    web_port: int = typer.Option(9090, "--web-port"),
    grpc_port: int = typer.Option(9876, "--grpc-port"),
):
    """Open a recording in the Rerun viewer."""
    from ..recording import open_viewer

    if not path.is_file():
        _fail(f"{path}: no such recording")
    raise typer.Exit(open_viewer(path, web=web, web_port=web_port, grpc_port=grpc_port))


@app.command("check-shape")
def check_shape_cmd(
    photo: Optional[Path] = typer.Argument(None, help="Photo to read the position and angles from (optional: give them below when planning)."),
    chart: Path = typer.Option(..., "--chart", help="S-57 cell or OGR vector file."),
    shore_height: Optional[float] = typer.Option(None, "--shore-height", help="Ellipsoidal height (m) of the charted shoreline."),
    geoid_height: Optional[float] = typer.Option(None, "--geoid-height"),
    water_level: float = typer.Option(0.0, "--water-level"),
    lat: Optional[float] = typer.Option(None, "--lat"),
    lon: Optional[float] = typer.Option(None, "--lon"),
    alt: Optional[float] = typer.Option(None, "--alt", help="Camera ellipsoidal height (m)."),
    yaw: Optional[float] = typer.Option(None, "--yaw"),
    pitch: Optional[float] = typer.Option(None, "--pitch", help="Paper convention: 0 = nadir (default 0 without a photo)."),
    roll: Optional[float] = typer.Option(None, "--roll", help="Default 0 without a photo."),
    camera: Optional[Path] = typer.Option(None, "--camera", help="Camera file (default without a photo: the paper's FC6310R)."),
    features: Optional[str] = typer.Option(None, "--features"),
    structures: str = typer.Option("two-sided", "--structures"),
    json_out: Optional[str] = typer.Option(None, "--json", help="Write the measures as JSON to PATH or '-'."),
):
    """Before any photo exists: is the charted shoreline in view too straight to trust?"""
    from ..pipeline import CorrectParams, Overrides, plan_view, shape_warning

    if photo is None:
        pitch = 0.0 if pitch is None else pitch
        roll = 0.0 if roll is None else roll
    params = CorrectParams(shore_height_m=shore_height, geoid_height_m=geoid_height, water_level_m=water_level,
                           features=_features(features), structures=structures)
    ov = Overrides(lat_deg=lat, lon_deg=lon, alt_m=alt, yaw_deg=yaw, pitch_deg=pitch, roll_deg=roll,
                   camera_file=str(camera) if camera else None)
    view, frame, cam, initial = plan_view(chart, photo, params, ov)
    sh = view.shape
    data = {"photo": str(photo) if photo else None, "chart": str(chart),
            "position": {"lat_deg": frame.lat_deg, "lon_deg": frame.lon_deg, "alt_m": frame.h_m},
            "angles": {"yaw_deg": initial[0], "pitch_deg": initial[1], "roll_deg": initial[2]},
            "shape": sh.as_dict(), "threshold": params.shape.straight_spread}
    w = shape_warning(sh, params)
    data["warnings"] = [w.as_dict()] if w else []
    if json_out:
        _write_json(json_out, data)
    con = err_console if json_out == "-" else Console()
    t = Table(title=f"shape of the charted shoreline in view ({Path(chart).name})")
    t.add_column("measure")
    t.add_column("value", justify="right")
    for k, v in sh.as_dict().items():
        t.add_row(k, f"{v:.4g}" if isinstance(v, float) else str(v))
    con.print(t)
    if sh.length_m == 0:
        con.print("[bold yellow]no charted shoreline in the footprint[/]")
    elif w:
        con.print(f"[bold red]straight[/] [{w.code}] {w.message}", highlight=False)
    else:
        con.print(f"[bold green]not straight[/]: direction spread {sh.direction_spread:.3f} >= "
                  f"{params.shape.straight_spread:g}", highlight=False)


@app.command()
def simulate(
    out: Path = typer.Argument(..., help="JPEG to write (a <name>.truth.json is written beside it)."),
    chart: Optional[Path] = typer.Option(None, "--chart", help="S-57 cell to render (LNDARE land, SLCONS structures); default: the built-in demo harbour."),
    lat: Optional[float] = typer.Option(None, "--lat", help="Camera latitude (deg); default: the demo harbour."),
    lon: Optional[float] = typer.Option(None, "--lon", help="Camera longitude (deg)."),
    height: float = typer.Option(100.0, "--height", help="Height of the camera above the shoreline (m)."),
    shore_height: Optional[float] = typer.Option(None, "--shore-height", help="Ellipsoidal height of the shoreline (m); default 29.27 for the demo, 0 for a chart."),
    yaw: float = typer.Option(0.0, "--yaw"),
    pitch: float = typer.Option(0.0, "--pitch", help="Paper convention: 0 = nadir."),
    roll: float = typer.Option(0.0, "--roll"),
    ins_error: str = typer.Option("1.0,-0.5,0.5", "--ins-error", help="Yaw,pitch,roll errors (deg) added to the angles written in the XMP."),
    dewarped: bool = typer.Option(False, "--dewarped", help="Write an already undistorted photo (DewarpFlag = 1)."),
    clutter: bool = typer.Option(True, "--clutter/--no-clutter"),
    seed: int = typer.Option(0, "--seed"),
):
    """Render a synthetic DJI photo of a chart with known true angles."""
    from ..synthetic import DEMO_GEOID_HEIGHT_M, DEMO_ORIGIN, Pose, RenderParams, demo_scene, scene_from_chart, simulate_photo

    try:
        err = tuple(float(x) for x in ins_error.split(","))
        if len(err) != 3:
            raise ValueError
    except ValueError:
        _fail(f"--ins-error must be three numbers 'yaw,pitch,roll', not {ins_error!r}")
    if chart is None:
        lat = DEMO_ORIGIN[0] if lat is None else lat
        lon = DEMO_ORIGIN[1] if lon is None else lon
        sh = DEMO_GEOID_HEIGHT_M if shore_height is None else shore_height
        scene, _ = demo_scene(shore_height_m=sh)
    else:
        if lat is None or lon is None:
            _fail("--lat and --lon are required with --chart")
        sh = 0.0 if shore_height is None else shore_height
        d = 0.02
        scene = scene_from_chart(chart, (lon - d, lat - d, lon + d, lat + d), sh)
    truth = Pose(lat, lon, sh + height, yaw, pitch, roll)
    sp = simulate_photo(out, scene, truth, err, dewarp_flag=int(dewarped),
                        params=RenderParams(clutter=clutter), seed=seed)
    truth_path = out.with_suffix(".truth.json")
    _write_json(str(truth_path), sp.as_dict())
    Console().print(f"wrote {out} and {truth_path}")


@app.command()
def demo(
    out: Optional[Path] = typer.Option(None, "--out", help="Folder to keep the generated chart and photo (default: a temporary folder)."),
    seed: int = typer.Option(7, "--seed", help="Random seed of the scene's clutter and INS errors."),
    recording: Path = typer.Option(Path("recordings") / "demo.rrd", "--recording", help="Rerun recording to leave."),
    no_recording: bool = typer.Option(False, "--no-recording"),
):
    """Generate a harbour chart and a photo of it, correct the photo, print true vs corrected angles."""
    import numpy as np

    from ..pipeline import CorrectParams, Overrides
    from ..synthetic import DEMO_GEOID_HEIGHT_M, DEMO_ORIGIN, Pose, demo_scene, simulate_photo, write_geojson

    console = Console()
    tmp = None
    if out is None:
        tmp = tempfile.TemporaryDirectory(prefix="shoreviz-demo-")
        folder = Path(tmp.name)
    else:
        folder = out
        folder.mkdir(parents=True, exist_ok=True)
    try:
        rng = np.random.default_rng(seed)
        scene, chart = demo_scene()
        chart_path = folder / "demo_harbour.geojson"
        write_geojson(chart_path, chart)
        truth = Pose(DEMO_ORIGIN[0], DEMO_ORIGIN[1], DEMO_GEOID_HEIGHT_M + 100.0,
                     float(rng.uniform(0, 360)), float(rng.uniform(-3, 3)), float(rng.uniform(-3, 3)))
        err = (float(rng.uniform(-2, 2)), float(rng.uniform(-1, 1)), float(rng.uniform(-1, 1)))
        photo = folder / "demo_photo.jpg"
        console.print(f"rendering a 5472 x 3648 photo of a generated harbour (chart {chart_path.name}), "
                      f"INS errors yaw {err[0]:+.3f}, pitch {err[1]:+.3f}, roll {err[2]:+.3f} deg ...")
        simulate_photo(photo, scene, truth, err, seed=seed)
        console.print(f"shoreviz correct {photo.name} --chart {chart_path.name} --geoid-height {DEMO_GEOID_HEIGHT_M}")
        rec_path = None if no_recording else recording
        result = _run_recorded(photo, chart_path, CorrectParams(geoid_height_m=DEMO_GEOID_HEIGHT_M), Overrides(),
                               rec_path)
        _angle_table(result, console, truth=truth.angles())
        if rec_path is not None:
            console.print(f"recording: {rec_path}  (open it with: shoreviz view {rec_path}, or add --web)",
                          highlight=False)
        if out is not None:
            _write_json(str(folder / "demo_photo.json"), result.as_dict())
            console.print(f"kept the chart, photo and result in {folder}")
        code = result.exit_code
    finally:
        if tmp is not None:
            tmp.cleanup()
    raise typer.Exit(code)


# --------------------------------------------------------------------------- a whole flight
_PER_PHOTO_OPTIONS = ("photo", "chart", "json_out", "recording", "quiet")


def _with_correct_options(command):
    """Give ``command`` (which takes ``**options``) every option of ``correct`` but the per-photo
    ones, so that each applies to every photo of a batch and none can be forgotten."""
    own = [p for p in inspect.signature(command, eval_str=True).parameters.values()
           if p.kind is not inspect.Parameter.VAR_KEYWORD]
    shared = [p.replace(kind=inspect.Parameter.KEYWORD_ONLY)
              for name, p in inspect.signature(correct, eval_str=True).parameters.items()
              if name not in _PER_PHOTO_OPTIONS]
    command.__signature__ = inspect.Signature(own + shared)
    command.__annotations__ = {p.name: p.annotation for p in own + shared}
    return command


class _SecondsPerPhoto(ProgressColumn):
    def render(self, task) -> Text:
        return Text(f"{1.0 / task.speed:.2f} s/photo" if task.speed else "- s/photo", style="progress.data.speed")


@app.command()
@_with_correct_options
def batch(
    photos: list[Path] = typer.Argument(..., help="Photos: files, or folders of *.jpg / *.jpeg."),
    charts: Path = typer.Option(..., "--charts", help="One chart file, a folder of S-57 cells, or an exchange set (CATALOG.031 or the ENC_ROOT folder)."),
    out: Path = typer.Option(..., "--out", help="Folder for results/, recordings/, summary.csv and summary.json."),
    jobs: int = typer.Option(1, "--jobs", "-j", help="Photos corrected in parallel (processes)."),
    executor: str = typer.Option("process", "--executor", help=r"process (this machine) or dask (a running dask.distributed scheduler; pip install 'shoreviz\[dask]')."),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help="Address of the dask scheduler, e.g. tcp://10.0.0.5:8786 (with --executor dask)."),
    **options,
):
    """Correct every photo of a flight against the best chart cell, with progress and resume."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    from ..batch import BatchOptions, run_batch

    params, ov = _correct_inputs(options)
    opts = BatchOptions(charts=str(charts), out_dir=str(out), params=params, overrides=ov,
                        record=not options["no_recording"], record_all_candidates=options["record_all_candidates"],
                        jobs=jobs, executor=executor, scheduler=scheduler)
    console = Console()
    counts: Counter = Counter()
    progress = Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                        _SecondsPerPhoto(), TimeRemainingColumn(), TextColumn("{task.fields[counts]}"),
                        console=console)
    task = progress.add_task("photos", total=None, counts="")

    def on_start(n, n_done, cells):
        console.print(f"{n} photos, {len(cells)} chart cells ({', '.join(c.describe() for c in cells[:6])}"
                      f"{' ...' if len(cells) > 6 else ''}); {n_done} done by an earlier run", highlight=False)
        progress.update(task, total=n, completed=n_done)  # done photos do not count in the rate
        progress.start()

    def on_row(row, skipped):
        counts[row["status"]] += 1
        progress.update(task, advance=0 if skipped else 1,
                        counts=" ".join(f"{k} {v}" for k, v in sorted(counts.items())))
        if not skipped:
            chart = Path(row["chart"]).name if row["chart"] else "-"
            note = row["error"] or (row["warnings"] and f"warnings: {row['warnings'].replace(';', ', ')}")
            progress.console.print(escape(f"{Path(row['file']).name}: {row['status']} ({chart}, {row['seconds']:.1f} s)"
                                          + (f"  {note}" if note else "")), highlight=False)

    try:
        report = run_batch(photos, opts, on_start, on_row)
    finally:
        if progress.live.is_started:
            progress.stop()
    s = report.summary
    run = s["timing"]["this_run"]
    rate = f"{100 * s['success_rate']:.0f}%" if s["success_rate"] is not None else "-"
    console.print(f"{s['n_results']} of {s['n_photos']} photos have results: "
                  + ", ".join(f"{k} {v}" for k, v in s["counts"].items())
                  + f"; corrected {rate}; this run {run['photos_run']} photos in {run['wall_s']:.1f} s"
                  + (f" ({run['wall_s_per_photo']:.2f} s/photo)" if run["wall_s_per_photo"] else ""), highlight=False)
    console.print(f"summary: {out / 'summary.csv'}, {out / 'summary.json'}", highlight=False)
    if report.interrupted:
        _fail(f"interrupted: {s['n_pending']} photos left; run the same command again to resume", 130)


@app.command()
def reference(
    photo: Path = typer.Argument(..., help="Photo whose camera position (DJI XMP) the reference is computed from."),
    center_point: str = typer.Option(..., "--center-point", help="LAT,LON,H of the photopoint on the optical axis (image centre), ellipsoidal height."),
    yaw_ref: Optional[float] = typer.Option(None, "--yaw-ref", help="Reference yaw (deg), e.g. the azimuth measured by total station."),
    axis_point: Optional[str] = typer.Option(None, "--axis-point", help="LAT,LON,H of a photopoint on the image-up axis (instead of --yaw-ref)."),
    frame: str = typer.Option("geodetic", "--frame", help="Local level frame: geodetic or geocentric (the paper's)."),
    literal: bool = typer.Option(False, "--literal", help="The paper's eq. 22 as printed (exact only at pitch 0)."),
    json_out: Optional[str] = typer.Option(None, "--json", help="Write the result as JSON to PATH or '-'."),
    csv_out: Optional[Path] = typer.Option(None, "--csv", help="Add (or replace) the photo's row in this reference CSV, for evaluate."),
):
    """Reference pitch and roll from ground control points (the paper's eq. 21-22)."""
    from ..frames import FRAMES
    from ..reference import parse_point, reference_for_photo, update_reference_csv

    if frame not in FRAMES:
        _fail(f"--frame must be one of {', '.join(FRAMES)}, not {frame!r}")
    center = parse_point(center_point, "--center-point")
    axis = parse_point(axis_point, "--axis-point") if axis_point is not None else None
    ref = reference_for_photo(photo, center, yaw_ref, axis, frame=frame, literal=literal)
    if json_out:
        _write_json(json_out, ref.as_dict())
    if csv_out:
        update_reference_csv(csv_out, ref)
    con = err_console if json_out == "-" else Console()
    t = Table(title=f"{photo.name}: reference angles (yaw {ref.yaw_from})")
    t.add_column("angle")
    t.add_column("reference (deg)", justify="right")
    for name, v in (("yaw", ref.yaw_deg), ("pitch", ref.pitch_deg), ("roll", ref.roll_deg)):
        t.add_row(name, f"{v:.4f}")
    con.print(t)
    if csv_out:
        con.print(f"reference row written to {csv_out}", highlight=False)


@app.command()
def evaluate(
    results: Path = typer.Argument(..., help="Folder of results (a batch's --out, or correct --json files)."),
    references: Path = typer.Option(..., "--reference", help="CSV with photo, yaw_deg, pitch_deg, roll_deg (see shoreviz reference --csv)."),
    statuses: str = typer.Option("ok", "--statuses", help="Comma-separated statuses counted in the statistics."),
    tolerance: float = typer.Option(0.1, "--tolerance", help="A photo is corrected correctly when every angle is within this (deg) of the reference."),
    csv_out: Optional[str] = typer.Option(None, "--csv", help="Statistics CSV to write (default RESULTS/evaluation.csv; '-' for stdout)."),
    json_out: Optional[str] = typer.Option(None, "--json", help="Statistics and per-photo differences as JSON to PATH or '-'."),
    recording: Optional[Path] = typer.Option(None, "--recording", help="Also write the per-photo differences and the statistics as a Rerun recording."),
):
    """The paper's Table 3: differences of the source and corrected angles from reference angles."""
    from ..evaluate import evaluate as run
    from ..io import atomic_write_bytes

    ev = run(results, references, tuple(s.strip() for s in statuses.split(",") if s.strip()), tolerance)
    csv_path = csv_out or str(results / "evaluation.csv")
    if csv_path == "-":
        sys.stdout.write(ev.stats_csv())
    else:
        atomic_write_bytes(csv_path, ev.stats_csv().encode())
    if json_out:
        _write_json(json_out, ev.as_dict())
    if recording is not None:
        from ..recording import record_evaluation

        record_evaluation(recording, ev)
    con = err_console if "-" in (csv_path, json_out) else Console()
    t = Table(title=f"differences from the reference angles (deg), {ev.stats[0].n} photos with status "
                    f"{', '.join(ev.statuses)}")
    for c in ("angle", "min |d|", "max |d|", "mean d", "std d"):
        t.add_column(c, justify="left" if c == "angle" else "right")
    for s in ev.stats:
        name = s.angle.removesuffix("_deg") + (" (source)" if s.kind == "source" else " (corrected)")
        t.add_row(name, *("-" if v is None else f"{v:.4f}" for v in (s.min_abs_deg, s.max_abs_deg, s.mean_deg,
                                                                      s.std_deg)))
    con.print(t)
    by_status = Counter(p["status"] for p in ev.photos)
    con.print(f"{ev.n_joined} photos with a reference and a result ("
              + ", ".join(f"{k} {v}" for k, v in sorted(by_status.items())) + f"); corrected within "
              f"{ev.tolerance_deg:g} deg: {ev.n_within} of {ev.n_joined}", highlight=False)
    if ev.no_result:
        con.print(f"[bold yellow]no result for[/] {', '.join(ev.no_result)}", highlight=False)
    if csv_path != "-":
        con.print(f"statistics: {csv_path}", highlight=False)


def main():
    """Console-script entry point: user errors become one line and exit code 2."""
    try:
        app()
    except ShorevizError as e:
        if isinstance(e, InputError):
            _fail_plain(str(e), 2)
        _fail_plain(str(e), 3)
    except KeyboardInterrupt:
        _fail_plain("interrupted", 130)


def _fail_plain(message: str, code: int):
    err_console.print(f"[bold red]shoreviz: error:[/] {escape(message)}", highlight=False, soft_wrap=True)
    sys.exit(code)


if __name__ == "__main__":
    main()
