"""The drone commands: correct, view, check-shape, batch, reference, evaluate."""

import sys
from collections import Counter
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Optional

import typer
from rich.console import Console
from rich.markup import escape

from ..drone.params import BatchOptions, CorrectParams, Overrides
from ..status import Status
from . import options as o
from .base import app, console_for, err_console, fail, parse_statuses, refuse_inputs_as_outputs, write_json

if TYPE_CHECKING:  # the library is imported by each command, when it runs (`shoreviz --help` needs typer and rich only)
    from ..drone.report import CorrectionResult


def angle_table(result: "CorrectionResult", console: Console, truth: tuple[float, float, float] | None = None) -> None:
    """The result as people read it: angles, iterations, std, structures, warnings."""
    from rich.panel import Panel
    from rich.table import Table

    from ..geo.frames import wrap_deg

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
        sd = result.observability.std
        console.print("std (deg): " + ", ".join(f"{n} {s:.4f}" for n, s in zip(("yaw", "pitch", "roll"), sd)),
                      highlight=False)
        sa = result.std_ats_deg
        if sa is not None:
            console.print("std as azimuth / tilt / swing (deg): " + ", ".join(
                f"{n} {s:.4f}" for n, s in zip(("azimuth", "tilt", "swing"), sa)), highlight=False)
    seen = [w for w in result.structures if w.in_view]
    if seen:
        by = {src: sum(w.source == src for w in seen) for src in ("photo", "chart", "nominal")}
        shown = ", ".join(f"{w.width_m:.2f} m {w.source}" for w in seen[:6]) + (" ..." if len(seen) > 6 else "")
        console.print(f"structures in view: {len(seen)} two-sided ({', '.join(f'{n} {k}' for k, n in by.items() if n)}"
                      f"): {shown}", highlight=False)
    if result.trust is not None:
        trust_lines(result, console)
    if result.status == Status.DEGENERATE:
        console.print(Panel("[bold]DEGENERATE[/]: one combination of the angles is not determined by this photo; "
                            "the corrected angles above are unreliable in that direction (see the warnings).",
                            style="bold red"))
    for w in result.warnings:
        console.print(f"[bold yellow]warning[/] [{w.code}] {w.message}", highlight=False)


def trust_lines(result: "CorrectionResult", console: Console) -> None:
    """The trust measurements (shoreviz/matcher/trust.py) under the table, and the ambiguous panel."""
    from rich.panel import Panel

    t = result.trust
    if t is None:
        return
    a = t.ambiguity
    ru = ("none" if a.runner_up_deg is None else
          f"ratio {a.runner_up_ratio:.2f} at yaw {a.runner_up_deg[0]:.4f}, pitch {a.runner_up_deg[1]:.4f}, "
          f"roll {a.runner_up_deg[2]:.4f} ({a.displacement_px:.0f} px away)")
    console.print(f"trust: valley half-width {t.valley_halfwidth_deg:.4f} deg (tolerance {t.tolerance_deg:g}); "
                  f"runner-up {ru}; match {100 * t.match_share:.0f}% within {t.match_radius_px:g} px", highlight=False)
    if result.status == Status.AMBIGUOUS:
        why = ("a second answer fits this photo almost as well" if "runner_up" in t.reasons
               else "most of the chart line finds no edge in the photo")
        console.print(Panel(f"[bold]AMBIGUOUS[/]: {why}; the corrected angles above may be wrong as a whole "
                            "(see the warnings).", style="bold red"))


@app.command()
@o.grouped
def correct(
    photo: Annotated[Path, typer.Argument(help="Drone photo (JPEG with DJI XMP, or give the values below).")],
    chart: o.Chart,
    correction: o.CorrectionOptions,
    metadata: o.OverrideOptions,
    json_out: o.JsonOut = None,
    recording: Annotated[Optional[Path], typer.Option("--recording", help="Rerun recording to write (default: recordings/<photo stem>.rrd).")] = None,
    no_recording: o.NoRecording = False,
    record_all_candidates: o.RecordAll = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No table.")] = False,
) -> None:
    """Correct one photo's yaw, pitch and roll against a chart; record every iteration to Rerun."""
    params = correction.params(keep_image=not no_recording)
    ov = metadata.overrides()
    rec_path = None if no_recording else (recording or Path("recordings") / f"{photo.stem}.rrd")
    refuse_inputs_as_outputs({"--json": json_out, "--recording": rec_path},
                             {"photo": photo, "chart": chart, "camera file": metadata.camera,
                              "pose file": metadata.poses})
    from ..io import remove_orphans_beside

    remove_orphans_beside(rec_path, json_out)
    result = run_recorded(photo, chart, params, ov, rec_path, record_all_candidates)
    if json_out:
        write_json(json_out, result.as_dict())
    if not quiet:
        con = console_for(json_out)
        angle_table(result, con)
        if rec_path is not None:
            con.print(f"recording: {rec_path}  (open it with: shoreviz view {rec_path})", highlight=False)
    raise typer.Exit(result.exit_code)


def run_recorded(photo: Path, chart: Path, params: "CorrectParams", overrides: "Overrides", rec_path: Path | None,
                 record_all_candidates: bool = False) -> "CorrectionResult":
    """Run ``correct`` with a Recorder observer when ``rec_path`` is set; no partial file on failure."""
    from ..drone.pipeline import correct as correct_photo

    if rec_path is None:
        return correct_photo(photo, chart, params, overrides)
    from ..recording import Recorder

    with Recorder(rec_path, record_all_candidates=record_all_candidates) as recorder:
        return correct_photo(photo, chart, params, overrides, observers=[recorder])


@app.command()
def view(
    path: Path = typer.Argument(..., help="Recording (.rrd) written by correct or demo."),
    web: bool = typer.Option(False, "--web", help="Serve the web viewer on localhost and print its address."),
    web_port: int = typer.Option(9090, "--web-port", help="Port of the web viewer (with --web)."),
    grpc_port: int = typer.Option(9876, "--grpc-port", help="Port the recording is served on (with --web)."),
) -> None:
    """Open a recording in the Rerun viewer."""
    if not path.is_file():
        fail(f"{path}: no such recording")
    for name, port in (("--web-port", web_port), ("--grpc-port", grpc_port)):
        if not 0 < port < 65536:
            fail(f"{name} must be a TCP port (1-65535), not {port}")
    try:
        with open(path, "rb") as f:
            magic = f.read(4)
    except OSError as e:
        fail(f"{path}: cannot read the recording ({e.strerror or e})")
    if not magic.startswith(b"RRF"):  # every .rrd begins with Rerun's file magic, RRF0..RRF2
        fail(f"{path}: not a Rerun recording (.rrd)")
    from ..recording import open_viewer

    raise typer.Exit(open_viewer(path, web=web, web_port=web_port, grpc_port=grpc_port))


@app.command("check-shape")
def check_shape_cmd(
    photo: Annotated[Optional[Path], typer.Argument(help="Photo to read the position and angles from (optional: give them below when planning).")] = None,
    chart: o.Chart = ...,  # type: ignore[assignment]
    shore_height: o.ShoreHeight = None,
    geoid_height: o.GeoidHeight = None,
    water_level: o.WaterLevel = CorrectParams.water_level_m,
    lat: o.Lat = None,
    lon: o.Lon = None,
    alt: o.Alt = None,
    yaw: o.Yaw = None,
    pitch: Annotated[Optional[float], typer.Option("--pitch", help="Paper convention: 0 = nadir (default 0 without a photo).")] = None,
    roll: Annotated[Optional[float], typer.Option("--roll", help="Default 0 without a photo.")] = None,
    camera: Annotated[Optional[Path], typer.Option("--camera", help="Camera file (default without a photo: the paper's FC6310R).")] = None,
    features: o.Features = None,
    structures: o.StructuresOpt = CorrectParams.structures.value,
    json_out: Annotated[Optional[str], typer.Option("--json", help="Write the measures as JSON to PATH or '-'.")] = None,
) -> None:
    """Before any photo exists: is the charted shoreline in view too straight to trust?"""
    from rich.table import Table

    from ..drone.view import plan_shape

    refuse_inputs_as_outputs({"--json": json_out}, {"photo": photo, "chart": chart, "camera file": camera})
    if photo is None:
        pitch = 0.0 if pitch is None else pitch
        roll = 0.0 if roll is None else roll
    params = CorrectParams(shore_height_m=shore_height, geoid_height_m=geoid_height, water_level_m=water_level,
                           features=o.parse_features(features), structures=structures)  # type: ignore[arg-type]
    plan = plan_shape(chart, photo, params, o.overrides(lat, lon, alt, yaw, pitch, roll, camera))
    if json_out:
        write_json(json_out, plan.as_dict())
    con = console_for(json_out)
    sh, w = plan.shape, plan.warning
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


def _seconds_per_photo_column():
    """Progress column: seconds per photo (rich.progress is imported by ``batch`` only)."""
    from rich.progress import ProgressColumn
    from rich.text import Text

    class SecondsPerPhoto(ProgressColumn):
        def render(self, task) -> Text:  # type: ignore[no-untyped-def]
            return Text(f"{1.0 / task.speed:.2f} s/photo" if task.speed else "- s/photo", style="progress.data.speed")

    return SecondsPerPhoto()


@app.command()
@o.grouped
def batch(
    photos: Annotated[list[Path], typer.Argument(help="Photos: files, or folders of *.jpg / *.jpeg.")],
    charts: Annotated[Path, typer.Option("--charts", help="One chart file, a folder of S-57 cells, or an exchange set (CATALOG.031 or the ENC_ROOT folder).")],
    out: Annotated[Path, typer.Option("--out", help="Folder for results/, recordings/, summary.csv and summary.json.")],
    correction: o.CorrectionOptions,
    metadata: o.OverrideOptions,
    jobs: Annotated[int, typer.Option("--jobs", "-j", help="Photos corrected in parallel (processes).")] = BatchOptions.jobs,
    executor: Annotated[str, typer.Option("--executor", help=r"process (this machine) or dask (a running dask.distributed scheduler; pip install 'shoreviz\[dask]').")] = BatchOptions.executor,
    scheduler: Annotated[Optional[str], typer.Option("--scheduler", help="Address of the dask scheduler, e.g. tcp://10.0.0.5:8786 (with --executor dask).")] = None,
    wait: Annotated[bool, typer.Option("--wait", help="Another run is working in --out: start when it ends (default: stop with exit code 6, naming it).")] = BatchOptions.wait,
    no_recording: o.NoRecording = False,
    record_all_candidates: o.RecordAll = False,
) -> None:
    """Correct every photo of a flight against the best chart cell, with progress and resume."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    from ..drone.batch import run_batch

    opts = BatchOptions(charts=str(charts), out_dir=str(out), params=correction.params(keep_image=not no_recording),
                        overrides=metadata.overrides(), record=not no_recording,
                        record_all_candidates=record_all_candidates, jobs=jobs, executor=executor,
                        scheduler=scheduler, wait=wait)
    if metadata.poses is not None:
        from ..drone.batch import list_photos
        from ..sources.poses import check_poses_cover

        check_poses_cover(metadata.poses, list_photos(photos))
    console = Console()
    counts: Counter = Counter()
    progress = Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                        _seconds_per_photo_column(), TimeRemainingColumn(), TextColumn("{task.fields[counts]}"),
                        console=console)
    task = progress.add_task("photos", total=None, counts="")

    def on_start(n, n_done, cells):
        console.print(f"{n} photos, {len(cells)} chart cells ({', '.join(c.describe() for c in cells[:6])}"
                      f"{' ...' if len(cells) > 6 else ''}); {n_done} done by an earlier run", highlight=False,
                      soft_wrap=True)  # one line in a log, whatever the terminal's width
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

    def on_wait(owner):
        who = owner.describe() if owner is not None else "another run"
        console.print(f"{out} is in use by {who}; waiting for it to end (Ctrl-C to give up)", highlight=False,
                      soft_wrap=True)

    def on_lock(stale, removed):
        if stale is not None:
            console.print(f"{out}: the run {stale.describe()} ended without releasing the folder; taking it over",
                          highlight=False, soft_wrap=True)
        if removed:
            console.print(f"removed {len(removed)} temporary files left by interrupted runs", highlight=False)

    try:
        report = run_batch(photos, opts, on_start, on_row, on_wait, on_lock)
    finally:
        if progress.live.is_started:
            progress.stop()
    batch_summary(report.summary, out, console)
    if report.interrupted:
        fail(f"interrupted: {report.summary['n_pending']} photos left; run the same command again to resume", 130)


def batch_summary(s: dict, out: Path, console: Console) -> None:
    """The two closing lines of ``batch``: the counts, the success rate and the time; the summary files."""
    run = s["timing"]["this_run"]
    rate = f"{100 * s['success_rate']:.0f}%" if s["success_rate"] is not None else "-"
    console.print(f"{s['n_results']} of {s['n_photos']} photos have results: "
                  + ", ".join(f"{k} {v}" for k, v in s["counts"].items())
                  + f"; corrected {rate}; this run {run['photos_run']} photos in {run['wall_s']:.1f} s"
                  + (f" ({run['wall_s_per_photo']:.2f} s/photo)" if run["wall_s_per_photo"] else ""), highlight=False)
    console.print(f"summary: {out / 'summary.csv'}, {out / 'summary.json'}", highlight=False)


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
    from rich.table import Table

    from ..drone.reference import parse_point, reference_for_photo, update_reference_csv
    from ..geo.frames import FRAMES

    if frame not in FRAMES:
        fail(f"--frame must be one of {', '.join(FRAMES)}, not {frame!r}")
    refuse_inputs_as_outputs({"--json": json_out, "--csv": csv_out}, {"photo": photo})
    center = parse_point(center_point, "--center-point")
    axis = parse_point(axis_point, "--axis-point") if axis_point is not None else None
    ref = reference_for_photo(photo, center, yaw_ref, axis, frame=frame, literal=literal)
    if json_out:
        write_json(json_out, ref.as_dict())
    if csv_out:
        update_reference_csv(csv_out, ref)
    con = console_for(json_out)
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
    from rich.table import Table

    from ..drone.evaluate import evaluate as run_evaluation
    from ..drone.evaluate import result_files
    from ..io import atomic_write_text

    if tolerance < 0:
        fail(f"--tolerance must be at least 0 (deg), not {tolerance}")
    wanted = parse_statuses(statuses)
    csv_path = csv_out or str(results / "evaluation.csv")
    found = result_files(results)
    refuse_inputs_as_outputs({"--csv": csv_path, "--json": json_out, "--recording": recording},
                             {"reference CSV": references, **{f"result file {f.relative_to(results)}": f for f, _ in found.values()}})
    ev = run_evaluation(results, references, wanted, tolerance, results={n: d for n, (_, d) in found.items()})
    if csv_path == "-":
        sys.stdout.write(ev.stats_csv())
    else:
        atomic_write_text(csv_path, ev.stats_csv())
    if json_out:
        write_json(json_out, ev.as_dict())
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
              f"{ev.tolerance_deg:g} deg: {ev.n_within} of {ev.n_selected} with status {', '.join(ev.statuses)}",
              highlight=False)
    if ev.no_result:
        con.print(f"[bold yellow]no result for[/] {', '.join(ev.no_result)}", highlight=False)
    if csv_path != "-":
        con.print(f"statistics: {csv_path}", highlight=False)
