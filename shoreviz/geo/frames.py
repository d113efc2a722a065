"""Reference frames: WGS84 geodetic -> ECEF -> local level (ENU) -> camera.

Transforms are named ``target_from_source`` (OpenSfM style). Angles are degrees at the
API and radians inside. Conventions (see docs/conventions.md):

* ECEF from geodetic: Naus et al. 2021 eq. 9-11 with the *corrected* eq. 11
  (``(1 - e^2)``, the paper prints ``(1 + e^2)``).
* Local level frame (eq. 3-5): rows East, North, Up. By default built with the
  *geodetic* latitude (ellipsoid normal = what an INS levels to); ``frame="geocentric"``
  reproduces the paper's choice of the geocentric latitude (eq. 12).
* Camera frame (eq. 6-8, with the parentheses the seed text lost): rows image-right,
  image-up, optical axis, expressed in ENU. At yaw = pitch = roll = 0 the camera looks
  straight down with image-up = North. Yaw is the azimuth of image-up clockwise from
  north; pitch > 0 tilts the optical axis towards image-up; roll > 0 puts the right side
  down. The triad is left-handed because image y points up.
* DJI gimbal angles: yaw = GimbalYawDegree, pitch = 90 + GimbalPitchDegree (gimbal
  pitch -90 = nadir = pitch 0 here), roll = GimbalRollDegree.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

WGS84_A_M = 6378137.0
WGS84_F = 1.0 / 298.257223563
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)

FRAMES = ("geodetic", "geocentric")


def wrap_deg(angle_deg):
    """Wrap an angle (or array) to [-180, 180)."""
    return (np.asarray(angle_deg, dtype=float) + 180.0) % 360.0 - 180.0


def ecef_from_geodetic(lat_deg, lon_deg, h_m) -> np.ndarray:
    """ECEF coordinates (..., 3) in metres of WGS84 geodetic points (eq. 9-11, corrected)."""
    lat = np.radians(np.asarray(lat_deg, dtype=float))
    lon = np.radians(np.asarray(lon_deg, dtype=float))
    h = np.asarray(h_m, dtype=float)
    sin_lat = np.sin(lat)
    n = WGS84_A_M / np.sqrt(1.0 - WGS84_E2 * sin_lat**2)
    x = (n + h) * np.cos(lat) * np.cos(lon)
    y = (n + h) * np.cos(lat) * np.sin(lon)
    z = (n * (1.0 - WGS84_E2) + h) * sin_lat
    return np.stack(np.broadcast_arrays(x, y, z), axis=-1)


def geocentric_latitude_deg(lat_deg, h_m=0.0):
    """Geocentric latitude of a geodetic point (eq. 12)."""
    xyz = ecef_from_geodetic(lat_deg, 0.0, h_m)
    return np.degrees(np.arctan2(xyz[..., 2], np.hypot(xyz[..., 0], xyz[..., 1])))


def geodetic_from_ecef(xyz, closed_form: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Inverse of :func:`ecef_from_geodetic`, returning (lat_deg, lon_deg, h_m): by pyproj, or
    with ``closed_form`` by Bowring's formula (1976) as PROJ's ``cart`` conversion computes it.

    The two agree to 1e-13 deg and 1e-8 m (a test compares them), but not bit for bit; pyproj
    stays the default so that the simulated scenes (and every benchmark photo rendered from
    them) are those of before. The closed form serves the photo's footprint and chart query in
    :func:`shoreviz.drone.view.chart_view`, sparing ``correct`` pyproj's import (0.1-0.3 s)."""
    xyz = np.asarray(xyz, dtype=float)
    if not closed_form:
        t = _ecef_to_geodetic()
        lon, lat, h = t.transform(xyz[..., 0], xyz[..., 1], xyz[..., 2])
        return np.asarray(lat), np.asarray(lon), np.asarray(h)
    x, y, z = xyz[..., 0], xyz[..., 1], xyz[..., 2]
    b = WGS84_A_M * (1.0 - WGS84_F)
    p = np.hypot(x, y)
    theta = np.arctan2(z * WGS84_A_M, p * b)
    c, s = np.cos(theta), np.sin(theta)
    phi = np.arctan2(z + WGS84_E2 / (1.0 - WGS84_E2) * b * s ** 3, p - WGS84_E2 * WGS84_A_M * c ** 3)
    sin_phi, cos_phi = np.sin(phi), np.cos(phi)
    n = WGS84_A_M / np.sqrt(1.0 - WGS84_E2 * sin_phi ** 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        near_pole = np.abs(cos_phi) < 1e-6  # within 0.2 m of the axis: the height from z
        r_pole = (np.hypot(WGS84_A_M ** 2 * cos_phi, b ** 2 * sin_phi) / np.hypot(WGS84_A_M * cos_phi, b * sin_phi))
        h = np.where(near_pole, np.abs(z) - r_pole, p / np.where(near_pole, 1.0, cos_phi) - n)
    return np.asarray(np.degrees(phi)), np.asarray(np.degrees(np.arctan2(y, x))), np.asarray(h)


_TRANSFORMERS: dict[str, object] = {}


def _ecef_to_geodetic():
    from pyproj import Transformer

    if "inv" not in _TRANSFORMERS:
        _TRANSFORMERS["inv"] = Transformer.from_crs("EPSG:4978", "EPSG:4979", always_xy=True)
    return _TRANSFORMERS["inv"]


def enu_from_ecef_rotation(lat_deg: float, lon_deg: float, h_m: float = 0.0,
                           frame: str = "geodetic") -> np.ndarray:
    """Rotation whose rows are the East, North, Up axes (eq. 3-5) in ECEF.

    ``frame="geodetic"`` (default) uses the geodetic latitude (standard ENU);
    ``frame="geocentric"`` uses the geocentric latitude as the paper does (eq. 12).
    """
    if frame not in FRAMES:
        raise ValueError(f"frame must be one of {FRAMES}, not {frame!r}")
    lat = float(lat_deg) if frame == "geodetic" else float(geocentric_latitude_deg(lat_deg, h_m))
    phi, lam = np.radians(lat), np.radians(float(lon_deg))
    sp, cp, sl, cl = np.sin(phi), np.cos(phi), np.sin(lam), np.cos(lam)
    return np.array([
        [-sl, cl, 0.0],
        [-sp * cl, -sp * sl, cp],
        [cp * cl, cp * sl, sp],
    ])


@dataclass(frozen=True)
class LocalFrame:
    """A local level frame centred on a geodetic origin (the camera's projection centre)."""

    lat_deg: float
    lon_deg: float
    h_m: float
    frame: str = "geodetic"

    @property
    def rotation(self) -> np.ndarray:
        """ENU-from-ECEF rotation (rows East, North, Up) of this frame."""
        return enu_from_ecef_rotation(self.lat_deg, self.lon_deg, self.h_m, self.frame)

    @property
    def origin_ecef(self) -> np.ndarray:
        """The frame's origin in ECEF metres."""
        return ecef_from_geodetic(self.lat_deg, self.lon_deg, self.h_m)

    def enu_from_geodetic(self, lat_deg, lon_deg, h_m) -> np.ndarray:
        """Local coordinates (N, 3) of geodetic points (eq. 13-14, first factor)."""
        d = ecef_from_geodetic(lat_deg, lon_deg, h_m) - self.origin_ecef
        return d @ self.rotation.T

    def geodetic_from_enu(self, enu, closed_form: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(lat_deg, lon_deg, h_m) of local points (``closed_form``: see :func:`geodetic_from_ecef`)."""
        xyz = np.asarray(enu, dtype=float) @ self.rotation + self.origin_ecef
        return geodetic_from_ecef(xyz, closed_form=closed_form)


def camera_from_enu(yaw_deg: float, pitch_deg: float, roll_deg: float) -> np.ndarray:
    """Rotation whose rows are the camera axes (image right, image up, optical axis) in ENU.

    This is eq. 6-8 of the paper with its lost parentheses restored (docs/background/design-notes.md section 1).
    Camera coordinates of a local point p are ``camera_from_enu(...) @ p``.
    """
    return camera_from_enu_batch(np.radians([yaw_deg]), np.radians([pitch_deg]),
                                 np.radians([roll_deg]))[0]


def camera_from_enu_batch(yaw_rad, pitch_rad, roll_rad) -> np.ndarray:
    """Vectorised :func:`camera_from_enu` on radian arrays: returns (K, 3, 3)."""
    psi, theta, phi = (np.asarray(a, dtype=float).reshape(-1) for a in (yaw_rad, pitch_rad, roll_rad))
    sps, cps = np.sin(psi), np.cos(psi)
    sth, cth = np.sin(theta), np.cos(theta)
    sph, cph = np.sin(phi), np.cos(phi)
    r = np.empty((psi.size, 3, 3))
    r[:, 0, 0] = cps * cph + sps * sth * sph
    r[:, 0, 1] = -sps * cph + cps * sth * sph
    r[:, 0, 2] = -cth * sph
    r[:, 1, 0] = sps * cth
    r[:, 1, 1] = cps * cth
    r[:, 1, 2] = sth
    r[:, 2, 0] = -cps * sph + sps * sth * cph
    r[:, 2, 1] = sps * sph + cps * sth * cph
    r[:, 2, 2] = -cth * cph
    return r


def angles_from_camera_rotation(r: np.ndarray) -> tuple[float, float, float]:
    """Inverse of :func:`camera_from_enu`: (yaw_deg, pitch_deg, roll_deg)."""
    yaw, pitch, roll = angles_from_camera_rotation_batch(np.asarray(r, dtype=float)[None])[0]
    return float(yaw), float(pitch), float(roll)


def angles_from_camera_rotation_batch(r: np.ndarray) -> np.ndarray:
    """Vectorised :func:`angles_from_camera_rotation` of rotations (K, 3, 3): (K, 3) degrees."""
    r = np.asarray(r, dtype=float)
    up = r[:, 1]
    pitch = np.degrees(np.arcsin(np.clip(up[:, 2], -1.0, 1.0)))
    yaw = wrap_deg(np.degrees(np.arctan2(up[:, 0], up[:, 1])))
    roll = np.degrees(np.arctan2(-r[:, 0, 2], -r[:, 2, 2]))
    return np.column_stack([yaw, pitch, roll])


def paper_from_dji(gimbal_yaw_deg: float, gimbal_pitch_deg: float, gimbal_roll_deg: float
                   ) -> tuple[float, float, float, bool]:
    """Paper angles (yaw, pitch, roll) from DJI gimbal angles, plus a 'flipped' flag.

    Some DJI frames report roll = +-180 with the yaw turned half round (a camera tilted
    past nadir); the same orientation has roll near 0, yaw + 180 and the pitch mirrored
    about -90. Such frames are normalised and flagged.
    """
    yaw, pitch, roll = float(gimbal_yaw_deg), float(gimbal_pitch_deg), float(gimbal_roll_deg)
    flipped = abs(roll) > 90.0
    if flipped:
        # DJI's gimbal angles are Z-Y-X Euler angles, for which (yaw + 180, 180 - pitch,
        # roll + 180) is the same orientation: take the branch with |roll| <= 90.
        yaw, pitch, roll = yaw + 180.0, float(wrap_deg(180.0 - pitch)), float(wrap_deg(roll + 180.0))
    pitch = 90.0 + pitch
    return float(wrap_deg(yaw)), pitch, roll, flipped


def dji_from_paper(yaw_deg: float, pitch_deg: float, roll_deg: float) -> tuple[float, float, float]:
    """DJI gimbal angles (yaw, pitch with -90 = nadir, roll) from paper angles."""
    return float(wrap_deg(yaw_deg)), float(pitch_deg) - 90.0, float(roll_deg)


def reference_pitch_roll_deg(optical_axis_point_nadir, literal: bool = False) -> tuple[float, float]:
    """Reference pitch and roll from the photopoint on the optical axis (eq. 21-22).

    ``optical_axis_point_nadir`` = (x, y, z) of that photopoint in the nadir frame of the
    reference yaw (x image-right, y image-up, z up: z < 0 below the camera).
    eq. 21 ``theta = atan(y / |z|)`` is exact; the paper's eq. 22
    ``phi = -atan(x / |z|)`` is exact only at theta = 0. By default the exact inverse
    of the camera rotation is used, ``phi = -atan2(x, hypot(y, z))``; ``literal=True``
    gives the paper's form.
    """
    x, y, z = (float(c) for c in optical_axis_point_nadir)
    theta = np.degrees(np.arctan(y / abs(z)))
    if literal:
        phi = -np.degrees(np.arctan(x / abs(z)))
    else:
        phi = -np.degrees(np.arctan2(x, np.hypot(y, z)))
    return float(theta), float(phi)


def nadir_from_enu(yaw_deg: float) -> np.ndarray:
    """Rows: image-right, image-up, up of the nadir frame at a given yaw (z up)."""
    s, c = np.sin(np.radians(yaw_deg)), np.cos(np.radians(yaw_deg))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _about(axis: np.ndarray, angle_rad: float) -> np.ndarray:
    """Rotation matrix of a right-handed turn by ``angle_rad`` about the unit ``axis`` (Rodrigues)."""
    x, y, z = axis / np.linalg.norm(axis)
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + math.sin(angle_rad) * k + (1.0 - math.cos(angle_rad)) * (k @ k)


def camera_from_ats(azimuth_deg: float, tilt_deg: float, swing_deg: float) -> np.ndarray:
    """camera_from_enu of azimuth / tilt / swing (the coastal-imaging convention, CIRN/Argus).

    azimuth: of the optical axis, clockwise from *true* north (a grid azimuth must first be
    turned by the grid's convergence); tilt: of the optical axis from the nadir; swing: about
    the optical axis. With swing 0 this is the paper's (yaw = azimuth, pitch = tilt, roll = 0);
    a positive swing turns the image axes clockwise about the optical axis as seen from behind
    the camera. Checked against the shared truth files, whose rows give both forms (to 4e-4 deg).
    """
    r = camera_from_enu(azimuth_deg, tilt_deg, 0.0)
    q = _about(r[2], -math.radians(swing_deg))
    return np.array([q @ r[0], q @ r[1], r[2]])


def ats_from_camera(r: np.ndarray) -> tuple[float, float, float]:
    """Inverse of :func:`camera_from_ats`: (azimuth_deg, tilt_deg, swing_deg)."""
    r = np.asarray(r, dtype=float)
    d = r[2]
    tilt = math.degrees(math.acos(float(np.clip(-d[2], -1.0, 1.0))))
    azimuth = math.degrees(math.atan2(d[0], d[1]))
    r0 = camera_from_enu(azimuth, tilt, 0.0)
    # the swing turns r0's image axes into r's about the optical axis
    swing = -math.degrees(math.atan2(float(np.dot(np.cross(r0[0], r[0]), d)), float(np.dot(r0[0], r[0]))))
    return float(wrap_deg(azimuth)), tilt, float(wrap_deg(swing))


def ats_jacobian(yaw_deg: float, pitch_deg: float, roll_deg: float, h_deg: float = 1e-3) -> np.ndarray:
    """(3, 3) derivatives of (azimuth, tilt, swing) by (yaw, pitch, roll) at paper angles, deg per deg
    (central differences): how a std or a move in the paper's angles reads as azimuth/tilt/swing."""
    a0 = np.array([yaw_deg, pitch_deg, roll_deg], dtype=float)
    cols = []
    for k in range(3):
        d = np.zeros(3)
        d[k] = h_deg
        plus = np.array(ats_from_camera(camera_from_enu(*(a0 + d))))
        minus = np.array(ats_from_camera(camera_from_enu(*(a0 - d))))
        diff = plus - minus
        diff[[0, 2]] = wrap_deg(diff[[0, 2]])
        cols.append(diff / (2.0 * h_deg))
    return np.column_stack(cols)


def rotation_angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    """The angle (deg) of the one rotation that takes orientation ``a`` to ``b`` (3x3 each)."""
    m = np.asarray(a, dtype=float) @ np.asarray(b, dtype=float).T
    return math.degrees(math.acos(float(np.clip((np.trace(m) - 1.0) / 2.0, -1.0, 1.0))))
