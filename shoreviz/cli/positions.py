"""``shoreviz positions``: GNSS projection centres (with the lever arm) against an aerial triangulation."""

from pathlib import Path
from typing import Annotated, Optional

import typer
from rich.console import Console

from .base import app, console_for, refuse_inputs_as_outputs, write_json

OUT_FILES = ("positions.csv", "table2.csv", "table3.csv", "positions.json")
"""The files ``--out DIR`` gets."""

#: the files ``--out`` gets
OUT_FILES = ("positions.csv", "table2.csv", "table3.csv", "positions.json")


def _photo_list(photos: list[Path]) -> list[Path]:
    from ..errors import InputError

    out: list[Path] = []
    for p in photos:
        if p.is_dir():
            out += sorted(q for q in p.iterdir() if q.suffix.lower() in (".jpg", ".jpeg"))
        elif p.exists():
            out.append(p)
        else:
            raise InputError(f"{p}: no such photo")
    if not out:
        raise InputError(f"{', '.join(map(str, photos))}: no photos (*.jpg, *.jpeg) in the folder"
                         if photos else "no photos given (files, or folders of *.jpg)")
    return out


@app.command()
def positions(
    photos: Annotated[list[Path], typer.Argument(help="Photos (JPEG with DJI XMP or EXIF GPS), or folders of them.")],
    at: Annotated[Path, typer.Option("--at", help="AT model: a COLMAP model folder, OpenSfM reconstruction.json, "
                                     "ODM shots.geojson or a CSV.")],
    fmt: Annotated[Optional[str], typer.Option("--format", help="colmap | opensfm | odm | csv (default: from the path).")]
    = None,
    at_crs: Annotated[Optional[str], typer.Option("--at-crs", help="CRS of the model's coordinates (COLMAP, CSV; the ODM "
                                               "grid), e.g. EPSG:4978 for ECEF.")] = None,
    crs: Annotated[Optional[str], typer.Option("--crs", help="CRS of the output coordinates and DX/DY/DZ (default: the "
                                            "UTM zone; the seed uses EPSG:2178).")] = None,
    lever_arm: Annotated[Optional[str], typer.Option("--lever-arm", help="F,R,D metres from the GNSS antenna to the "
                                                  "camera's projection centre, in the aircraft body frame.")] = None,
    trajectory: Annotated[Optional[Path], typer.Option("--trajectory", help="Capture times: DJI Timestamp.MRK, or a CSV "
                                                    "with photo, time.")] = None,
    out: Annotated[Optional[Path], typer.Option("--out", help="Folder for positions.csv, table2.csv, table3.csv, "
                                             "positions.json.")] = None,
    recording: Annotated[Optional[Path], typer.Option("--recording", help="Write a Rerun recording (series, map, "
                                                   "tables).")] = None,
    reference_out: Annotated[Optional[Path], typer.Option("--reference-out", help="Write the AT angles as a reference "
                                                       "CSV for shoreviz evaluate.")] = None,
    json_out: Annotated[Optional[str], typer.Option("--json", help="Write the result as JSON to PATH, or '-' for "
                                                 "stdout.")] = None,
    require_all: Annotated[bool, typer.Option("--require-all", help="Exit 2 if any photo is missing from the model "
                                              "(default: list them and go on).")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No tables.")] = False,
) -> None:
    """Projection centres from GNSS (+ lever arm) against the AT: DX/DY/DZ, Tables 2 and 3, time offset, angles."""
    import contextlib

    from ..io import remove_orphans_beside, run_lock
    from ..positions.compare import parse_lever_arm

    lever = parse_lever_arm(lever_arm)
    files = _photo_list(photos)
    # every file the run writes against every input (an AT CSV named DIR/positions.csv under --out DIR was
    # replaced by the output of that name) and against each other
    in_out = {} if out is None else {f"--out's {name}": out / name for name in OUT_FILES}
    refuse_inputs_as_outputs({**in_out, "--recording": recording, "--reference-out": reference_out, "--json": json_out},
                             {"AT model": at, "trajectory": trajectory, **{f"photo {f.name}": f for f in files}})
    with contextlib.ExitStack() as held:
        if out is not None:  # one run at a time in --out (docs/long-runs.md)
            held.enter_context(run_lock(out, "shoreviz positions"))
        remove_orphans_beside(None if out is None else out / "positions.csv", reference_out, json_out, recording)
        _positions(files, at, fmt, at_crs, crs, lever, trajectory, out, recording, reference_out, json_out,
                   require_all, quiet)


def _positions(files, at, fmt, at_crs, crs, lever, trajectory, out, recording, reference_out, json_out, require_all,
               quiet) -> None:
    from ..io import atomic_write_text
    from ..positions.compare import compare_positions
    from ..positions.exterior import read_exterior

    model = read_exterior(at, fmt, at_crs)
    result = compare_positions(files, model, crs, lever, trajectory, require_all=require_all)
    if out is not None:
        import json

        texts = (result.positions_csv(), result.table2_csv(), result.table3_csv(),
                 json.dumps(result.as_dict(), indent=2, allow_nan=False) + "\n")
        for name, text in zip(OUT_FILES, texts, strict=True):
            atomic_write_text(out / name, text)
    if reference_out is not None:
        atomic_write_text(reference_out, result.reference_csv())
    if json_out:
        write_json(json_out, result.as_dict())
    if recording is not None:
        from ..recording.positions import record_positions

        record_positions(recording, result)
    if quiet:
        return
    con = console_for(json_out)
    _print_tables(result, con)
    for name, path in (("tables", out), ("reference angles", reference_out), ("recording", recording)):
        if path is not None:
            con.print(f"{name}: {path}", highlight=False)


def _print_tables(result, con: Console) -> None:
    from rich.table import Table

    t = Table(title=f"GNSS - AT per photo ({result.crs_name}), m")
    for c in ("epoch", "photo", "time (s)", "DX", "DY", "DZ", "yaw gimbal-AT", "pitch", "roll"):
        t.add_column(c, justify="left" if c == "photo" else "right", no_wrap=c == "photo")
    for p in result.photos:
        dang = ["-"] * 3
        if p.gimbal_deg is not None and p.at_deg is not None:
            from ..geo.frames import wrap_deg

            dang = [f"{float(wrap_deg(p.gimbal_deg[0] - p.at_deg[0])):+.2f}",
                    f"{p.gimbal_deg[1] - p.at_deg[1]:+.2f}", f"{p.gimbal_deg[2] - p.at_deg[2]:+.2f}"]
        t.add_row(str(p.epoch), p.photo, "-" if p.time_s is None else f"{p.time_s:.1f}",
                  *(f"{v:+.3f}" for v in p.d_m), *dang)
    con.print(t)
    t2 = Table(title=f"Table 2: DX, DY, DZ over {len(result.photos)} photos (m)")
    for c in ("", "DX", "DY", "DZ"):
        t2.add_column(c, justify="right")
    for label, key in (("mean", "mean_m"), ("std (n-1)", "std_m"), ("min", "min_m"), ("max", "max_m"),
                       ("median", "median_m")):
        t2.add_row(label, *(f"{getattr(s, key):.3f}" for s in result.table2))
    con.print(t2)
    for fits in (result.table3_epoch, result.table3_time):
        if fits is None:
            continue
        unit = "m per epoch" if fits[0].against == "epoch" else "m/s"
        t3 = Table(title=f"Table 3: least-squares line against {fits[0].against}")
        for c in ("", "DX", "DY", "DZ"):
            t3.add_column(c, justify="right")
        t3.add_row(f"slope ({unit})", *(f"{f.slope_m_per_unit:.3e}" for f in fits))
        t3.add_row("intercept (m)", *(f"{f.intercept_m:.3f}" for f in fits))
        t3.add_row("fit error RMS (m)", *(f"{f.fit_rms_m:.3f}" for f in fits))
        con.print(t3)
    if result.time_offset is not None:
        to = result.time_offset
        con.print(f"camera-GNSS time offset: {to.offset_ms:.0f} +- {to.std_ms:.0f} ms ({to.n} photos, velocity from "
                  f"{to.velocity_source}; > 0: GNSS positions are from after the exposure)", highlight=False)
    if result.angles:
        ta = Table(title=f"gimbal - AT angles (deg, paper convention), {result.angles[0].n} photos")
        for c in ("angle", "mean", "std", "min", "max"):
            ta.add_column(c, justify="left" if c == "angle" else "right")
        for a in result.angles:
            ta.add_row(a.angle.removesuffix("_deg"), f"{a.mean_deg:+.3f}", f"{a.std_deg:.3f}", f"{a.min_deg:+.3f}",
                       f"{a.max_deg:+.3f}")
        con.print(ta)
    if result.only_in_photos:
        con.print(f"[bold yellow]not in the AT model[/]: {', '.join(result.only_in_photos)}", highlight=False)
    if result.only_in_model:
        con.print(f"[bold yellow]in the AT model only[/]: {', '.join(result.only_in_model)}", highlight=False)
    for w in result.warnings:
        if w.startswith(("AT yaw", "not every", "the velocity", "RtkFlag")):
            con.print(f"[bold yellow]warning[/] {w}", highlight=False)
