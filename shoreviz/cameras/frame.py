"""The drone's frame camera: pinhole + Brown distortion (OpenCV's 5-coefficient model).

:class:`FrameCamera` is the first implementation of :class:`shoreviz.cameras.base.CameraModel`
and the one place where a drone pixel is computed: :meth:`FrameCamera.project` (local points
through K rotations to pixels, the search's hot path) and :meth:`FrameCamera.pixel_from_normalized`
both apply the Brown model through :meth:`FrameCamera.distort_normalized`.

Culling (one policy): a point behind the camera, or beyond the radius up to which the radial
polynomial is monotonic (beyond it, it folds points back into the image), is NaN; every
other point gets its distorted pixel, which lies outside the photo when the point is outside
the field of view (use :meth:`FrameCamera.in_frame`).

DJI writes the calibration as ``DewarpData = "date;fx,fy,cx,cy,k1,k2,p1,p2,k3"`` with
fx, fy in pixels and cx, cy the principal point's offsets from the image centre.

Documented choice (tested): the image centre is ``(W/2, H/2)`` in OpenCV pixel
coordinates (pixel (0, 0)'s centre at (0, 0)), so the camera matrix is
``[[fx, 0, W/2 + cx], [0, fy, H/2 + cy], [0, 0, 1]]``. DJI does not document whether it
means W/2 or (W-1)/2: the difference is half a pixel (~0.008 deg on a 20 MP camera).

``DewarpFlag = 1`` means the JPEG is already undistorted: the camera then keeps its
pinhole parameters but ``image_is_undistorted`` tells the edge step not to undistort.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import numpy as np

from ..errors import CameraError
from .base import in_image

DIST_NAMES = ("k1", "k2", "p1", "p2", "k3")


@dataclass(frozen=True)
class FrameCamera:
    """Pinhole camera with Brown distortion (a :class:`~shoreviz.cameras.base.CameraModel`)."""

    width_px: int
    height_px: int
    fx_px: float
    fy_px: float
    cx_px: float = 0.0  # principal point offset from the image centre
    cy_px: float = 0.0
    k1: float = 0.0
    k2: float = 0.0
    p1: float = 0.0
    p2: float = 0.0
    k3: float = 0.0
    image_is_undistorted: bool = False  # DewarpFlag = 1

    def __post_init__(self):
        if self.width_px <= 0 or self.height_px <= 0:
            raise CameraError(f"camera: image size must be positive, not {self.width_px}x{self.height_px}")
        if not (self.fx_px > 0 and self.fy_px > 0):
            raise CameraError(f"camera: focal lengths must be positive pixels, not fx={self.fx_px}, fy={self.fy_px}")

    @property
    def principal_point_px(self) -> tuple[float, float]:
        """(u0, v0) = (W/2 + cx, H/2 + cy) in OpenCV pixel coordinates."""
        return self.width_px / 2.0 + self.cx_px, self.height_px / 2.0 + self.cy_px

    @property
    def matrix(self) -> np.ndarray:
        """OpenCV's camera matrix K."""
        u0, v0 = self.principal_point_px
        return np.array([[self.fx_px, 0.0, u0], [0.0, self.fy_px, v0], [0.0, 0.0, 1.0]])

    @property
    def dist_coeffs(self) -> np.ndarray:
        """OpenCV's distortion vector (k1, k2, p1, p2, k3)."""
        return np.array([self.k1, self.k2, self.p1, self.p2, self.k3])

    @property
    def has_distortion(self) -> bool:
        """Whether any distortion coefficient is non-zero."""
        return bool(np.any(self.dist_coeffs != 0.0))

    @property
    def focal_px(self) -> float:
        """Mean focal length (px)."""
        return 0.5 * (self.fx_px + self.fy_px)

    @property
    def r_nom_rad(self) -> float:
        """Angular resolution at the image centre: eq. 19, which reduces to atan(1/f_px)."""
        return math.atan(1.0 / self.focal_px)

    @property
    def r_nom_deg(self) -> float:
        """Angle of one pixel at the centre (eq. 19), degrees."""
        return math.degrees(self.r_nom_rad)

    def undistorted(self) -> FrameCamera:
        """The pinhole camera of the undistorted image (same matrix, no distortion)."""
        return replace(self, k1=0.0, k2=0.0, p1=0.0, p2=0.0, k3=0.0, image_is_undistorted=True)

    # -- projection -------------------------------------------------------------------
    def pixel_from_normalized(self, x, y, distort: bool = True):
        """Pixels (u, v) of normalised vision-frame coordinates (x right, y down)."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        if distort and self.has_distortion:
            x, y = self.distort_normalized(x, y)
        u0, v0 = self.principal_point_px
        return u0 + self.fx_px * x, v0 + self.fy_px * y

    def distort_normalized(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Brown model (OpenCV's) on normalised coordinates, in their dtype (float32 or float64).

        xd = x radial + 2 p1 x y + p2 (r2 + 2 x^2) and yd = y radial + p1 (r2 + 2 y^2) + 2 p2 x y,
        computed as xd = x t + p2 r2, yd = y t + p1 r2 with t = radial + 2 p2 x + 2 p1 y (fewer
        passes). Only valid within the monotonic radius, see :meth:`project`.
        """
        f = np.asarray(x).dtype.type if np.asarray(x).dtype in (np.float32, np.float64) else np.float64
        x = np.asarray(x, dtype=f)
        y = np.asarray(y, dtype=f)
        k1, k2, k3, p1, p2 = f(self.k1), f(self.k2), f(self.k3), f(self.p1), f(self.p2)
        r2 = x * x
        r2 += y * y
        t = r2 * k3
        t += k2
        t *= r2
        t += k1
        t *= r2
        t += 1
        t += x * (2 * p2)
        t += y * (2 * p1)
        xd = x * t
        xd += r2 * p2
        t *= y
        t += r2 * p1
        return xd, t

    @functools.cached_property
    def monotonic_r2(self) -> float:
        """Squared normalised radius up to which the radial polynomial is monotonic."""
        r = np.linspace(0.0, 4.0, 40001)
        r2 = r * r
        rd = r * (1 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3)))
        falling = np.flatnonzero(np.diff(rd) <= 0)
        r_mono = r[falling[0]] if len(falling) else r[-1]
        return float(r_mono) ** 2

    @property
    def lens_distorts(self) -> bool:
        """Whether this camera's pixels are distorted ones (Brown model applied in :meth:`project`)."""
        return self.has_distortion and not self.image_is_undistorted

    def project(self, points_local: np.ndarray, rotations: np.ndarray,
                centres: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Pixels (K, N) of local points (N, 3) under rotations (K, 3, 3) camera_from_local.

        The points' dtype sets the arithmetic: float32 (the search) or float64. NaN behind the
        camera and beyond the monotonic radius (culled *before* distortion); pixels of the
        undistorted image for a pinhole camera, of the original photo for a distorted one (the
        chart is projected through the lens, the paper's conclusion 5).
        """
        pts = np.asarray(points_local)
        if pts.dtype not in (np.float32, np.float64):
            pts = pts.astype(np.float64)
        f = pts.dtype.type
        r = np.array(rotations, dtype=np.float64).reshape(-1, 3, 3)
        r[:, 1] *= -1.0  # image y points down: negate the camera's y row once, not every point
        k = len(r)
        c = (r.astype(f).reshape(3 * k, 3) @ pts.T).reshape(k, 3, -1)  # one GEMM for all poses
        if centres is not None:
            c -= (r @ np.asarray(centres, dtype=np.float64).reshape(k, 3, 1)).astype(f)
        c3 = c[:, 2]
        u0, v0 = self.principal_point_px
        nan = f(np.nan)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            inv = np.reciprocal(c3)
            np.copyto(inv, nan, where=c3 <= 1e-6)
            x = c[:, 0] * inv
            y = c[:, 1] * inv
            if self.lens_distorts:
                out = (x * x + y * y) > self.monotonic_r2
                np.copyto(x, nan, where=out)
                x, y = self.distort_normalized(x, y)
            x *= f(self.fx_px)
            x += f(u0)
            y *= f(self.fy_px)
            y += f(v0)
        return x, y

    def ray(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Unit directions (N, 3) in the camera frame (x right, y image-up, z optical axis) of pixels."""
        x, y = self.normalized_from_pixel(np.ravel(u), np.ravel(v), undistort=self.lens_distorts)
        d = np.column_stack([x, -y, np.ones_like(x)])
        return d / np.linalg.norm(d, axis=1, keepdims=True)

    def in_frame(self, u: np.ndarray, v: np.ndarray, margin_px: float = 0.0) -> np.ndarray:
        """True where a pixel lies on the photo (:func:`shoreviz.cameras.base.in_image`)."""
        return in_image(u, v, self.width_px, self.height_px, margin_px)

    def normalized_from_pixel(self, u, v, undistort: bool = True):
        """Normalised undistorted coordinates of (distorted) pixels."""
        import cv2

        u = np.asarray(u, dtype=np.float64)
        v = np.asarray(v, dtype=np.float64)
        pts = np.stack([u.ravel(), v.ravel()], axis=-1).reshape(-1, 1, 2)
        dist = self.dist_coeffs if (undistort and self.has_distortion) else np.zeros(5)
        crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-14)
        out = cv2.undistortPoints(pts, self.matrix, dist, R=np.eye(3), P=np.eye(3),
                                  criteria=crit).reshape(-1, 2)
        return out[:, 0].reshape(u.shape), out[:, 1].reshape(u.shape)

    def fov_bounds(self, margin_px: float = 2.0) -> tuple[float, float, float, float]:
        """(xmin, xmax, ymin, ymax) of the normalised undistorted field of view.

        Points outside this box are culled *before* distortion: applied far outside the
        field of view the Brown polynomial folds back and lands points inside the image.
        """
        w, h, m = self.width_px, self.height_px, margin_px
        n = 64
        t = np.linspace(0.0, 1.0, n)
        us = np.concatenate([-m + t * (w + 2 * m), np.full(n, w + m), -m + t * (w + 2 * m), np.full(n, -m)])
        vs = np.concatenate([np.full(n, -m), -m + t * (h + 2 * m), np.full(n, h + m), -m + t * (h + 2 * m)])
        x, y = self.normalized_from_pixel(us, vs, undistort=not self.image_is_undistorted)
        return float(x.min()), float(x.max()), float(y.min()), float(y.max())


def parse_dewarp_data(text: str, source: str = "DewarpData") -> dict[str, float]:
    """Parse DJI ``DewarpData`` ("date;fx,fy,cx,cy,k1,k2,p1,p2,k3") into a dict."""
    body = text.split(";", 1)[1] if ";" in text else text
    parts = [p.strip() for p in body.split(",") if p.strip()]
    names = ("fx_px", "fy_px", "cx_px", "cy_px") + DIST_NAMES
    if len(parts) != len(names):
        raise CameraError(f"{source}: DewarpData must hold 9 numbers (fx,fy,cx,cy,k1,k2,p1,p2,k3), "
                          f"got {len(parts)}: {text!r}")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise CameraError(f"{source}: DewarpData holds a value that is not a number: {text!r}") from None
    return dict(zip(names, values))


# The paper's camera (DJI Phantom 4 RTK, FC6310R), NOTES section 2.
FC6310R = FrameCamera(
    width_px=5472, height_px=3648, fx_px=3670.0, fy_px=3663.45, cx_px=-2.89, cy_px=-0.88,
    k1=-0.262391, k2=0.111511, p1=0.000859802, p2=-0.000259255, k3=-0.0396721,
)
FC6310R_DEWARP = "2018-01-01;3670.0,3663.45,-2.89,-0.88,-0.262391,0.111511,0.000859802,-0.000259255,-0.0396721"
