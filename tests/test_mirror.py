"""The mirror camera: eq. 21 against a ray trace of a physical hyperbolic mirror, the
inverse, head-up orientation and the IMU tilt convention."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shoreviz.cameras.base import CameraModel, PoseModel
from shoreviz.cameras.mirror import MirrorCamera, mirror_constants, rim_radius_px
from shoreviz.ship.state import ShipPose, observer_from_enu

A, B, F = 0.0281, 0.0234, 2252.0  # docs/background/design-notes.md section 7's example mirror
CAM = MirrorCamera(A, B, F, 1600, 1600, cx_px=3.5, cy_px=-2.25)


def _trace(cam: MirrorCamera, u, v, below: bool):
    """Ray-trace a pixel through the physical set-up: returns (mirror point M, outgoing unit ray r),
    with F1 at the origin. Uses only the hyperboloid, the pinhole and the law of reflection."""
    a, b = cam.mirror_a_m, cam.mirror_b_m
    c = math.hypot(a, b)
    u0, v0 = cam.centre_px
    if not below:
        # pinhole at (0, 0, 2c) looking down; image right = +x, image up = +y
        centre = np.array([0.0, 0.0, 2 * c])
        d = np.array([(u - u0) / cam.focal_px, -(v - v0) / cam.focal_px, -1.0])
        z_centre = c  # hyperboloid centre (seed eq. 14)
    else:
        # pinhole at (0, 0, -2c) looking up; its raw image (right = +x, down = +y) turned by 180 deg
        ur, vr = 2 * u0 - u, 2 * v0 - v
        centre = np.array([0.0, 0.0, -2 * c])
        d = np.array([(ur - u0) / cam.focal_px, (vr - v0) / cam.focal_px, 1.0])
        z_centre = -c
    d = d / np.linalg.norm(d)
    # (Z)^2/a^2 - (X^2 + Y^2)/b^2 = 1 with Z = z - z_centre along centre + t d
    z0 = centre[2] - z_centre
    qa = d[2] ** 2 / a**2 - (d[0] ** 2 + d[1] ** 2) / b**2
    qb = 2 * z0 * d[2] / a**2
    qc = z0**2 / a**2 - 1.0
    roots = np.roots([qa, qb, qc])
    roots = np.sort(roots[np.isreal(roots)].real)
    sheet = -1.0 if not below else 1.0  # the sheet around F1: lower (Z < 0) or upper (Z > 0)
    t = next(t for t in roots if t > 0 and sheet * (z0 + t * d[2]) > 0)
    m = centre + t * d
    n = np.array([-2 * m[0] / b**2, -2 * m[1] / b**2, 2 * (m[2] - z_centre) / a**2])
    n /= np.linalg.norm(n)
    r = d - 2 * np.dot(d, n) * n
    return m, r


@pytest.mark.parametrize("below", [False, True])
def test_ray_trace_agrees_with_eq21(below):
    cam = MirrorCamera(A, B, F, 1600, 1600, cx_px=3.5, cy_px=-2.25, camera_below=below, mirror_image=below)
    rng = np.random.default_rng(1)
    u0, v0 = cam.centre_px
    worst_px, worst_focus = 0.0, 0.0
    for _ in range(200):
        rad = rng.uniform(5.0, 790.0)
        az = rng.uniform(0, 2 * np.pi)
        u, v = u0 + rad * np.cos(az), v0 + rad * np.sin(az)
        m, r = _trace(cam, u, v, below)
        # the reflected ray's line passes through F1 (the origin): r parallel to M, pointing away
        worst_focus = max(worst_focus, np.linalg.norm(np.cross(r, m / np.linalg.norm(m))))
        assert np.dot(r, m) > 0
        world = m + 50.0 * r  # a world point on that ray, 50 m out, relative to F1
        pu, pv = cam.pixels_from_camera(world, cull=False)
        worst_px = max(worst_px, abs(float(pu) - u), abs(float(pv) - v))
    assert worst_focus < 1e-9
    assert worst_px < 1e-6


def test_orientation_differs_without_flags():
    """The camera-below trace does *not* match the plain model: the flags matter."""
    cam = MirrorCamera(A, B, F, 1600, 1600, camera_below=True, mirror_image=True)
    plain = MirrorCamera(A, B, F, 1600, 1600)
    u0, v0 = cam.centre_px
    m, r = _trace(cam, u0 + 300.0, v0 - 500.0, below=True)
    pu, pv = plain.pixels_from_camera(m + 50 * r, cull=False)
    assert abs(float(pu) - (u0 + 300.0)) + abs(float(pv) - (v0 - 500.0)) > 10.0


def test_constants():
    xi, gamma = mirror_constants(A, B, F)
    c = math.hypot(A, B)
    assert xi == pytest.approx(0.966, abs=1e-3)
    assert gamma == pytest.approx(580.0, abs=1.0)
    assert xi**2 + (B * B / (A * A + c * c)) ** 2 == pytest.approx(1.0, abs=1e-12)
    assert CAM.horizon_radius_px == pytest.approx(gamma / xi)
    # docs/background/design-notes.md section 7: ~10.9 px per degree radially at the horizon
    assert 1.0 / CAM.r_nom_deg == pytest.approx(10.85, abs=0.05)
    # the rim radius of a physical rim agrees with eq. 21 at the rim's direction
    rim = rim_radius_px(A, B, F, 0.028)
    zr = c - A * math.sqrt(1 + (0.028 / B) ** 2)
    pu, _pv = CAM.pixels_from_camera(np.array([0.028, 0.0, zr]), cull=False)
    assert float(pu) - CAM.centre_px[0] == pytest.approx(rim, abs=1e-6)


def test_protocols():
    assert isinstance(CAM, CameraModel)
    assert isinstance(ShipPose(), PoseModel)
    assert isinstance(ShipPose(solve_position=True), PoseModel)


@settings(max_examples=200, deadline=None)
@given(az=st.floats(0, 2 * np.pi), el=st.floats(-50, 85), dist=st.floats(0.5, 1e5))
def test_round_trip(az, el, dist):
    e = math.radians(el)
    p = dist * np.array([math.cos(e) * math.sin(az), math.cos(e) * math.cos(az), math.sin(e)])
    u, v = CAM.pixels_from_camera(p, cull=False)
    assert np.isfinite(u) and np.isfinite(v)
    s = CAM.ray(u, v)
    np.testing.assert_allclose(s, p / np.linalg.norm(p), atol=1e-9)
    # and pixels -> ray -> pixels
    u2, v2 = CAM.pixels_from_camera(s, cull=False)
    assert abs(float(u2 - u)) < 1e-6 and abs(float(v2 - v)) < 1e-6


def test_validity_and_rim():
    xi = CAM.xi
    # a direction just beyond z + xi|P| = 0 is not imaged
    e = -math.asin(xi) - 1e-3
    u, v = CAM.pixels_from_camera(np.array([math.cos(e), 0.0, math.sin(e)]), cull=False)
    assert np.isnan(u) and np.isnan(v)
    # beyond the rim: NaN with culling; the rim is the inscribed circle by default
    assert CAM.usable_rim_px == pytest.approx(800 - 1 - 3.5)
    far = np.array([math.cos(math.radians(-30)), 0.0, math.sin(math.radians(-30))])
    assert np.isfinite(CAM.pixels_from_camera(far, cull=False)[0])
    assert np.isnan(CAM.pixels_from_camera(far)[0])
    u0, v0 = CAM.centre_px
    ring = MirrorCamera(A, B, F, 1600, 1600, rim_px=700, inner_px=100)
    assert ring.in_frame(np.array([u0 + 650.0, u0 + 750.0, u0 + 50.0, np.nan]), np.full(4, v0)).tolist() == [
        True, False, False, False]


@pytest.mark.parametrize("heading", [0.0, 90.0, 225.0])
def test_head_up(heading):
    pose = ShipPose()
    rot, centres = pose.poses(np.array([[heading]]))
    assert centres is None
    h = math.radians(heading)
    ahead = 2000 * np.array([[math.sin(h), math.cos(h), -0.01]])
    star = 2000 * np.array([[math.sin(h + math.pi / 2), math.cos(h + math.pi / 2), -0.01]])
    u0, v0 = CAM.centre_px
    ua, va = CAM.project(ahead, rot)
    us, vs = CAM.project(star, rot)
    assert abs(ua[0, 0] - u0) < 1e-2 and va[0, 0] < v0 - 500  # dead ahead: straight up
    assert us[0, 0] > u0 + 500 and abs(vs[0, 0] - v0) < 1e-2  # starboard: right
    # the horizon circle: a point at elevation 0 lies at gamma / xi
    assert math.hypot(ua[0, 0] - u0, va[0, 0] - v0) > CAM.horizon_radius_px  # below the horizon: outside
    flipped = MirrorCamera(A, B, F, 1600, 1600, cx_px=3.5, cy_px=-2.25, mirror_image=True)
    uf, vf = flipped.project(star, rot)
    assert uf[0, 0] == pytest.approx(2 * u0 - us[0, 0], abs=1e-3) and vf[0, 0] == pytest.approx(vs[0, 0], abs=1e-3)


def test_imu_tilt_convention():
    r = observer_from_enu([30.0], pitch_deg=5.0, roll_deg=3.0)[0]
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)
    star, bow, _up = r
    assert bow[2] == pytest.approx(math.sin(math.radians(5.0)))  # pitch > 0: bow up
    assert star[2] < 0  # roll > 0: starboard down
    assert star[2] == pytest.approx(-math.sin(math.radians(3.0)) * math.cos(math.radians(5.0)))
    # a pitched-up bow sees the horizon ahead lower in the image: a level point ahead moves outwards
    level = observer_from_enu([30.0])[0]
    h = math.radians(30.0)
    ahead = np.array([[1000 * math.sin(h), 1000 * math.cos(h), 0.0]])
    _u0, v0 = CAM.centre_px
    _, v_level = CAM.project(ahead, level[None])
    _, v_pitch = CAM.project(ahead, r[None])
    assert v0 - v_pitch[0, 0] > v0 - v_level[0, 0]


def test_position_offsets():
    pose = ShipPose(solve_position=True)
    assert pose.names == ("heading", "east", "north") and pose.units == ("deg", "m", "m")
    rot, centres = pose.poses(np.array([[0.0, 10.0, -20.0]]))
    np.testing.assert_allclose(centres, [[10.0, -20.0, 0.0]])
    # a point at the camera's offset position, dead ahead: same pixel as without the offset
    u1, v1 = CAM.project(np.array([[10.0, 980.0, -15.0]]), rot, centres)
    u2, v2 = CAM.project(np.array([[0.0, 1000.0, -15.0]]), rot)
    assert abs(u1[0, 0] - u2[0, 0]) < 1e-3 and abs(v1[0, 0] - v2[0, 0]) < 1e-3
