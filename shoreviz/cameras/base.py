"""The camera-model interface: everything that turns a local point into a pixel.

A camera model maps points of the local level frame (ENU metres about the nominal
camera position, see :mod:`shoreviz.geo.frames`) through K poses to pixels. Its *camera
frame* is the paper's (eq. 6-8): x = image right, y = image up, z = the model's axis;
pixel ``u`` grows to the right and ``v`` downwards. A pose is a rotation
``camera_from_local`` (3 x 3, rows = the camera axes in local coordinates) and a camera
centre in the local frame (None: the origin).

Implementations: :class:`shoreviz.cameras.frame.FrameCamera` (the drone's pinhole camera
with Brown distortion) and the ship's hyperbolic mirror camera. The matcher (search,
refinement, observability, structure widths, the recording) depends only on this
Protocol and on a :class:`PoseModel`, which says what the search varies.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class CameraModel(Protocol):
    """A camera the matcher can project through (see the module docstring)."""

    @property
    def width_px(self) -> int:
        """Image width in pixels."""
        ...

    @property
    def height_px(self) -> int:
        """Image height in pixels."""
        ...

    @property
    def r_nom_deg(self) -> float:
        """Angle of one pixel where the matcher works (eq. 19): sets the search radius l."""
        ...

    def project(self, points_local: np.ndarray, rotations: np.ndarray,
                centres: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Pixels of N local points (N, 3) under K poses: rotations (K, 3, 3) camera_from_local
        and centres (K, 3) in the local frame (None: all at the origin).

        Returns (u, v), each (K, N) float32; NaN where the model cannot image the point
        (behind the camera, beyond the lens model's validity). A finite pixel may still lie
        outside the image: test it with :meth:`in_frame`.
        """
        ...

    def ray(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Unit directions (N, 3) in the camera frame of pixels (N,): the inverse of project."""
        ...

    def in_frame(self, u: np.ndarray, v: np.ndarray, margin_px: float = 0.0) -> np.ndarray:
        """True where a pixel lies on the image: ``-m <= u <= W - 1 + m`` and ``-m <= v <= H - 1 + m``
        (pixel centres at integers), and inside any valid area the model has. NaN is False."""
        ...


def in_image(u: np.ndarray, v: np.ndarray, width_px: int, height_px: int, margin_px: float = 0.0) -> np.ndarray:
    """The one "pixel is on the image" test: ``-m <= u <= W - 1 + m``, same for v; NaN is False."""
    m = margin_px
    with np.errstate(invalid="ignore"):
        return (u >= -m) & (u <= width_px - 1 + m) & (v >= -m) & (v <= height_px - 1 + m)


@runtime_checkable
class PoseModel(Protocol):
    """What the search varies: P parameters (angles in degrees, positions in metres) -> poses.

    ``scale`` gives, for each parameter, its units per search degree: a search level of
    sigma deg varies parameter k over +-sigma * scale[k] (1 for angles).
    """

    @property
    def names(self) -> tuple[str, ...]:
        """Parameter names, e.g. ("yaw", "pitch", "roll")."""
        ...

    @property
    def units(self) -> tuple[str, ...]:
        """Their units ("deg" or "m"): JSON keys are ``<name>_<unit>``."""
        ...

    @property
    def scale(self) -> tuple[float, ...]:
        """Units of each parameter per search degree."""
        ...

    def poses(self, params: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """Rotations (K, 3, 3) camera_from_local and centres (K, 3) or None for params (K, P)."""
        ...
