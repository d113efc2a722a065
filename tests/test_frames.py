import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pyproj import Transformer

from shoreviz.geo.frames import (
    LocalFrame,
    angles_from_camera_rotation,
    ats_from_camera,
    ats_jacobian,
    camera_from_enu,
    camera_from_enu_batch,
    dji_from_paper,
    ecef_from_geodetic,
    enu_from_ecef_rotation,
    geocentric_latitude_deg,
    geodetic_from_ecef,
    nadir_from_enu,
    paper_from_dji,
    reference_pitch_roll_deg,
)

lat_s = st.floats(-89.0, 89.0)
lon_s = st.floats(-180.0, 180.0)
h_s = st.floats(-100.0, 5000.0)


@settings(max_examples=200, deadline=None)
@given(lat_s, lon_s, h_s)
def test_ecef_matches_pyproj(lat, lon, h):
    t = Transformer.from_crs("EPSG:4979", "EPSG:4978", always_xy=True)
    ref = np.array(t.transform(lon, lat, h))
    assert np.allclose(ecef_from_geodetic(lat, lon, h), ref, atol=1e-6)


@settings(max_examples=200, deadline=None)
@given(st.floats(-90.0, 90.0), lon_s, h_s)
def test_geodetic_from_ecef_matches_pyproj(lat, lon, h):
    """The closed form (Bowring, as PROJ's cart) gives pyproj's answer, poles included."""
    xyz = ecef_from_geodetic(lat, lon, h)
    t = Transformer.from_crs("EPSG:4978", "EPSG:4979", always_xy=True)
    ref_lon, ref_lat, ref_h = t.transform(*xyz)
    got_lat, got_lon, got_h = geodetic_from_ecef(xyz, closed_form=True)
    assert abs(got_lat - ref_lat) < 1e-12 and abs(got_h - ref_h) < 1e-6
    assert abs((got_lon - ref_lon + 180.0) % 360.0 - 180.0) < 1e-12 or abs(abs(lat) - 90.0) < 1e-9
    assert abs(got_lat - lat) < 1e-9 and abs(got_h - h) < 1e-6


def test_eq11_sign_matters():
    # the paper's printed (1 + e^2) would put Gdynia ~ 85 km off along z
    z = ecef_from_geodetic(54.5, 18.5, 0.0)[2]
    t = Transformer.from_crs("EPSG:4979", "EPSG:4978", always_xy=True)
    assert abs(z - t.transform(18.5, 54.5, 0.0)[2]) < 1e-6


def test_enu_matches_pyproj_topocentric():
    lat0, lon0, h0 = 54.5336, 18.5468, 129.27
    pipe = (f"+proj=pipeline +step +proj=cart +ellps=WGS84 +step +proj=topocentric +ellps=WGS84 "
            f"+lat_0={lat0} +lon_0={lon0} +h_0={h0}")
    t = Transformer.from_pipeline(pipe)
    rng = np.random.default_rng(0)
    lat = lat0 + rng.uniform(-0.01, 0.01, 50)
    lon = lon0 + rng.uniform(-0.01, 0.01, 50)
    h = rng.uniform(0, 50, 50)
    ref = np.column_stack(t.transform(lon, lat, h))
    got = LocalFrame(lat0, lon0, h0).enu_from_geodetic(lat, lon, h)
    assert np.allclose(got, ref, atol=1e-6)


def test_enu_round_trip():
    f = LocalFrame(38.97, -76.48, 80.0)
    enu = np.array([[10.0, -20.0, -100.0], [150.0, 80.0, -95.0]])
    lat, lon, h = f.geodetic_from_enu(enu)
    assert np.allclose(f.enu_from_geodetic(lat, lon, h), enu, atol=1e-6)


def test_geocentric_frame_tilt():
    # geodetic - geocentric latitude ~ 0.18 deg at 54.5 N (docs/background/design-notes.md section 1)
    d = 54.5 - geocentric_latitude_deg(54.5, 0.0)
    assert 0.17 < d < 0.20
    a = enu_from_ecef_rotation(54.5, 18.5, frame="geodetic")[2]
    b = enu_from_ecef_rotation(54.5, 18.5, frame="geocentric")[2]
    assert np.degrees(np.arccos(a @ b)) == pytest.approx(d, abs=1e-9)
    with pytest.raises(ValueError):
        enu_from_ecef_rotation(0, 0, frame="nope")


@settings(max_examples=200, deadline=None)
@given(st.floats(-180, 180), st.floats(-80, 80), st.floats(-80, 80))
def test_camera_rotation_orthonormal_and_eq7(yaw, pitch, roll):
    r = camera_from_enu(yaw, pitch, roll)
    assert np.allclose(r @ r.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(-1.0)  # left-handed: image y points up
    p, t = np.radians(yaw), np.radians(pitch)
    # eq. 7 survived intact in the seed: e2c = (sin psi cos theta, cos psi cos theta, sin theta)
    assert np.allclose(r[1], [np.sin(p) * np.cos(t), np.cos(p) * np.cos(t), np.sin(t)])
    assert np.allclose(angles_from_camera_rotation(r), (((yaw + 180) % 360) - 180, pitch, roll), atol=1e-9) or \
        abs(abs(yaw) - 180) < 1e-9


def test_camera_rotation_meanings():
    r = camera_from_enu(0, 0, 0)
    assert np.allclose(r, [[1, 0, 0], [0, 1, 0], [0, 0, -1]])  # nadir, image up = North
    r = camera_from_enu(90, 0, 0)
    assert np.allclose(r[1], [1, 0, 0])  # yaw 90: image up = East
    r = camera_from_enu(0, 10, 0)
    assert r[2][1] > 0  # pitch > 0 tilts the optical axis towards image-up (North)
    r = camera_from_enu(0, 0, 10)
    assert r[2][0] < 0  # roll > 0 (right side down): the axis swings left (West)
    assert r[0][2] < 0  # ... and image-right points down
    batch = camera_from_enu_batch(np.radians([10, 20]), np.radians([1, 2]), np.radians([3, 4]))
    assert np.allclose(batch[1], camera_from_enu(20, 2, 4))


def test_dji_conversion_and_flip():
    assert paper_from_dji(44.2, -89.9, 0.0) == pytest.approx((44.2, 0.1, 0.0, False))
    assert dji_from_paper(44.2, 0.1, 0.0) == pytest.approx((44.2, -89.9, 0.0))
    # camera tilted 5 deg past nadir, reported as roll 180 with the yaw turned half round
    y, p, r, flipped = paper_from_dji(30.0 + 180.0, -90.0 + 5.0, 180.0)
    assert flipped
    assert (y, p, r) == pytest.approx((30.0, -5.0, 0.0))


@settings(max_examples=100, deadline=None)
@given(st.floats(-180, 180), st.floats(-20, 20), st.floats(-20, 20))
def test_reference_angles_round_trip(yaw, pitch, roll):
    # photopoint on the optical axis, 100 m below, expressed in the nadir frame
    axis = camera_from_enu(yaw, pitch, roll)[2]
    p_enu = axis * (100.0 / -axis[2])
    p_nadir = nadir_from_enu(yaw) @ p_enu
    theta, phi = reference_pitch_roll_deg(p_nadir)
    assert theta == pytest.approx(pitch, abs=1e-9)
    assert phi == pytest.approx(roll, abs=1e-9)
    # the paper's literal eq. 22 is exact only at pitch 0
    theta0, phi0 = reference_pitch_roll_deg(nadir_from_enu(yaw) @ (camera_from_enu(yaw, 0, roll)[2]), literal=True)
    assert phi0 == pytest.approx(roll, abs=1e-9)


def test_ats_jacobian_predicts_a_small_move_and_reads_the_oblique_yaw_roll_as_swing():
    a = np.array([9.0374, 76.5938, 1.7064])  # a Narrabeen frame's truth (76.6 deg from the nadir)
    j = ats_jacobian(*a)
    d = np.array([0.05, -0.03, 0.04])
    moved = np.subtract(ats_from_camera(camera_from_enu(*(a + d))), ats_from_camera(camera_from_enu(*a)))
    assert np.allclose(j @ d, moved, atol=2e-4)
    # the data README's example: 0.9 deg in both yaw and roll is a 0.2 deg swing about the optical axis
    az, tilt, swing = j @ np.array([0.9, 0.0, 0.9])
    assert abs(az) < 0.05 and abs(tilt) < 0.02 and 0.15 < abs(swing) < 0.25
    # at the nadir the paper's angles are azimuth-free: tilt and swing follow pitch and roll one to one
    jn = ats_jacobian(30.0, 5.0, 0.0)
    assert abs(abs(jn[1, 1]) - 1.0) < 1e-3
