import json

import cv2
import numpy as np
import pytest

from shoreviz.cameras import FC6310R, FC6310R_DEWARP, FrameCamera, parse_dewarp_data, read_camera_file
from shoreviz.errors import CameraError


def test_parse_dewarp_data():
    d = parse_dewarp_data(FC6310R_DEWARP)
    assert d == {"fx_px": 3670.0, "fy_px": 3663.45, "cx_px": -2.89, "cy_px": -0.88, "k1": -0.262391,
                 "k2": 0.111511, "p1": 0.000859802, "p2": -0.000259255, "k3": -0.0396721}
    with pytest.raises(CameraError):
        parse_dewarp_data("2020;1,2,3")
    with pytest.raises(CameraError):
        parse_dewarp_data("2020;1,2,3,4,5,6,7,8,x")


def test_camera_matrix_centre_convention():
    # documented choice: principal point = (W/2 + cx, H/2 + cy)
    k = FC6310R.matrix
    assert k[0, 2] == pytest.approx(5472 / 2 - 2.89)
    assert k[1, 2] == pytest.approx(3648 / 2 - 0.88)
    assert np.allclose(FC6310R.dist_coeffs, [-0.262391, 0.111511, 0.000859802, -0.000259255, -0.0396721])


def test_r_nom_and_levels():
    # eq. 19 reduces to atan(1/f_px): 0.0157 deg for the paper's camera
    assert FC6310R.r_nom_deg == pytest.approx(0.01563, abs=1e-4)
    from shoreviz.search import sigma_levels_deg

    levels = sigma_levels_deg(3.0, FC6310R.r_nom_deg)
    assert len(levels) == 8 and levels[-1] == pytest.approx(0.0234375)
    # eq. 17: l_1 = 0.75 * 3 / r_nom = 144 px (the paper's figure prints 115)
    assert 0.75 * 3.0 / FC6310R.r_nom_deg == pytest.approx(144, abs=0.5)


def test_distortion_matches_opencv_project_points():
    rng = np.random.default_rng(1)
    x = rng.uniform(-0.7, 0.7, 500)
    y = rng.uniform(-0.45, 0.45, 500)
    obj = np.column_stack([x, y, np.ones_like(x)])
    ref, _ = cv2.projectPoints(obj, np.zeros(3), np.zeros(3), FC6310R.matrix, FC6310R.dist_coeffs)
    u, v = FC6310R.pixel_from_normalized(x, y, distort=True)
    assert np.allclose(np.column_stack([u, v]), ref.reshape(-1, 2), atol=1e-6)


def test_undistort_inverts_distort():
    rng = np.random.default_rng(2)
    x = rng.uniform(-0.7, 0.7, 200)
    y = rng.uniform(-0.45, 0.45, 200)
    u, v = FC6310R.pixel_from_normalized(x, y)
    xb, yb = FC6310R.normalized_from_pixel(u, v)
    assert np.allclose(xb, x, atol=1e-7) and np.allclose(yb, y, atol=1e-7)


def test_fov_culling_prevents_fold_back():
    # far outside the field of view the Brown polynomial folds back into the image
    far = np.array([1.8])
    u, _ = FC6310R.pixel_from_normalized(far, np.array([0.0]))
    assert 0 <= u[0] < FC6310R.width_px  # the fold-back the culling exists for
    xmin, xmax, ymin, ymax = FC6310R.fov_bounds()
    assert xmax < 1.8 and xmin > -1.8
    pts = np.array([[1.8 * 100, 0.0, -100.0]])  # ENU point seen at x = 1.8 at nadir
    u, v = FC6310R.project(pts, np.array([[[1, 0, 0], [0, 1, 0], [0, 0, -1.0]]]))
    assert not FC6310R.in_frame(u[0], v[0])[0]


def test_camera_file(tmp_path):
    p = tmp_path / "cam.json"
    p.write_text(json.dumps({"fx": 1000, "fy": 1001, "cx": 1, "cy": -1, "k1": 0.1, "width": 800, "height": 600}))
    d = read_camera_file(p)
    assert d["fx_px"] == 1000 and d["k1"] == 0.1 and d["width_px"] == 800
    cam = FrameCamera(**d)
    assert cam.principal_point_px == (401.0, 299.0)
    t = tmp_path / "cam.txt"
    t.write_text(FC6310R_DEWARP)
    assert read_camera_file(t)["fy_px"] == 3663.45
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(CameraError, match="bad.json"):
        read_camera_file(bad)
    with pytest.raises(CameraError):
        read_camera_file(tmp_path / "missing.json")
    with pytest.raises(CameraError):
        FrameCamera(10, 10, -1.0, 1.0)
