"""Photo preparation (Algorithm 1, initialisation): decode, undistort, edges, distance field.

Paper defaults: grey, Gaussian blur sigma = 1, Canny with hysteresis (150, 225) and 3x3
Sobel kernels. A distance transform of the edge map then answers every nearest-edge
query (the paper's d_min) in O(1).

OpenCV is imported on its first use, by the functions that process an image, not with
:class:`EdgeParams`: a command that builds its parameters but reads no image does not load it.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..cameras import FrameCamera
from ..errors import PhotoError
from ..timing import StageTimer
from .params import EdgeParams

if TYPE_CHECKING:
    import cv2
else:

    class _OnFirstUse:
        """``cv2`` until its first attribute is asked for: then the module itself, here and after."""

        def __getattr__(self, attr):
            module = importlib.import_module("cv2")
            globals()["cv2"] = module
            return getattr(module, attr)

    cv2 = _OnFirstUse()

OUTSIDE = -1.0  # distance-field value of pixels with no image content (undistortion border)


@dataclass(frozen=True, eq=False)
class EdgeMap:
    """A photo's Canny edges, their distance field and validity mask (and, for display, the image)."""

    edges: np.ndarray  # uint8 (H, W), 255 on edge pixels (undistorted image)
    distance_px: np.ndarray  # float32 (H, W): distance to the nearest edge; OUTSIDE off-image
    valid: np.ndarray  # bool (H, W): pixel has image content
    image: np.ndarray | None = None  # grey photo the edges were found in, kept for display
    blurred: np.ndarray | None = None  # the blurred grey image Canny saw (for sub-pixel edges)
    undistorted: bool = True  # whether image/edges are in undistorted (pinhole) pixels
    timings_s: dict = field(default_factory=dict)
    colour: np.ndarray | None = None  # the BGR photo in the same pixels, when a colour edge source needs it
    source: str = "grey"  # which edges these are: "grey" (Canny on the grey photo) or "water" (matcher/water.py)
    land_side_agreement: float | None = None  # the water edges' land-side vote (None: not voted)
    canny_thresholds: tuple[float, float] | None = None  # (low, high) the grey edges were found at

    def camera_for(self, camera: FrameCamera) -> FrameCamera:
        """The camera whose pixels these edges are in (pinhole if the photo was undistorted)."""
        return camera.undistorted() if self.undistorted else camera

    @functools.cached_property
    def neutral(self) -> NeutralCost:
        """The neutral out-of-frame cost of this distance field, for any radius."""
        return NeutralCost(self.distance_px)

    @property
    def n_edges(self) -> int:
        """Number of edge pixels."""
        return int(np.count_nonzero(self.edges))

    @property
    def shape(self) -> tuple[int, int]:
        """(H, W) of the edge map."""
        return self.edges.shape


class NeutralCost:
    """:func:`neutral_cost` for any radius from one sorted sample of the distance field.

    The sample is a regular grid of about ``samples`` pixels (every ``stride``-th pixel
    when given): an expectation over the photo needs no more (on two simulated 20 MP
    photos, 100 000 pixels agreed with all 20 million to 0.06% at radii of 1-140 px).
    """

    def __init__(self, distance_px: np.ndarray, stride: int | None = None, samples: int = 100_000):
        if stride is None:
            stride = max(1, int(np.sqrt(distance_px.size / samples)))
        d = distance_px[::stride, ::stride]
        d = np.sort(d[d >= 0].astype(np.float32, copy=False))
        self._d = d
        self._cum = np.concatenate([[0.0], np.cumsum(np.square(d, dtype=np.float64))])

    def __call__(self, radius_px: float) -> float:
        """E[min(d, l)^2] over the photo for l = ``radius_px``."""
        n = len(self._d)
        if n == 0:
            return float(radius_px) ** 2
        k = int(np.searchsorted(self._d, np.float32(radius_px), side="left"))
        return float((self._cum[k] + (n - k) * float(radius_px) ** 2) / n)


def decode_photo(path: str | Path, color: bool = False) -> np.ndarray:
    """Decode a photo; PhotoError naming the file if it is not a readable image."""
    p = Path(path)
    try:
        data = np.fromfile(str(p), dtype=np.uint8)
    except OSError as e:
        raise PhotoError(f"{p}: cannot read photo ({e.strerror or e.__class__.__name__})") from None
    flag = cv2.IMREAD_COLOR if color else cv2.IMREAD_GRAYSCALE
    img = cv2.imdecode(data, flag | cv2.IMREAD_IGNORE_ORIENTATION) if data.size else None
    if img is None:
        raise PhotoError(f"{p}: not a readable image (corrupt or unsupported JPEG)")
    return img


@functools.lru_cache(maxsize=4)
def _undistort_maps(camera: FrameCamera):
    k = camera.matrix
    return cv2.initUndistortRectifyMap(k, camera.dist_coeffs, None, k, (camera.width_px, camera.height_px),
                                       cv2.CV_16SC2)


def undistort_image(img: np.ndarray, camera: FrameCamera) -> tuple[np.ndarray, np.ndarray]:
    """Undistorted image with the same camera matrix, and its validity mask."""
    h, w = img.shape[:2]
    if camera.image_is_undistorted or not camera.has_distortion:
        return img, np.ones((h, w), dtype=bool)
    map1, map2 = _undistort_maps(camera)
    out = cv2.remap(img, map1, map2, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=0)
    ones = np.full((h, w), 255, dtype=np.uint8)
    valid = cv2.remap(ones, map1, map2, cv2.INTER_NEAREST, borderMode=cv2.BORDER_CONSTANT, borderValue=0)
    return out, valid > 0


def blur(grey: np.ndarray, params: EdgeParams = EdgeParams()) -> np.ndarray:
    """Grey conversion (if needed) and the Gaussian blur Canny sees."""
    if grey.ndim == 3:
        grey = cv2.cvtColor(grey, cv2.COLOR_BGR2GRAY)
    if params.blur_sigma_px > 0:
        grey = cv2.GaussianBlur(grey, (0, 0), params.blur_sigma_px)
    return grey


def detect_edges(grey: np.ndarray, params: EdgeParams = EdgeParams(), blurred: np.ndarray | None = None,
                 thresholds: tuple[float, float] | None = None) -> np.ndarray:
    """Gaussian blur then Canny (uint8, 255 on edges), at fixed or image-adapted thresholds
    (``thresholds``: :func:`canny_thresholds` of ``blurred``, already computed)."""
    b = blur(grey, params) if blurred is None else blurred
    low, high = canny_thresholds(b, params) if thresholds is None else thresholds
    return cv2.Canny(b, low, high, apertureSize=params.sobel_aperture, L2gradient=params.l2_gradient)


def canny_thresholds(blurred: np.ndarray, params: EdgeParams) -> tuple[float, float]:
    """(low, high): the fixed ones, or ``high_percentile`` of the gradient magnitude Canny computes
    (L1 norm of the Sobel derivatives at ``sobel_aperture``) and ``low_ratio`` of it."""
    if params.high_percentile is None:
        return params.canny_low, params.canny_high
    step = max(1, int(np.sqrt(blurred.size / 2_000_000)))  # a regular sample of about 2 Mpx is plenty
    mag = gradient_magnitude(np.ascontiguousarray(blurred[::step, ::step]), params)
    high = max(float(np.percentile(mag, params.high_percentile)), 1.0)
    return params.low_ratio * high, high


def gradient_magnitude(blurred: np.ndarray, params: EdgeParams = EdgeParams()) -> np.ndarray:
    """(H, W) float32: the gradient magnitude Canny computes on the blurred image (the Sobel
    derivatives at ``sobel_aperture``, their L1 norm, or L2 with ``l2_gradient``)."""
    gx = cv2.Sobel(blurred, cv2.CV_32F, 1, 0, ksize=params.sobel_aperture)
    gy = cv2.Sobel(blurred, cv2.CV_32F, 0, 1, ksize=params.sobel_aperture)
    if params.l2_gradient:
        return np.hypot(gx, gy)
    np.abs(gx, out=gx)
    gx += np.abs(gy)
    return gx


def line_contrast(edge_map: EdgeMap, u: np.ndarray, v: np.ndarray, params: EdgeParams = EdgeParams()) -> float:
    """How far the chart line's edges stand above the image's texture and noise: the median, over
    the line's points on the valid pixels (``u``, ``v``: their pixels at the answer), of the
    strongest gradient within one pixel (3 x 3), over the median gradient of the valid pixels.
    NaN without the blurred image, points or valid pixels.

    Where the ratio is low, texture and noise decide which parts of the line Canny finds and
    where: the edges found are displaced together over the texture's extent, and the cost's
    floor with them (the ship at lower contrast: docs/background/ship.md, "Weak edges")."""
    b = edge_map.blurred
    if b is None:
        return math.nan
    h, w = b.shape[:2]
    u = np.asarray(u, dtype=float)
    v = np.asarray(v, dtype=float)
    ok = np.isfinite(u) & np.isfinite(v) & (u >= 0) & (u <= w - 1) & (v >= 0) & (v <= h - 1)
    ui, vi = np.rint(u[ok]).astype(int), np.rint(v[ok]).astype(int)
    valid = edge_map.valid
    on = valid[vi, ui]
    if not on.any() or not valid.any():
        return math.nan
    mag = gradient_magnitude(b, params)
    background = float(np.median(mag[valid]))
    vi, ui = vi[on], ui[on]
    near = np.max([mag[np.clip(vi + dv, 0, h - 1), np.clip(ui + du, 0, w - 1)]
                   for dv in (-1, 0, 1) for du in (-1, 0, 1)], axis=0)
    line = float(np.median(near))
    return line / max(background, 1e-6)


_REMAP_MAX = 32000  # cv2.remap's limit on either side of its maps (SHRT_MAX), with room
_REMAP_ROW = 4096  # the width of the maps' rows when there are reads for two rows or more


def remap_flat(image: np.ndarray, u: np.ndarray, v: np.ndarray, interpolation: int,
               border_value: float) -> np.ndarray:
    """``cv2.remap`` reads of ``image`` at the pixels u, v (float32, C-contiguous, any shape),
    ``border_value`` beyond it. The maps go to OpenCV as rows of 4096 pixels (the rest in one
    shorter row): cv2.remap pays per row of its maps, and it shares a map's rows among its
    threads, which a map of one row keeps on one. Each read depends on its own pixel only: the
    same values in any shape."""
    n = u.size
    uf, vf = u.reshape(-1), v.reshape(-1)
    if n < 2 * _REMAP_ROW:
        return cv2.remap(image, uf[None], vf[None], interpolation, borderMode=cv2.BORDER_CONSTANT,
                         borderValue=border_value).reshape(u.shape)
    out = np.empty(n, np.float32)
    full = n - n % _REMAP_ROW
    block = _REMAP_ROW * _REMAP_MAX  # full rows per call, within the maps' limit
    for s in range(0, full, block):
        e = min(full, s + block)
        out[s:e] = cv2.remap(image, uf[s:e].reshape(-1, _REMAP_ROW), vf[s:e].reshape(-1, _REMAP_ROW),
                             interpolation, borderMode=cv2.BORDER_CONSTANT, borderValue=border_value).reshape(-1)
    if full < n:
        out[full:] = cv2.remap(image, uf[None, full:], vf[None, full:], interpolation,
                               borderMode=cv2.BORDER_CONSTANT, borderValue=border_value)[0]
    return out.reshape(u.shape)


def read_nearest(field: np.ndarray, u_px: np.ndarray, v_px: np.ndarray, off_image: float = -1.0) -> np.ndarray:
    """``field`` (float32 image) at the nearest pixel of each (u, v), any array shape;
    ``off_image`` off the image and at NaN coordinates (``cv2.remap``: one C pass,
    multi-threaded)."""
    u = np.asarray(u_px, dtype=np.float32)
    v = np.asarray(v_px, dtype=np.float32)
    if u.ndim == 2 and 0 < u.shape[0] < _REMAP_MAX and 0 < u.shape[1] < _REMAP_MAX:  # a map as it is
        return cv2.remap(field, np.ascontiguousarray(u), np.ascontiguousarray(v), cv2.INTER_NEAREST,
                         borderMode=cv2.BORDER_CONSTANT, borderValue=float(off_image))
    if u.size == 0:
        return np.zeros(u.shape, np.float32)
    return remap_flat(field, u, v, cv2.INTER_NEAREST, float(off_image))


def distance_field(edges: np.ndarray, valid: np.ndarray | None = None, exact: bool = True) -> np.ndarray:
    """Euclidean distance (px) from each pixel to the nearest edge pixel; OUTSIDE off-image.

    ``exact=False`` uses OpenCV's 5x5 mask: at most 2% relative error, about 1.6x faster.
    """
    src = cv2.compare(edges, 0, cv2.CMP_EQ)  # type: ignore[call-overload]  # 255 off the edges, 0 on them
    if cv2.countNonZero(src) == src.size:
        d = np.full(edges.shape, np.float32(np.hypot(*edges.shape)), dtype=np.float32)
    else:
        d = cv2.distanceTransform(src, cv2.DIST_L2, cv2.DIST_MASK_PRECISE if exact else cv2.DIST_MASK_5)
    if valid is not None and not valid.all():
        d[~valid] = OUTSIDE
    return d


def edge_map_from_image(image: np.ndarray, params: EdgeParams = EdgeParams(), valid: np.ndarray | None = None,
                        keep_image: bool = False, undistorted: bool = True) -> EdgeMap:
    """Edges and distance field of an image already in memory (grey or BGR).

    ``valid``: pixels with image content (False elsewhere: no edges, OUTSIDE in the field);
    the border of the no-data region is not taken as an edge. ``undistorted`` records
    whether the pixels are pinhole pixels (see :meth:`EdgeMap.camera_for`).
    """
    timer = StageTimer()
    with timer("edges"):
        blurred = blur(image, params)
        thresholds = canny_thresholds(blurred, params)
        edges = detect_edges(image, params, blurred=blurred, thresholds=thresholds)
        if valid is not None and not valid.all():
            # the border of the no-data region is not an edge of the scene
            inner = cv2.erode(valid.astype(np.uint8), np.ones((5, 5), np.uint8)) > 0
            edges[~inner] = 0
            valid = inner
        elif valid is None:
            valid = np.ones(image.shape[:2], dtype=bool)
    with timer("distance_field"):
        dist = distance_field(edges, valid, exact=params.exact_distance is not False)
    return EdgeMap(edges=edges, distance_px=dist, valid=valid, image=image if keep_image else None,
                   blurred=blurred, undistorted=undistorted, timings_s=timer.timings_s,
                   canny_thresholds=(float(thresholds[0]), float(thresholds[1])))


def prepare_photo(path: str | Path, camera: FrameCamera, params: EdgeParams = EdgeParams(),
                  keep_image: bool = False) -> EdgeMap:
    """Decode, undistort, detect edges and build the distance field of one photo."""
    timer = StageTimer()
    colour = params.source != "grey"
    with timer("decode"):
        img = decode_photo(path, color=colour)
    h, w = img.shape[:2]
    if (w, h) != (camera.width_px, camera.height_px):
        raise PhotoError(f"{path}: image is {w}x{h} but the camera is calibrated for "
                         f"{camera.width_px}x{camera.height_px}")
    with timer("undistort"):
        if params.undistort is not False:
            und, valid = undistort_image(img, camera)
        else:
            und, valid = img, np.ones(img.shape[:2], dtype=bool)
    grey = cv2.cvtColor(und, cv2.COLOR_BGR2GRAY) if colour else und
    em = edge_map_from_image(grey, params, valid, keep_image=keep_image,
                             undistorted=params.undistort is not False or camera.image_is_undistorted
                             or not camera.has_distortion)
    return dataclasses.replace(em, timings_s={**timer.timings_s, **em.timings_s}, colour=und if colour else None)
