"""Reference angles from photopoints (eq. 21-22): synthetic ground control points of known poses."""

import json
import subprocess
import sys

import cv2
import numpy as np
import pytest

from shoreviz.drone.reference import reference_angles, reference_for_photo, update_reference_csv
from shoreviz.errors import InputError
from shoreviz.geo.frames import LocalFrame, camera_from_enu, wrap_deg
from shoreviz.sources.references import read_references
from shoreviz.synthetic import insert_xmp


def _ground_point(frame: LocalFrame, direction, ground_h: float):
    """Where a ray from the camera meets the ellipsoidal height ``ground_h`` (lat, lon, h)."""
    d = np.asarray(direction, float)
    s = (ground_h - frame.h_m) / d[2]
    for _ in range(6):  # the height of a local point is not its z: iterate on the ellipsoid
        _, _, h = frame.geodetic_from_enu(s * d)
        s += (ground_h - float(h)) / d[2]
    lat, lon, h = frame.geodetic_from_enu(s * d)
    return float(lat), float(lon), float(h)


def _photopoints(camera, angles, ground_h):
    """The photopoints a surveyor would measure: the image centre and a point up the image's axis."""
    frame = LocalFrame(*camera)
    r = camera_from_enu(*angles)  # rows: image right, image up, optical axis (ENU)
    return _ground_point(frame, r[2], ground_h), _ground_point(frame, r[2] + 0.3 * r[1], ground_h)


def _poses(n, seed):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        camera = (rng.uniform(-60, 60), rng.uniform(-180, 180), rng.uniform(60, 200))
        angles = (rng.uniform(-180, 180), rng.uniform(-10, 10), rng.uniform(-10, 10))
        yield camera, angles, rng.uniform(-30, 45)


def _err(got, want):
    e = np.array(got[:3]) - np.array(want)
    e[0] = wrap_deg(e[0])
    return np.abs(e).max()


def test_known_angles_within_0001_deg():
    for camera, angles, ground_h in _poses(100, seed=21):
        center, axis = _photopoints(camera, angles, ground_h)
        assert _err(reference_angles(camera, center, yaw_ref_deg=angles[0]), angles) < 1e-3
        assert _err(reference_angles(camera, center, axis=axis), angles) < 1e-3


def test_literal_eq22_holds_at_zero_pitch_only():
    camera, ground_h = (54.5, 18.5, 131.44), 29.27
    center, _ = _photopoints(camera, (120.0, 0.0, 2.0), ground_h)
    assert _err(reference_angles(camera, center, yaw_ref_deg=120.0, literal=True), (120.0, 0.0, 2.0)) < 1e-3
    center, _ = _photopoints(camera, (120.0, 8.0, 6.0), ground_h)
    _, _, roll, _ = reference_angles(camera, center, yaw_ref_deg=120.0, literal=True)
    assert roll == pytest.approx(np.degrees(np.arctan(np.tan(np.radians(6.0)) / np.cos(np.radians(8.0)))), abs=1e-6)


def test_the_ground_azimuth_is_not_the_yaw_of_a_tilted_camera():
    # the paper's psi_r is the azimuth from Z_OP to Z_e2P: off by ~ pitch x roll; the axis point solves it
    camera, angles = (54.5, 18.5, 131.44), (40.0, 3.0, 3.0)
    center, axis = _photopoints(camera, angles, 29.27)
    frame = LocalFrame(*camera)
    c, a = frame.enu_from_geodetic(*center), frame.enu_from_geodetic(*axis)
    azimuth = np.degrees(np.arctan2(a[0] - c[0], a[1] - c[1]))
    assert abs(azimuth - angles[0]) > 0.1
    assert _err(reference_angles(camera, center, axis=axis), angles) < 1e-3


def test_bad_photopoints():
    camera = (54.5, 18.5, 131.44)
    with pytest.raises(InputError, match="not below the camera"):
        reference_angles(camera, (54.5, 18.5, 140.0), yaw_ref_deg=0.0)
    with pytest.raises(InputError, match="either --yaw-ref"):
        reference_angles(camera, (54.5, 18.5, 29.0))
    with pytest.raises(InputError, match="optical axis"):
        reference_angles(camera, (54.5, 18.5, 29.0), axis=(54.5, 18.5, 29.0))


def _photo(path, camera):
    ok, buf = cv2.imencode(".jpg", np.full((30, 40, 3), 90, np.uint8))
    path.write_bytes(insert_xmp(buf.tobytes(), {"GpsLatitude": f"{camera[0]:+.10f}",
                                                "GpsLongtitude": f"{camera[1]:+.10f}",
                                                "AbsoluteAltitude": f"{camera[2]:+.4f}"}))
    return path


def _cli(*args):
    p = subprocess.run([sys.executable, "-m", "shoreviz", "reference", *map(str, args)], capture_output=True,
                       text=True, timeout=120)
    return p.returncode, p.stdout, p.stderr


def test_cli_reads_the_camera_position_from_the_photo(tmp_path):
    camera, angles = (54.53, 18.55, 131.44), (-55.76, -0.91, 0.92)  # the paper's photo 2 (Table 2)
    photo = _photo(tmp_path / "DJI_0002.JPG", camera)
    center, axis = _photopoints(camera, angles, 29.27)
    refs = tmp_path / "refs.csv"
    code, out, err = _cli(photo, "--center-point", ",".join(f"{v:.10f}" for v in center),
                          "--axis-point", ",".join(f"{v:.10f}" for v in axis), "--json", "-", "--csv", refs)
    assert code == 0, err
    got = json.loads(out)["reference"]
    assert _err((got["yaw_deg"], got["pitch_deg"], got["roll_deg"]), angles) < 1e-3
    assert read_references(refs)["DJI_0002.JPG"] == pytest.approx((got["yaw_deg"], got["pitch_deg"], got["roll_deg"]))
    code, _, err = _cli(photo, "--center-point", "54.53,18.55", "--yaw-ref", "10")
    assert code == 2 and "--center-point" in err and "Traceback" not in err
    plain = tmp_path / "plain.jpg"
    ok, buf = cv2.imencode(".jpg", np.zeros((8, 8, 3), np.uint8))
    plain.write_bytes(buf.tobytes())
    code, _, err = _cli(plain, "--center-point", "54.53,18.55,29", "--yaw-ref", "10")
    assert code == 2 and "plain.jpg" in err and "GpsLatitude" in err


def test_reference_csv_rows_are_added_and_replaced(tmp_path):
    refs = tmp_path / "refs.csv"
    refs.write_text("photo,yaw_deg,pitch_deg,roll_deg,note\nDJI_0001.JPG,1,2,3,kept\n")
    camera = (54.53, 18.55, 131.44)
    center, _ = _photopoints(camera, (10.0, 1.0, -1.0), 29.27)
    for name in ("DJI_0002.JPG", "DJI_0001.JPG"):
        update_reference_csv(refs, reference_for_photo(_photo(tmp_path / name, camera), center, yaw_ref_deg=10.0))
    got = read_references(refs)
    assert list(got) == ["DJI_0002.JPG", "DJI_0001.JPG"]
    assert got["DJI_0001.JPG"] == pytest.approx((10.0, 1.0, -1.0), abs=1e-3)
    assert refs.read_text().splitlines()[0] == "photo,yaw_deg,pitch_deg,roll_deg,note"
    bad = tmp_path / "bad.csv"
    bad.write_text("photo,yaw\nx.jpg,1\n")
    with pytest.raises(InputError, match="no column yaw_deg, pitch_deg, roll_deg"):
        read_references(bad)
    bad.write_text("photo,yaw_deg,pitch_deg,roll_deg\nx.jpg,1,two,3\n")
    with pytest.raises(InputError, match="line 2"):
        read_references(bad)
