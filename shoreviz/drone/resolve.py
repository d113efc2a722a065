"""From a photo's metadata (and the user's overrides) to the camera, its position and its angles.

:func:`camera_at_photo` is the one place where metadata -> pose -> camera -> altitude check
happens; ``correct``, ``check-shape`` and the chart catalogue all use it.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

from ..cameras import FC6310R, FrameCamera, parse_dewarp_data
from ..errors import MetadataError
from ..geo.frames import LocalFrame, paper_from_dji, wrap_deg
from ..sources.camera_files import read_camera_file
from ..sources.metadata import PhotoMetadata
from ..sources.poses import PoseRow, read_poses
from ..sources.sensors import sensor_for
from ..status import Warning_
from .params import Overrides


@dataclass(frozen=True)
class PhotoPose:
    """A photo's camera, local frame (at its position) and initial angles (paper convention)."""

    metadata: PhotoMetadata
    camera: FrameCamera
    frame: LocalFrame
    initial_deg: tuple[float, float, float]
    warnings: tuple[Warning_, ...]


def resolve_pose(meta: PhotoMetadata, ov: Overrides) -> tuple[tuple[float, float, float],
                                                              tuple[float, float, float], list[Warning_]]:
    """((lat, lon, alt), (yaw, pitch, roll) in the paper's convention, warnings)."""
    name = meta.path
    warnings: list[Warning_] = []

    missing: list[tuple[str, str]] = []

    def need(value, field_name, flag):
        if value is None:
            missing.append((field_name, flag))
            return float("nan")
        return float(value)

    row = _pose_row(ov.poses_file, name) if ov.poses_file else None
    alt_datum = _altitude_datum(meta, ov, row, warnings)
    if ov.height_datum and alt_datum and alt_datum != ov.height_datum.lower():
        raise MetadataError(f"{row and ov.poses_file or name}: heights in two datums: the camera's height is "
                            f"{alt_datum}, --height-datum says {ov.height_datum}; give both in one datum")
    lat = ov.lat_deg if ov.lat_deg is not None else (row.lat_deg if row else meta.lat_deg)
    lon = ov.lon_deg if ov.lon_deg is not None else (row.lon_deg if row else meta.lon_deg)
    alt = ov.alt_m if ov.alt_m is not None else (row.alt_m if row else meta.alt_m)
    lat = need(lat, "latitude (GpsLatitude)", "--lat")
    lon = need(lon, "longitude (GpsLongtitude)", "--lon")
    alt = need(alt, "altitude (AbsoluteAltitude)", "--alt")
    gy, gp, gr = meta.gimbal_yaw_deg, meta.gimbal_pitch_deg, meta.gimbal_roll_deg
    yaw: float | None
    pitch: float | None
    roll: float | None
    if gy is not None and gp is not None and gr is not None:
        yaw, pitch, roll, flipped = paper_from_dji(gy, gp, gr)
        if flipped:
            warnings.append(Warning_("gimbal_flipped", f"gimbal roll {gr:+.2f} deg reported with the yaw turned "
                                     f"half round; normalised to yaw {yaw:.2f}, pitch {pitch:.2f}, roll {roll:.2f}"))
    else:
        yaw = pitch = roll = None
    if row is not None:
        yaw, pitch, roll = row.yaw_deg, row.pitch_deg, row.roll_deg
    yaw = ov.yaw_deg if ov.yaw_deg is not None else yaw
    pitch = ov.pitch_deg if ov.pitch_deg is not None else pitch
    roll = ov.roll_deg if ov.roll_deg is not None else roll
    yaw = need(yaw, "yaw (GimbalYawDegree)", "--yaw")
    pitch = need(pitch, "pitch (GimbalPitchDegree)", "--pitch (paper convention: 0 = nadir)")
    roll = need(roll, "roll (GimbalRollDegree)", "--roll")
    if missing:
        raise MetadataError(f"{name}: no {', '.join(m[0] for m in missing)} in the photo's metadata; "
                            f"give {' '.join(m[1] for m in missing)}")
    if not (-90 <= lat <= 90 and -180 <= lon <= 180):
        raise MetadataError(f"{name}: position out of range (lat {lat}, lon {lon})")
    if meta.rtk_flag is not None and meta.rtk_flag != 50 and ov.lat_deg is None:
        warnings.append(Warning_("no_rtk_fix", f"RtkFlag = {meta.rtk_flag} (50 = fixed): the position may be "
                                 "metres off, which no angle correction can absorb"))
    return (lat, lon, alt), (float(wrap_deg(yaw)), pitch, roll), warnings


@functools.cache
def _poses(path: str) -> dict[str, PoseRow]:
    return read_poses(path)


def _pose_row(path: str, photo: str) -> PoseRow:
    rows = _poses(str(Path(path).resolve()))
    row = rows.get(Path(photo).name)
    if row is None:
        raise MetadataError(f"{path}: the pose file has no row for {Path(photo).name}")
    return row


def _altitude_datum(meta: PhotoMetadata, ov: Overrides, row: PoseRow | None, warnings: list[Warning_]) -> str | None:
    """The datum of the camera height that will be used, where it is known ("ellipsoidal" for an
    RTK fix's AbsoluteAltitude); a warning where it is a barometric AbsoluteAltitude."""
    if ov.alt_m is not None:
        return None  # --alt is in --height-datum's datum by definition
    if row is not None:
        return row.height_datum
    if meta.alt_m is None:
        return None
    if meta.rtk_flag is not None and meta.rtk_flag > 0:
        return "ellipsoidal"
    warnings.append(Warning_("barometric_altitude", (
        f"AbsoluteAltitude {meta.alt_m:.2f} m without an RTK fix is barometric (roughly above sea level, often metres "
        "off): it is used as given, in the datum of --shore-height; give --alt (and --height-datum) to be sure")))
    return None


def resolve_camera(meta: PhotoMetadata, ov: Overrides, warnings: list[Warning_] | None = None) -> FrameCamera:
    """The photo's camera: DewarpData, else CalibratedFocalLength/OpticalCenter, then --camera FILE,
    else the approximate camera of a known DJI model (with a warning in ``warnings``)."""
    name = meta.path
    kw: dict = {}
    if meta.dewarp_data:
        kw.update(parse_dewarp_data(meta.dewarp_data, source=f"{name}: DewarpData"))
    elif meta.calibrated_focal_length_px:
        f = meta.calibrated_focal_length_px
        kw.update(fx_px=f, fy_px=f)
        if meta.width_px and meta.calibrated_optical_center_x_px is not None:
            kw["cx_px"] = meta.calibrated_optical_center_x_px - meta.width_px / 2.0
        if meta.height_px and meta.calibrated_optical_center_y_px is not None:
            kw["cy_px"] = meta.calibrated_optical_center_y_px - meta.height_px / 2.0
    if ov.camera_file:
        size = (meta.width_px, meta.height_px) if meta.width_px and meta.height_px else None
        kw.update(read_camera_file(ov.camera_file, size))
    sensor = sensor_for(meta.make, meta.model) if "fx_px" not in kw and meta.width_px else None
    if sensor is not None and meta.width_px:
        f = sensor.focal_px(meta.width_px)
        kw.update(fx_px=f, fy_px=f)
        if warnings is not None:
            warnings.append(Warning_("approximate_camera", (
                f"no calibration in the photo: the {sensor.model}'s published {sensor.focal_mm} mm lens on a "
                f"{sensor.sensor_width_mm} mm wide sensor gives fx = fy = {f:.0f} px, centred, no distortion; "
                "give --camera FILE for a calibrated camera")))
    if "fx_px" not in kw:
        raise MetadataError(f"{name}: no camera calibration (DewarpData) in the photo's metadata; "
                            "give one with --camera FILE (JSON with fx, fy, cx, cy, k1, k2, p1, p2, k3; "
                            "see docs/formats/camera.md)")
    kw.setdefault("width_px", meta.width_px)
    kw.setdefault("height_px", meta.height_px)
    if kw["width_px"] is None or kw["height_px"] is None:
        raise MetadataError(f"{name}: image size unknown; give width and height in the --camera file")
    if meta.width_px and (kw["width_px"], kw["height_px"]) != (meta.width_px, meta.height_px):
        raise MetadataError(f"{name}: image is {meta.width_px}x{meta.height_px} but the camera file is for "
                            f"{kw['width_px']}x{kw['height_px']}")
    if meta.dewarp_flag == 1:
        kw["image_is_undistorted"] = True
    return FrameCamera(**kw)


def camera_at_photo(meta: PhotoMetadata, overrides: Overrides, shore_height_m: float, frame_kind: str = "geodetic",
                    default_camera: FrameCamera | None = None) -> PhotoPose:
    """Pose, camera and local frame of a photo (or a planned pose), with the altitude check.

    ``default_camera``: used when the metadata has no calibration and no --camera file is
    given (planning without a photo: the paper's FC6310R).
    """
    (lat, lon, alt), initial, warnings = resolve_pose(meta, overrides)
    if default_camera is not None and overrides.camera_file is None:
        camera = default_camera
    else:
        camera = resolve_camera(meta, overrides, warnings)
    if alt <= shore_height_m + 1.0:
        raise MetadataError(f"{meta.path}: camera altitude {alt:.2f} m is not above the shoreline height "
                            f"{shore_height_m:.2f} m; check AbsoluteAltitude (barometric on non-RTK models) "
                            "or give --alt")
    return PhotoPose(meta, camera, LocalFrame(lat, lon, alt, frame_kind), initial, tuple(warnings))


PLANNING_CAMERA = FC6310R  # the camera of a planned pose without a --camera file (the paper's)
