"""The contract every CameraModel and every PoseModel keeps (OpenSfM's camera-fixture style).

Each camera in ``CAMERAS`` and each pose model in ``POSES`` is checked by the same tests:

* pixel -> ray -> pixel returns the pixel (to 1e-3 px) all over the usable image;
* ``in_frame`` is True on its border and False just beyond it, for margins 0 and 2 px, and
  False at NaN;
* the matcher's Jacobian (:func:`shoreviz.cameras.pose.normal_jacobian`) agrees with an
  independent finite difference (Richardson-extrapolated central differences of the
  pixels) and predicts the pixels of a small pose change to first order;
* a pose model's rotations are orthonormal and its names, units and scales agree.

Adding a camera or a pose model is one line in ``CAMERAS`` or ``POSES``: a pose model is
tested with every camera (the test points are made by ray-casting the camera's own pixels
out to the pose's local frame, so any pairing images them).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pytest

from shoreviz.cameras.base import CameraModel, PoseModel
from shoreviz.cameras.frame import FC6310R, FrameCamera
from shoreviz.cameras.mirror import MirrorCamera
from shoreviz.cameras.pose import AttitudePose, normal_jacobian, pixels
from shoreviz.ship.state import ShipPose


@dataclass(frozen=True)
class Border:
    """Pixels on a camera's usable border (in_frame True at margin m) and ``eps`` beyond it."""

    inside: tuple[np.ndarray, np.ndarray]
    outside: tuple[np.ndarray, np.ndarray]


def _rectangle_border(w: int, h: int, m: float, eps: float = 1e-3) -> Border:
    t = np.linspace(0.0, 1.0, 33)
    xs, ys = -m + t * (w - 1 + 2 * m), -m + t * (h - 1 + 2 * m)
    lo_x, hi_x, lo_y, hi_y = -m, w - 1 + m, -m, h - 1 + m
    inside = (np.concatenate([xs, xs, np.full_like(ys, lo_x), np.full_like(ys, hi_x)]),
              np.concatenate([np.full_like(xs, lo_y), np.full_like(xs, hi_y), ys, ys]))
    outside = (np.concatenate([xs, xs, np.full_like(ys, lo_x - eps), np.full_like(ys, hi_x + eps)]),
               np.concatenate([np.full_like(xs, lo_y - eps), np.full_like(xs, hi_y + eps), ys, ys]))
    return Border(inside, outside)


def frame_border(cam: FrameCamera, m: float) -> Border:
    """The photo's rectangle: pixel centres 0 ... W - 1 (+- m)."""
    return _rectangle_border(cam.width_px, cam.height_px, m)


def ring_border(cam: MirrorCamera, m: float, eps: float = 1e-3) -> Border:
    """The mirror's usable ring: the rim and the inner disc's circle (+- m)."""
    u0, v0 = cam.centre_px
    a = np.linspace(0.0, 2 * np.pi, 72, endpoint=False)
    rim, inner = cam.usable_rim_px + m, cam.inner_px - m
    r_in = np.concatenate([np.full_like(a, rim - eps), np.full_like(a, inner + eps)])
    r_out = np.concatenate([np.full_like(a, rim + eps), np.full_like(a, inner - eps)])
    aa = np.concatenate([a, a])
    return Border((u0 + r_in * np.cos(aa), v0 + r_in * np.sin(aa)),
                  (u0 + r_out * np.cos(aa), v0 + r_out * np.sin(aa)))


@dataclass(frozen=True)
class CameraCase:
    """A camera under test and how to find its usable border."""

    camera: CameraModel
    border: Callable[[float], Border]


def _frame(cam: FrameCamera) -> CameraCase:
    return CameraCase(cam, lambda m: frame_border(cam, m))


def _mirror(cam: MirrorCamera) -> CameraCase:
    return CameraCase(cam, lambda m: ring_border(cam, m))


PINHOLE = FrameCamera(1200, 800, 1000.0, 1010.0, cx_px=3.5, cy_px=-2.0)
# barrel distortion moving the corners ~500 px; its radial polynomial stays monotonic beyond them
STRONG = FrameCamera(1600, 1200, 1000.0, 1004.0, cx_px=-4.0, cy_px=6.0,
                     k1=-0.30, k2=0.09, p1=0.002, p2=-0.0015, k3=-0.01)

CAMERAS: dict[str, Callable[[], CameraCase]] = {
    "frame-pinhole": lambda: _frame(PINHOLE),
    "frame-fc6310r": lambda: _frame(FC6310R),
    "frame-strong-distortion": lambda: _frame(STRONG),
    "frame-undistorted-jpeg": lambda: _frame(FC6310R.undistorted()),
    "mirror": lambda: _mirror(MirrorCamera(0.0281, 0.0234, 2252.0, 1600, 1600, inner_px=70.0)),
    "mirror-offset-rim": lambda: _mirror(MirrorCamera(0.0281, 0.0234, 2252.0, 1640, 1600, cx_px=7.0,
                                                      cy_px=-5.0, rim_px=760.0, inner_px=90.0)),
    "mirror-below-mirrored": lambda: _mirror(MirrorCamera(0.03, 0.025, 1800.0, 1400, 1400, camera_below=True,
                                                          mirror_image=True, inner_px=50.0)),
}

POSES: dict[str, tuple[Callable[[], PoseModel], tuple[float, ...]]] = {
    # name: (the pose model, the parameters at which it is tested)
    "attitude": (AttitudePose, (37.0, 4.0, -3.0)),
    "ship-heading": (lambda: ShipPose(pitch_deg=1.5, roll_deg=-2.0), (123.0,)),
    "ship-heading-position": (lambda: ShipPose(solve_position=True, roll_deg=1.0), (-40.0, 12.0, -7.0)),
}


@pytest.fixture(params=sorted(CAMERAS), ids=str)
def case(request) -> CameraCase:
    return CAMERAS[request.param]()


@pytest.fixture(params=sorted(POSES), ids=str)
def pose_case(request) -> tuple[PoseModel, np.ndarray]:
    make, params = POSES[request.param]
    return make(), np.asarray(params, dtype=float)


def usable_pixels(cam: CameraModel, n: int = 41, margin_px: float = -1.0) -> tuple[np.ndarray, np.ndarray]:
    """A grid of pixels over the whole image that in_frame keeps (border included, less 1 px)."""
    u, v = np.meshgrid(np.linspace(0.0, cam.width_px - 1, n), np.linspace(0.0, cam.height_px - 1, n))
    u, v = u.ravel(), v.ravel()
    keep = cam.in_frame(u, v, margin_px)
    return u[keep], v[keep]


# ----------------------------------------------------------------------------- cameras
def test_implements_the_protocol(case):
    assert isinstance(case.camera, CameraModel)
    assert case.camera.r_nom_deg > 0


def test_pixel_ray_pixel_round_trip(case):
    cam = case.camera
    u, v = usable_pixels(cam)
    assert len(u) > 100
    d = cam.ray(u, v)
    assert d.shape == (len(u), 3)
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0, atol=1e-9)
    for dist in (1.0, 2500.0):  # the ray's points at any distance image to the same pixel
        pu, pv = cam.project(dist * d, np.eye(3)[None])
        assert pu.shape == (1, len(u))
        np.testing.assert_allclose(pu[0], u, atol=1e-3 + 1e-6 * cam.width_px)
        np.testing.assert_allclose(pv[0], v, atol=1e-3 + 1e-6 * cam.height_px)


def test_project_culls_what_it_cannot_image(case):
    cam = case.camera
    u, v = usable_pixels(cam, n=9)
    d = cam.ray(u, v)
    pu, pv = cam.project(-d, np.eye(3)[None])  # the opposite directions
    # behind a frame camera (NaN); a mirror images the antipode elsewhere or not at all
    back = np.isnan(pu[0]) | ~cam.in_frame(pu[0], pv[0]) | (np.hypot(pu[0] - u, pv[0] - v) > 1.0)
    assert back.all()


@pytest.mark.parametrize("margin_px", [0.0, 2.0])
def test_in_frame_at_the_border(case, margin_px):
    cam = case.camera
    b = case.border(margin_px)
    assert cam.in_frame(*b.inside, margin_px).all()
    assert not cam.in_frame(*b.outside, margin_px).any()
    if margin_px:
        assert not cam.in_frame(*b.inside, 0.0).all()  # the margin widens the frame


def test_in_frame_of_nan_is_false(case):
    cam = case.camera
    u0, v0 = cam.width_px / 2.0, cam.height_px / 2.0
    assert not cam.in_frame(np.array([np.nan, u0, np.nan]), np.array([v0, np.nan, np.nan]), 5.0).any()


# ----------------------------------------------------------------------------- poses
def test_pose_model_shape(pose_case):
    pose, p0 = pose_case
    assert isinstance(pose, PoseModel)
    n = len(pose.names)
    assert n == len(p0) == len(pose.units) == len(pose.scale)
    assert set(pose.units) <= {"deg", "m"} and all(s > 0 for s in pose.scale)
    batch = np.stack([p0, p0 + 1.0])
    rot, centres = pose.poses(batch)
    assert rot.shape == (2, 3, 3)
    np.testing.assert_allclose(rot @ np.transpose(rot, (0, 2, 1)), np.broadcast_to(np.eye(3), (2, 3, 3)), atol=1e-12)
    assert centres is None or np.asarray(centres).shape == (2, 3)
    assert not np.allclose(rot[0], rot[1]) or (centres is not None and not np.allclose(centres[0], centres[1]))


def seen_points(cam: CameraModel, pose: PoseModel, p0: np.ndarray, dist_m: float = 800.0) -> np.ndarray:
    """Local points (N, 3) that ``cam`` sees at pose ``p0``: its pixels' rays cast ``dist_m`` out."""
    u, v = usable_pixels(cam, n=15, margin_px=-40.0)
    rot, centres = pose.poses(p0[None])
    local = (dist_m * cam.ray(u, v)) @ rot[0]  # camera_from_local is orthonormal: its inverse is its transpose
    if centres is not None:
        local = local + np.asarray(centres)[0]
    return local


def _pixels64(cam, pose, pts, p) -> np.ndarray:
    u, v = pixels(cam, pose, pts, np.asarray(p, dtype=float)[None])
    return np.stack([u[0], v[0]]).astype(float)


def test_jacobian_against_finite_differences(case, pose_case):
    cam = case.camera
    pose, p0 = pose_case
    pts = seen_points(cam, pose, p0)
    base = _pixels64(cam, pose, pts, p0)
    assert np.isfinite(base).all() and cam.in_frame(base[0], base[1]).all()
    rng = np.random.default_rng(7)
    phi = rng.uniform(0, 2 * np.pi, len(pts))
    nx, ny = np.cos(phi), np.sin(phi)
    jac = normal_jacobian(cam, pose, pts, p0, nx, ny)
    assert jac.shape == (len(pts), len(p0))

    def central(k: int, h: float) -> np.ndarray:
        dp = np.zeros_like(p0)
        dp[k] = h
        d = (_pixels64(cam, pose, pts, p0 + dp) - _pixels64(cam, pose, pts, p0 - dp)) / (2 * h)
        return nx * d[0] + ny * d[1]

    for k in range(len(p0)):
        h = 0.04 * pose.scale[k]
        ref = (4 * central(k, h / 2) - central(k, h)) / 3  # Richardson: O(h^4)
        size = np.abs(ref).max()
        assert size > 1e-3, f"parameter {pose.names[k]} moves no pixel"
        np.testing.assert_allclose(jac[:, k], ref, atol=0.01 * size + 0.02, err_msg=pose.names[k])


def test_jacobian_predicts_a_small_pose_change(case, pose_case):
    cam = case.camera
    pose, p0 = pose_case
    pts = seen_points(cam, pose, p0)
    base = _pixels64(cam, pose, pts, p0)
    dp = 0.05 * np.asarray(pose.scale) * np.array([1.0, -0.7, 0.4][: len(p0)])
    moved = _pixels64(cam, pose, pts, p0 + dp) - base
    ju = normal_jacobian(cam, pose, pts, p0, np.ones(len(pts)), np.zeros(len(pts)))
    jv = normal_jacobian(cam, pose, pts, p0, np.zeros(len(pts)), np.ones(len(pts)))
    pred = np.stack([ju @ dp, jv @ dp])
    size = np.abs(moved).max()
    assert size > 0.05
    # first order: the residual is second order in dp, far below the move itself
    assert np.abs(pred - moved).max() < 0.05 * size + 0.02, (np.abs(pred - moved).max(), size)


def test_strong_distortion_is_strong():
    """The strongly distorted case bends the image corner by tens of pixels (else it tests nothing)."""
    u0, v0 = STRONG.principal_point_px
    d = STRONG.ray(np.array([0.0]), np.array([0.0]))
    x, y = d[0, 0] / d[0, 2], -d[0, 1] / d[0, 2]
    pinhole = (u0 + STRONG.fx_px * x, v0 + STRONG.fy_px * y)
    assert math.hypot(pinhole[0] - 0.0, pinhole[1] - 0.0) > 100.0
