"""Rerun recordings of the ship's panoramic camera: ``locate`` step by step, and ``panorama``.

:class:`ShipRecorder` observes :func:`shoreviz.ship.locate.locate`; like the drone's
:class:`shoreviz.recording.Recorder` it writes a temporary file beside the target and
renames it when the run ends, so a recording is complete or absent.

Layout:

* static: ``image`` (the panorama, JPEG), ``image/edges``, ``image/enc/initial`` (chart
  line at the initial pose), ``image/horizon`` and ``image/rim`` (circles), ``params``,
  ``map/shoreline`` (the visible chart lines), ``map/ship/initial`` (+ ``heading``);
  ``unwrapped`` (the strip around the horizon, bearing from the bow against elevation, at
  full resolution: :class:`shoreviz.cameras.mirror.Unwrap`), ``unwrapped/edges``,
  ``unwrapped/enc/initial``;
* timeline ``iteration`` (both stages one after the other): ``image/enc/best``,
  ``image/enc/found`` / ``image/enc/unfound``, ``unwrapped/enc/best`` / ``unwrapped/enc/found``,
  ``stats/{d_min_mean_px,d_min_std_px,n_seeking,n_found,score,radius_px}``,
  ``corrections/heading_deg``, ``corrections/position/{east_m,north_m}`` (with the position);
* at the end: ``image/enc/refined`` and ``unwrapped/enc/refined``, ``corrections/refined/*``,
  ``map/ship/corrected`` (+ ``heading``), ``std/*``, ``log``.
"""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from ..cameras.mirror import Unwrap
from ..cameras.pose import pixels_at
from ..geo.frames import wrap_deg
from . import COLORS
from .stream import RecordingFile

__all__ = ["ShipRecorder", "record_panorama", "ship_blueprint"]


SERIES = {
    "stats/d_min_mean_px": "d_min mean (px)", "stats/d_min_std_px": "d_min std (px)",
    "stats/radius_px": "radius l (px)",
    "stats/n_seeking": "points seeking", "stats/n_found": "points found", "stats/score": "score S",
    "corrections/heading_deg": "heading (deg)", "corrections/refined/heading_deg": "heading, refined (deg)",
    "corrections/position/east_m": "east (m)", "corrections/position/north_m": "north (m)",
    "corrections/refined/east_m": "east, refined (m)", "corrections/refined/north_m": "north, refined (m)",
}
"""Every time series of the recording and its legend name (logged once, static, as ``SeriesLines``)."""


def ship_blueprint(solve_position: bool = True,
                   strip_window_px: tuple[float, float, float] | None = None) -> rrb.Blueprint:
    """Image and its unwrapped strip with overlays; the statistics and corrections as the drone's
    recording shows them (one panel per quantity, named series); log, map and parameters.

    ``strip_window_px``: (first column, last column, rows) of the strip the view opens on (a
    quarter of the horizon is readable in the panel; the whole strip is a sliver).
    """
    bounds = None
    if strip_window_px is not None:
        c0, c1, rows = strip_window_px
        bounds = rrb.VisualBounds2D(x_range=[c0, c1], y_range=[-0.5, rows - 0.5])
    series = [
        rrb.TimeSeriesView(origin="stats", contents=["stats/d_min_mean_px", "stats/d_min_std_px", "stats/radius_px"],
                           name="d_min mean and std, radius l (px)"),
        rrb.TimeSeriesView(origin="stats", contents=["stats/n_seeking", "stats/n_found"],
                           name="points seeking and found"),
        rrb.TimeSeriesView(origin="corrections", contents=["corrections/heading_deg",
                                                           "corrections/refined/heading_deg"],
                           name="heading correction (deg)"),
    ]
    if solve_position:
        series.append(rrb.TimeSeriesView(origin="corrections", contents=["corrections/position/**",
                                                                         "corrections/refined/east_m",
                                                                         "corrections/refined/north_m"],
                                         name="position correction (m)"))
    series.append(rrb.TimeSeriesView(origin="stats", contents=["stats/score"], name="score S of the best candidate"))
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial2DView(origin="image", name="panorama, edges and chart line"),
                rrb.Spatial2DView(origin="unwrapped", name="unwrapped: bearing from the bow (x) against elevation",
                                  visual_bounds=bounds),
                row_shares=[3, 1.3],
            ),
            rrb.Vertical(*series),
            rrb.Vertical(
                rrb.TextLogView(origin="log", name="log"),
                rrb.MapView(origin="map", name="map"),
                rrb.TextDocumentView(origin="params", name="parameters"),
            ),
            column_shares=[3, 2, 1.3],
        ),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(timeline="iteration", play_state="following"),
    )


def strip_window(unwrap: Unwrap, cols: np.ndarray, width_deg: float = 90.0) -> tuple[float, float, float]:
    """The ``width_deg`` wide window of the strip (first column, last column, rows) that holds the
    most of the given columns (the chart line's): where the view opens."""
    w = unwrap.width_px
    n = max(1, int(round(width_deg / unwrap.deg_per_col)))
    c = np.asarray(cols, dtype=float)
    c = c[np.isfinite(c)]
    if not len(c) or n >= w:
        return 0.0, float(min(n, w)), float(unwrap.height_px)
    hist = np.bincount(np.clip(c.astype(np.int64), 0, w - 1), minlength=w)
    window = np.convolve(np.concatenate([hist, hist[: n - 1]]), np.ones(n, dtype=np.int64), mode="valid")[:w]
    start = float(min(int(np.argmax(window)), w - n))  # a window across bearing 0 opens at its right end
    return start, start + n, float(unwrap.height_px)


def _strips(u: np.ndarray, v: np.ndarray, ok: np.ndarray, line_id: np.ndarray) -> list[np.ndarray]:
    idx = np.flatnonzero(ok)
    if len(idx) < 2:
        return []
    breaks = np.flatnonzero((np.diff(idx) > 1) | (np.diff(line_id[idx]) != 0)) + 1
    return [np.column_stack([u[p], v[p]]).astype(np.float32) for p in np.split(idx, breaks) if len(p) >= 2]


def _heading_line(lat: float, lon: float, heading_deg: float, length_m: float = 300.0) -> np.ndarray:
    a = math.radians(heading_deg)
    dlat = length_m * math.cos(a) / 111_320.0
    dlon = length_m * math.sin(a) / (111_320.0 * math.cos(math.radians(lat)))
    return np.array([[lat, lon], [lat + dlat, lon + dlon]])


def _circle(u0: float, v0: float, r: float, n: int = 360) -> np.ndarray:
    t = np.linspace(0, 2 * np.pi, n)
    return np.column_stack([u0 + r * np.cos(t), v0 + r * np.sin(t)]).astype(np.float32)


class ShipRecorder:
    """Writes a Rerun recording of one ``locate`` run (an observer)."""

    def __init__(self, path: str | Path, jpeg_quality: int = 80, max_points: int = 5_000,
                 solve_position: bool = True):
        self.path = Path(path)
        self.jpeg_quality = jpeg_quality
        self.max_points = max_points
        self.solve_position = solve_position  # the blueprint's position panel
        self._unwrap: Unwrap | None = None
        self.rec: rr.RecordingStream = None  # type: ignore[assignment]  # set by on_setup
        self._file: RecordingFile | None = None
        self._n = 0
        self._series: dict[str, list] = {"iteration": []}
        self.finished = False

    def _line(self, entity: str, setup, pose, at, color, static: bool = False) -> None:
        """The chart line at a pose, on the image (``image/<entity>``) and on the strip (``unwrapped/<entity>``)."""
        pts = setup.scene.points()
        u, v = pixels_at(setup.camera, pose, pts.enu_m, at)
        self._lines(entity, setup, u, v, color, static)

    def _lines(self, entity: str, setup, u: np.ndarray, v: np.ndarray, color, static: bool = False) -> None:
        ok = setup.camera.in_frame(u, v)
        line_id = setup.scene.points().line_id
        radii = rr.Radius.ui_points(1.5)
        self.rec.log(f"image/{entity}", rr.LineStrips2D(_strips(u, v, ok, line_id), colors=color, radii=radii),
                     static=static)
        if self._unwrap is not None:
            self.rec.log(f"unwrapped/{entity}", rr.LineStrips2D(self._unwrap.strips(u, v, line_id), colors=color,
                                                                radii=radii), static=static)

    def on_setup(self, setup) -> None:
        """Start the file; log the parameters, the map and the geometry of the mirror."""
        from ..ship.state import ShipPose

        s = setup.initial
        self._unwrap = Unwrap(setup.camera)
        u, v = pixels_at(setup.camera, ShipPose(False, s.pitch_deg, s.roll_deg), setup.scene.points().enu_m,
                         (s.heading_deg,))
        window = strip_window(self._unwrap, self._unwrap.from_pixels(u, v)[0])
        self._file = RecordingFile(self.path, Path(setup.image).stem, ship_blueprint(self.solve_position, window))
        self.rec = self._file.rec
        rec = self.rec
        for name, label in SERIES.items():
            if self.solve_position or not name.endswith("_m"):
                rec.log(name, rr.SeriesLines(names=[label]), static=True)
        cam = setup.camera
        lines = [f"- image: `{setup.image}`", f"- chart: `{setup.chart}`",
                 f"- initial: heading {s.heading_deg:.3f} deg, lat {s.lat_deg:.7f}, lon {s.lon_deg:.7f}, "
                 f"height {s.height_m:.2f} m, pitch {s.pitch_deg:g}, roll {s.roll_deg:g}",
                 f"- mirror a {cam.mirror_a_m} m, b {cam.mirror_b_m} m, f {cam.focal_px} px: xi {cam.xi:.4f}, "
                 f"gamma {cam.gamma_px:.1f} px, horizon radius {cam.horizon_radius_px:.1f} px",
                 f"- shore height {setup.scene.shore_height_m:.2f} m, horizon {setup.scene.horizon_m:.0f} m, "
                 f"{setup.n_points} visible chart points, {setup.n_in_view} on the ring"]
        rec.log("params", rr.TextDocument("\n".join(lines), media_type="text/markdown"), static=True)
        geo = []
        for ln in setup.scene.lines:
            idx = np.flatnonzero(ln.visible)
            if len(idx) < 2:
                continue
            for part in np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1):
                if len(part) >= 2:
                    geo.append(ln.lonlat[part][:, ::-1])
        if geo:
            rec.log("map/shoreline", rr.GeoLineStrings(lat_lon=geo, colors=COLORS["shoreline"],
                                                       radii=rr.Radius.ui_points(2.0)), static=True)
        rec.log("map/ship/initial", rr.GeoPoints(lat_lon=[[s.lat_deg, s.lon_deg]], radii=rr.Radius.ui_points(6.0),
                                                 colors=COLORS["initial"]), static=True)
        rec.log("map/ship/initial/heading", rr.GeoLineStrings(lat_lon=[_heading_line(s.lat_deg, s.lon_deg,
                                                                                     s.heading_deg)],
                                                              colors=COLORS["initial"], radii=rr.Radius.ui_points(2.0)),
                static=True)
        u0, v0 = cam.centre_px
        rec.log("image/horizon", rr.LineStrips2D([_circle(u0, v0, cam.horizon_radius_px)], colors=(120, 120, 255),
                                                 radii=rr.Radius.ui_points(1.0)), static=True)
        rec.log("image/rim", rr.LineStrips2D([_circle(u0, v0, cam.usable_rim_px)], colors=(255, 255, 255),
                                             radii=rr.Radius.ui_points(1.0)), static=True)

    def _jpeg(self, entity: str, image: np.ndarray) -> None:
        ok, buf = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, self.jpeg_quality])
        if ok:
            self.rec.log(entity, rr.EncodedImage(contents=buf.tobytes(), media_type="image/jpeg", draw_order=0.0),
                         static=True)

    def on_edges(self, edge_map, setup) -> None:
        """The image, its edges and the chart line at the initial pose; the same on the unwrapped strip."""
        rec = self.rec
        unwrap = self._unwrap
        if edge_map.image is not None:
            self._jpeg("image", edge_map.image)
            if unwrap is not None:
                self._jpeg("unwrapped", unwrap.image(edge_map.image))
        nz = cv2.findNonZero(edge_map.edges)
        pts = nz.reshape(-1, 2).astype(np.float32) if nz is not None else np.zeros((0, 2), np.float32)
        radii = rr.Radius.ui_points(1.0)
        rec.log("image/edges", rr.Points2D(pts, colors=COLORS["edges"], radii=radii, draw_order=1.0), static=True)
        if unwrap is not None:
            col, row = unwrap.from_pixels(pts[:, 0], pts[:, 1])
            keep = np.isfinite(col)
            rec.log("unwrapped/edges", rr.Points2D(np.column_stack([col[keep], row[keep]]).astype(np.float32),
                                                   colors=COLORS["edges"], radii=radii, draw_order=1.0), static=True)
        from ..ship.state import ShipPose

        s = setup.initial
        self._line("enc/initial", setup, ShipPose(False, s.pitch_deg, s.roll_deg), (s.heading_deg,),
                   COLORS["initial"], static=True)

    def on_iteration(self, it, setup) -> None:
        """One search level: the best chart line, found/unfound points, the statistics."""
        rec = self.rec
        self._n += 1
        rec.set_time("iteration", sequence=self._n)
        cam = setup.camera
        u, v = it.line_u_px, it.line_v_px
        ok = cam.in_frame(u, v)
        self._lines("enc/best", setup, u, v, COLORS["best"])
        step = max(1, int(np.ceil(len(u) / self.max_points)))
        radii = rr.Radius.ui_points(2.0)
        for name, sel, color in (("found", it.found, COLORS["found"]), ("unfound", ok & ~it.found, COLORS["unfound"])):
            idx = np.flatnonzero(sel)[::step]
            rec.log(f"image/enc/{name}", rr.Points2D(np.column_stack([u[idx], v[idx]]).astype(np.float32),
                                                      colors=color, radii=radii, draw_order=3.0))
            if self._unwrap is not None:
                col, row = self._unwrap.from_pixels(u[idx], v[idx])
                keep = np.isfinite(col)
                rec.log(f"unwrapped/enc/{name}", rr.Points2D(np.column_stack([col[keep], row[keep]]).astype(np.float32),
                                                             colors=color, radii=radii, draw_order=3.0))
        s = setup.initial
        b = dict(zip(it.pose.names, it.best, strict=True))
        corr = {"corrections/heading_deg": float(wrap_deg(b["heading"] - s.heading_deg))}
        if self.solve_position:
            corr |= {"corrections/position/east_m": b.get("east", 0.0),
                     "corrections/position/north_m": b.get("north", 0.0)}
        self._series["iteration"].append(self._n)
        for name, value in (("stats/d_min_mean_px", it.d_min_mean_px), ("stats/d_min_std_px", it.d_min_std_px),
                            ("stats/n_seeking", it.n_seeking), ("stats/n_found", it.n_found),
                            ("stats/score", it.score), ("stats/radius_px", it.radius_px), *corr.items()):
            self._series.setdefault(name, []).append(float(value))

    def on_result(self, result) -> None:
        """The answer: refined chart line, corrected ship on the map, std, the log; then close."""
        rec = self.rec
        if rec is None:
            return
        seq = np.asarray(self._series.pop("iteration"), dtype=np.int64)
        if len(seq):
            for name, values in self._series.items():
                rr.send_columns(name, indexes=[rr.TimeColumn("iteration", sequence=seq)],
                                columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=np.float64)),
                                recording=rec)
            rec.set_time("iteration", sequence=int(seq[-1]))
        setup = result.setup
        c = result.corrected
        if c is not None:
            from ..ship.state import ShipPose

            pose = ShipPose(result.params.solve_position, c.pitch_deg, c.roll_deg, result.params.metres_per_deg)
            at = (c.heading_deg, *result.offset_m) if result.params.solve_position else (c.heading_deg,)
            self._line("enc/refined", setup, pose, at, COLORS["refined"])
            refined = {"heading_deg": result.correction["heading_deg"]}
            if result.params.solve_position:
                refined |= {"east_m": result.offset_m[0], "north_m": result.offset_m[1]}
            for name, value in refined.items():
                rec.log(f"corrections/refined/{name}", rr.Scalars(float(value)))
            rec.log("map/ship/corrected", rr.GeoPoints(lat_lon=[[c.lat_deg, c.lon_deg]], radii=rr.Radius.ui_points(6.0),
                                                       colors=COLORS["best"]))
            rec.log("map/ship/corrected/heading", rr.GeoLineStrings(
                lat_lon=[_heading_line(c.lat_deg, c.lon_deg, c.heading_deg)], colors=COLORS["best"],
                radii=rr.Radius.ui_points(2.0)))
        obs = result.observability
        if obs is not None:
            for k, val in obs.std_dict().items():
                rec.log(f"std/{k}", rr.Scalars(float(val) if val is not None else float("nan")))
        for w in result.warnings:
            rec.log("log", rr.TextLog(f"[{w.code}] {w.message}", level=rr.TextLogLevel.WARN))
        if c is not None:
            d = result.correction
            text = (f"status {result.status}: heading {c.heading_deg:.4f} deg (correction {d['heading_deg']:+.4f}), "
                    f"lat {c.lat_deg:.7f}, lon {c.lon_deg:.7f} "
                    f"(east {d['east_m']:+.2f} m, north {d['north_m']:+.2f} m)")
        else:
            text = f"status {result.status}: no answer"
        rec.log("log", rr.TextLog(text, level=rr.TextLogLevel.INFO if result.exit_code == 0 else rr.TextLogLevel.ERROR))
        self.close()

    def close(self, keep: bool = True) -> None:
        """Write the footer and move the file into place (or drop it with ``keep=False``)."""
        if self._file is None or self.finished:
            return
        self.finished = True
        self._file.close(keep)


def record_panorama(path: str | Path, pano, panorama_bgr: np.ndarray, mercator_bgr: np.ndarray) -> None:
    """A recording of ``shoreviz panorama``: both renderings, the chart lines' pixels, the map."""
    bp = rrb.Blueprint(rrb.Horizontal(rrb.Spatial2DView(origin="mercator", name="Mercator (Fig. 5a)"),
                                      rrb.Spatial2DView(origin="panorama", name="hyperboloidal (Fig. 5b)"),
                                      rrb.MapView(origin="map", name="map")))
    with RecordingFile(path, "panorama", bp) as rec:
        for name, img in (("mercator", mercator_bgr), ("panorama", panorama_bgr)):
            ok, buf = cv2.imencode(".png", img)
            rec.log(name, rr.EncodedImage(contents=buf.tobytes(), media_type="image/png"), static=True)
        strips = [uv.astype(np.float32) for _, _, uv in pano.polylines]
        rec.log("panorama/lines", rr.LineStrips2D(strips, colors=COLORS["best"], radii=rr.Radius.ui_points(1.0)),
                static=True)
        geo = [ll[:, ::-1] for _, ll, _ in pano.polylines]
        if geo:
            rec.log("map/shoreline", rr.GeoLineStrings(lat_lon=geo, colors=COLORS["shoreline"],
                                                       radii=rr.Radius.ui_points(2.0)), static=True)
        s = pano.scene.state
        rec.log("map/ship", rr.GeoPoints(lat_lon=[[s.lat_deg, s.lon_deg]], radii=rr.Radius.ui_points(6.0),
                                         colors=COLORS["initial"]), static=True)
        rec.log("map/ship/heading", rr.GeoLineStrings(lat_lon=[_heading_line(s.lat_deg, s.lon_deg, s.heading_deg)],
                                                      colors=COLORS["initial"]), static=True)
