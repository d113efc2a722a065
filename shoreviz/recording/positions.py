"""Rerun recording of ``shoreviz positions``: DX/DY/DZ series, regression lines, the flight on a map, tables.

Layout (entity paths):

* timeline ``photo`` (sequence = epoch): ``differences/{dx_m,dy_m,dz_m}`` (GNSS - AT in the output
  CRS), ``regression/{dx_m,dy_m,dz_m}`` (Table 3's line against the epoch at each epoch),
  ``angles/{yaw,pitch,roll}_deg`` (gimbal - AT, when the model has rotations; not for the photos whose
  AT yaw is more than 90 deg from the gimbal's, which the log names);
* static: ``map/gnss`` and ``map/at`` (the projection centres as GeoPoints), ``map/track`` (the
  GNSS track), ``map/differences`` (a GeoLineString from each AT centre to its GNSS centre,
  scaled by ``vector_scale`` so that decimetres show on the map), ``tables`` (Tables 2 and 3, the
  time offset and the angle statistics as markdown); ``log`` (at photo 0: warnings and the photos
  present in only one source).

The file is written to a temporary name beside the target and renamed once complete (footer written).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from .stream import RecordingFile

AXES = ("dx_m", "dy_m", "dz_m")


def blueprint() -> rrb.Blueprint:
    """Series of the differences with their lines, the map, and the tables."""
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.TimeSeriesView(origin="/", contents=["differences/dx_m", "regression/dx_m"], name="DX (m)"),
                rrb.TimeSeriesView(origin="/", contents=["differences/dy_m", "regression/dy_m"], name="DY (m)"),
                rrb.TimeSeriesView(origin="/", contents=["differences/dz_m", "regression/dz_m"], name="DZ (m)"),
                rrb.TimeSeriesView(origin="angles", name="gimbal - AT angles (deg)"),
            ),
            rrb.Vertical(
                rrb.MapView(origin="map", name="flight: GNSS (orange), AT (cyan), differences"),
                rrb.TextDocumentView(origin="tables", name="Tables 2 and 3"),
                rrb.TextLogView(origin="log", name="log"),
                row_shares=[2, 3, 1],
            ),
        ),
        rrb.TimePanel(timeline="photo"),
    )


def _markdown(result) -> str:
    lines = [f"# GNSS - AT, {len(result.photos)} photos ({result.crs_name})", "",
             f"model `{result.model}` ({result.model_format}); lever arm F,R,D = "
             + ", ".join(f"{v:g}" for v in result.lever_arm_frd_m) + " m", "",
             "## Table 2 (m)", "", "| statistic | DX | DY | DZ |", "|---|---|---|---|"]
    for label, key in (("mean", "mean_m"), ("std (n-1)", "std_m"), ("min", "min_m"), ("max", "max_m"),
                       ("median", "median_m")):
        lines.append(f"| {label} | " + " | ".join(f"{getattr(s, key):.3f}" for s in result.table2) + " |")
    for fits in (result.table3_epoch, result.table3_time):
        if fits is None:
            continue
        lines += ["", f"## Table 3: line against {fits[0].against}", "", "| coefficient | DX | DY | DZ |",
                  "|---|---|---|---|",
                  "| slope | " + " | ".join(f"{f.slope_m_per_unit:.3e}" for f in fits) + " |",
                  "| intercept (m) | " + " | ".join(f"{f.intercept_m:.3f}" for f in fits) + " |",
                  "| fit error RMS (m) | " + " | ".join(f"{f.fit_rms_m:.3f}" for f in fits) + " |"]
    if result.time_offset is not None:
        to = result.time_offset
        lines += ["", f"**camera-GNSS time offset**: {to.offset_ms:.0f} +- {to.std_ms:.0f} ms ({to.n} photos, "
                      f"velocity from {to.velocity_source})"]
    if result.angles:
        lines += ["", "## gimbal - AT angles (deg)", "", "| angle | n | mean | std | min | max |",
                  "|---|---|---|---|---|---|"]
        lines += [f"| {a.angle} | {a.n} | {a.mean_deg:+.3f} | {a.std_deg:.3f} | {a.min_deg:+.3f} | {a.max_deg:+.3f} |"
                  for a in result.angles]
    return "\n".join(lines)


def record_positions(path: str | Path, result, vector_scale: float = 10.0) -> None:
    """Write the recording of a :class:`shoreviz.positions.compare.PositionsResult` to ``path`` (atomically)."""
    with RecordingFile(path, "positions", blueprint()) as rec:
        photos = result.photos
        seq = np.array([p.epoch for p in photos], dtype=np.int64)
        d = np.array([p.d_m for p in photos])
        idx = [rr.TimeColumn("photo", sequence=seq)]
        for k, axis in enumerate(AXES):
            rec.log(f"differences/{axis}", rr.SeriesPoints(names=[axis.removesuffix("_m").upper()],
                                                           marker_sizes=[4.0]), static=True)
            rr.send_columns(f"differences/{axis}", indexes=idx, columns=rr.Scalars.columns(scalars=d[:, k]),
                            recording=rec)
            fit = result.table3_epoch[k]
            rec.log(f"regression/{axis}", rr.SeriesLines(names=[f"line {fit.slope_m_per_unit:+.2e} x + "
                                                                f"{fit.intercept_m:+.3f}"]), static=True)
            rr.send_columns(f"regression/{axis}", indexes=idx,
                            columns=rr.Scalars.columns(scalars=fit.slope_m_per_unit * seq + fit.intercept_m),
                            recording=rec)
        with_angles = [p for p in photos if p.gimbal_deg is not None and p.at_deg is not None
                       and p.photo not in result.angles_excluded]
        if with_angles:
            sa = np.array([p.epoch for p in with_angles], dtype=np.int64)
            g = np.array([p.gimbal_deg for p in with_angles])
            a = np.array([p.at_deg for p in with_angles])
            da = g - a
            da[:, 0] = (da[:, 0] + 180.0) % 360.0 - 180.0
            for k, name in enumerate(("yaw_deg", "pitch_deg", "roll_deg")):
                rec.log(f"angles/{name}", rr.SeriesPoints(names=[name.removesuffix("_deg")], marker_sizes=[3.0]),
                        static=True)  # points: photos left out leave gaps, not interpolated lines
                rr.send_columns(f"angles/{name}", indexes=[rr.TimeColumn("photo", sequence=sa)],
                                columns=rr.Scalars.columns(scalars=da[:, k]), recording=rec)
        gl = np.array([p.gnss_lat_lon_h[:2] for p in photos])
        al = np.array([p.at_lat_lon_h[:2] for p in photos])
        rec.log("map/gnss", rr.GeoPoints(lat_lon=gl, radii=rr.Radius.ui_points(5.0), colors=(255, 140, 0)),
                static=True)
        rec.log("map/at", rr.GeoPoints(lat_lon=al, radii=rr.Radius.ui_points(4.0), colors=(0, 200, 255)),
                static=True)
        rec.log("map/track", rr.GeoLineStrings(lat_lon=[gl], colors=(255, 140, 0), radii=rr.Radius.ui_points(1.0)),
                static=True)
        vectors = [np.array([al[i], al[i] + vector_scale * (gl[i] - al[i])]) for i in range(len(photos))]
        rec.log("map/differences", rr.GeoLineStrings(lat_lon=vectors, colors=(255, 60, 60),
                                                     radii=rr.Radius.ui_points(2.0)), static=True)
        rec.log("tables", rr.TextDocument(_markdown(result), media_type="text/markdown"), static=True)
        rec.set_time("photo", sequence=0)  # the log view lists entries on the timeline, not static ones
        rec.log("log", rr.TextLog(f"difference vectors on the map are drawn {vector_scale:g} x longer"))
        for w in result.warnings:
            rec.log("log", rr.TextLog(w, level="WARN"))
