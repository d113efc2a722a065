"""The mapping commands: ``export`` (orthority, ODM, Metashape/Pix4D files) and ``ortho`` (before/after orthophotos)."""

from pathlib import Path
from typing import Annotated, Optional

import typer

from ..errors import InputError
from .base import app, console_for, err_console, parse_statuses

STATUSES_HELP = "Comma-separated statuses to export (default ok; e.g. ok,degenerate)."


def _records(results: Path, centres: str, camera: Optional[Path], ground_height: Optional[float]):
    """Export records of a drone result / batch folder, or of a positions.json."""
    import json

    from ..drone.exports import read_result_records

    if results.is_file() and results.suffix.lower() == ".json":
        try:
            data = json.loads(results.read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
            raise InputError(f"{results}: not a readable JSON file ({e.__class__.__name__})") from None
        from ..positions.exports import is_positions_file, read_positions_records

        if is_positions_file(data):
            cam = None
            if camera is not None:
                from ..cameras.frame import FrameCamera
                from ..sources.camera_files import read_camera_file

                kw = read_camera_file(camera)
                if "width_px" not in kw or "height_px" not in kw:
                    raise InputError(f"{camera}: the camera file needs width and height for the export")
                cam = FrameCamera(**kw)
            return read_positions_records(results, centres, cam, ground_height)
    records = read_result_records(results, camera)
    if ground_height is not None:
        from dataclasses import replace

        records = [replace(r, plane_height_m=ground_height) for r in records]
    return records


@app.command("export")
def export_cmd(
    results: Annotated[Path, typer.Argument(help="A batch output folder (its results/*.json), one result JSON, or the positions.json of `shoreviz positions --out`.")],
    fmt: Annotated[str, typer.Option("--format", help="orthority (int_param.yaml + ext_param.geojson), odm (geo.txt) or csv (exterior.csv for Metashape / Pix4D).")],
    out: Annotated[Path, typer.Option("--out", help="Output folder (new or empty, unless --overwrite).")],
    crs: Annotated[Optional[str], typer.Option("--crs", help="Output CRS: EPSG code, EPSG:a+b compound (heights in its vertical datum) or PROJ string (default: the photos' UTM zone, ellipsoidal heights).")] = None,
    statuses: Annotated[str, typer.Option("--statuses", help=STATUSES_HELP)] = "ok",
    geoid_height: Annotated[Optional[float], typer.Option("--geoid-height", help="Geoid height N (m) for a CRS with a vertical datum whose geoid grid PROJ does not have: z = h - N.")] = None,
    camera: Annotated[Optional[Path], typer.Option("--camera", help="Camera file (JSON or DewarpData), for results without the lens distortion and for positions.json.")] = None,
    centres: Annotated[str, typer.Option("--centres", help="positions.json: at (the AT's centres and angles) or gnss (GNSS + lever arm, gimbal angles).")] = "at",
    ground_height: Annotated[Optional[float], typer.Option("--ground-height", help="Ellipsoidal height (m) of the ground plane (default: the result's shoreline height); orthority's heights are scaled about it.")] = None,
    no_scale_heights: Annotated[bool, typer.Option("--no-scale-heights", help="orthority: write the true camera heights (not scaled by the grid's scale factor about the ground plane).")] = False,
    overwrite: Annotated[bool, typer.Option("--overwrite", help="Write into a folder that holds other files (replacing this export's files).")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No table.")] = False,
) -> None:
    """Write corrected angles (or projection centres) for orthority, ODM or Metashape/Pix4D, in a map CRS."""
    from rich.table import Table

    from ..export.formats import FORMATS, area_warnings, default_grid, export
    from ..export.grid import grid_crs

    if fmt not in FORMATS:
        raise InputError(f"--format must be one of {', '.join(FORMATS)}, not {fmt!r}")
    wanted = parse_statuses(statuses)
    grid = grid_crs(crs, geoid_height) if crs is not None else None
    records = _records(results, centres, camera, ground_height)
    if grid is None:
        grid = default_grid(records, wanted, str(results), geoid_height)
    warned = area_warnings(records, wanted, grid)
    for w in warned:
        err_console.print(f"[bold yellow]warning:[/] {w}", highlight=False, soft_wrap=True)
    report = export(records, fmt, grid, out, wanted, overwrite=overwrite, scale_heights=not no_scale_heights,
                    warnings=warned)
    if quiet:
        return
    con = console_for(None)
    t = Table(title=f"{fmt} export in {report.crs}: {len(report.exported)} photo(s); z = {report.height_datum}")
    for c in ("photo", "status", "x", "y", "z", "convergence (deg)", "grid scale"):
        t.add_column(c, justify="left" if c in ("photo", "status") else "right")
    for p in report.exported:
        t.add_row(p.record.photo, p.record.status, f"{p.xyz[0]:.3f}", f"{p.xyz[1]:.3f}", f"{p.xyz[2]:.3f}",
                  f"{p.convergence_deg:+.5f}", f"{p.scale:.7f}")
    con.print(t)
    if report.skipped:
        con.print(f"[bold yellow]not exported[/] ({len(report.skipped)}): "
                  + ", ".join(f"{r.photo} ({r.note or r.status})" for r in report.skipped), highlight=False,
                  soft_wrap=True)
    con.print(f"files: {', '.join(str(Path(report.out_dir) / f) for f in report.files)}", highlight=False,
              soft_wrap=True)


@app.command("ortho")
def ortho_cmd(
    photo: Annotated[Path, typer.Argument(help="The photo (JPEG).")],
    result: Annotated[Path, typer.Option("--result", help="Its result JSON (shoreviz correct --json, or a batch's results/).")],
    out: Annotated[Path, typer.Option("--out", help="Output folder for ins.tif, corrected.tif, ortho.png, ortho.json, ortho.rrd.")],
    crs: Annotated[Optional[str], typer.Option("--crs", help="Projected CRS of the orthophotos (default: the photo's UTM zone).")] = None,
    gsd: Annotated[Optional[float], typer.Option("--gsd", help="Ground resolution (m per pixel; default: the photo's, where the optical axis meets the water).")] = None,
    chart: Annotated[Optional[Path], typer.Option("--chart", help="Chart whose line is drawn (default: the result's).")] = None,
    camera: Annotated[Optional[Path], typer.Option("--camera", help="Camera file, for results without the lens distortion.")] = None,
    no_recording: Annotated[bool, typer.Option("--no-recording", help="Do not write ortho.rrd.")] = False,
    overwrite: Annotated[bool, typer.Option("--overwrite", help="Write into a folder that holds other files.")] = False,
    photo_renamed: Annotated[bool, typer.Option("--photo-renamed", help="The photo is the result's under another name (or re-saved): do not check its name and size against the result's.")] = False,
) -> None:
    """Orthorectify a photo onto the water plane with the INS and the corrected angles, the chart line over both."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    from ..drone.ortho import make_ortho

    progress = Progress(TextColumn("[bold]orthophotos"), BarColumn(), TextColumn("{task.percentage:>3.0f}%"),
                        TimeRemainingColumn(), console=err_console, transient=True)
    task = progress.add_task("rows", total=None)

    def on_rows(done: int, total: int) -> None:
        if not progress.live.is_started and total >= 4000:  # large orthophotos only
            progress.start()
        progress.update(task, completed=done, total=total)

    try:
        report = make_ortho(photo, result, out, crs, gsd, chart, camera, overwrite, on_rows, photo_renamed)
    finally:
        progress.stop()
    if not no_recording:
        from ..recording.ortho import record_ortho

        record_ortho(Path(out) / "ortho.rrd", report.before, report.after, report.lines_px, report.summary())
    con = console_for(None)
    con.print(report.summary(), highlight=False, soft_wrap=True)
    files = ["ins.tif", "corrected.tif", "ortho.png", "ortho.json"] + ([] if no_recording else ["ortho.rrd"])
    con.print(f"files: {', '.join(str(Path(out) / f) for f in files)}", highlight=False, soft_wrap=True)
    t = report.timings_s
    con.print(f"{t['total']:.2f} s (orthophotos {t['ortho_ins']:.2f} + {t['ortho_corrected']:.2f} s, GeoTIFFs "
              f"{t['geotiff']:.2f} s)", highlight=False)
