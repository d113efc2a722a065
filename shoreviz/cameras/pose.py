"""What the matcher varies, and the one entry point from a pose to pixels.

:class:`AttitudePose` is the drone's: yaw, pitch and roll in the paper's convention
(:func:`shoreviz.geo.frames.camera_from_enu_batch`, eq. 6-8), the camera at the origin of its
local frame (the RTK position is taken as given). Other pose models (the ship's heading and
position) implement the same :class:`~shoreviz.cameras.base.PoseModel` Protocol.

:func:`pixels` is where every pixel of the matcher is computed: a pose model turns
parameters into rotations and centres, a camera model turns those into pixels.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geo.frames import angles_from_camera_rotation_batch, camera_from_enu, camera_from_enu_batch, wrap_deg
from .base import CameraModel, PoseModel


@dataclass(frozen=True)
class AttitudePose:
    """Yaw, pitch, roll (deg, the paper's convention) of a camera at the local origin."""

    names: tuple[str, ...] = ("yaw", "pitch", "roll")
    units: tuple[str, ...] = ("deg", "deg", "deg")
    scale: tuple[float, ...] = (1.0, 1.0, 1.0)

    def poses(self, params: np.ndarray) -> tuple[np.ndarray, None]:
        """camera_from_enu rotations (K, 3, 3) of angle triples (K, 3) in degrees; no centres."""
        a = np.radians(np.asarray(params, dtype=np.float64).reshape(-1, 3))
        return camera_from_enu_batch(a[:, 0], a[:, 1], a[:, 2]), None

    def rotation_per_unit(self, params, direction, h: float = 0.01) -> float:
        """Degrees the camera turns per search unit along ``direction`` (search units) at
        ``params``: 1 for pitch, about 1 for any direction at nadir, far less along the
        yaw-and-roll direction of an oblique camera (both turn it about nearly one axis)."""
        a = np.asarray(params, dtype=np.float64).reshape(3)
        d = np.asarray(direction, dtype=np.float64).reshape(3) * np.asarray(self.scale)
        r, _ = self.poses(np.stack([a, a + h * d]))
        c = (np.trace(r[1] @ r[0].T) - 1.0) / 2.0
        return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))) / h)


ATTITUDE = AttitudePose()


def _rodrigues_batch(w_rad: np.ndarray) -> np.ndarray:
    """Rotation matrices (K, 3, 3) of rotation vectors (K, 3) in radians."""
    theta = np.linalg.norm(w_rad, axis=1)
    k = np.zeros_like(w_rad)
    nz = theta > 0
    k[nz] = w_rad[nz] / theta[nz, None]
    kx = np.zeros((len(w_rad), 3, 3))
    kx[:, 0, 1], kx[:, 0, 2], kx[:, 1, 2] = -k[:, 2], k[:, 1], -k[:, 0]
    kx[:, 1, 0], kx[:, 2, 0], kx[:, 2, 1] = k[:, 2], -k[:, 1], k[:, 0]
    s, c = np.sin(theta)[:, None, None], np.cos(theta)[:, None, None]
    return np.eye(3)[None] + s * kx + (1.0 - c) * (kx @ kx)


@dataclass(frozen=True)
class CameraAxesPose:
    """Small rotations (deg) of the camera about its own axes at a start attitude: about image
    right (the tilt), image up (the pan) and the optical axis (the swing).

    The drone's search runs in these when the camera is oblique (drone/pipeline.py): there the
    paper's yaw and roll turn the camera about nearly one axis (the vertical), so a search level of
    sigma deg reaches only about sigma / 4 of swing about the optical axis; about the camera's own
    axes every level reaches sigma in each. :meth:`attitude` gives the paper's angles of a result.
    """

    start_deg: tuple[float, float, float]  # paper angles at which the axes are taken
    names: tuple[str, ...] = ("tilt", "pan", "swing")
    units: tuple[str, ...] = ("deg", "deg", "deg")
    scale: tuple[float, ...] = (1.0, 1.0, 1.0)

    def poses(self, params: np.ndarray) -> tuple[np.ndarray, None]:
        """camera_from_enu rotations (K, 3, 3) of (K, 3) turns about the start camera's axes."""
        w = np.radians(np.asarray(params, dtype=np.float64).reshape(-1, 3))
        r0 = camera_from_enu(*self.start_deg)
        return _rodrigues_batch(w) @ r0[None], None

    def turns_to(self, attitude_deg) -> tuple[float, float, float]:
        """The turns about the start camera's axes (deg) that give paper angles ``attitude_deg``."""
        r0 = camera_from_enu(*self.start_deg)
        d = camera_from_enu(*attitude_deg) @ r0.T
        angle = float(np.arccos(np.clip((np.trace(d) - 1.0) / 2.0, -1.0, 1.0)))
        v = np.array([d[2, 1] - d[1, 2], d[0, 2] - d[2, 0], d[1, 0] - d[0, 1]])
        w = v * (angle / (2.0 * np.sin(angle))) if angle > 1e-12 else v / 2.0
        return tuple(float(x) for x in np.degrees(w))  # type: ignore[return-value]

    def attitude(self, params: np.ndarray) -> np.ndarray:
        """Paper angles (K, 3) of turns (K, 3), the yaw kept within 180 deg of the start's."""
        a = angles_from_camera_rotation_batch(self.poses(params)[0])
        a[:, 0] = self.start_deg[0] + wrap_deg(a[:, 0] - self.start_deg[0])
        return a


def pixels(camera: CameraModel, pose: PoseModel, points_local: np.ndarray,
           params: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pixels (K, N) of local points (N, 3) at K parameter vectors (K, P) of ``pose``.

    NaN where the camera cannot image a point; the points' dtype (float32 or float64) sets
    the arithmetic.
    """
    rotations, centres = pose.poses(np.atleast_2d(np.asarray(params, dtype=np.float64)))
    return camera.project(points_local, rotations, centres)


def pixels_at(camera: CameraModel, pose: PoseModel, points_local: np.ndarray,
              params) -> tuple[np.ndarray, np.ndarray]:
    """Pixels (N,) of local points at one parameter vector (see :func:`pixels`), in float32."""
    u, v = pixels(camera, pose, np.asarray(points_local, dtype=np.float32), np.asarray(params, dtype=np.float64))
    return u[0], v[0]


def normal_jacobian(camera: CameraModel, pose: PoseModel, points_local: np.ndarray, params,
                    nx: np.ndarray, ny: np.ndarray, step: float = 1e-3) -> np.ndarray:
    """(N, P) derivatives of each point's pixel position along the unit normal (nx, ny), in px
    per unit of each parameter (central differences of ``step`` search units, i.e.
    ``step * scale[k]`` in the parameter's unit)."""
    a = np.asarray(params, dtype=float)
    scale = np.asarray(pose.scale, dtype=float)
    pts = np.asarray(points_local, dtype=np.float32)
    cols = []
    for k in range(len(a)):
        h = step * scale[k]
        dp, dm = a.copy(), a.copy()
        dp[k] += h
        dm[k] -= h
        up, vp = pixels_at(camera, pose, pts, dp)
        um, vm = pixels_at(camera, pose, pts, dm)
        cols.append((nx * (up.astype(float) - um) + ny * (vp.astype(float) - vm)) / (2 * h))
    return np.column_stack(cols)
