"""Corrected photos as export records: a batch's ``results/*.json`` (or one result JSON) -> :class:`PhotoRecord`.

The result JSON (:mod:`shoreviz.drone.report`) gives the corrected yaw/pitch/roll (paper convention,
local level frame), their std, the camera's position (WGS84, ellipsoidal height), the camera and the
shoreline's ellipsoidal height (the water plane). Results written before the lens distortion was
part of the JSON need ``camera_file`` for orthority.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from ..cameras.frame import DIST_NAMES, FrameCamera
from ..errors import InputError
from ..export.formats import PhotoRecord
from ..sources.camera_files import read_camera_file

ANGLES = ("yaw_deg", "pitch_deg", "roll_deg")


def result_files(path: str | Path) -> list[Path]:
    """One result JSON, or a batch folder's ``results/*.json`` (or a folder of result JSONs)."""
    p = Path(path)
    if p.is_file():
        return [p]
    if not p.is_dir():
        raise InputError(f"{p}: no such result file or folder")
    folder = p / "results" if (p / "results").is_dir() else p
    files = sorted(f for f in folder.glob("*.json") if f.is_file())
    files = [f for f in files if f.name not in ("summary.json", "batch.json", "export.json")]
    if not files:
        raise InputError(f"{p}: no results in the folder (expected results/*.json, as `shoreviz batch` writes)")
    return files


def load_result(path: Path) -> dict:
    """A result JSON (InputError naming the file when it is not one)."""
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"{path}: cannot read the result ({e.__class__.__name__})") from None
    except json.JSONDecodeError as e:
        raise InputError(f"{path}: the result is not valid JSON ({e.msg} at line {e.lineno})") from None
    if not isinstance(data, dict) or "photo" not in data or "status" not in data:
        raise InputError(f"{path}: not a shoreviz result (no 'photo' and 'status')")
    return data


def _angles(d) -> tuple[float, float, float] | None:
    if not isinstance(d, dict) or any(d.get(k) is None for k in ANGLES):
        return None
    return float(d["yaw_deg"]), float(d["pitch_deg"]), float(d["roll_deg"])


def _std(d) -> tuple[float | None, float | None, float | None] | None:
    if not isinstance(d, dict):
        return None
    vals = [d.get(k) for k in ANGLES]
    return tuple(None if v is None or not math.isfinite(float(v)) else float(v) for v in vals)  # type: ignore[return-value]


def result_frame(data: dict, path: Path) -> str:
    """The local level frame of a result's angles (``frame``; results written before it was recorded: geodetic,
    ``correct``'s default); InputError naming the file for a frame shoreviz does not know."""
    from ..geo.frames import FRAMES

    frame = data.get("frame", "geodetic")
    if frame not in FRAMES:
        raise InputError(f"{path}: the result's angles are in the frame {frame!r}, not one of {', '.join(FRAMES)}")
    return str(frame)


def geodetic_angles(angles_deg: tuple[float, float, float], frame: str, lat_deg: float, lon_deg: float,
                    h_m: float) -> tuple[float, float, float]:
    """Paper angles in the ``frame`` local level frame at a camera -> the same orientation's angles in the
    geodetic one (ENU on the ellipsoid normal, the frame of the exports and of the map grids): the camera's
    rotation taken through ECEF. The geocentric frame's "up" leans by the difference of the two latitudes
    (0.19 deg at 39 N, none at the equator and the poles)."""
    if frame == "geodetic":
        return angles_deg
    from ..geo.frames import angles_from_camera_rotation, camera_from_enu, enu_from_ecef_rotation

    cam_from_ecef = camera_from_enu(*angles_deg) @ enu_from_ecef_rotation(lat_deg, lon_deg, h_m, frame)
    return angles_from_camera_rotation(cam_from_ecef @ enu_from_ecef_rotation(lat_deg, lon_deg, h_m).T)


def camera_of_result(data: dict, path: Path, override: dict | None) -> tuple[FrameCamera | None, str]:
    """The result's camera (``override``: a camera file's values), or None and why."""
    cam = data.get("camera")
    if not isinstance(cam, dict):
        return None, "no camera in the result"
    kw = {k: cam[k] for k in ("width_px", "height_px", "fx_px", "fy_px", "cx_px", "cy_px", "image_is_undistorted")
          if k in cam}
    if override is not None:
        kw.update(override)
    elif all(k in cam for k in DIST_NAMES):
        kw.update({k: float(cam[k]) for k in DIST_NAMES})
    elif not cam.get("image_is_undistorted", False):
        return None, "the result has no lens distortion (written by an older shoreviz): give --camera"
    try:
        kw["width_px"], kw["height_px"] = int(kw["width_px"]), int(kw["height_px"])
        return FrameCamera(**kw), ""
    except (KeyError, TypeError, ValueError) as e:
        raise InputError(f"{path}: the result's camera is incomplete ({e})") from None


def read_result_records(path: str | Path, camera_file: str | Path | None = None) -> list[PhotoRecord]:
    """Export records of a result JSON or a batch folder (every status; the export filters them)."""
    override = read_camera_file(camera_file) if camera_file is not None else None
    out = []
    for f in result_files(path):
        data = load_result(f)
        pos = data["position"] if isinstance(data.get("position"), dict) else {}
        angles = _angles(data.get("corrected"))
        frame = result_frame(data, f)
        if angles is not None and frame != "geodetic":
            try:
                angles = geodetic_angles(angles, frame, float(pos["lat_deg"]), float(pos["lon_deg"]),
                                         float(pos["alt_m"]))
            except (KeyError, TypeError, ValueError):
                angles = None  # no position: not exported ("no position")
        camera, why = camera_of_result(data, f, override)
        out.append(PhotoRecord(
            photo=Path(str(data["photo"])).name, status=str(data["status"]),
            lat_deg=pos.get("lat_deg"), lon_deg=pos.get("lon_deg"), h_m=pos.get("alt_m"),
            angles_deg=angles, std_deg=_std(data.get("std_deg")), camera=camera,
            plane_height_m=data.get("shore_height_m"), source=str(f),
            note="" if camera is not None or angles is None else why))
    return out
