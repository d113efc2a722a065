"""Exterior-orientation readers: files written in each format with known poses come back exactly."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from pyproj import CRS, Proj, Transformer

from shoreviz.errors import InputError
from shoreviz.geo.frames import camera_from_enu, wrap_deg
from shoreviz.positions.exterior import (
    _colmap_text_images,
    cam_from_ecef_from_paper_angles,
    ecef_from_crs,
    enu_from_ecef,
    paper_angles,
    read_exterior,
)

LAT, LON, H = 54.52, 18.55, 140.0  # Gdynia, 140 m ellipsoidal
UTM34 = CRS.from_epsg(32634)


def _poses(n: int = 5, seed: int = 1):
    """n known poses: (name, ECEF centre, paper yaw/pitch/roll)."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        lat = LAT + rng.uniform(-0.003, 0.003)
        lon = LON + rng.uniform(-0.005, 0.005)
        h = H + rng.uniform(-5, 5)
        ecef = ecef_from_crs(CRS.from_epsg(4979), [[lon, lat, h]])[0]
        ang = (float(rng.uniform(-179, 179)), float(rng.uniform(-20, 20)), float(rng.uniform(-20, 20)))
        out.append((f"IMG_{i:04d}.JPG", ecef, ang))
    return out


def _close_angles(a, b, tol=1e-8):
    assert abs(float(wrap_deg(a[0] - b[0]))) < tol
    assert abs(a[1] - b[1]) < tol and abs(a[2] - b[2]) < tol


def test_paper_angles_round_trip_and_vision_convention():
    ecef = ecef_from_crs(CRS.from_epsg(4979), [[LON, LAT, H]])[0]
    rng = np.random.default_rng(3)
    for _ in range(50):
        ang = (rng.uniform(-180, 180), rng.uniform(-40, 40), rng.uniform(-40, 40))
        r = cam_from_ecef_from_paper_angles(*ang, ecef)
        assert np.allclose(r @ r.T, np.eye(3), atol=1e-12) and np.linalg.det(r) == pytest.approx(1.0)
        _close_angles(paper_angles(r, ecef), ang)
    # nadir at yaw 0: vision x = East, y (image down) = South, z (optical axis) = Down
    r_enu = cam_from_ecef_from_paper_angles(0, 0, 0, ecef) @ enu_from_ecef(LAT, LON).T
    assert np.allclose(r_enu, [[1, 0, 0], [0, -1, 0], [0, 0, -1]], atol=1e-12)
    # the vision rows are diag(1,-1,1) times the paper's rows
    r_enu = cam_from_ecef_from_paper_angles(30, 5, -7, ecef) @ enu_from_ecef(LAT, LON).T
    assert np.allclose(r_enu, np.diag([1, -1, 1]) @ camera_from_enu(30, 5, -7), atol=1e-12)


def _write_colmap(tmp_path, poses, world: CRS):
    pycolmap = pytest.importorskip("pycolmap")
    rec = pycolmap.Reconstruction()
    cam = pycolmap.Camera(model="SIMPLE_PINHOLE", width=400, height=300, params=[300.0, 200.0, 150.0], camera_id=1)
    rec.add_camera_with_trivial_rig(cam)
    to_world = Transformer.from_crs(CRS.from_epsg(4978), world.to_3d() if not world.is_geocentric else world,
                                    always_xy=True)
    for i, (name, ecef, ang) in enumerate(poses, 1):
        c_w = np.array(to_world.transform(*ecef))
        # rotation against the world axes: the world's ECEF axes at the centre (identity for ECEF)
        if world.is_geocentric:
            axes = np.eye(3)
        else:  # columns: the CRS axes in ECEF (finite differences, polar decomposition)
            from shoreviz.positions.exterior import _ecef_axes_of_crs

            axes = _ecef_axes_of_crs(world, c_w)
        r = cam_from_ecef_from_paper_angles(*ang, ecef) @ axes
        im = pycolmap.Image(name=name, camera_id=1, image_id=i)
        rec.add_image_with_trivial_frame(im, pycolmap.Rigid3d(pycolmap.Rotation3d(r), -r @ c_w))
    text, binary = tmp_path / "text", tmp_path / "bin"
    text.mkdir()
    binary.mkdir()
    rec.write_text(str(text))
    rec.write_binary(str(binary))
    return text, binary


def test_colmap_text_and_binary_ecef(tmp_path):
    poses = _poses()
    text, binary = _write_colmap(tmp_path, poses, CRS.from_epsg(4978))
    assert (text / "images.txt").is_file() and (binary / "images.bin").is_file()
    for folder in (text, binary):
        model = read_exterior(folder, "colmap", "EPSG:4978")
        got = model.by_name()
        assert sorted(got) == sorted(p[0] for p in poses)
        for name, ecef, ang in poses:
            assert np.allclose(got[name].ecef_m, ecef, atol=1e-6)
            _close_angles(paper_angles(got[name].rotation(), got[name].ecef_m), ang)
    # the pycolmap-free parser of images.txt gives the same centres
    for name, r, t in _colmap_text_images(text / "images.txt"):
        ecef = dict((p[0], p[1]) for p in poses)[name]
        assert np.allclose(-r.T @ t, ecef, atol=1e-6)


def test_colmap_in_utm_takes_the_grid_convergence(tmp_path):
    """A model in UTM coordinates: centres back in ECEF (the rotation here is written with the reader's own
    grid axes; the ODM test below checks those axes independently, against pyproj's meridian convergence)."""
    poses = _poses(3, seed=7)
    text, _ = _write_colmap(tmp_path, poses, UTM34)
    got = read_exterior(text, "colmap", "EPSG:32634").by_name()
    for name, ecef, ang in poses:
        assert np.allclose(got[name].ecef_m, ecef, atol=1e-5)
        _close_angles(paper_angles(got[name].rotation(), got[name].ecef_m), ang, tol=1e-6)


def test_colmap_without_georeference_is_an_error(tmp_path):
    text, _ = _write_colmap(tmp_path, _poses(2), CRS.from_epsg(4978))
    with pytest.raises(InputError, match="no georeference"):
        read_exterior(text, "colmap", None)
    with pytest.raises(InputError, match="unknown coordinate reference system"):
        read_exterior(text, "colmap", "EPSG:999999")
    with pytest.raises(InputError, match="not a COLMAP sparse model"):
        read_exterior(tmp_path, "colmap", "EPSG:4978")


def _rodrigues_vec(r: np.ndarray) -> list[float]:
    import cv2

    return [float(v) for v in cv2.Rodrigues(np.asarray(r, dtype=float))[0].ravel()]


def test_opensfm_reconstruction(tmp_path):
    poses = _poses()
    ref = (LAT + 0.001, LON - 0.002, 100.0)
    origin = ecef_from_crs(CRS.from_epsg(4979), [[ref[1], ref[0], ref[2]]])[0]
    enu = enu_from_ecef(ref[0], ref[1])
    shots = {}
    for name, ecef, ang in poses:
        c = enu @ (ecef - origin)
        r = cam_from_ecef_from_paper_angles(*ang, ecef) @ enu.T  # cam_from_topocentric
        shots[name] = {"rotation": _rodrigues_vec(r), "translation": list(-r @ c), "camera": "c"}
    data = [{"cameras": {"c": {}}, "shots": shots,
             "reference_lla": {"latitude": ref[0], "longitude": ref[1], "altitude": ref[2]}}]
    p = tmp_path / "reconstruction.json"
    p.write_text(json.dumps(data))
    got = read_exterior(p).by_name()
    for name, ecef, ang in poses:
        assert np.allclose(got[name].ecef_m, ecef, atol=1e-6)
        _close_angles(paper_angles(got[name].rotation(), got[name].ecef_m), ang)
    # reference_lla.json beside it works too; without either it is an error
    del data[0]["reference_lla"]
    p.write_text(json.dumps(data))
    with pytest.raises(InputError, match="no georeference"):
        read_exterior(p, "opensfm")
    (tmp_path / "reference_lla.json").write_text(json.dumps({"latitude": ref[0], "longitude": ref[1],
                                                             "altitude": ref[2]}))
    got = read_exterior(p, "opensfm").by_name()
    assert np.allclose(got[poses[0][0]].ecef_m, poses[0][1], atol=1e-6)


def test_odm_shots_geojson_rotation_against_the_utm_grid(tmp_path):
    """ODM rotations are against the UTM grid; true yaw = grid yaw + meridian convergence (pyproj)."""
    to_geo = Transformer.from_crs(CRS.from_epsg(4978), CRS.from_epsg(4979), always_xy=True)
    feats, truth = [], {}
    proj = Proj(UTM34)
    for name, ecef, ang in _poses(4, seed=11):
        lon, lat, h = to_geo.transform(*ecef)
        grid_yaw = ang[0]
        # the rotation written as if the grid were ENU: yaw against grid north, level camera
        r_grid = np.diag([1, -1, 1]) @ camera_from_enu(grid_yaw, 0.0, 0.0)
        x, y = proj(lon, lat)
        feats.append({"type": "Feature", "properties": {"filename": name, "rotation": _rodrigues_vec(r_grid),
                                                        "translation": [x, y, h]},
                      "geometry": {"type": "Point", "coordinates": [lon, lat, h]}})
        conv = proj.get_factors(lon, lat).meridian_convergence
        truth[name] = (ecef, grid_yaw + conv)
    p = tmp_path / "shots.geojson"
    p.write_text(json.dumps({"type": "FeatureCollection", "features": feats}))
    model = read_exterior(p)
    assert model.format == "odm" and "32634" in model.crs
    for name, o in model.by_name().items():
        ecef, yaw = truth[name]
        assert np.allclose(o.ecef_m, ecef, atol=1e-6)
        y, pitch, roll = paper_angles(o.rotation(), o.ecef_m)
        assert abs(float(wrap_deg(y - yaw))) < 1e-4
        assert abs(pitch) < 1e-4 and abs(roll) < 1e-4


def _write_csv(p, header, rows):
    with open(p, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)


def test_csv_omega_phi_kappa_signs(tmp_path):
    """Against ENU axes (geographic CRS): kappa turns image-up counter-clockwise (yaw = -kappa), omega tilts
    the optical axis towards image-up (pitch = omega), phi swings it left (roll = phi)."""
    p = tmp_path / "eo.csv"
    _write_csv(p, ["photo", "x", "y", "z", "omega", "phi", "kappa"],
               [["k.jpg", LON, LAT, H, 0, 0, 30], ["o.jpg", LON, LAT, H, 7, 0, 0], ["p.jpg", LON, LAT, H, 0, 5, 0]])
    got = read_exterior(p, "csv", "EPSG:4979").by_name()
    _close_angles(paper_angles(got["k.jpg"].rotation(), got["k.jpg"].ecef_m), (-30, 0, 0), tol=1e-9)
    _close_angles(paper_angles(got["o.jpg"].rotation(), got["o.jpg"].ecef_m), (0, 7, 0), tol=1e-9)
    _close_angles(paper_angles(got["p.jpg"].rotation(), got["p.jpg"].ecef_m), (0, 0, 5), tol=1e-9)
    ecef = ecef_from_crs(CRS.from_epsg(4979), [[LON, LAT, H]])[0]
    assert np.allclose(got["k.jpg"].ecef_m, ecef, atol=1e-6)


def test_csv_yaw_pitch_roll_and_positions_only(tmp_path):
    poses = _poses(3, seed=5)
    to_utm = Transformer.from_crs(CRS.from_epsg(4978), UTM34.to_3d(), always_xy=True)
    p = tmp_path / "eo.csv"
    _write_csv(p, ["photo", "x", "y", "z", "yaw", "pitch", "roll"],
               [[n, *to_utm.transform(*e), *a] for n, e, a in poses])
    got = read_exterior(p, "csv", "EPSG:32634").by_name()
    for name, ecef, ang in poses:
        assert np.allclose(got[name].ecef_m, ecef, atol=1e-5)
        _close_angles(paper_angles(got[name].rotation(), got[name].ecef_m), ang, tol=1e-9)
    q = tmp_path / "xyz.csv"
    _write_csv(q, ["photo", "x", "y", "z"], [[n, *to_utm.transform(*e)] for n, e, _ in poses])
    assert all(o.cam_from_ecef is None for o in read_exterior(q, "csv", "EPSG:32634").orientations)
    with pytest.raises(InputError, match="no georeference"):
        read_exterior(q, "csv", None)
    _write_csv(q, ["photo", "x", "y"], [["a", 1, 2]])
    with pytest.raises(InputError, match="missing z"):
        read_exterior(q, "csv", "EPSG:32634")


def test_unknown_format_and_missing_model(tmp_path):
    with pytest.raises(InputError, match="no such AT model"):
        read_exterior(tmp_path / "nope.json")
    (tmp_path / "m.xyz").write_text("x")
    with pytest.raises(InputError, match="--format"):
        read_exterior(tmp_path / "m.xyz")
    with pytest.raises(InputError, match="--format must be one of"):
        read_exterior(tmp_path / "m.xyz", "pix4d")
