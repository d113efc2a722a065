"""The ship's hypercatadioptric camera: a hyperbolic mirror with a pinhole camera at its
second focus (seed ``001_b7e01fb8f44be958.txt``, eq. 14-21; docs/background/design-notes.md section 7).

Camera frame (head-up, the observer frame of the seed with the heading counted
clockwise): x = starboard, y = bow, z = up, origin at the mirror's inner focus F1 (the
single effective viewpoint, whose ellipsoidal height is the camera height). Projection
(eq. 21, the unified central catadioptric model of Geyer-Daniilidis and Mei)::

    u = W/2 + cx + gamma x / (z + xi |P|)
    v = H/2 + cy - gamma y / (z + xi |P|)

with ``c = sqrt(a^2 + b^2)``, ``xi = 2ac / (a^2 + c^2)``, ``gamma = f b^2 / (a^2 + c^2)``.
A point dead ahead is straight above the image centre, one to starboard to its right;
the zenith is at the centre, the sea horizon at radius ``gamma / xi`` and the sea
outside it, out to the mirror's rim.

Physical set-up this formula describes (checked by the ray trace in
``tests/test_mirror.py``, which uses only the law of reflection): F1 at the origin, the
lower sheet of ``(z - c)^2 / a^2 - (x^2 + y^2) / b^2 = 1`` as the mirror (the seed's
eq. 14, vertex at ``z = c - a`` above F1, convex upwards), the pinhole at the second
focus ``(0, 0, 2c)`` looking straight down with image right = starboard. That camera's
raw image *is* the head-up image, not mirrored. A camera *below* an upward-looking
mirror (``camera_below=True``: pinhole at ``(0, 0, -2c)`` looking up, mirror the upper
sheet of the hyperboloid centred at ``-c``, the seed's eq. 17) sees the nadir at the
centre and the sky outside the horizon circle: ``z`` changes sign in the denominator,
and its raw image turned by 180 deg (the seed's "inverted by 180 deg") is the mirror
image of head-up: give ``mirror_image=True`` as well.

Pixels: centres at integers, the image centre at ``(W/2 + cx, H/2 + cy)`` (the same
documented choice as the drone camera, NOTES section 2).

**The unwrapped view** (:class:`Unwrap`): bearing against elevation around the horizon. In
the raw mirror image the coast is a band a few pixels wide along the horizon circle, which
cannot be inspected. :class:`Unwrap` resamples a strip around the horizon into a
rectangle at the camera's full resolution there:

* column ``j``: the bearing clockwise from the bow, ``j * deg_per_col`` (0 ... 360 deg),
  one column per pixel of the horizon circle's circumference (``2 pi gamma / xi``);
* row ``i``: the elevation ``elev_max_deg - i * deg_per_row`` (up is up), one row per
  radial pixel at the horizon (``r_nom_deg``).

Both directions are in the camera frame (starboard, bow, up): the IMU's pitch and roll tilt
it, the heading does not change it, so the strip stays put while the search turns the chart
line. The image is resampled with the camera's own projection (``project`` of each
direction, then ``cv2.remap``), and any pixel of the raw image (edges, the chart line's
pixels) maps into the strip through the camera's ``ray``: the same model both ways.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .base import in_image

MAX_SIDE_PX = 10_000
"""The largest image side of a mirror camera (px). Panoramic cameras' sensors are up to about 8000 px a side; a
larger value is a slip (--size 100000,100000 asked numpy for 30 GB and died in a traceback), and the image arrays of
a 10000 x 10000 panorama (edges, gradients, masks) take a few GB already."""

__all__ = ["MAX_SIDE_PX", "MirrorCamera", "Unwrap", "UnwrapParams", "mirror_constants", "rim_radius_px"]


def mirror_constants(a_m: float, b_m: float, focal_px: float) -> tuple[float, float]:
    """(xi, gamma_px) of a hyperbolic mirror with semi-axes a, b and a camera of focal f (eq. 21)."""
    c = math.hypot(a_m, b_m)
    xi = 2.0 * a_m * c / (a_m * a_m + c * c)
    gamma = focal_px * b_m * b_m / (a_m * a_m + c * c)
    return xi, gamma


def rim_radius_px(a_m: float, b_m: float, focal_px: float, rim_m: float) -> float:
    """Image radius (px) of a mirror rim of radius ``rim_m`` (m), by the pinhole at the second focus."""
    c = math.hypot(a_m, b_m)
    z = c - a_m * math.sqrt(1.0 + (rim_m / b_m) ** 2)  # lower sheet of the seed's eq. 14
    return focal_px * rim_m / (2.0 * c - z)


@dataclass(frozen=True)
class MirrorCamera:
    """A hyperbolic-mirror panoramic camera (see the module docstring): implements CameraModel.

    ``rim_px``: image radius of the mirror's rim (None: the inscribed circle of the
    image); ``inner_px``: radius of the centre disc that shows the camera itself (not
    usable). Both count from the image centre.
    """

    mirror_a_m: float
    mirror_b_m: float
    focal_px: float
    width_px: int
    height_px: int
    cx_px: float = 0.0
    cy_px: float = 0.0
    mirror_image: bool = False
    camera_below: bool = False
    rim_px: float | None = None
    inner_px: float = 0.0

    def __post_init__(self):
        if not (self.mirror_a_m > 0 and self.mirror_b_m > 0):
            raise ValueError("mirror semi-axes a and b must be positive")
        if not self.focal_px > 0:
            raise ValueError("focal length must be positive")
        if self.width_px < 2 or self.height_px < 2:
            raise ValueError("image size must be at least 2 x 2 pixels")
        if max(self.width_px, self.height_px) > MAX_SIDE_PX:
            raise ValueError(f"--size {self.width_px},{self.height_px}: at most {MAX_SIDE_PX} px a side")
        if not self.inner_px >= 0:
            raise ValueError(f"--inner-px must be 0 or more, not {self.inner_px:g}")
        if self.rim_px is not None and not self.rim_px > self.inner_px:
            raise ValueError("rim radius must exceed the inner radius")

    # ----------------------------------------------------------------- constants
    @property
    def c_m(self) -> float:
        """Half the distance between the foci, sqrt(a^2 + b^2)."""
        return math.hypot(self.mirror_a_m, self.mirror_b_m)

    @property
    def xi(self) -> float:
        """xi = 2ac / (a^2 + c^2) (= 2e / (1 + e^2), e = c / a)."""
        return mirror_constants(self.mirror_a_m, self.mirror_b_m, self.focal_px)[0]

    @property
    def gamma_px(self) -> float:
        """gamma = f b^2 / (a^2 + c^2), pixels."""
        return mirror_constants(self.mirror_a_m, self.mirror_b_m, self.focal_px)[1]

    @property
    def centre_px(self) -> tuple[float, float]:
        """(u0, v0) = (W/2 + cx, H/2 + cy)."""
        return self.width_px / 2.0 + self.cx_px, self.height_px / 2.0 + self.cy_px

    @property
    def horizon_radius_px(self) -> float:
        """Radius of the image of the horizontal directions (elevation 0): gamma / xi."""
        return self.gamma_px / self.xi

    @property
    def usable_rim_px(self) -> float:
        """The rim radius in use: ``rim_px`` or the inscribed circle of the image."""
        if self.rim_px is not None:
            return float(self.rim_px)
        u0, v0 = self.centre_px
        return float(min(u0, v0, self.width_px - 1 - u0, self.height_px - 1 - v0))

    @property
    def r_nom_deg(self) -> float:
        """Angle of one pixel radially at the horizon: xi^2 / gamma rad (the scale near the
        horizon is gamma / xi^2 px per radian radially, gamma / xi tangentially)."""
        return math.degrees(self.xi**2 / self.gamma_px)

    def radius_px(self, elevation_deg) -> np.ndarray:
        """Image radius (px) of directions at an elevation (deg, > 0 up), level platform; NaN where not imaged."""
        e = np.radians(np.asarray(elevation_deg, dtype=float))
        z = -np.sin(e) if self.camera_below else np.sin(e)
        den = z + self.xi
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(den > 0, self.gamma_px * np.cos(e) / den, np.nan)

    def elevation_deg(self, radius_px) -> np.ndarray:
        """Elevation (deg) of the directions imaged at a radius (px): the inverse of :meth:`radius_px`."""
        r = np.asarray(radius_px, dtype=float)
        u0, v0 = self.centre_px
        d = self.ray(np.full(r.shape, u0) + r, np.full(r.shape, v0))
        return np.degrees(np.arcsin(np.clip(d[..., 2], -1.0, 1.0)))

    # ----------------------------------------------------------------- projection
    def pixels_from_camera(self, p_cam: np.ndarray, cull: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Float64 pixels of camera-frame points (..., 3): eq. 21. NaN where ``z + xi|P| <= 0``
        and, with ``cull``, beyond the usable rim."""
        p = np.asarray(p_cam, dtype=float)
        x, y, z = p[..., 0], p[..., 1], p[..., 2]
        if self.camera_below:
            z = -z
        norm = np.sqrt(x * x + y * y + z * z)
        den = z + self.xi * norm
        g = self.gamma_px
        u0, v0 = self.centre_px
        with np.errstate(divide="ignore", invalid="ignore"):
            mx = g * x / den
            my = g * y / den
        bad = ~(den > 1e-12 * np.maximum(norm, 1e-300))
        if cull:
            rim = self.usable_rim_px
            bad |= mx * mx + my * my > (rim + 1.0) ** 2
        if self.mirror_image:
            mx = -mx
        u = np.where(bad, np.nan, u0 + mx)
        v = np.where(bad, np.nan, v0 - my)
        return u, v

    def project(self, points_local: np.ndarray, rotations: np.ndarray,
                centres: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Pixels (K, N) float32 of N local points under K poses (CameraModel.project)."""
        pts = np.asarray(points_local, dtype=float)
        r = np.asarray(rotations, dtype=float).reshape(-1, 3, 3)
        if centres is None:
            rel = np.broadcast_to(pts[None], (len(r),) + pts.shape)
        else:
            rel = pts[None, :, :] - np.asarray(centres, dtype=float).reshape(-1, 1, 3)
        cam = np.einsum("kij,knj->kni", r, rel)
        u, v = self.pixels_from_camera(cam)
        return u.astype(np.float32), v.astype(np.float32)

    def ray(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Unit directions (N, 3) in the camera frame of pixels: the exact inverse of eq. 21.

        See docs/background/design-notes.md section 7.
        """
        u = np.asarray(u, dtype=float)
        v = np.asarray(v, dtype=float)
        u0, v0 = self.centre_px
        x = (u - u0) / self.gamma_px
        y = -(v - v0) / self.gamma_px
        if self.mirror_image:
            x = -x
        xi = self.xi
        m2 = x * x + y * y
        lam = (xi + np.sqrt(1.0 + (1.0 - xi * xi) * m2)) / (m2 + 1.0)
        z = lam - xi
        if self.camera_below:
            z = -z
        return np.stack([lam * x, lam * y, z], axis=-1)

    def in_frame(self, u: np.ndarray, v: np.ndarray, margin_px: float = 0.0) -> np.ndarray:
        """On the image and inside the usable ring ``inner_px <= r <= rim`` (+- margin); NaN is False."""
        u = np.asarray(u, dtype=float)
        v = np.asarray(v, dtype=float)
        u0, v0 = self.centre_px
        r2 = (u - u0) ** 2 + (v - v0) ** 2
        rim = self.usable_rim_px + margin_px
        inner = max(self.inner_px - margin_px, 0.0)
        with np.errstate(invalid="ignore"):
            ring = (r2 <= rim * rim) & (r2 >= inner * inner)
        return in_image(u, v, self.width_px, self.height_px, margin_px) & ring

    def ring_mask(self, margin_px: float = 0.0) -> np.ndarray:
        """(H, W) bool: the pixels of the usable ring (for the edge map's ``valid``)."""
        vv, uu = np.mgrid[0:self.height_px, 0:self.width_px]
        return self.in_frame(uu.astype(float), vv.astype(float), -margin_px)

    def as_dict(self) -> dict:
        """The camera's parameters and constants, for JSON reports."""
        return {"mirror_a_m": self.mirror_a_m, "mirror_b_m": self.mirror_b_m, "focal_px": self.focal_px,
                "width_px": self.width_px, "height_px": self.height_px, "cx_px": self.cx_px, "cy_px": self.cy_px,
                "mirror_image": self.mirror_image, "camera_below": self.camera_below,
                "rim_px": self.usable_rim_px, "inner_px": self.inner_px, "xi": self.xi, "gamma": self.gamma_px,
                "horizon_radius_px": self.horizon_radius_px, "r_nom_deg": self.r_nom_deg}


@dataclass(frozen=True)
class UnwrapParams:
    """The strip's extent in elevation (deg, > 0 above the camera's horizontal plane)."""

    elev_min_deg: float = -8.0
    elev_max_deg: float = 3.0

    def __post_init__(self):
        if not -90.0 <= self.elev_min_deg < self.elev_max_deg <= 90.0:
            raise ValueError("the unwrapped strip needs -90 <= elev_min_deg < elev_max_deg <= 90")


@dataclass(frozen=True)
class Unwrap:
    """Bearing-elevation resampling of a :class:`MirrorCamera`'s image (see the module docstring)."""

    camera: MirrorCamera
    params: UnwrapParams = UnwrapParams()

    @property
    def width_px(self) -> int:
        """Columns: one per pixel of the horizon circle."""
        return int(math.ceil(2.0 * math.pi * self.camera.horizon_radius_px))

    @property
    def deg_per_col(self) -> float:
        """Bearing step of a column (deg)."""
        return 360.0 / self.width_px

    @property
    def deg_per_row(self) -> float:
        """Elevation step of a row (deg): the camera's radial resolution at the horizon."""
        return self.camera.r_nom_deg

    @property
    def height_px(self) -> int:
        """Rows: the strip's elevation range at ``deg_per_row``."""
        p = self.params
        return int(math.floor((p.elev_max_deg - p.elev_min_deg) / self.deg_per_row)) + 1

    def directions(self) -> np.ndarray:
        """(H, W, 3) unit directions (camera frame) of the strip's pixel centres."""
        az = np.radians(np.arange(self.width_px) * self.deg_per_col)
        el = np.radians(self.params.elev_max_deg - np.arange(self.height_px) * self.deg_per_row)
        a, e = np.meshgrid(az, el)
        return np.stack([np.cos(e) * np.sin(a), np.cos(e) * np.cos(a), np.sin(e)], axis=-1)

    def maps(self) -> tuple[np.ndarray, np.ndarray]:
        """(map_u, map_v), each (H, W) float32, for ``cv2.remap``: -1 where the ring does not image."""
        d = self.directions().reshape(-1, 3)
        u, v = self.camera.project(d, np.eye(3)[None])
        u, v = u[0], v[0]
        bad = ~self.camera.in_frame(u, v)
        u = np.where(bad, -1.0, u).astype(np.float32)
        v = np.where(bad, -1.0, v).astype(np.float32)
        return u.reshape(self.height_px, self.width_px), v.reshape(self.height_px, self.width_px)

    def image(self, raw: np.ndarray) -> np.ndarray:
        """The strip of a raw image (H x W or H x W x C, the camera's size); black where not imaged."""
        if raw.shape[:2] != (self.camera.height_px, self.camera.width_px):
            raise ValueError(f"image is {raw.shape[1]} x {raw.shape[0]}, the camera "
                             f"{self.camera.width_px} x {self.camera.height_px}")
        mu, mv = self.maps()
        import cv2  # lazy: the camera models load without OpenCV

        return cv2.remap(raw, mu, mv, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=0)

    def from_directions(self, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Strip coordinates (col, row), float, of camera-frame directions (N, 3)."""
        d = np.asarray(d, dtype=float)
        az = np.degrees(np.arctan2(d[:, 0], d[:, 1])) % 360.0
        el = np.degrees(np.arctan2(d[:, 2], np.hypot(d[:, 0], d[:, 1])))
        return az / self.deg_per_col, (self.params.elev_max_deg - el) / self.deg_per_row

    def from_pixels(self, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Strip coordinates (col, row) of raw-image pixels; NaN where a pixel is off the ring or
        outside the strip's elevations."""
        u = np.asarray(u, dtype=float).ravel()
        v = np.asarray(v, dtype=float).ravel()
        ok = self.camera.in_frame(u, v)
        col = np.full(u.shape, np.nan)
        row = np.full(u.shape, np.nan)
        if ok.any():
            c, r = self.from_directions(self.camera.ray(u[ok], v[ok]))
            col[ok], row[ok] = c, r
        with np.errstate(invalid="ignore"):
            out = ~((row >= -0.5) & (row <= self.height_px - 0.5))
        col[out] = np.nan
        row[out] = np.nan
        return col, row

    def strips(self, u: np.ndarray, v: np.ndarray, line_id: np.ndarray | None = None) -> list[np.ndarray]:
        """Polylines (M, 2) in the strip of a chart line's raw pixels: broken where a point is
        missing, where the line id changes and where the line crosses bearing 0/360."""
        col, row = self.from_pixels(u, v)
        ok = np.isfinite(col)
        idx = np.flatnonzero(ok)
        if len(idx) < 2:
            return []
        brk = np.diff(idx) > 1
        brk |= np.abs(np.diff(col[idx])) > 0.5 * self.width_px  # the seam at bearing 0
        if line_id is not None:
            brk |= np.diff(np.asarray(line_id)[idx]) != 0
        parts = np.split(idx, np.flatnonzero(brk) + 1)
        return [np.column_stack([col[p], row[p]]).astype(np.float32) for p in parts if len(p) >= 2]
