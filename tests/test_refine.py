"""Continuous refinement on a synthetic photo with sub-pixel edges and known truth."""

import cv2
import numpy as np
import pytest
import shapely

from shoreviz.cameras import ATTITUDE, FC6310R, FrameCamera, pixels, pixels_at
from shoreviz.geo.projection import densify
from shoreviz.matcher.edges import EdgeMap, blur, detect_edges, distance_field
from shoreviz.matcher.refine import RefineParams, refine

CAM = FrameCamera(2400, 1600, 2000.0, 2000.0)
TRUTH = (40.0, 1.2, -0.8)


def _scene():
    # land polygon (a quay with corners and a curved shore), 100 m below the camera
    t = np.linspace(0, np.pi, 60)
    curve = np.column_stack([-50 + 100 * t / np.pi, 10 * np.sin(3 * t) - 5])
    ring = np.vstack([[-200, -200], curve[0] + [0, 0], curve, [50, 30], [20, 30], [20, 10], [200, 10], [200, -200]])
    return shapely.Polygon(ring)


def _render(poly, angles):
    """Draw the land polygon supersampled 8x (unbiased edges), return the photo and chart points."""
    ring = np.asarray(poly.exterior.coords)
    pts = densify([np.column_stack([ring, np.full(len(ring), -100.0)])], 0.05)
    u, v = pixels_at(CAM, ATTITUDE, pts.enu_m, angles)
    s = 8
    big = np.full((CAM.height_px * s, CAM.width_px * s), 60, np.uint8)
    ok = np.isfinite(u)
    xy = np.column_stack([u[ok], v[ok]])
    hi = np.round(((xy + 0.5) * s - 0.5) * 16).astype(np.int32)
    cv2.fillPoly(big, [hi], 180, lineType=cv2.LINE_8, shift=4)
    img = cv2.resize(big, (CAM.width_px, CAM.height_px), interpolation=cv2.INTER_AREA)
    img = np.clip(img.astype(np.int16) + np.random.default_rng(0).normal(0, 2, img.shape).astype(np.int16),
                  0, 255).astype(np.uint8)
    return img, pts


@pytest.fixture(scope="module")
def photo():
    img, pts = _render(_scene(), TRUTH)
    b = blur(img)
    e = detect_edges(img, blurred=b)
    valid = np.ones(e.shape, bool)
    return EdgeMap(edges=e, distance_px=distance_field(e, valid), valid=valid, blurred=b), pts


def test_refine_recovers_sub_step_offsets(photo):
    em, pts = photo
    start = np.array(TRUTH) + [0.012, -0.009, 0.01]  # within one grid step of the truth
    r = refine(pts.enu_m, CAM, em, tuple(start))
    assert r is not None and r.converged
    err = np.array(r.solution) - TRUTH
    assert np.all(np.abs(err) < 0.003), err  # 0.003 deg = 0.1 px at f = 2000 px
    assert r.rms_px < 0.3


def test_subpixel_edges_help(photo):
    em, pts = photo
    start = tuple(np.array(TRUTH) + [0.01, 0.01, -0.01])
    a = refine(pts.enu_m, CAM, em, start, RefineParams(subpixel_edges=True))
    b = refine(pts.enu_m, CAM, em, start, RefineParams(subpixel_edges=False))
    assert a.rms_px < b.rms_px


def test_refine_none_without_edges(photo):
    em, pts = photo
    empty = EdgeMap(edges=np.zeros_like(em.edges), distance_px=np.full(em.edges.shape, 1e3, np.float32),
                    valid=em.valid, blurred=em.blurred)
    assert refine(pts.enu_m, CAM, empty, TRUTH) is None


def test_distorted_projection_matches_cv2():
    rng = np.random.default_rng(4)
    pts = np.column_stack([rng.uniform(-60, 60, 400), rng.uniform(-40, 40, 400), np.full(400, -100.0)])
    ang = np.array([[25.0, 1.5, -2.0]])
    u, v = pixels(FC6310R, ATTITUDE, pts.astype(np.float32), ang)
    from shoreviz.geo.frames import camera_from_enu

    r_cv = np.diag([1.0, -1.0, 1.0]) @ camera_from_enu(*ang[0])
    ref, _ = cv2.projectPoints(pts, cv2.Rodrigues(r_cv)[0], np.zeros(3), FC6310R.matrix, FC6310R.dist_coeffs)
    ok = np.isfinite(u[0])
    assert ok.sum() > 300
    assert np.allclose(np.column_stack([u[0][ok], v[0][ok]]), ref.reshape(-1, 2)[ok], atol=0.01)


def test_points_outside_the_view_never_land_inside():
    """Regression: clamping outside points to the field-of-view box put them in the corner."""
    g = np.linspace(-3.0, 3.0, 121)
    xx, yy = np.meshgrid(g, g)
    x, y = xx.ravel(), yy.ravel()
    pts = np.column_stack([x * 100.0, -y * 100.0, np.full(len(x), -100.0)])  # nadir: x right, y down
    u, v = pixels(FC6310R, ATTITUDE, pts.astype(np.float32), [[0.0, 0.0, 0.0]])
    inside = np.isfinite(u[0]) & (u[0] >= 0) & (u[0] < FC6310R.width_px) & (v[0] >= 0) & (v[0] < FC6310R.height_px)
    # the truth: a point is in the photo iff its distorted projection (without fold-back) is
    xb, yb = FC6310R.normalized_from_pixel(np.array([0.0, FC6310R.width_px - 1.0]), np.array([0.0, 0.0]))
    xmin, xmax, ymin, ymax = FC6310R.fov_bounds(margin_px=0.0)
    far = (x < xmin - 0.05) | (x > xmax + 0.05) | (y < ymin - 0.05) | (y > ymax + 0.05)
    assert not np.any(inside & far)
    assert inside.sum() > 100
