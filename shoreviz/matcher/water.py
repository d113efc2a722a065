"""Water/land edges of a colour photo: the red-minus-blue boundary, with the land on its side.

On a real shore the grey Canny edges of the paper (150/225) find buildings, roads and surf
foam, not the soft boundary between wet sand and water; and a building front or a road
parallel to the beach makes a deeper minimum than the shoreline. The coastal-imaging
community finds the shoreline in the red-minus-blue image (water is blue, sand and
vegetation are not). This module keeps the R-B edges whose colour *rises landward*, on the
side of the chart line that the photo shows to be land:

1. the land side of each chart line, voted along the line at the start pose: across every
   sampled point, the strongest R-B step within ``reach_px`` of the line along its normal,
   and the sign of that step (a start a few degrees off still straddles the water/land step,
   while a local two-sided sample would see sand on both sides);
2. Canny on the R-B gradient (thresholds from its percentiles, as for grey), each edge pixel
   kept only if its R-B gradient points within ``angle_deg`` of the landward normal of the
   nearest chart point at the start. A building front behind a beach has sand on its
   *seaward* side and is dropped; so is the inner edge of a foam band.

When the vote is not decisive (a line in the surf, a grey photo, a line that is not a
water/land boundary in view) there is no water map and the caller keeps the grey edges.
The math is camera-agnostic: it takes the start pose's pixels, not a camera.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from .edges import EdgeMap, distance_field
from .params import EdgeParams


@dataclass(frozen=True)
class LandSide:
    """The land side of the chart lines at the start pose, voted from the photo's colours."""

    normal_u: np.ndarray  # (N,) landward unit normal in the image, per chart point (0 where unknown)
    normal_v: np.ndarray
    agreement: float  # step-weighted share of voting points that agree with their line's side (0..1)
    n_votes: int  # sampled points that voted


def red_minus_blue(bgr: np.ndarray, blur_px: float) -> np.ndarray:
    """The red-minus-blue image (float32, -255..255), Gaussian-blurred by ``blur_px``."""
    f = bgr.astype(np.float32)
    rb = f[..., 2] - f[..., 0]
    return cv2.GaussianBlur(rb, (0, 0), blur_px) if blur_px > 0 else rb


def is_colour(bgr: np.ndarray | None) -> bool:
    """Whether an image has colour at all (not three equal channels, nor one)."""
    if bgr is None or bgr.ndim != 3 or bgr.shape[2] < 3:
        return False
    s = bgr[::7, ::7].astype(np.int16)
    return bool(np.abs(s[..., 2] - s[..., 0]).mean() > 1.0)


def _normals(u: np.ndarray, v: np.ndarray, line_id: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit normals (rotated tangents) of the projected lines, per point (within each line)."""
    nu = np.zeros_like(u)
    nv = np.zeros_like(v)
    for lid in np.unique(line_id):
        idx = np.flatnonzero(line_id == lid)
        if len(idx) < 3:
            continue
        tu = np.gradient(u[idx])
        tv = np.gradient(v[idx])
        n = np.hypot(tu, tv)
        with np.errstate(invalid="ignore", divide="ignore"):
            nu[idx] = -tv / n
            nv[idx] = tu / n
    bad = ~(np.isfinite(nu) & np.isfinite(nv))
    nu[bad] = 0.0
    nv[bad] = 0.0
    return nu, nv


def _sample(img: np.ndarray, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Nearest-pixel values and whether each pixel lies on the image."""
    h, w = img.shape[:2]
    ok = np.isfinite(u) & np.isfinite(v) & (u >= 0) & (u <= w - 1) & (v >= 0) & (v <= h - 1)
    out = np.zeros(u.shape, np.float32)
    out[ok] = img[np.rint(v[ok]).astype(np.intp), np.rint(u[ok]).astype(np.intp)]
    return out, ok


def land_side(rb: np.ndarray, u: np.ndarray, v: np.ndarray, line_id: np.ndarray, reach_px: float,
              step_px: float = 4.0, every: int = 10) -> LandSide:
    """The landward normal of every chart point: per line, the sign of the strongest R-B step
    within ``reach_px`` along the normal, voted over the line's points (weighted by the step)."""
    nu, nv = _normals(u, v, line_id)
    h, w = rb.shape
    on = np.isfinite(u) & (u >= 0) & (u <= w - 1) & (v >= 0) & (v <= h - 1) & ((nu != 0) | (nv != 0))
    ks = np.arange(-reach_px, reach_px + step_px / 2, step_px)
    lag = max(1, int(round(12.0 / step_px)))  # the step is measured over ~12 px
    agree_w = total_w = 0.0
    n_votes = 0
    side = np.zeros_like(u)
    for lid in np.unique(line_id):
        idx = np.flatnonzero((line_id == lid) & on)[::every]
        if len(idx) < 5:
            continue
        pu = u[idx, None] + ks[None, :] * nu[idx, None]
        pv = v[idx, None] + ks[None, :] * nv[idx, None]
        prof, inside = _sample(rb, pu, pv)
        step = prof[:, lag:] - prof[:, :-lag]
        step[~(inside[:, lag:] & inside[:, :-lag])] = 0.0
        best = step[np.arange(len(idx)), np.argmax(np.abs(step), axis=1)]
        weight = np.abs(best)
        s = 1.0 if float(np.sum(best)) >= 0.0 else -1.0
        agree_w += float(weight[np.sign(best) == s].sum())
        total_w += float(weight.sum())
        n_votes += len(idx)
        side[line_id == lid] = s
    agreement = agree_w / total_w if total_w > 0 else 0.0
    return LandSide(nu * side, nv * side, agreement, n_votes)


def _nearest_point(u: np.ndarray, v: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """For every pixel, the index of the nearest projected chart point (-1 with none)."""
    h, w = shape
    ok = np.flatnonzero(np.isfinite(u) & np.isfinite(v) & (u >= 0) & (u <= w - 1) & (v >= 0) & (v <= h - 1))
    if len(ok) == 0:
        return np.full(shape, -1, np.intp)
    src = np.full(shape, 255, np.uint8)
    ui = np.rint(u[ok]).astype(np.intp)
    vi = np.rint(v[ok]).astype(np.intp)
    src[vi, ui] = 0
    _d, labels = cv2.distanceTransformWithLabels(src, cv2.DIST_L2, 5, labelType=cv2.DIST_LABEL_PIXEL)
    lut = np.full(int(labels.max()) + 1, -1, np.intp)
    lut[labels[vi, ui]] = ok
    return lut[labels]


def water_edges(rb: np.ndarray, side: LandSide, u: np.ndarray, v: np.ndarray, params: EdgeParams) -> np.ndarray:
    """Canny edges of the R-B image whose gradient points landward (uint8, 255 on edges)."""
    gx = cv2.Sobel(rb, cv2.CV_32F, 1, 0, ksize=3)
    gy = cv2.Sobel(rb, cv2.CV_32F, 0, 1, ksize=3)
    mag = np.abs(gx) + np.abs(gy)
    high = float(np.percentile(mag[::3, ::3], params.water_percentile))
    scale = 1.0 if high <= 0 else min(1.0, 8000.0 / high)  # int16 derivatives for Canny
    dx = np.clip(gx * scale, -32767, 32767).astype(np.int16)
    dy = np.clip(gy * scale, -32767, 32767).astype(np.int16)
    edges = cv2.Canny(dx, dy, params.low_ratio * high * scale, high * scale)
    near = _nearest_point(u, v, rb.shape)
    ys, xs = np.nonzero(edges)
    k = near[ys, xs]
    nu = np.where(k >= 0, side.normal_u[np.maximum(k, 0)], 0.0)
    nv = np.where(k >= 0, side.normal_v[np.maximum(k, 0)], 0.0)
    g = np.hypot(gx[ys, xs], gy[ys, xs]) + 1e-6
    cos = (gx[ys, xs] * nu + gy[ys, xs] * nv) / g
    drop = cos < np.cos(np.radians(params.water_angle_deg))
    edges[ys[drop], xs[drop]] = 0
    return edges


def water_edge_map(bgr: np.ndarray | None, grey_map: EdgeMap, u: np.ndarray, v: np.ndarray, line_id: np.ndarray,
                   reach_px: float, params: EdgeParams) -> tuple[EdgeMap | None, LandSide | None]:
    """The water/land edge map of a colour photo (pixels of ``grey_map``), or None when the land
    side is not decisive; ``u``, ``v`` are the chart points' pixels at the start pose."""
    if bgr is None or not is_colour(bgr):
        return None, None
    rb = red_minus_blue(bgr, params.water_blur_px)
    side = land_side(rb, u, v, line_id, reach_px)
    if side.n_votes < params.water_min_votes or side.agreement < params.water_min_agreement:
        return None, side
    edges = water_edges(rb, side, u, v, params)
    valid = grey_map.valid
    edges[~valid] = 0
    dist = distance_field(edges, valid, exact=params.exact_distance is not False)
    # ``blurred`` is the image these edges were found in (R-B): the refinement's sub-pixel edges read it
    return EdgeMap(edges=edges, distance_px=dist, valid=valid, image=grey_map.image, blurred=rb,
                   undistorted=grey_map.undistorted, timings_s=dict(grey_map.timings_s), source="water",
                   land_side_agreement=side.agreement), side
