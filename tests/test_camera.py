import json

import cv2
import numpy as np
import pytest

from shoreviz.cameras import FC6310R, FC6310R_DEWARP, FrameCamera, parse_dewarp_data
from shoreviz.errors import CameraError
from shoreviz.sources.camera_files import read_camera_file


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
    from shoreviz.matcher.search import sigma_levels_deg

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


# --------------------------------------------------------------------------- properties (hypothesis)
from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


def _radial(r):
    c = FC6310R
    return r * (1.0 + c.k1 * r**2 + c.k2 * r**4 + c.k3 * r**6)


# The FC6310R's radial Brown function r_d = r (1 + k1 r^2 + k2 r^4 + k3 r^6) rises to 0.88958 at r = 1.275 and
# then falls: pixels whose distorted normalised radius is larger are the image of no direction at all, and
# near that maximum cv2.undistortPoints' fixed point converges too slowly for 1e-6 px. Those are only the
# far corners: the properties below hold on the image within this distorted radius (99.92% of its pixels).
RD_INVERTIBLE = 0.88


def _distorted_radius(u, v):
    c = FC6310R
    u0, v0 = c.principal_point_px
    return np.hypot((np.asarray(u) - u0) / c.fx_px, (np.asarray(v) - v0) / c.fy_px)


def test_fc6310r_corners_are_the_image_of_no_direction():
    """Why the round trips below leave out the far corners: the Brown polynomial cannot reach them."""
    rd_max = _radial(_R).max()
    assert 1.27 < R_MONOTONIC < 1.28
    assert 0.885 < rd_max < 0.8896
    corner = _distorted_radius(0.0, 0.0)
    assert corner > rd_max  # pixel (0, 0): no direction maps there
    w, h = FC6310R.width_px, FC6310R.height_px
    uu, vv = np.meshgrid(np.arange(0, w, 8.0), np.arange(0, h, 8.0))
    assert (_distorted_radius(uu, vv) > RD_INVERTIBLE).mean() < 1e-3


@st.composite
def _pixel_in_image(draw):
    w, h = FC6310R.width_px, FC6310R.height_px
    u = draw(st.floats(0.0, w - 1.0, allow_nan=False))
    v = draw(st.floats(0.0, h - 1.0, allow_nan=False))
    return u, v


@settings(max_examples=200, deadline=None)
@given(st.lists(_pixel_in_image(), min_size=1, max_size=50))
def test_pixel_normalized_pixel_round_trip(pixels):
    """pixel -> normalized_from_pixel -> pixel_from_normalized is the same pixel within 1e-6 px."""
    u, v = np.array(pixels).T
    keep = _distorted_radius(u, v) <= RD_INVERTIBLE
    u, v = u[keep], v[keep]
    x, y = FC6310R.normalized_from_pixel(u, v)
    u2, v2 = FC6310R.pixel_from_normalized(x, y)
    assert np.all(np.hypot(u2 - u, v2 - v) < 1e-6)


_FOV = FC6310R.fov_bounds(margin_px=0.0)
_R = np.linspace(0.0, 3.0, 300_001)
R_MONOTONIC = float(_R[np.argmax(_radial(_R))])  # 1.275: beyond it the Brown polynomial folds back


@st.composite
def _direction_in_view(draw):
    """A unit direction in the camera frame (x right, y down, z forward) whose pixel is on the image."""
    xmin, xmax, ymin, ymax = _FOV
    x = draw(st.floats(xmin, xmax, allow_nan=False))
    y = draw(st.floats(ymin, ymax, allow_nan=False))
    d = np.array([x, y, 1.0])
    return d / np.linalg.norm(d)


@settings(max_examples=200, deadline=None)
@given(st.lists(_direction_in_view(), min_size=1, max_size=50))
def test_direction_pixel_direction_round_trip(directions):
    """A direction in the field of view -> its pixel -> back is the same direction (to 1e-9 rad, about
    4e-6 px at the FC6310R's 3670 px focal length)."""
    d = np.array(directions)
    u, v = FC6310R.pixel_from_normalized(d[:, 0] / d[:, 2], d[:, 1] / d[:, 2])
    w, h = FC6310R.width_px, FC6310R.height_px
    on = (u >= 0) & (u <= w - 1) & (v >= 0) & (v <= h - 1) & (_distorted_radius(u, v) <= RD_INVERTIBLE)
    on &= np.hypot(d[:, 0], d[:, 1]) / d[:, 2] < R_MONOTONIC  # (the box's corners reach past the fold)
    d, u, v = d[on], u[on], v[on]
    x, y = FC6310R.normalized_from_pixel(u, v)
    back = np.stack([x, y, np.ones_like(x)], axis=-1)
    back /= np.linalg.norm(back, axis=-1, keepdims=True)
    angle = np.arccos(np.clip(np.sum(back * d, axis=-1), -1.0, 1.0))
    assert np.all(np.linalg.norm(back - d, axis=-1) < 1e-9), angle.max()


# ---------------------------------------------------- FrameCamera.project / ray (the CameraModel interface)
from shoreviz.cameras import ATTITUDE, CameraModel  # noqa: E402

PINHOLE = FC6310R.undistorted()


def _invertible(camera: FrameCamera, u, v):
    """Pixels on the image where the camera's model is invertible (see RD_INVERTIBLE)."""
    on = camera.in_frame(u, v)
    return on & (_distorted_radius(u, v) <= RD_INVERTIBLE) if camera.lens_distorts else on


_ANGLES = st.tuples(st.floats(-180, 180), st.floats(-90, 90), st.floats(-180, 180))
_CENTRE = st.tuples(*[st.floats(-500, 500)] * 3)


@st.composite
def _poses(draw, max_k=3):
    """K poses: rotations camera_from_local (the drone's yaw/pitch/roll) and camera centres (local m)."""
    angles = np.array(draw(st.lists(_ANGLES, min_size=1, max_size=max_k)))
    rotations, _ = ATTITUDE.poses(angles)
    centres = np.array(draw(st.lists(_CENTRE, min_size=len(angles), max_size=len(angles))))
    return rotations, centres


def test_frame_camera_is_a_camera_model():
    assert isinstance(FC6310R, CameraModel) and isinstance(PINHOLE, CameraModel)


@pytest.mark.parametrize("camera", [FC6310R, PINHOLE], ids=["brown", "pinhole"])
@settings(max_examples=60, deadline=None)
@given(directions=st.lists(_direction_in_view(), min_size=1, max_size=40), poses=_poses(),
       ranges=st.lists(st.floats(1.0, 3000.0), min_size=40, max_size=40))
def test_project_then_ray_gives_the_direction(camera, directions, poses, ranges):
    """Local points seen in given camera-frame directions under K poses: project -> ray returns each
    direction (1e-9), for every pose of the batch; the pixels are float64 for float64 points."""
    rotations, centres = poses
    d = np.array(directions)  # (N, 3), x right, y down, z forward (see _direction_in_view)
    d_cam = d * np.array([1.0, -1.0, 1.0])  # the camera frame of the interface: y image-up
    s = np.array(ranges[: len(d)])[:, None]
    pts = centres[0] + (s * d_cam) @ rotations[0]  # the points as pose 0 sees them: c + R^T (s d)
    u, v = camera.project(pts, rotations, centres)
    assert u.shape == v.shape == (len(rotations), len(d)) and u.dtype == np.float64
    for k in range(len(rotations)):  # every pose: the direction it sees each point in, computed plainly
        c = (pts - centres[k]) @ rotations[k].T
        with np.errstate(invalid="ignore"):  # a point at pose k's centre has no direction (and no pixel)
            want = c / np.linalg.norm(c, axis=1, keepdims=True)
        front = c[:, 2] > 1e-6
        assert np.all(np.isnan(u[k][~front]))  # behind the camera: no pixel
        keep = front & _invertible(camera, u[k], v[k])
        if k == 0:
            assert front.all()  # pose 0 sees every point in front of it, by construction
        if keep.any():
            back = camera.ray(u[k][keep], v[k][keep])
            assert np.all(np.linalg.norm(back - want[keep], axis=1) < 1e-9)


@pytest.mark.parametrize("camera", [FC6310R, PINHOLE], ids=["brown", "pinhole"])
@settings(max_examples=60, deadline=None)
@given(pixels=st.lists(_pixel_in_image(), min_size=1, max_size=40), poses=_poses(max_k=1),
       ranges=st.lists(st.floats(1.0, 3000.0), min_size=40, max_size=40))
def test_ray_then_project_gives_the_pixel(camera, pixels, poses, ranges):
    """A pixel -> its ray -> a local point on it (any pose, any range) -> project: the same pixel
    within 1e-6 px."""
    rotations, centres = poses
    u, v = np.array(pixels).T
    keep = _invertible(camera, u, v)
    u, v = u[keep], v[keep]
    d = camera.ray(u, v)
    assert d.shape == (len(u), 3) and np.allclose(np.linalg.norm(d, axis=1), 1.0)
    pts = centres[0] + (np.array(ranges[: len(u)])[:, None] * d) @ rotations[0]
    u2, v2 = camera.project(pts, rotations, centres)
    assert np.all(np.hypot(u2[0] - u, v2[0] - v) < 1e-6)


@settings(max_examples=40, deadline=None)
@given(directions=st.lists(_direction_in_view(), min_size=1, max_size=40), poses=_poses(),
       ranges=st.lists(st.floats(1.0, 3000.0), min_size=40, max_size=40))
def test_project_float32_agrees_with_float64(directions, poses, ranges):
    """The search's float32 arithmetic, for the drone's poses (the camera at the local origin):
    within 0.01 px of float64 on and near the photo."""
    rotations, _ = poses
    d = np.array(directions) * np.array([1.0, -1.0, 1.0])
    pts = (np.array(ranges[: len(d)])[:, None] * d) @ rotations[0]
    u64, v64 = FC6310R.project(pts, rotations)
    u32, v32 = FC6310R.project(pts.astype(np.float32), rotations)
    assert u32.dtype == np.float32
    near = FC6310R.in_frame(u64, v64, margin_px=100.0)
    assert np.array_equal(np.isnan(u32[near]), np.isnan(u64[near]))
    assert np.all(np.abs(u32[near] - u64[near]) < 0.01) and np.all(np.abs(v32[near] - v64[near]) < 0.01)


def test_project_culls_behind_and_beyond_the_monotonic_radius():
    """One culling policy: NaN behind the camera and beyond the radius where the Brown polynomial
    folds back (a point there would otherwise land inside the photo); in_frame is False at NaN."""
    r_mono = np.sqrt(FC6310R.monotonic_r2)
    assert abs(r_mono - R_MONOTONIC) < 1e-3
    eye = np.eye(3)[None]
    pts = np.array([[0.0, 0.0, 10.0], [0.0, 0.0, -10.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0],
                    [0.99 * r_mono, 0.0, 1.0], [1.01 * r_mono, 0.0, 1.0], [1.6, 0.0, 1.0]])
    u, v = FC6310R.project(pts, eye)
    assert np.isfinite(u[0, [0, 4]]).all() and np.isnan(u[0, [1, 2, 3, 5, 6]]).all()
    assert not FC6310R.in_frame(u[0], v[0])[[1, 2, 3, 5, 6]].any()
    # without the cull, the far point would fold back into the photo
    xd, _ = FC6310R.distort_normalized(np.array([1.6]), np.array([0.0]))
    u_fold = FC6310R.principal_point_px[0] + FC6310R.fx_px * xd[0]
    assert 0 <= u_fold <= FC6310R.width_px - 1
    # the pinhole camera has no fold: only the points behind are culled
    u, _ = PINHOLE.project(pts, eye)
    assert np.isnan(u[0, [1, 2, 3]]).all() and np.isfinite(u[0, [0, 4, 5, 6]]).all()
