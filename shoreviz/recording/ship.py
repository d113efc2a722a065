"""Rerun recordings of the ship's panoramic camera: ``locate`` step by step, and ``panorama``.

:class:`ShipRecorder` observes :func:`shoreviz.ship.locate.locate`; like the drone's
:class:`shoreviz.recording.Recorder` it writes a temporary file beside the target and
renames it when the run ends, so a recording is complete or absent.

Layout:

* static: ``image`` (the panorama, JPEG), ``image/edges``, ``image/enc/initial`` (chart
  line at the initial pose), ``image/horizon`` and ``image/rim`` (circles), ``params``,
  ``map/shoreline`` (the visible chart lines), ``map/ship/initial`` (+ ``heading``);
* timeline ``iteration`` (both stages one after the other): ``image/enc/best``,
  ``image/enc/found`` / ``image/enc/unfound``,
  ``stats/{d_min_mean_px,d_min_std_px,n_seeking,n_found,score,radius_px}``,
  ``corrections/{heading_deg,east_m,north_m}``;
* at the end: ``image/enc/refined``, ``map/ship/corrected`` (+ ``heading``), ``std/*``, ``log``.
"""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from ..cameras.pose import pixels_at
from ..geo.frames import wrap_deg
from . import COLORS
from .stream import RecordingFile

__all__ = ["ShipRecorder", "record_panorama", "ship_blueprint"]


def ship_blueprint() -> rrb.Blueprint:
    """Image with overlays; the statistics and corrections; log, map and parameters."""
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial2DView(origin="image", name="panorama, edges and chart line"),
            rrb.Vertical(
                rrb.TimeSeriesView(origin="stats", contents=["stats/d_min_mean_px", "stats/d_min_std_px",
                                                             "stats/radius_px"],
                                   name="d_min mean and std, radius (px)"),
                rrb.TimeSeriesView(origin="stats", contents=["stats/n_seeking", "stats/n_found"],
                                   name="points seeking and found"),
                rrb.TimeSeriesView(origin="corrections", name="corrections (deg, m)"),
                rrb.TimeSeriesView(origin="stats", contents=["stats/score"], name="score S of the best candidate"),
            ),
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

    def __init__(self, path: str | Path, jpeg_quality: int = 80, max_points: int = 5_000):
        self.path = Path(path)
        self.jpeg_quality = jpeg_quality
        self.max_points = max_points
        self.rec: rr.RecordingStream = None  # type: ignore[assignment]  # set by on_setup
        self._file: RecordingFile | None = None
        self._n = 0
        self._series: dict[str, list] = {"iteration": []}
        self.finished = False

    def _line(self, entity: str, setup, pose, at, color, static: bool = False) -> None:
        pts = setup.scene.points()
        u, v = pixels_at(setup.camera, pose, pts.enu_m, at)
        ok = setup.camera.in_frame(u, v)
        self.rec.log(entity, rr.LineStrips2D(_strips(u, v, ok, pts.line_id), colors=color,
                                             radii=rr.Radius.ui_points(1.5)), static=static)

    def on_setup(self, setup) -> None:
        """Start the file; log the parameters, the map and the geometry of the mirror."""
        self._file = RecordingFile(self.path, Path(setup.image).stem, ship_blueprint())
        self.rec = self._file.rec
        rec = self.rec
        s = setup.initial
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

    def on_edges(self, edge_map, setup) -> None:
        """The image, its edges and the chart line at the initial pose."""
        rec = self.rec
        if edge_map.image is not None:
            ok, buf = cv2.imencode(".jpg", edge_map.image, [cv2.IMWRITE_JPEG_QUALITY, self.jpeg_quality])
            if ok:
                rec.log("image", rr.EncodedImage(contents=buf.tobytes(), media_type="image/jpeg", draw_order=0.0),
                        static=True)
        nz = cv2.findNonZero(edge_map.edges)
        pts = nz.reshape(-1, 2).astype(np.float32) if nz is not None else np.zeros((0, 2), np.float32)
        rec.log("image/edges", rr.Points2D(pts, colors=COLORS["edges"], radii=rr.Radius.ui_points(1.0),
                                           draw_order=1.0), static=True)
        from ..ship.state import ShipPose

        s = setup.initial
        self._line("image/enc/initial", setup, ShipPose(False, s.pitch_deg, s.roll_deg), (s.heading_deg,),
                   COLORS["initial"], static=True)

    def on_iteration(self, it, setup) -> None:
        """One search level: the best chart line, found/unfound points, the statistics."""
        rec = self.rec
        self._n += 1
        rec.set_time("iteration", sequence=self._n)
        cam = setup.camera
        u, v = it.line_u_px, it.line_v_px
        ok = cam.in_frame(u, v)
        pts = setup.scene.points()
        rec.log("image/enc/best", rr.LineStrips2D(_strips(u, v, ok, pts.line_id), colors=COLORS["best"],
                                                  radii=rr.Radius.ui_points(1.5)))
        uv = np.column_stack([u, v]).astype(np.float32)
        step = max(1, int(np.ceil(len(uv) / self.max_points)))
        rec.log("image/enc/found", rr.Points2D(uv[it.found][::step], colors=COLORS["found"],
                                               radii=rr.Radius.ui_points(2.0), draw_order=3.0))
        rec.log("image/enc/unfound", rr.Points2D(uv[ok & ~it.found][::step], colors=COLORS["unfound"],
                                                 radii=rr.Radius.ui_points(2.0), draw_order=3.0))
        s = setup.initial
        b = dict(zip(it.pose.names, it.best, strict=True))
        corr = {"corrections/heading_deg": float(wrap_deg(b["heading"] - s.heading_deg)),
                "corrections/east_m": b.get("east", 0.0), "corrections/north_m": b.get("north", 0.0)}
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
            self._line("image/enc/refined", setup, pose, at, COLORS["refined"])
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
