"""GNSS projection centres against an AT: known offsets, lever arm, time offset and noise are recovered."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest
from conftest import PHOTOS, need, one_line_error, run_here
from pyproj import CRS, Transformer

from shoreviz.errors import InputError
from shoreviz.positions.compare import (
    GnssPosition,
    compare_positions,
    estimate_time_offset,
    lever_arm_enu,
    parse_lever_arm,
    read_gnss_positions,
    read_trajectory,
    table2,
    table3,
)
from shoreviz.positions.exterior import (
    ExteriorModel,
    ExteriorOrientation,
    cam_from_ecef_from_paper_angles,
    enu_from_ecef,
)
from shoreviz.sources.references import read_references

ROOT = Path(__file__).resolve().parents[1]
LAT0, LON0, H0 = 54.52, 18.55, 200.0
ECEF = CRS.from_epsg(4978)
GEO = CRS.from_epsg(4979)
TO_ECEF = Transformer.from_crs(GEO, ECEF, always_xy=True)
TO_GEO = Transformer.from_crs(ECEF, GEO, always_xy=True)


# --------------------------------------------------------------------------- lever arm
def _axis_rotation(axis, deg):
    return cv2.Rodrigues(np.radians(deg) * np.asarray(axis, dtype=float))[0]


def _lever_independent(frd, yaw, pitch, roll):
    """Intrinsic Z-Y-X (yaw about Down, then pitch about the new right axis, then roll about the new forward
    axis) composed from OpenCV's Rodrigues rotations, then NED -> ENU."""
    r = _axis_rotation((0, 0, 1), yaw) @ _axis_rotation((0, 1, 0), pitch) @ _axis_rotation((1, 0, 0), roll)
    ned = r @ np.asarray(frd, dtype=float)
    return np.array([ned[1], ned[0], -ned[2]])


def test_lever_arm_signs():
    # 1 m forward at flight yaw 90 moves the centre 1 m East
    assert np.allclose(lever_arm_enu((1, 0, 0), 90, 0, 0), (1, 0, 0), atol=1e-12)
    assert np.allclose(lever_arm_enu((1, 0, 0), 0, 0, 0), (0, 1, 0), atol=1e-12)
    # 1 m right at yaw 0 is East; 1 m down is down
    assert np.allclose(lever_arm_enu((0, 1, 0), 0, 0, 0), (1, 0, 0), atol=1e-12)
    assert np.allclose(lever_arm_enu((0, 0, 1), 0, 0, 0), (0, 0, -1), atol=1e-12)
    # pitch > 0 (nose up) lifts a forward arm; roll > 0 (right wing down) lowers a right arm
    assert np.allclose(lever_arm_enu((1, 0, 0), 0, 30, 0), (0, np.cos(np.radians(30)), 0.5), atol=1e-12)
    assert np.allclose(lever_arm_enu((0, 1, 0), 0, 0, 30), (np.cos(np.radians(30)), 0, -0.5), atol=1e-12)
    rng = np.random.default_rng(0)
    for _ in range(100):
        frd, ypr = rng.normal(size=3), (rng.uniform(-180, 180), rng.uniform(-30, 30), rng.uniform(-30, 30))
        assert np.allclose(lever_arm_enu(frd, *ypr), _lever_independent(frd, *ypr), atol=1e-12)


def test_parse_lever_arm():
    assert parse_lever_arm("0.1,-0.2,0.3") == (0.1, -0.2, 0.3)
    assert parse_lever_arm(None) == (0.0, 0.0, 0.0)
    with pytest.raises(InputError, match="--lever-arm"):
        parse_lever_arm("1,2")


# --------------------------------------------------------------------------- a synthetic flight
LEVER = (0.30, 0.10, -0.20)
BIAS_ENU = np.array([0.8, -0.3, 0.5])
DT_S = 0.150
NOISE_M = 0.02
TREND_UP = 0.01  # m per epoch, in Up
ANGLE_OFFSET = np.array([0.4, -0.2, 0.3])


def _flight(seed=2, n_strip=15, speed=8.0, interval=2.0):
    """Two strips (East, then West), the true centres, and GNSS records with known errors."""
    rng = np.random.default_rng(seed)
    e0 = enu_from_ecef(LAT0, LON0)
    origin = np.array(TO_ECEF.transform(LON0, LAT0, H0))
    rows = []
    t = 0.0
    k = 0
    for heading, north, sign in ((90.0, 0.0, 1.0), (-90.0, 100.0, -1.0)):
        for i in range(n_strip):
            east = sign * (i * speed * interval - 100.0)
            c_enu0 = np.array([east, north, rng.uniform(-1, 1)])
            c = origin + e0.T @ c_enu0
            lon, lat, h = TO_GEO.transform(*c)
            v_enu = np.array([sign * speed, 0.0, 0.0])
            fl = (heading + rng.uniform(-2, 2), rng.uniform(-3, 3), rng.uniform(-3, 3))
            at_ang = (heading + rng.uniform(-3, 3), rng.uniform(-2, 2), rng.uniform(-2, 2))
            e = enu_from_ecef(lat, lon)
            err = BIAS_ENU + v_enu * DT_S + rng.normal(0, NOISE_M, 3) + np.array([0, 0, TREND_UP * k])
            ant = c + e.T @ (-_lever_independent(LEVER, *fl) + err)
            alon, alat, ah = TO_GEO.transform(*ant)
            rows.append(dict(name=f"DJI_{k + 1:04d}.JPG", t=t, c=c, ant=ant, geo=(alat, alon, ah), fl=fl,
                             at_ang=at_ang, err=err))
            t += interval
            k += 1
        t += 20.0  # the turn
    return rows


def _inputs(rows, drop_from_model=(), extra_in_model=()):
    gnss = [GnssPosition(r["name"], r["name"], r["geo"][0], r["geo"][1], r["geo"][2], "xmp", r["t"], "test",
                         None, None, r["fl"], tuple(np.array(r["at_ang"]) + ANGLE_OFFSET), None) for r in rows]
    ors = [ExteriorOrientation(r["name"], tuple(r["c"]), tuple(map(tuple, cam_from_ecef_from_paper_angles(
        *r["at_ang"], r["c"])))) for r in rows if r["name"] not in drop_from_model]
    ors += [ExteriorOrientation(n, tuple(rows[0]["c"]), None) for n in extra_in_model]
    return gnss, ExteriorModel("synthetic", "test", "EPSG:4978", tuple(ors))


def test_synthetic_flight_recovers_offsets_lever_time_and_tables():
    rows = _flight()
    gnss, model = _inputs(rows)
    res = compare_positions(None, model, lever_arm_frd_m=LEVER, gnss=gnss)
    assert res.crs == "EPSG:32634" and len(res.photos) == len(rows)
    # independent differences: GNSS antenna + lever arm (scipy ZYX) and the AT centre, both to UTM by pyproj
    to_utm = Transformer.from_crs(ECEF, CRS.from_epsg(32634).to_3d(), always_xy=True)
    d_exp = []
    for r in rows:
        lat, lon = r["geo"][0], r["geo"][1]
        cam = r["ant"] + enu_from_ecef(lat, lon).T @ _lever_independent(LEVER, *r["fl"])
        d_exp.append(np.array(to_utm.transform(*cam)) - np.array(to_utm.transform(*r["c"])))
    d_exp = np.array(d_exp)
    d = np.array([p.d_m for p in res.photos])
    assert np.allclose(d, d_exp, atol=1e-6)
    # the known ENU error comes back per photo (the lever arm is removed exactly)
    d_enu = np.array([p.d_enu_m for p in res.photos])
    assert np.allclose(d_enu, [r["err"] for r in rows], atol=1e-6)
    # Table 2 against numpy
    for k, s in enumerate(res.table2):
        col = d[:, k]
        assert s.n == len(col)
        for got, want in ((s.mean_m, col.mean()), (s.std_m, col.std(ddof=1)), (s.min_m, col.min()),
                          (s.max_m, col.max()), (s.median_m, np.median(col))):
            assert abs(got - want) < 1e-9
    # Table 3 against numpy.polyfit (epoch and time)
    t = np.array([r["t"] for r in rows])
    for fits, x in ((res.table3_epoch, np.arange(len(rows), dtype=float)), (res.table3_time, t - t[0])):
        for k, f in enumerate(fits):
            slope, intercept = np.polyfit(x, d[:, k], 1)
            rms = np.sqrt(np.mean((d[:, k] - (slope * x + intercept)) ** 2))
            assert abs(f.slope_m_per_unit - slope) < 1e-9 and abs(f.intercept_m - intercept) < 1e-9
            assert abs(f.fit_rms_m - rms) < 1e-9
    # the known trend in Up shows in DZ's slope (grid Up = ENU Up); the mean offsets come back
    assert abs(res.table3_epoch[2].slope_m_per_unit - TREND_UP) < 0.003
    assert np.allclose(d_enu[:, :2].mean(axis=0), BIAS_ENU[:2], atol=4 * NOISE_M / np.sqrt(len(rows)))
    # the time offset (velocity from the AT centres over the capture times)
    to = res.time_offset
    assert to is not None and to.n == len(rows)
    assert abs(to.offset_ms - DT_S * 1000) < 4 * to.std_ms and to.std_ms < 5.0
    assert abs(to.bias_east_m - BIAS_ENU[0]) < 0.02 and abs(to.bias_north_m - BIAS_ENU[1]) < 0.02
    # angles: gimbal - AT = the known offset
    for a, want in zip(res.angles, ANGLE_OFFSET, strict=True):
        assert abs(a.mean_deg - want) < 1e-7 and a.std_deg < 1e-7
    assert not res.only_in_photos and not res.only_in_model


def test_lever_arm_effect_is_the_body_arm_rotated():
    rows = _flight(seed=4)
    gnss, model = _inputs(rows)
    with_arm = compare_positions(None, model, lever_arm_frd_m=LEVER, gnss=gnss)
    without = compare_positions(None, model, gnss=gnss)
    delta = np.array([a.d_enu_m for a in with_arm.photos]) - np.array([b.d_enu_m for b in without.photos])
    want = np.array([_lever_independent(LEVER, *r["fl"]) for r in rows])
    assert np.allclose(delta, want, atol=1e-6)
    # the forward arm lands East on the eastbound strip and West on the westbound one
    assert delta[0, 0] > 0.25 and delta[-1, 0] < -0.25


def test_time_offset_regression_against_independent_lstsq():
    rng = np.random.default_rng(9)
    v = rng.normal(0, 5, (30, 2))
    d = np.array([0.3, -0.1]) + v * 0.08 + rng.normal(0, 0.05, (30, 2))
    to = estimate_time_offset(d, v, "test")
    a = np.zeros((60, 3))
    a[0::2, 0], a[1::2, 1], a[0::2, 2], a[1::2, 2] = 1, 1, v[:, 0], v[:, 1]
    sol, res, *_ = np.linalg.lstsq(a, d.reshape(-1), rcond=None)
    cov = res[0] / (60 - 3) * np.linalg.inv(a.T @ a)
    assert abs(to.offset_ms - sol[2] * 1000) < 1e-9 and abs(to.std_ms - np.sqrt(cov[2, 2]) * 1000) < 1e-9
    assert abs(to.offset_ms - 80) < 4 * to.std_ms
    assert estimate_time_offset(d[:2], v[:2]) is None
    assert estimate_time_offset(d, np.ones_like(v)) is None  # constant velocity: dt and bias inseparable


def test_table_functions_match_numpy():
    rng = np.random.default_rng(1)
    d = rng.normal(size=(17, 3))
    x = np.sort(rng.uniform(0, 100, 17))
    for k, s in enumerate(table2(d)):
        assert abs(s.std_m - np.std(d[:, k], ddof=1)) < 1e-12 and abs(s.median_m - np.median(d[:, k])) < 1e-12
    for k, f in enumerate(table3(x, d, "time")):
        assert np.allclose((f.slope_m_per_unit, f.intercept_m), np.polyfit(x, d[:, k], 1), atol=1e-12)


def test_photos_in_one_source_are_listed_and_require_all():
    rows = _flight(n_strip=4)
    gnss, model = _inputs(rows, drop_from_model=(rows[2]["name"],), extra_in_model=("OTHER.JPG",))
    gnss[0] = replace(gnss[0], rtk_flag=16, rtk_std_m=(0.5, 0.6, 1.2))
    res = compare_positions(None, model, gnss=gnss)
    assert res.only_in_photos == (rows[2]["name"],) and res.only_in_model == ("OTHER.JPG",)
    assert any("RtkFlag is not 50" in w and rows[0]["name"] in w for w in res.warnings)
    assert "0.5000,0.6000,1.2000" in res.positions_csv().splitlines()[1]
    assert len(res.photos) == len(rows) - 1
    js = res.as_dict()
    assert js["only_in_photos"] == [rows[2]["name"]] and js["only_in_model"] == ["OTHER.JPG"]
    with pytest.raises(InputError, match="missing from the AT model"):
        compare_positions(None, model, gnss=gnss, require_all=True)
    with pytest.raises(InputError, match="geographic"):
        compare_positions(None, model, crs="EPSG:4326", gnss=gnss)
    ecef = compare_positions(None, model, crs="EPSG:4978", gnss=gnss)  # geocentric output: DX = GNSS - AT in ECEF
    want = np.array([np.asarray(r["ant"]) - r["c"] for r in rows if r["name"] != rows[2]["name"]])
    assert np.allclose([p.d_m for p in ecef.photos], want, atol=1e-6)
    _, other = _inputs([dict(r, name=r["name"].lower()) for r in rows])
    with pytest.raises(InputError, match="mismatched names.*case"):
        compare_positions(None, other, gnss=gnss)


def test_reference_csv_is_read_by_evaluate(tmp_path):
    rows = _flight(n_strip=3)
    gnss, model = _inputs(rows)
    res = compare_positions(None, model, gnss=gnss)
    p = tmp_path / "refs.csv"
    p.write_text(res.reference_csv())
    refs = read_references(p)
    for r in rows:
        assert np.allclose(refs[r["name"]], r["at_ang"], atol=1e-9)


def test_reference_csv_leaves_out_the_photos_rotated_by_a_half_turn(tmp_path):
    """A photo whose AT yaw is 180 deg from its gimbal's (pixels rotated, Brighton's DJI_0024/26/27/28) is left out
    of the angle statistics and of the reference CSV: evaluate would count the half turn as an error."""
    rows = _flight(n_strip=3)
    turned = rows[2]["name"]
    gnss, _ = _inputs(rows)  # the gimbal's angles as flown, the AT's yaw a half turn off
    _, model = _inputs([dict(r, at_ang=(r["at_ang"][0] + 180.0, *r["at_ang"][1:])) if r["name"] == turned else r
                        for r in rows])
    res = compare_positions(None, model, gnss=gnss)
    assert res.angles_excluded == (turned,)
    p = tmp_path / "refs.csv"
    p.write_text(res.reference_csv())
    refs = read_references(p)
    assert turned not in refs and len(refs) == len(rows) - 1


def test_trajectory_files(tmp_path):
    mrk = tmp_path / "Timestamp.MRK"
    tail = "\t   -6,N\t   17,E\t -171,V\t47.6,Lat\t-122.3,Lon\t49.5,Ellh\t0.01, 0.01, 0.03\t16,Q\n"
    mrk.write_text(f"1\t293372.581049\t[2025]{tail}2\t293374.581000\t[2025]{tail}")
    got = read_trajectory(mrk, ["DJI_0001.JPG", "DJI_0002.JPG", "DJI_0003.JPG"])
    assert got["DJI_0002.JPG"] - got["DJI_0001.JPG"] == pytest.approx(1.999951)
    assert got["DJI_0001.JPG"] == pytest.approx(2025 * 604800 + 293372.581049)
    assert "DJI_0003.JPG" not in got
    c = tmp_path / "t.csv"
    c.write_text("photo,time\na.jpg,10.5\nb.jpg,2016-06-23T16:31:59+00:00\n")
    got = read_trajectory(c, ["a.jpg", "b.jpg"])
    assert got["a.jpg"] == 10.5 and got["b.jpg"] == pytest.approx(1466699519.0)


# --------------------------------------------------------------------------- the CLI
def run(*args):
    p = subprocess.run([sys.executable, "-m", "shoreviz", *map(str, args)], capture_output=True, text=True,
                       cwd=ROOT, timeout=300)
    return p.returncode, p.stdout, p.stderr


def _photos(tmp_path, rows):
    from shoreviz.synthetic.xmp import insert_xmp

    ok, jpg = cv2.imencode(".jpg", np.full((48, 64), 128, np.uint8))
    folder = tmp_path / "photos"
    folder.mkdir()
    for r in rows:
        tags = {"GpsLatitude": f"{r['geo'][0]:.10f}", "GpsLongtitude": f"{r['geo'][1]:.10f}",
                "AbsoluteAltitude": f"{r['geo'][2]:+.4f}", "FlightYawDegree": f"{r['fl'][0]:.6f}",
                "FlightPitchDegree": f"{r['fl'][1]:.6f}", "FlightRollDegree": f"{r['fl'][2]:.6f}",
                "GimbalYawDegree": f"{r['at_ang'][0]:.6f}", "GimbalPitchDegree": f"{r['at_ang'][1] - 90:.6f}",
                "GimbalRollDegree": f"{r['at_ang'][2]:.6f}"}
        (folder / r["name"]).write_bytes(insert_xmp(jpg.tobytes(), tags, make="DJI", model="FC6310R"))
    traj = tmp_path / "times.csv"
    traj.write_text("photo,time\n" + "".join(f"{r['name']},{r['t']}\n" for r in rows))
    return folder, traj


def _model_csv(path, rows, skip=()):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["photo", "x", "y", "z", "yaw", "pitch", "roll"])
        for r in rows:
            if r["name"] in skip:
                continue
            lon, lat, h = TO_GEO.transform(*r["c"])
            w.writerow([r["name"], repr(lon), repr(lat), repr(h), *r["at_ang"]])


def test_cli_end_to_end(tmp_path):
    rows = _flight(n_strip=6)
    folder, traj = _photos(tmp_path, rows)
    model = tmp_path / "eo.csv"
    _model_csv(model, rows, skip=(rows[3]["name"],))
    out = tmp_path / "out"
    code, stdout, err = run("positions", folder, "--at", model, "--at-crs", "EPSG:4979", "--lever-arm",
                            ",".join(map(str, LEVER)), "--trajectory", traj, "--out", out, "--reference-out",
                            tmp_path / "refs.csv", "--json", tmp_path / "r.json", "--recording", tmp_path / "p.rrd")
    assert code == 0, err
    assert "Table 2" in stdout and "Table 3" in stdout and "not in the AT model" in stdout
    js = json.loads((tmp_path / "r.json").read_text())
    assert js["only_in_photos"] == [rows[3]["name"]] and js["n_photos"] == len(rows) - 1
    d_enu = np.array([p["d_enu_m"] for p in js["photos"]])
    err_known = np.array([r["err"] for r in rows if r["name"] != rows[3]["name"]])
    assert np.allclose(d_enu, err_known, atol=2e-4)  # the XMP keeps 1e-10 deg (~1e-5 m) and 1e-4 m heights
    with open(out / "positions.csv") as f:
        table = list(csv.DictReader(f))
    assert len(table) == len(rows) - 1 and {"photo", "epoch", "time_s", "dx_m", "dy_m", "dz_m"} <= set(table[0])
    assert (out / "table2.csv").is_file() and (out / "table3.csv").is_file()
    assert len(read_references(tmp_path / "refs.csv")) == len(rows) - 1
    from rerun.chunk import RrdReader

    chunks = RrdReader(tmp_path / "p.rrd").store().stream().filter(content="/differences/dx_m").to_chunks()
    assert chunks


def test_cli_bad_inputs(tmp_path, capsys, monkeypatch):
    rows = _flight(n_strip=3)
    folder, _ = _photos(tmp_path, rows)
    model = tmp_path / "eo.csv"
    _model_csv(model, rows)

    def bad(args, *words):
        code, _, err = run_here(capsys, monkeypatch, "positions", folder, "--at", *args)
        one_line_error(code, err, *words)

    bad([model], "no georeference", "--at-crs")
    bad([model, "--at-crs", "EPSG:4979", "--crs", "EPSG:999999"], "unknown coordinate reference system")
    bad([model, "--at-crs", "EPSG:99999x"], "--at-crs")
    bad([model, "--at-crs", "EPSG:4979", "--crs", "EPSG:4326"], "geographic")
    wrong = tmp_path / "bad.csv"
    _model_csv(wrong, [dict(r, name="X" + r["name"]) for r in rows])
    bad([wrong, "--at-crs", "EPSG:4979"], "mismatched names")
    part = tmp_path / "part.csv"
    _model_csv(part, rows, skip=(rows[0]["name"],))
    bad([part, "--at-crs", "EPSG:4979", "--require-all"], "missing from the AT model", rows[0]["name"])
    rec = tmp_path / "reconstruction.json"
    rec.write_text(json.dumps([{"shots": {"a.jpg": {"rotation": [0, 0, 0], "translation": [0, 0, 0]}}}]))
    bad([rec], "no georeference")
    bad([tmp_path / "nope"], "no such AT model")
    lines = model.read_text().splitlines()
    nan_x = tmp_path / "nan.csv"
    nan_x.write_text("\n".join([lines[0], "DJI_0001.JPG,nan," + lines[1].split(",", 2)[2], *lines[2:]]) + "\n")
    bad([nan_x, "--at-crs", "EPSG:4979"], str(nan_x), "line 2", "finite")
    far = tmp_path / "far.csv"  # a CRS's area: a UTM easting 1e9 m
    far.write_text("photo,x,y,z\nDJI_0001.JPG,1e9,5e6,100\nDJI_0002.JPG,5e5,5e6,100\n")
    bad([far, "--at-crs", "EPSG:32615"], str(far), "line 2")
    bad([model, "--at-crs", "EPSG:4979", "--lever-arm", "1,2"], "--lever-arm")
    # the installed entry point, once, as a user runs it
    one_line_error(*run("positions", folder, "--at", model)[::2], "no georeference")


def test_cli_outputs_in_out_never_replace_an_input(tmp_path, capsys, monkeypatch):
    """Every file --out DIR gets is checked against every input and every other output (an AT CSV named
    DIR/positions.csv was replaced by the table of that name, exit 0): refused, exit 2, the input kept."""
    rows = _flight(n_strip=3)
    folder, traj = _photos(tmp_path, rows)
    out = tmp_path / "out"
    out.mkdir()
    model = out / "positions.csv"
    _model_csv(model, rows)
    kept = model.read_bytes()
    base = ["positions", folder, "--at-crs", "EPSG:4979", "--out", out, "-q"]
    code, _, err = run_here(capsys, monkeypatch, *base, "--at", model)
    one_line_error(code, err, "positions.csv", "AT model")
    assert model.read_bytes() == kept
    moved = tmp_path / "eo.csv"
    model.rename(moved)
    traj_in_out = out / "table2.csv"
    traj_in_out.write_bytes(traj.read_bytes())
    code, _, err = run_here(capsys, monkeypatch, *base, "--at", moved, "--trajectory", traj_in_out)
    one_line_error(code, err, "table2.csv", "trajectory")
    assert traj_in_out.read_bytes() == traj.read_bytes()
    for extra, words in ((["--json", out / "positions.json"], ("--json", "same file")),
                         (["--reference-out", out / "table3.csv"], ("--reference-out", "same file")),
                         (["--json", tmp_path], ("--json", "folder")),
                         (["--json", traj / "x.json"], ("--json", "is a file"))):
        code, _, err = run_here(capsys, monkeypatch, *base, "--at", moved, *extra)
        one_line_error(code, err, *words)
    assert sorted(p.name for p in out.iterdir()) == ["table2.csv"]


# --------------------------------------------------------------------------- the real flight
BRIGHTON = PHOTOS / "brighton_beach"


def test_brighton_gnss_positions_and_capture_times():
    photos = sorted(need(BRIGHTON).glob("*.JPG"))
    gnss = read_gnss_positions(photos)
    assert len(gnss) == 14
    assert all(g.source == "exif" and g.time_source == "exif" and g.flight_ypr_deg is not None for g in gnss)
    assert all(46.84 < g.lat_deg < 46.85 and -92.0 < g.lon_deg < -91.99 for g in gnss)
    t = [g.time_s for g in gnss]  # the file numbers follow the capture order: 16:31:59 ... 16:33:56
    assert t == sorted(t) and t[-1] - t[0] == 117.0


@pytest.mark.slow
def test_brighton_triangulation_end_to_end(tmp_path):
    """pycolmap on the real flight at 600 px: all photos register, the similarity leaves zero-mean
    differences, and the AT finds the four photos whose pixels were rotated by 180 deg."""
    import importlib.util

    pytest.importorskip("pycolmap")
    photos = sorted(need(BRIGHTON).glob("*.JPG"))
    path = ROOT / "benchmarks" / "triangulate_brighton.py"
    spec = importlib.util.spec_from_file_location("triangulate_brighton", path)
    tb = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tb)
    size = tb.resize_photos(photos, tmp_path / "images", 600)
    rec, _ = tb.triangulate(tmp_path / "images", tmp_path, size, 4000)
    assert rec.num_reg_images() == 14
    from shoreviz.positions.exterior import ECEF as ECEF_CRS
    from shoreviz.positions.exterior import ecef_from_crs, read_exterior

    gnss = read_gnss_positions(photos)
    tb.georegister(rec, {g.photo: ecef_from_crs(GEO, [[g.lon_deg, g.lat_deg, g.h_m]])[0] for g in gnss})
    (tmp_path / "model").mkdir()
    rec.write_binary(str(tmp_path / "model"))
    res = compare_positions(photos, read_exterior(tmp_path / "model", "colmap", ECEF_CRS.to_string()))
    assert len(res.photos) == 14 and not res.only_in_photos and not res.only_in_model
    for s in res.table2:
        assert abs(s.mean_m) < 1e-3 and 0.01 < s.std_m < 1.0
    assert res.angles_excluded == ("DJI_0024.JPG", "DJI_0026.JPG", "DJI_0027.JPG", "DJI_0028.JPG")
