import cv2
import numpy as np

from shoreviz.cameras import FC6310R
from shoreviz.geo.frames import LocalFrame, camera_from_enu
from shoreviz.geo.projection import densify, ground_sample_distance_m, lines_to_enu, polylines_px


def test_densify_spacing_and_ends():
    line = np.array([[0.0, 0.0, -100.0], [10.0, 0.0, -100.0], [10.0, 5.0, -100.0]])
    pts = densify([line], 0.3)
    d = np.linalg.norm(np.diff(pts.enu_m, axis=0), axis=1)
    assert d.max() <= 0.3 + 1e-12
    assert np.allclose(pts.enu_m[0], line[0]) and np.allclose(pts.enu_m[-1], line[-1])
    assert (pts.line_id == 0).all()
    assert len(densify([], 1.0)) == 0


def test_gsd():
    assert ground_sample_distance_m(FC6310R, -100.0) == np.float64(100.0 / FC6310R.focal_px)


def test_project_matches_cv2_project_points():
    rng = np.random.default_rng(3)
    pts = np.column_stack([rng.uniform(-60, 60, 300), rng.uniform(-40, 40, 300), np.full(300, -100.0)])
    yaw, pitch, roll = 33.0, 2.0, -1.5
    r = camera_from_enu(yaw, pitch, roll)
    u, v = FC6310R.project(pts, r[None])
    ok = FC6310R.in_frame(u[0], v[0])
    # OpenCV's vision frame: x right, y down, z forward = diag(1, -1, 1) @ our rows
    r_cv = np.diag([1.0, -1.0, 1.0]) @ r
    rvec, _ = cv2.Rodrigues(r_cv)
    ref, _ = cv2.projectPoints(pts, rvec, np.zeros(3), FC6310R.matrix, FC6310R.dist_coeffs)
    ref = ref.reshape(-1, 2)
    assert ok.sum() > 100
    assert np.allclose(np.column_stack([u[0][ok], v[0][ok]]), ref[ok], atol=1e-6)


def test_behind_camera_dropped_and_polylines():
    pts = np.array([[0.0, 0.0, -100.0], [1.0, 0.0, -100.0], [0.0, 0.0, 50.0], [2.0, 0.0, -100.0], [3.0, 0, -100.0]])
    u, v = FC6310R.project(pts, camera_from_enu(0, 0, 0)[None])
    valid = FC6310R.in_frame(u[0], v[0])
    assert list(valid) == [True, True, False, True, True]
    strips = polylines_px(u[0], v[0], valid, np.zeros(5, dtype=np.int32))
    assert len(strips) == 2


def test_lines_to_enu_height():
    import shapely

    f = LocalFrame(38.97, -76.48, 100.0)
    enu = lines_to_enu([shapely.LineString([(-76.48, 38.97), (-76.479, 38.97)])], f, 0.0)[0]
    assert np.allclose(enu[0], [0, 0, -100.0], atol=1e-6)
    assert abs(enu[1, 0] - 86.7) < 0.5  # ~86.7 m per 0.001 deg of longitude at 39 N
