"""``shoreviz ortho``: a corrected photo orthorectified onto the water plane with the INS and the corrected angles.

Reads the photo and its result JSON (angles, position, camera, the shoreline's ellipsoidal height =
the water plane, the chart); writes into the output folder ``ins.tif`` and ``corrected.tif``
(GeoTIFFs on one grid), ``ortho.png`` (both side by side with the chart line drawn over them) and
``ortho.json`` (the grid, the resolution, the chart line's offset in the INS orthophoto, timings).
The recording is the caller's (:mod:`shoreviz.recording.ortho`), from the returned report.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from .. import __version__
from ..errors import InputError, PhotoError
from ..export.formats import check_out_dir
from ..export.grid import GridCRS, grid_crs, utm_crs
from ..export.ortho import (
    OrthoGrid,
    choose_grid,
    ground_shift_m,
    lines_in_grid,
    orthophoto,
    write_geotiff,
)
from ..export.ortho import Progress as Progress
from ..geo.frames import LocalFrame
from ..geo.projection import densify, lines_to_enu
from ..io import atomic_write_bytes, atomic_write_text
from .exports import camera_of_result, load_result, result_frame

FILES = ("ins.tif", "corrected.tif", "ortho.png", "ortho.json")


@dataclass(frozen=True, eq=False)
class OrthoReport:
    """What ``ortho`` made: the grid, both orthophotos (BGR), the chart lines in grid pixels, the offset."""

    out_dir: str
    grid: OrthoGrid
    before: np.ndarray
    after: np.ndarray
    lines_px: list
    shift_median_m: float | None  # the chart line's offset in the INS orthophoto (median over its points)
    shift_max_m: float | None
    timings_s: dict

    def summary(self) -> str:
        """One line for people."""
        g = self.grid
        s = (f"{g.width_px}x{g.height_px} px at {g.gsd_m:g} m in {g.grid.label()}; ")
        if self.shift_median_m is None:
            return s + "no chart line in the photo"
        return s + (f"chart line off by {self.shift_median_m:.2f} m (median; max {self.shift_max_m:.2f} m) "
                    "with the INS angles, on it with the corrected angles")

    def as_dict(self) -> dict:
        """``ortho.json``."""
        g = self.grid
        return {"crs": g.grid.label(), "gsd_m": g.gsd_m, "width_px": g.width_px, "height_px": g.height_px,
                "transform": list(g.transform), "files": list(FILES),
                "chart_offset_before_m": {"median": self.shift_median_m, "max": self.shift_max_m},
                "timings_s": {k: round(v, 3) for k, v in self.timings_s.items()}, "version": __version__}


def _read_photo(path: Path, data: dict, rpath: Path, renamed: bool = False) -> np.ndarray:
    """The photo's pixels, once it is known to be a whole JPEG and the result's photo.

    The JPEG's structure is read as ``correct`` reads it (:func:`~shoreviz.sources.metadata.read_metadata`:
    a truncated file is refused, where OpenCV would decode its first part and fill the rest with grey).
    The photo must carry the name the result gives it and, when the result records it
    (``photo_bytes``), its size; ``renamed`` skips both checks (the photo renamed or re-saved).
    """
    from ..sources.metadata import read_metadata

    if not path.is_file():
        raise PhotoError(f"{path}: no such photo")
    meta = read_metadata(path)
    named = Path(str(data.get("photo", ""))).name
    if not renamed:
        if named != path.name:
            raise InputError(f"{path}: not the photo of {rpath}, which is of {named!r}; give that photo, "
                             "or --photo-renamed if this is it under another name")
        size = data.get("photo_bytes")
        if isinstance(size, int) and meta.file_size_bytes is not None and size != meta.file_size_bytes:
            raise InputError(f"{path}: not the photo of {rpath}: {meta.file_size_bytes} bytes, the result's "
                             f"{named!r} had {size}; give that photo, or --photo-renamed if this is it re-saved")
    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        raise PhotoError(f"{path}: cannot decode the photo")
    return img


def _angles(data: dict, key: str, path: Path) -> tuple[float, float, float]:
    a = data.get(key)
    if not isinstance(a, dict) or any(a.get(k) is None for k in ("yaw_deg", "pitch_deg", "roll_deg")):
        raise InputError(f"{path}: the result has no {key} angles (status {data.get('status')})")
    return float(a["yaw_deg"]), float(a["pitch_deg"]), float(a["roll_deg"])


def _chart_lines(chart: Path, features, frame: LocalFrame, og: OrthoGrid) -> list[np.ndarray]:
    from pyproj import Transformer

    from ..export.grid import WGS84_3D
    from ..sources.chart import read_shoreline

    h = og.grid.horizontal
    back = Transformer.from_crs(h if len(h.axis_info) >= 3 else h.to_3d(), WGS84_3D, always_xy=True)
    xs = [og.west, og.west + og.width_px * og.gsd_m]
    ys = [og.north - og.height_px * og.gsd_m, og.north]
    lon, lat, _ = back.transform([xs[0], xs[1], xs[0], xs[1]], [ys[0], ys[0], ys[1], ys[1]], [0.0] * 4)
    bbox = (float(min(lon)), float(min(lat)), float(max(lon)), float(max(lat)))
    shore = read_shoreline(chart, features or None, bbox)
    return [np.asarray(ln.coords, dtype=float)[:, :2] for ln in shore.lines]


def make_ortho(photo: str | Path, result: str | Path, out_dir: str | Path, crs: str | None = None,
               gsd_m: float | None = None, chart: str | Path | None = None, camera_file: str | Path | None = None,
               overwrite: bool = False, progress: Progress | None = None, photo_renamed: bool = False
               ) -> OrthoReport:
    """Both orthophotos of ``photo`` from its ``result`` JSON, written into ``out_dir`` (see the module docstring)."""
    t0 = time.perf_counter()
    rpath = Path(result)
    data = load_result(rpath)
    image = _read_photo(Path(photo), data, rpath, photo_renamed)
    out = check_out_dir(out_dir, overwrite)
    from ..sources.camera_files import read_camera_file

    camera, why = camera_of_result(data, rpath, read_camera_file(camera_file) if camera_file else None)
    if camera is None:
        raise InputError(f"{rpath}: {why}")
    before = _angles(data, "initial", rpath)
    after = _angles(data, "corrected", rpath)
    pos = data.get("position") or {}
    kind = result_frame(data, rpath)  # the angles' local level frame: the pixel maps go through it
    try:
        frame = LocalFrame(float(pos["lat_deg"]), float(pos["lon_deg"]), float(pos["alt_m"]), kind)
        plane = float(data["shore_height_m"])
    except (KeyError, TypeError, ValueError):
        raise InputError(f"{rpath}: the result has no position or shore_height_m") from None
    grid: GridCRS = grid_crs(crs if crs is not None else utm_crs(frame.lat_deg, frame.lon_deg))
    og = choose_grid(camera, frame, (before, after), plane, grid, gsd_m)
    timings = {"setup": time.perf_counter() - t0}
    n_rows = 2 * og.height_px

    def part(offset):
        return None if progress is None else (lambda done, total: progress(offset + done, n_rows))
    t = time.perf_counter()
    ins, ins_ok = orthophoto(image, camera, frame, before, plane, og, part(0))
    timings["ortho_ins"] = time.perf_counter() - t
    t = time.perf_counter()
    cor, cor_ok = orthophoto(image, camera, frame, after, plane, og, part(og.height_px))
    timings["ortho_corrected"] = time.perf_counter() - t

    chart_path = Path(chart) if chart is not None else (Path(str(data["chart"])) if data.get("chart") else None)
    lines_px: list[np.ndarray] = []
    shift_med = shift_max = None
    if chart_path is not None:
        if not chart_path.exists():
            raise InputError(f"{chart_path}: the result's chart is not there; give --chart")
        features = (data.get("shoreline") or {}).get("features")
        lines = _chart_lines(chart_path, features, frame, og)
        lines_px = lines_in_grid(lines, og)
        pts = densify(lines_to_enu(lines, frame, plane), max(og.gsd_m, 0.05))
        if len(pts):
            d = ground_shift_m(camera, frame, before, after, plane, pts.enu_m)
            d = d[np.isfinite(d)]
            if len(d):
                shift_med, shift_max = float(np.median(d)), float(np.max(d))
    t = time.perf_counter()
    write_geotiff(out / "ins.tif", ins, ins_ok, og)
    write_geotiff(out / "corrected.tif", cor, cor_ok, og)
    timings["geotiff"] = time.perf_counter() - t
    png = side_by_side(ins, cor, lines_px)
    ok, buf = cv2.imencode(".png", png)
    if ok:
        atomic_write_bytes(out / "ortho.png", buf.tobytes())
    timings["total"] = time.perf_counter() - t0
    report = OrthoReport(str(out), og, ins, cor, lines_px, shift_med, shift_max, timings)
    atomic_write_text(out / "ortho.json", json.dumps(report.as_dict(), indent=2, allow_nan=False) + "\n")
    return report


def side_by_side(before: np.ndarray, after: np.ndarray, lines_px: list, max_px: int = 1600) -> np.ndarray:
    """Both orthophotos, downscaled to ``max_px`` on the long side, with the chart line in red and a caption."""
    h, w = before.shape[:2]
    f = min(1.0, max_px / max(h, w))
    size = (max(1, round(w * f)), max(1, round(h * f)))
    panels = []
    for img, title in ((before, "INS angles"), (after, "corrected angles")):
        small = cv2.resize(img, size, interpolation=cv2.INTER_AREA) if f < 1.0 else img.copy()
        pts = [np.round(((ln + 0.5) * f - 0.5) * 4).astype(np.int32) for ln in lines_px if len(ln) >= 2]
        cv2.polylines(small, pts, False, (40, 40, 255), 2, cv2.LINE_AA, shift=2)
        cv2.putText(small, title, (12, 36), cv2.FONT_HERSHEY_SIMPLEX, 1.0, (255, 255, 255), 2, cv2.LINE_AA)
        panels.append(small)
    gap = np.full((size[1], 8, 3), 255, dtype=np.uint8)
    return np.hstack([panels[0], gap, panels[1]])
