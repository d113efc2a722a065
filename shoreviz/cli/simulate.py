"""The synthetic-scene commands: simulate (one photo with known truth) and demo (the embedded default).

The only commands that import :mod:`shoreviz.synthetic` (a test fixture, outside the library).
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Annotated, Optional

import typer
from rich.console import Console

from ..params import CorrectParams
from ..resolve import Overrides
from ..synthetic import Pose, RenderParams, demo_case, scene_for, simulate_photo
from .app import app, fail, write_json
from .drone import angle_table, run_recorded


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
) -> None:
    """Generate a harbour chart and a photo of it, correct the photo, print true vs corrected angles."""
    console = Console()
    with tempfile.TemporaryDirectory(prefix="shoreviz-demo-") as tmp:
        folder = Path(tmp) if out is None else out
        folder.mkdir(parents=True, exist_ok=True)
        console.print("rendering a 5472 x 3648 photo of a generated harbour ...")
        case = demo_case(folder, seed)
        e = case.ins_error_deg
        console.print(f"INS errors yaw {e[0]:+.3f}, pitch {e[1]:+.3f}, roll {e[2]:+.3f} deg; shoreviz correct "
                      f"{case.photo_path.name} --chart {case.chart_path.name} --geoid-height {case.geoid_height_m}")
        rec_path = None if no_recording else recording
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
