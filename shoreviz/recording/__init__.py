"""Rerun recording of a correction: every iteration of the match, in one file.

:class:`Recorder` is an observer of :func:`shoreviz.drone.pipeline.correct`. It owns an explicit
``rr.RecordingStream``, writes to a temporary file beside the target and renames it when
the run ends (footer written), so a recording is either complete or absent. This is the
only module that imports rerun.

Layout (entity paths; later tools and tests read these):

* static: ``photo`` (the photo file's own bytes, colour; a colour JPEG of the undistorted
  photo when the pipeline undistorted it), ``photo/edges`` (Canny edge pixels),
  ``photo/enc/initial`` (chart line at the initial angles), ``params`` (the run's
  parameters), ``map/shoreline``, ``map/camera``, ``map/footprint``;
* timeline ``iteration``: ``photo/enc/best`` (chart line of the level's best candidate),
  ``photo/enc/found`` / ``photo/enc/unfound`` (chart points with / without an edge within
  the radius), ``photo/enc/radius`` (the neighbourhood circle at a few points),
  ``stats/{d_min_mean_px,d_min_std_px,n_seeking,n_found,score,radius_px}``,
  ``corrections/{yaw,pitch,roll}_deg`` (that iteration's angle minus the initial angle);
* timeline ``candidate`` (and ``iteration``): ``candidates/score`` for every scored
  candidate; with ``record_all_candidates`` also ``candidates/line``;
* ``photo/shape/simplified`` (static): the RDP-simplified shoreline of the shape check;
  ``shape/*`` its measures (constant series), ``std/*`` the fit's standard deviations;
* ``corrections/refined/*`` and ``photo/enc/refined`` (last iteration): the answer after
  the continuous refinement;
* ``photo/enc/runner_up`` (last iteration): the chart line of the best distinct runner-up
  basin; ``trust/valley/<k>`` the cost along the k-th scanned direction (timeline
  ``valley_offset``, 1e-4 deg) with ``trust/valley/<k>_rise`` the rise marking its edge,
  ``trust/valley_halfwidth_deg/<k>``, ``trust/runner_up_ratio``, ``trust/match_share`` and
  the ``trust`` document;
* ``log``: warnings and the final result; ``structures/width_m/<feature>`` (the width each
  level used) and the ``structures`` table of the final widths and their sources.

:func:`record_evaluation` writes the accuracy analysis of ``shoreviz evaluate``: per photo
(timeline ``photo``) ``differences/{source,corrected}/{yaw,pitch,roll}_deg``, and the
statistics table ``evaluation``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from ..cameras import ATTITUDE, in_image, pixels_at
from ..drone.pipeline import BaseObserver
from ..geo.frames import camera_from_enu
from ..geo.horizon import DEFAULT_REFRACTION
from ..geo.projection import polylines_px
from ..matcher.horizon import predicted_horizon_px
from .photo import Background, edge_points, encoded_photo, original_photo, shows_file_pixels
from .stream import RecordingFile

COLORS = {
    "edges": (255, 220, 0),
    "initial": (255, 60, 60),
    "best": (0, 200, 255),
    "found": (60, 255, 60),
    "unfound": (255, 0, 200),
    "radius": (255, 255, 255),
    "shoreline": (0, 90, 255),
    "footprint": (255, 140, 0),
    "refined": (0, 200, 255),  # the final chart line: the same cyan as the best line
    "runner_up": (255, 150, 0),  # the best distinct runner-up basin's chart line (orange)
}


def blueprint() -> rrb.Blueprint:
    """Photo with overlays large; time series grouped like the paper's figures; log; map."""
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial2DView(origin="photo", name="photo, edges and chart line"),
            rrb.Vertical(
                rrb.TimeSeriesView(origin="stats", contents=["stats/d_min_mean_px", "stats/d_min_std_px",
                                                             "stats/radius_px"],
                                   name="d_min mean and std, radius l (px), Fig. 10-11"),
                rrb.TimeSeriesView(origin="stats", contents=["stats/n_seeking", "stats/n_found"],
                                   name="points seeking and found, Fig. 12-15"),
                rrb.TimeSeriesView(origin="corrections", name="corrections (deg), Fig. 16-17"),
                rrb.TimeSeriesView(origin="stats", contents=["stats/score"], name="score S of the best candidate"),
                rrb.TimeSeriesView(origin="candidates", contents=["candidates/score"],
                                   name="score of every candidate"),
                rrb.TimeSeriesView(origin="shape", name="shape of the shoreline in view"),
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


def _thin(a: np.ndarray, n_max: int) -> np.ndarray:
    if len(a) <= n_max:
        return a
    return a[:: int(np.ceil(len(a) / n_max))]


class Recorder(BaseObserver):
    """Writes a Rerun recording of one ``correct`` run (an observer of the pipeline)."""

    def __init__(self, path: str | Path, record_all_candidates: bool = False, jpeg_quality: int = 70,
                 max_edge_points: int = 150_000, max_line_points: int = 5_000):
        self.path = Path(path)
        self.record_all_candidates = record_all_candidates
        self.jpeg_quality = jpeg_quality
        self.max_edge_points = max_edge_points
        self.max_line_points = max_line_points
        self.rec: rr.RecordingStream | None = None
        self._file: RecordingFile | None = None
        self._n_candidates = 0
        self._series: dict[str, list] = {"iteration": []}
        self._setup = None
        self._background = Background()  # photo / edge layers logged off the critical path
        self.finished = False

    # -- helpers -----------------------------------------------------------------------
    def _log_line(self, entity: str, u, v, color, static: bool = False):
        s = self._setup
        assert s is not None and self.rec is not None  # on_setup came first
        w, h = s.camera.width_px, s.camera.height_px
        strips = polylines_px(u, v, in_image(u, v, w, h), s.points.line_id)
        self.rec.log(entity, rr.LineStrips2D(strips, colors=color, radii=rr.Radius.ui_points(1.5)), static=static)

    # -- observer interface --------------------------------------------------------------
    def on_setup(self, setup):
        """Static data: the parameters, the initial chart line, the map."""
        self._setup = setup
        self._file = RecordingFile(self.path, Path(setup.photo).stem, blueprint())
        self.rec = self._file.rec
        rec = self.rec
        f = setup.frame
        params = [
            f"# {Path(setup.photo).name}",
            f"- chart: `{setup.chart}`; features: {', '.join(setup.shoreline.requested)}",
            f"- camera position: {f.lat_deg:.7f}, {f.lon_deg:.7f}, {f.h_m:.2f} m (in the datum of the shoreline "
            f"height); frame {f.frame}",
            f"- shoreline height: {setup.shore_height_m:.2f} m; {len(setup.points)} chart points "
            f"({setup.points.spacing_m * 100:.1f} cm apart), {setup.n_in_view} in view",
            f"- camera: {setup.camera.width_px} x {setup.camera.height_px}, fx {setup.camera.fx_px:.2f}, "
            f"fy {setup.camera.fy_px:.2f}, r_nom {setup.camera.r_nom_deg:.4f} deg",
            f"- initial yaw {setup.initial_deg[0]:.4f}, pitch {setup.initial_deg[1]:.4f}, "
            f"roll {setup.initial_deg[2]:.4f} deg",
        ]
        n_struct = len(setup.structure_model.structures)
        if n_struct:
            params.append(f"- structures modelled two-sided: {n_struct} (widths estimated from the photo unless "
                          "the chart gives HORWID; see the `structures` table)")
        rec.log("candidates/score", rr.SeriesPoints(marker_sizes=[1.5], names=["candidate score"]), static=True)
        lines = [np.asarray(g.coords)[:, [1, 0]] for g in setup.shoreline.lines if len(g.coords) >= 2]
        if lines:
            rec.log("map/shoreline", rr.GeoLineStrings(lat_lon=lines, colors=COLORS["shoreline"],
                                                       radii=rr.Radius.ui_points(2.0)), static=True)
        fp = setup.footprint_lonlat[:, [1, 0]]
        rec.log("map/footprint", rr.GeoLineStrings(lat_lon=[np.vstack([fp, fp[:1]])], colors=COLORS["footprint"],
                                                   radii=rr.Radius.ui_points(2.0)), static=True)
        rec.log("map/camera", rr.GeoPoints(lat_lon=[[f.lat_deg, f.lon_deg]], radii=rr.Radius.ui_points(6.0),
                                           colors=(255, 0, 0)), static=True)
        # the set-up's warnings at iteration 0, not static: a static row on `log` would shadow
        # every later (timed) row, and the viewer's log view would show none of them
        rec.set_time("iteration", sequence=0)
        for w in setup.warnings:
            rec.log("log", rr.TextLog(f"[{w.code}] {w.message}", level=rr.TextLogLevel.WARN))
        sh = setup.shape
        params.append(f"- shape: direction spread {sh.direction_spread:.4f}, {sh.n_bends} bends, max deviation "
                      f"from RDP {sh.deviation_max_m:.3f} m, snake continuity {sh.snake_continuity:.3f}, "
                      f"curvature {sh.snake_curvature:.2f}{' - STRAIGHT' if sh.straight else ''}")
        rec.log("params", rr.TextDocument("\n".join(params), media_type="text/markdown"), static=True)

    def on_edges(self, edge_map, setup):
        """The photo and its edges."""
        rec = self.rec
        self._log_photo(edge_map, setup)
        self._background.start(lambda: self._log_edges(edge_map.edges), "edges")
        agree = edge_map.land_side_agreement
        note = (f"edges: {edge_map.source}" + (f" (land side agreed by {agree:.0%} of the line)" if agree is not None
                                                else ""))
        rec.log("edges_source", rr.TextDocument(note), static=True)
        self._camera = edge_map.camera_for(setup.camera)
        u, v = pixels_at(self._camera, ATTITUDE, setup.points.enu_m, setup.initial_deg)
        self._log_line("photo/enc/initial", u, v, COLORS["initial"], static=True)
        sh = setup.shape
        if sh.simplified_enu:
            dz = setup.shore_height_m - setup.frame.h_m
            strips = []
            cam = self._camera
            for xy in sh.simplified_enu:
                dense = np.vstack([np.linspace(a, b, 50) for a, b in zip(xy[:-1], xy[1:])])
                u, v = pixels_at(cam, ATTITUDE, np.column_stack([dense, np.full(len(dense), dz)]), setup.initial_deg)
                ok = np.isfinite(u)
                if ok.sum() >= 2:
                    strips.append(np.column_stack([u[ok], v[ok]]).astype(np.float32))
            rec.log("photo/shape/simplified", rr.LineStrips2D(strips, colors=(255, 255, 255),
                                                              radii=rr.Radius.ui_points(1.0)), static=True)

    def _log_photo(self, edge_map, setup):
        """``photo``: the file's own bytes when the edges are in its pixels, else (undistorted)
        a colour JPEG made from the file in a background thread (see :mod:`.photo`)."""
        rec = self.rec
        same = shows_file_pixels(setup.camera, edge_map)
        original = original_photo(setup.photo) if same else None
        if original is not None:
            rec.log("photo", rr.EncodedImage(contents=original[0], media_type=original[1], draw_order=0.0),
                    static=True)
            return

        def job():
            data = encoded_photo(setup.photo, setup.camera, undistort=not same, jpeg_quality=self.jpeg_quality)
            if data is not None:
                rec.log("photo", rr.EncodedImage(contents=data, media_type="image/jpeg", draw_order=0.0),
                        static=True)

        self._background.start(job, "photo")

    def _log_edges(self, edges):
        """``photo/edges``: the Canny edge pixels as points (run in a background thread)."""
        self.rec.log("photo/edges", rr.Points2D(edge_points(edges, self.max_edge_points), colors=COLORS["edges"],
                                                radii=rr.Radius.ui_points(1.0), draw_order=1.0), static=True)

    def on_iteration(self, it, setup):
        """Queue the iteration's layers for the worker thread (in order; joined in on_result)."""
        self._background.serial(lambda: self._log_iteration(it, setup))

    def _log_iteration(self, it, setup):
        """One level: the best line, found/unfound points, radius, statistics, corrections, candidates."""
        rec = self.rec
        rec.set_time("iteration", sequence=it.index)
        self._log_line("photo/enc/best", it.line_u_px, it.line_v_px, COLORS["best"])
        uv = np.column_stack([it.line_u_px, it.line_v_px]).astype(np.float32)
        seeking = np.isfinite(it.line_u_px)
        w, h = setup.camera.width_px, setup.camera.height_px
        seeking &= (it.line_u_px >= 0) & (it.line_u_px <= w - 1) & (it.line_v_px >= 0) & (it.line_v_px <= h - 1)
        found = uv[it.found]
        unfound = uv[seeking & ~it.found]
        rec.log("photo/enc/found", rr.Points2D(_thin(found, self.max_line_points), colors=COLORS["found"],
                                               radii=rr.Radius.ui_points(2.0), draw_order=3.0))
        rec.log("photo/enc/unfound", rr.Points2D(_thin(unfound, self.max_line_points), colors=COLORS["unfound"],
                                                 radii=rr.Radius.ui_points(2.0), draw_order=3.0))
        centres = _thin(found if len(found) else uv[seeking], 12)[:12]
        half = [[it.radius_px, it.radius_px]] * len(centres)
        rec.log("photo/enc/radius", rr.Ellipses2D(centers=centres, half_sizes=half,
                                                  colors=COLORS["radius"], line_radii=rr.Radius.ui_points(1.0)))
        sh = setup.shape
        init = setup.initial_deg
        dyaw = (it.yaw_deg - init[0] + 180.0) % 360.0 - 180.0
        # scalars are batched and sent as columns when the run ends (one call per series)
        self._series["iteration"].append(it.index)
        for name, value in (("stats/d_min_mean_px", it.d_min_mean_px), ("stats/d_min_std_px", it.d_min_std_px),
                            ("stats/n_seeking", it.n_seeking), ("stats/n_found", it.n_found),
                            ("stats/score", it.score), ("stats/radius_px", it.radius_px),
                            ("shape/direction_spread", sh.direction_spread),
                            ("shape/snake_continuity", sh.snake_continuity),
                            ("shape/snake_curvature", sh.snake_curvature),
                            ("shape/deviation_mean_m", sh.deviation_mean_m),
                            ("corrections/yaw_deg", dyaw), ("corrections/pitch_deg", it.pitch_deg - init[1]),
                            ("corrections/roll_deg", it.roll_deg - init[2])):
            self._series.setdefault(name, []).append(float(value))
        k = len(it.candidates)
        seq = np.arange(self._n_candidates, self._n_candidates + k)
        self._n_candidates += k
        rr.send_columns("candidates/score",
                        indexes=[rr.TimeColumn("candidate", sequence=seq),
                                 rr.TimeColumn("iteration", sequence=np.full(k, it.index))],
                        columns=rr.Scalars.columns(scalars=it.candidates[:, 3]), recording=rec)
        if self.record_all_candidates:
            pts = it.points_enu[:: max(1, len(it.points_enu) // 4000)]
            cam = self._camera
            strips = []
            for c in it.candidates:
                u, v = pixels_at(cam, ATTITUDE, pts, c[:3])
                ok = np.isfinite(u) & (u >= 0) & (u < w) & (v >= 0) & (v < h)
                strips.append(np.column_stack([u[ok], v[ok]]).astype(np.float32))
            for j, s in enumerate(strips):
                rec.set_time("candidate", sequence=int(seq[j]))
                rec.log("candidates/line", rr.Points2D(s, colors=(200, 200, 200), radii=rr.Radius.ui_points(1.0)))
            rec.reset_time()
            rec.set_time("iteration", sequence=it.index)

    def _send_series(self):
        seq = np.asarray(self._series.pop("iteration"), dtype=np.int64)
        for name, values in self._series.items():
            rr.send_columns(name, indexes=[rr.TimeColumn("iteration", sequence=seq)],
                            columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=np.float64)),
                            recording=self.rec)
        self._series = {"iteration": []}

    def on_result(self, result):
        """The answer: refined line, std, structures, warnings; then the file is completed."""
        rec = self.rec
        if rec is None:
            return
        self._background.drain()  # every iteration logged and its scalars collected
        if self._series["iteration"]:
            self._send_series()
        if result.iterations:
            rec.set_time("iteration", sequence=result.iterations[-1].index)
        if result.refinement is not None and result.correction_deg is not None:
            for name, value in zip(("yaw_deg", "pitch_deg", "roll_deg"), result.correction_deg):
                rec.log(f"corrections/refined/{name}", rr.Scalars(float(value)))
            u, v = pixels_at(self._camera, ATTITUDE, result.points.enu_m, result.corrected_deg)
            self._log_line("photo/enc/refined", u, v, COLORS["refined"])
        self._log_structures(result)
        self._log_trust(result)
        self._log_horizon(result)
        obs = result.observability
        if obs is not None:
            for name, value in zip(("yaw_deg", "pitch_deg", "roll_deg"), obs.std):
                rec.log(f"std/{name}", rr.Scalars(float(value) if np.isfinite(value) else float("nan")))
            rec.log("std/eigen_ratio", rr.Scalars(float(obs.eigen_ratio)))
        for w in result.warnings:
            if w not in result.setup.warnings:
                rec.log("log", rr.TextLog(f"[{w.code}] {w.message}", level=rr.TextLogLevel.WARN))
        if result.corrected_deg is not None:
            c, d = result.corrected_deg, result.correction_deg
            text = (f"status {result.status}: corrected yaw {c[0]:.4f}, pitch {c[1]:.4f}, roll {c[2]:.4f} deg "
                    f"(correction {d[0]:+.4f}, {d[1]:+.4f}, {d[2]:+.4f}) after {len(result.iterations)} iterations")
        else:
            text = f"status {result.status}: no correction"
        rec.log("log", rr.TextLog(text, level=rr.TextLogLevel.INFO if result.exit_code == 0 else rr.TextLogLevel.ERROR))
        self.close()

    def _log_horizon(self, result):
        """``photo/horizon``: the horizon predicted at the start (yellow), the sea-sky boundary found
        near it (points), and the horizon of the answer (green when sharp, grey when not)."""
        hz = getattr(result, "horizon", None)
        if hz is None or self.rec is None:
            return
        s = result.setup
        h = s.frame.h_m - s.shore_height_m
        k = result.params.horizon.refraction_k if result.params else DEFAULT_REFRACTION
        fitted_colour = (60, 220, 60) if hz.sharp else (150, 150, 150)
        for entity, rot, colour in (("photo/horizon/predicted", camera_from_enu(*s.initial_deg), (255, 220, 0)),
                                    ("photo/horizon/fitted", hz.rotation, fitted_colour)):
            u, v = predicted_horizon_px(self._camera, rot, h, k)
            if len(u) > 1:
                self.rec.log(entity, rr.LineStrips2D([np.column_stack([u, v])], colors=colour,
                                                     radii=rr.Radius.ui_points(1.5)))
        self.rec.log("photo/horizon/boundary", rr.Points2D(np.column_stack([hz.boundary_u_px, hz.boundary_v_px]),
                                                           colors=(255, 80, 80), radii=rr.Radius.ui_points(2.0)))
        self.rec.log("photo/horizon/sharp", rr.TextDocument(
            f"sharp: {hz.sharp}" + (f" ({hz.reason})" if hz.reason else "") +
            f"\ncontrast {hz.contrast:.3f}, slope {hz.gradient_per_deg:.0f} grey/deg, "
            f"IQR {hz.residual_iqr_deg:.3f} deg; tilt {hz.tilt_deg:+.3f}, swing {hz.swing_deg:+.3f} deg"))

    def _log_trust(self, result):
        """The trust decision: the runner-up's chart line (orange) beside the answer's, the
        valley profiles as series over the offset along each scanned direction (timeline
        ``valley_offset``, in 1e-4 deg), their half-widths and the runner-up ratio."""
        t = getattr(result, "trust", None)
        if t is None:
            return
        rec = self.rec
        ru = t.ambiguity.runner_up_deg
        if ru is not None:
            u, v = pixels_at(self._camera, ATTITUDE, result.points.enu_m, np.asarray(ru))
            self._log_line("photo/enc/runner_up", u, v, COLORS["runner_up"])
        for k, vl in enumerate(t.valleys):
            seq = np.rint(vl.offsets_deg * 1e4).astype(np.int64)
            rr.send_columns(f"trust/valley/{k}", indexes=[rr.TimeColumn("valley_offset", sequence=seq)],
                            columns=rr.Scalars.columns(scalars=np.asarray(vl.cost, dtype=np.float64)), recording=rec)
            rr.send_columns(f"trust/valley/{k}_rise", indexes=[rr.TimeColumn("valley_offset", sequence=seq[[0, -1]])],
                            columns=rr.Scalars.columns(scalars=[vl.rise, vl.rise]), recording=rec)
            rec.log(f"trust/valley_halfwidth_deg/{k}", rr.Scalars(float(vl.halfwidth_deg)))
        rec.log("trust/runner_up_ratio", rr.Scalars(float(t.ambiguity.runner_up_ratio)))
        rec.log("trust/match_share", rr.Scalars(float(t.match_share)))
        widths = ", ".join(f"{vl.halfwidth_deg:.4f} along {vl.words}" for vl in t.valleys)
        where = "none" if ru is None else ", ".join(f"{x:.4f}" for x in ru)
        lines = [f"# trust: {t.status}",
                 f"- valley half-widths (deg): {widths} (tolerance {t.tolerance_deg:g})",
                 (f"- runner-up: {where} (ratio {t.ambiguity.runner_up_ratio:.3f}, "
                  f"{t.ambiguity.displacement_px:.0f} px, {t.ambiguity.source})"),
                 f"- match share {t.match_share:.3f} within {t.match_radius_px:g} px"]
        rec.log("trust", rr.TextDocument("\n".join(lines), media_type="text/markdown"), static=True)

    def _log_structures(self, result):
        """Widths used at each iteration (structures seen in the photo) and a final table."""
        final = result.structures
        if not final:
            return
        rec = self.rec
        n = len(result.iterations)
        used = ([result.setup.structure_model.initial_widths()] + list(result.width_history))[:n]
        seq = np.arange(1, len(used) + 1, dtype=np.int64)
        rows = ["| feature | CATSLC | name | width (m) | source | support | in view |", "|---|---|---|---|---|---|---|"]
        for k, w in enumerate(final):
            if w.in_view:
                rr.send_columns(f"structures/width_m/{w.index}", indexes=[rr.TimeColumn("iteration", sequence=seq)],
                                columns=rr.Scalars.columns(scalars=[u[k].width_m for u in used]), recording=rec)
            sup = "-" if w.support is None else f"{w.support:.2f}"
            seen = "-" if w.in_view is None else f"{w.in_view:.2f}"
            rows.append(f"| {w.index} | {w.catslc} | {w.name or '-'} | {w.width_m:.2f} | {w.source} | {sup} | {seen} |")
        rec.log("structures", rr.TextDocument("\n".join(rows), media_type="text/markdown"), static=True)

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *exc: object) -> None:
        # a run that finished has moved its complete file into place already; any other end
        # (an exception, an interrupted run) leaves no file
        self.close(keep=False)

    def close(self, keep: bool = True):
        """Write the footer and move the file into place (or drop it with ``keep=False``)."""
        if self._file is None or self.finished:
            return
        self._background.join(raise_errors=keep)  # the photo and edge layers are in before the footer
        self.finished = True
        self._file.close(keep)


def open_viewer(path: str | Path, web: bool = False, web_port: int = 9090, grpc_port: int = 9876) -> int:
    """Open a recording in the native viewer, or serve it to the web viewer on localhost."""
    import shutil
    import subprocess
    import sys

    exe = shutil.which("rerun")
    base = [exe] if exe else [sys.executable, "-m", "rerun"]
    if web:
        url = web_url(web_port, grpc_port)
        print(f"serving {path} at {url} (Ctrl-C to stop)", flush=True)
        return subprocess.run(base + ["--serve-web", "--web-viewer-port", str(web_port), "--port", str(grpc_port),
                                      str(path)]).returncode
    return subprocess.run(base + [str(path)]).returncode


def web_url(web_port: int = 9090, grpc_port: int = 9876) -> str:
    """The address of the web viewer serving a recording on localhost."""
    return f"http://127.0.0.1:{web_port}?url=rerun%2Bhttp%3A%2F%2Flocalhost%3A{grpc_port}%2Fproxy"


def record_evaluation(path: str | Path, evaluation) -> None:
    """The per-photo differences from the reference angles and the Table 3 statistics, as a
    recording (written to a temporary file and renamed)."""
    with RecordingFile(path, "evaluation") as rec:
        photos = [p for p in evaluation.photos if p["source"] and p["corrected"]]
        seq = np.arange(len(photos), dtype=np.int64)
        for kind in ("source", "corrected"):
            for angle in ("yaw_deg", "pitch_deg", "roll_deg"):
                rr.send_columns(f"differences/{kind}/{angle}", indexes=[rr.TimeColumn("photo", sequence=seq)],
                                columns=rr.Scalars.columns(scalars=[p[kind][angle] for p in photos]), recording=rec)
        for i, p in enumerate(photos):
            rec.set_time("photo", sequence=i)
            rec.log("log", rr.TextLog(f"{p['photo']}: status {p['status']}"))
        rows = ["| angle | kind | n | min abs (deg) | max abs (deg) | mean (deg) | std (deg) |",
                "|---|---|---|---|---|---|---|"]
        for st in evaluation.stats:
            vals = ["-" if v is None else f"{v:.4f}" for v in (st.min_abs_deg, st.max_abs_deg, st.mean_deg, st.std_deg)]
            rows.append(f"| {st.angle} | {st.kind} | {st.n} | " + " | ".join(vals) + " |")
        rec.log("evaluation", rr.TextDocument("\n".join(rows), media_type="text/markdown"), static=True)
