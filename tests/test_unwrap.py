"""The unwrapped view of a mirror panorama (shoreviz.cameras.mirror.Unwrap)."""

import math

import cv2
import numpy as np
import pytest

from shoreviz.cameras.mirror import MirrorCamera, Unwrap, UnwrapParams

CAMERAS = {
    "demo": MirrorCamera(0.0281, 0.0234, 2252.0, 1600, 1600, inner_px=70.0),
    "below-mirrored": MirrorCamera(0.03, 0.025, 1800.0, 1400, 1400, cx_px=4.0, cy_px=-3.0, camera_below=True,
                                   mirror_image=True, inner_px=50.0),
}


@pytest.fixture(params=sorted(CAMERAS))
def unwrap(request) -> Unwrap:
    return Unwrap(CAMERAS[request.param], UnwrapParams(-8.0, 3.0))


def test_full_resolution_at_the_horizon(unwrap):
    cam = unwrap.camera
    assert unwrap.width_px == math.ceil(2 * math.pi * cam.horizon_radius_px)
    assert unwrap.deg_per_row == pytest.approx(cam.r_nom_deg)
    assert unwrap.height_px == math.floor(11.0 / cam.r_nom_deg) + 1


def test_bearing_and_elevation_of_a_pixel(unwrap):
    cam = unwrap.camera
    bearing = np.array([0.0, 37.0, 90.0, 181.5, 300.0])
    elev = np.array([0.0, -2.0, 1.0, -6.5, 2.5])
    b, e = np.radians(bearing), np.radians(elev)
    d = np.column_stack([np.cos(e) * np.sin(b), np.cos(e) * np.cos(b), np.sin(e)])  # starboard, bow, up
    u, v = cam.project(d, np.eye(3)[None])
    col, row = unwrap.from_pixels(u[0], v[0])
    np.testing.assert_allclose(col * unwrap.deg_per_col, bearing, atol=1e-3)
    np.testing.assert_allclose(3.0 - row * unwrap.deg_per_row, elev, atol=1e-3)
    # dead ahead is straight above the image centre in the head-up image: column 0
    assert abs(col[0]) < 1e-3 or abs(col[0] - unwrap.width_px) < 1e-3


def test_the_horizon_circle_is_one_row_of_the_strip(unwrap):
    cam = unwrap.camera
    raw = np.zeros((cam.height_px, cam.width_px), np.uint8)
    u0, v0 = cam.centre_px
    t = np.linspace(0, 2 * np.pi, 20000)
    r = cam.horizon_radius_px
    raw[np.round(v0 + r * np.sin(t)).astype(int), np.round(u0 + r * np.cos(t)).astype(int)] = 255
    strip = unwrap.image(raw)
    assert strip.shape == (unwrap.height_px, unwrap.width_px)
    rows = np.argmax(strip, axis=0)
    want = 3.0 / unwrap.deg_per_row  # elevation 0
    assert np.median(np.abs(rows - want)) <= 1.0
    assert (strip.max(axis=0) > 0).mean() > 0.99  # all the way round


def test_off_the_ring_is_black_and_nan(unwrap):
    cam = unwrap.camera
    raw = np.full((cam.height_px, cam.width_px, 3), 200, np.uint8)
    strip = Unwrap(cam, UnwrapParams(-89.0, 89.0)).image(raw)
    assert (strip[0] == 0).all() or (strip[-1] == 0).all()  # the zenith/nadir disc is not imaged
    u0, v0 = cam.centre_px
    col, row = unwrap.from_pixels(np.array([u0, u0 + cam.usable_rim_px + 5]), np.array([v0, v0]))
    assert np.isnan(col).all() and np.isnan(row).all()
    with pytest.raises(ValueError):
        unwrap.image(np.zeros((10, 10), np.uint8))


def test_strips_break_at_the_seam(unwrap):
    cam = unwrap.camera
    bearing = np.radians(np.linspace(350.0, 370.0, 201))  # across bearing 0
    d = np.column_stack([np.sin(bearing), np.cos(bearing), np.full(len(bearing), -0.02)])
    u, v = cam.project(d, np.eye(3)[None])
    parts = unwrap.strips(u[0], v[0])
    assert len(parts) == 2
    for p in parts:
        assert np.all(np.abs(np.diff(p[:, 0])) < 5)


def test_remap_uses_the_camera_model(unwrap):
    """A raw image whose pixel values encode their radius: the strip's rows hold constant radius."""
    cam = unwrap.camera
    u0, v0 = cam.centre_px
    vv, uu = np.mgrid[0:cam.height_px, 0:cam.width_px]
    raw = np.hypot(uu - u0, vv - v0).astype(np.float32)
    strip = cv2.remap(raw, *unwrap.maps(), cv2.INTER_LINEAR)
    want = cam.radius_px(3.0 - np.arange(unwrap.height_px) * unwrap.deg_per_row)
    ok = np.isfinite(want) & (want < cam.usable_rim_px - 1)
    np.testing.assert_allclose(np.median(strip[ok], axis=1), want[ok], atol=0.05)


def test_the_strip_view_opens_where_the_chart_line_is():
    from shoreviz.recording.ship import strip_window

    uw = Unwrap(CAMERAS["demo"])
    n = round(90.0 / uw.deg_per_col)
    c0, c1, rows = strip_window(uw, np.r_[np.arange(2000, 2300), [10.0, np.nan]])
    assert c1 - c0 == n and rows == uw.height_px
    assert c0 <= 2000 and 2299 <= c1
    c0, c1, _ = strip_window(uw, np.arange(uw.width_px - 50, uw.width_px, dtype=float))  # at bearing 360
    assert c1 == uw.width_px and c0 == uw.width_px - n
    assert strip_window(uw, np.array([np.nan])) == (0.0, float(n), float(uw.height_px))
