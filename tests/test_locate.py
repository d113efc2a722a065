"""``locate`` end to end on simulated panoramas, its statuses and its bad-input errors."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
from conftest import WA, need, one_line_error, run_here

from shoreviz.errors import InputError, PhotoError
from shoreviz.geo.frames import LocalFrame
from shoreviz.ship.locate import LocateParams, locate
from shoreviz.ship.scene import PanoramaParams
from shoreviz.ship.state import ShipState
from shoreviz.synthetic.panorama import DEMO_CAMERA, DEMO_ORIGIN, simulate_panorama, write_demo_chart

ROOT = Path(__file__).resolve().parents[1]
PARAMS = PanoramaParams(shore_height_m=0.0)


@pytest.fixture(scope="module")
def bay(tmp_path_factory):
    folder = tmp_path_factory.mktemp("bay")
    chart, origin = write_demo_chart(folder / "bay.geojson")
    truth = ShipState(origin[0], origin[1], 16.0, 57.3)
    sim = simulate_panorama(folder / "pano.jpg", chart, truth, 0.0, DEMO_CAMERA, heading_error_deg=4.2,
                            position_error_m=(0.0, 0.0), seed=3)
    return folder, chart, truth, sim


def test_locate_heading(bay):
    folder, chart, truth, sim = bay
    r = locate(sim.image, chart, DEMO_CAMERA, sim.reported, LocateParams(panorama=PARAMS, mask=sim.mask))
    assert r.status == "ok", r.warnings
    err = (r.corrected.heading_deg - truth.heading_deg + 180) % 360 - 180
    assert abs(err) < 0.1
    d = json.loads(json.dumps(r.as_dict()))
    assert d["correction"]["heading_deg"] == pytest.approx(-4.2, abs=0.1)
    assert d["std"]["heading_deg"] > 0 and d["observability"]["weak"] is False
    assert len(d["iterations"]) == 7 and {"n_seeking", "n_found", "d_min_mean_px", "score", "heading_deg"} <= set(
        d["iterations"][0])
    assert d["corrected"]["lat"] == pytest.approx(truth.lat_deg)
    assert r.exit_code == 0
    # the one verdict: the matcher's trust decision on the ship's pose model
    t = d["trust"]
    assert t["status"] == "ok" and len(t["valleys"]) == 1 and set(t["valleys"][0]["direction"]) == {"heading"}
    assert 0 < t["valley_halfwidth_deg"] <= t["tolerance"]["heading_deg"]
    assert d["std"]["heading_deg"] >= t["valleys"][0]["halfwidth_deg"]  # the honest std: at least the valley
    assert t["match_share"] >= 0.5 and t["ambiguity"]["runner_up_ratio"] < 0.65


def test_locate_recording(bay, tmp_path):
    from shoreviz.cli.ship import run_locate

    folder, chart, truth, sim = bay
    rec = tmp_path / "ship.rrd"
    r = run_locate(sim.image, chart, DEMO_CAMERA, sim.reported, LocateParams(panorama=PARAMS, mask=sim.mask,
                                                                          keep_image=True), rec)
    assert r.status == "ok" and rec.is_file() and rec.stat().st_size > 10_000
    assert not list(tmp_path.glob(".*.tmp"))
    from rerun.chunk import RrdReader

    store = RrdReader(rec).store()
    chunks = store.stream().filter(content="/stats/n_found", has_timeline="iteration").to_chunks()
    assert chunks
    # the unwrapped strip, with the chart line of every level
    assert store.stream().filter(content="/unwrapped/enc/best", has_timeline="iteration").to_chunks()


@pytest.mark.slow
def test_locate_position(bay, tmp_path):
    """Heading and position: within 5 m where the status says the position is determined."""
    folder, chart, truth, _ = bay
    sim = simulate_panorama(tmp_path / "p.jpg", chart, truth, 0.0, DEMO_CAMERA, heading_error_deg=-2.5,
                            position_error_m=(22.0, -17.0), seed=5)
    r = locate(sim.image, chart, DEMO_CAMERA, sim.reported,
               LocateParams(panorama=PARAMS, mask=sim.mask, solve="heading,position"))
    assert r.status in ("ok", "degenerate")
    frame = LocalFrame(sim.reported.lat_deg, sim.reported.lon_deg, sim.reported.height_m)
    want = frame.enu_from_geodetic(truth.lat_deg, truth.lon_deg, truth.height_m).reshape(3)
    err_m = float(np.hypot(r.offset_m[0] - want[0], r.offset_m[1] - want[1]))
    if r.status == "ok":
        assert err_m < 5.0
    assert {"heading_deg", "east_m", "north_m"} == set(r.as_dict()["std"])


def test_bad_inputs(bay, tmp_path):
    folder, chart, truth, sim = bay
    small = tmp_path / "small.jpg"
    cv2.imwrite(str(small), np.zeros((100, 120, 3), np.uint8))
    with pytest.raises(PhotoError, match="not a panorama of the given size"):
        locate(small, chart, DEMO_CAMERA, sim.reported, LocateParams(panorama=PARAMS))
    frame = LocalFrame(DEMO_ORIGIN[0], DEMO_ORIGIN[1], 0.0)
    lat, lon, _ = frame.geodetic_from_enu(np.array([[-2000.0, 0.0, 0.0]]))  # inside the western land
    with pytest.raises(InputError, match="on land"):
        locate(sim.image, chart, DEMO_CAMERA, ShipState(float(lat[0]), float(lon[0]), 16.0, 0.0),
               LocateParams(panorama=PARAMS))
    with pytest.raises(InputError, match="no charted coast in view"):
        locate(sim.image, chart, DEMO_CAMERA, sim.reported,
               LocateParams(panorama=PanoramaParams(shore_height_m=0.0, max_range_m=200.0)))


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "shoreviz", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=120)


def test_cli_errors_one_line(bay, tmp_path):
    folder, chart, truth, sim = bay
    base = ["locate", sim.image, "--chart", str(chart), "--shore-height", "0", "--mirror-a", "0.0281",
            "--mirror-b", "0.0234", "--focal-px", "2252", "--no-recording", "-q"]
    r = _cli(*base)  # no position, height, heading
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "--lat" in r.stderr
    rep = sim.reported
    args = base + ["--lat", str(rep.lat_deg), "--lon", str(rep.lon_deg), "--height", "16", "--heading",
                   str(rep.heading_deg)]
    r = _cli(*args, "--size", "1000,1000")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "not a panorama" in r.stderr
    out = tmp_path / "r.json"
    r = _cli(*args, "--mask", str(sim.mask), "--json", str(out))
    assert r.returncode == 0, r.stderr
    d = json.loads(out.read_text())
    assert d["status"] == "ok" and abs((d["corrected"]["heading_deg"] - truth.heading_deg + 180) % 360 - 180) < 0.1


def test_cli_bad_values_name_the_option_or_file(bay, tmp_path, capsys, monkeypatch):
    """Each refused before the search (exit 2, one line naming the option or the file): --sigma-max beyond a
    half turn (1e6 searched for 15+ min) or not above 0, a missing image ("not a readable image"), a JPEG mask
    cut short (decoded silently), an output that is a folder (exit 5, "Is a directory") or under a file
    ("File exists"), --inner-px below 0 (accepted)."""
    folder, chart, truth, sim = bay
    rep = sim.reported
    base = ["--chart", chart, "--shore-height", "0", "--mirror-a", "0.0281", "--mirror-b", "0.0234", "--focal-px",
            "2252", "--no-recording", "-q", "--lat", rep.lat_deg, "--lon", rep.lon_deg, "--height", "16",
            "--heading", rep.heading_deg]
    cut = tmp_path / "cut.jpg"
    ok, jpg = cv2.imencode(".jpg", np.full((DEMO_CAMERA.height_px, DEMO_CAMERA.width_px), 200, np.uint8))
    cut.write_bytes(jpg.tobytes()[: len(jpg) // 2])
    afile = tmp_path / "afile"
    afile.write_text("x")
    for extra, words in ((["--sigma-max", "1e6"], ("--sigma-max", "180", "1e+06")),
                         (["--sigma-max", "0"], ("--sigma-max",)),
                         (["--sigma-max", "-3"], ("--sigma-max",)),
                         (["--mask", cut], (str(cut), "truncated")),
                         (["--json", tmp_path], ("--json", "folder")),
                         (["--json", afile / "x.json"], ("--json", "is a file")),
                         (["--inner-px", "-10"], ("--inner-px",))):
        code, _, err = run_here(capsys, monkeypatch, "locate", sim.image, *base, *extra)
        one_line_error(code, err, *words)
    code, _, err = run_here(capsys, monkeypatch, "locate", tmp_path / "nope.jpg", *base)
    one_line_error(code, err, "nope.jpg", "no such")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile", "cut.jpg"]


def test_a_drone_photo_as_a_panorama_carries_weak_edges_whatever_its_status(tmp_path, capsys, monkeypatch):
    """A drone photo (not a mirror panorama) at a real chart: the chart line's edges stand ~2 times above the
    image's median gradient (the rule's 18); the answer came out `degenerate` (by its valley) without the
    weak_edges warning, which only an `ok` answer got."""
    from conftest import MD, PHOTOS

    photo, chart = need(PHOTOS / "DJI_0030.JPG"), need(MD)
    out = tmp_path / "r.json"
    code, _, err = run_here(capsys, monkeypatch, "locate", photo, "--chart", chart, "--lat", "38.975", "--lon",
                             "-76.47", "--height", "15", "--shore-height", "0", "--mirror-a", "0.0281", "--mirror-b",
                             "0.0234", "--focal-px", "2252", "--no-recording", "--heading", "32", "-q", "--json", out)
    d = json.loads(out.read_text())
    assert d["status"] != "ok" and d["edge_contrast"] < LocateParams().min_edge_contrast, d["status"]
    assert "weak_edges" in {w["code"] for w in d["warnings"]}, d["warnings"]


def test_panorama_cli_refuses_colliding_outputs_and_huge_sizes(bay, tmp_path, capsys, monkeypatch):
    """panorama --out X.png --json X.mercator.png: the JSON would replace the side image; --size 100000,100000:
    a numpy memory traceback. Both exit 2, one line, nothing written."""
    folder, chart, truth, sim = bay
    base = ["panorama", "--chart", chart, "--lat", truth.lat_deg, "--lon", truth.lon_deg, "--height", "16",
            "--heading", "30", "--shore-height", "0", "--mirror-a", "0.0281", "--mirror-b", "0.0234",
            "--focal-px", "2252"]
    x = tmp_path / "X.png"
    code, _, err = run_here(capsys, monkeypatch, *base, "--size", "1600,1600", "--out", x, "--json",
                             tmp_path / "X.mercator.png")
    one_line_error(code, err, "--json", "same file")
    code, _, err = run_here(capsys, monkeypatch, *base, "--size", "100000,100000", "--out", x)
    one_line_error(code, err, "--size", "10000")
    assert not list(tmp_path.iterdir())


def test_polish_puts_the_answer_on_the_floor_of_the_verdicts_cost(bay):
    """An answer on the floor of the verdict's cost stays (the refinement's, on this bay); one 1.5 px off it
    (where the refinement can leave one) comes back onto the floor, and the valley walked from there is
    narrower than from the answer off it."""
    from shoreviz.matcher.trust import Cost, valley
    from shoreviz.ship.locate import polish
    from shoreviz.ship.state import ShipPose

    folder, chart, truth, sim = bay
    p = LocateParams(panorama=PARAMS, mask=sim.mask)
    r = locate(sim.image, chart, DEMO_CAMERA, sim.reported, p)
    r0 = locate(sim.image, chart, DEMO_CAMERA, sim.reported, dataclasses.replace(p, polish=False))
    assert r.status == "ok" and "polish_heading" in r.timings_s and "polish_heading" not in r0.timings_s
    a = r.corrected.heading_deg
    assert a == r0.corrected.heading_deg  # on the floor: kept
    last = r.iterations[-1][1]
    pose = ShipPose(False, 0.0, 0.0, p.metres_per_deg)
    cost = Cost(last.points_enu, DEMO_CAMERA, r.edge_map.distance_px, r.trust.radius_px, pose)
    rise = r.trust.valleys[0].rise
    t = np.arange(-0.3, 0.3, 0.0025)
    floor = float(cost(a + t[:, None]).min())
    off = a + 1.5 * DEMO_CAMERA.r_nom_deg
    assert cost(np.array([[off]]))[0] > floor + rise  # off the floor
    back = polish(last.points_enu, DEMO_CAMERA, r.edge_map, (off,), last, p.trust, pose)[0]
    assert cost(np.array([[back]]))[0] <= floor + rise
    widths = [valley(cost, np.array([x]), np.array([1.0]), 10.0, rise).halfwidth_deg for x in (back, off)]
    assert widths[0] < widths[1] and abs(back - a) < widths[0]


def test_better_basin_takes_the_deeper_basin_the_search_lost(bay):
    """An answer left 3 deg off the truth (where the coarse levels can leave one on a coast seen as arcs)
    moves into the truth's basin, with a warning; the right answer stays, without one."""
    from shoreviz.ship.locate import better_basin
    from shoreviz.ship.state import ShipPose

    folder, chart, truth, sim = bay
    p = LocateParams(panorama=PARAMS, mask=sim.mask)
    r = locate(sim.image, chart, DEMO_CAMERA, sim.reported, p)
    assert r.status == "ok" and "better_basin" not in {w.code for w in r.warnings}
    last = r.iterations[-1][1]
    pose = ShipPose(False, 0.0, 0.0, p.metres_per_deg)
    args = (last.points_enu, None, DEMO_CAMERA, r.edge_map, last, p)
    start = (sim.reported.heading_deg,)
    a = r.corrected.heading_deg
    for answer, moved in (((a + 3.0) % 360.0,), True), ((a,), False):
        warnings: list = []
        got, _ = better_basin("heading", pose, start, answer, None, *args, warnings)
        err = (got[0] - truth.heading_deg + 180) % 360 - 180
        assert abs(err) < 0.1 and [w.code for w in warnings] == (["better_basin"] if moved else [])
    off = dataclasses.replace(p, check_better_basin=False)
    r0 = locate(sim.image, chart, DEMO_CAMERA, sim.reported, off)
    assert "better_basin_heading" in r.timings_s and "better_basin_heading" not in r0.timings_s


@pytest.mark.slow
def test_better_basin_moves_an_answer_off_a_dip_on_a_valleys_flank(tmp_path):
    """bench_locate --n 6 --seed 101, US5WA22M scene 1 (its truth, heading error and render seed): the
    search's answer sits in a dip 0.05 deg wide 0.75 deg from the truth, on the flank of the valley whose
    floor lies 27 px^2 lower; the runner-up scan skips that floor (no barrier between: the same valley),
    so without the check the verdict says `ok` 0.75 deg off. With it the answer is the floor, right.
    The search lost that floor to the chart points its candidates hid behind the mask (each at the neutral
    cost): with the search's content support (the default since) it finds the floor itself, so the guarded
    case is the search without it."""
    chart = need(WA)
    truth = ShipState(47.313709565045286, -122.44142582163752, 15.238716459933435, 228.3035397297106)
    sim = simulate_panorama(tmp_path / "p.jpg", chart, truth, 0.0, DEMO_CAMERA, 3.693315446785695, (0.0, 0.0),
                            seed=144635538)
    p = LocateParams(panorama=PARAMS, mask=sim.mask)
    old = dataclasses.replace(p, search=dataclasses.replace(p.search, content_support=False))
    errs = {}
    for name, q in (("check", old), ("none", dataclasses.replace(old, check_better_basin=False)),
                    ("support", dataclasses.replace(p, check_better_basin=False))):
        r = locate(sim.image, chart, DEMO_CAMERA, sim.reported, q)
        errs[name] = ((r.corrected.heading_deg - truth.heading_deg + 180) % 360 - 180, r.status,
                      "better_basin" in {w.code for w in r.warnings})
    assert abs(errs["check"][0]) < 0.1 and errs["check"][1] == "ok" and errs["check"][2], errs
    assert abs(errs["none"][0]) > 0.5 and not errs["none"][2], errs  # the case it guards (without: a wrong answer)
    assert abs(errs["support"][0]) < 0.1 and errs["support"][1] == "ok", errs  # the search alone, content support on


def test_a_position_search_keeps_the_basin_whose_chart_points_the_mask_hides(tmp_path):
    """The reviewer's scene (simulate-panorama --chart US5WA22M --lat 47.285 --lon -122.44 --height 14
    --heading 45 --heading-error 1.5 --position-error 10,-10 --seed 14), --solve heading,position. At the
    position stage's first level (81 px radius) a candidate near the truth put 6-7 of its 686 chart points on
    the mask's struts, each at the neutral cost of 4807 px^2, while the other points of any candidate cost
    about 1 px^2: it ranked 108th of 125 and the 8 kept were those hiding none, 100 m and 2 deg off. The
    answer came out 2.67 deg and 56 m off, `degenerate` with a std of 0.20 deg and 8-11 m (the verdict's
    cost 618 px^2 there, 337 at the truth). Each level now scores its candidates on the points that all of
    them put on image content (SearchParams.content_support): the answer is near the truth, and its std
    covers its error. Without the content support, the position stage's start basin (locate.start_basin)
    brings the answer back as well."""
    chart = need(WA)
    truth = ShipState(47.285, -122.44, 14.0, 45.0)
    sim = simulate_panorama(tmp_path / "p.jpg", chart, truth, 0.0, DEMO_CAMERA, 1.5, (10.0, -10.0), seed=14)
    r = locate(sim.image, chart, DEMO_CAMERA, sim.reported,
               LocateParams(panorama=PARAMS, mask=sim.mask, solve="heading,position"))
    assert r.status.answered and r.exit_code == 0
    frame = LocalFrame(sim.reported.lat_deg, sim.reported.lon_deg, sim.reported.height_m)
    want = frame.enu_from_geodetic(truth.lat_deg, truth.lon_deg, truth.height_m).reshape(3)
    err = np.array([(r.corrected.heading_deg - truth.heading_deg + 180) % 360 - 180,
                    r.offset_m[0] - want[0], r.offset_m[1] - want[1]])
    std = np.array([r.observability.std_dict()[k] for k in ("heading_deg", "east_m", "north_m")])
    assert abs(err[0]) < 0.5 and np.hypot(err[1], err[2]) < 25.0, (err, std)  # 2.67 deg and 56 m before
    assert np.all(np.abs(err) <= 2.0 * std), (err, std)  # the std says how wide (before: 13 std off in heading)
    # each stage's reach about its own start: before, the heading read "at the edge of the search range
    # (+-3.97 deg)", the position stage's reach about the report, though it had started from the heading stage's
    assert "search_limit" not in {w.code for w in r.warnings}
    # the position stage's start basin (locate.start_basin): without the content support the search loses the
    # truth's basin again, and the verdict's cost at the stage's start (359 px^2 against the answer's 618) brings
    # the answer back to it
    p = LocateParams(panorama=PARAMS, mask=sim.mask, solve="heading,position")
    p = dataclasses.replace(p, search=dataclasses.replace(p.search, content_support=False))
    r = locate(sim.image, chart, DEMO_CAMERA, sim.reported, p)
    err = np.array([(r.corrected.heading_deg - truth.heading_deg + 180) % 360 - 180,
                    r.offset_m[0] - want[0], r.offset_m[1] - want[1]])
    std = np.array([r.observability.std_dict()[k] for k in ("heading_deg", "east_m", "north_m")])
    assert "better_basin" in {w.code for w in r.warnings}
    assert abs(err[0]) < 0.5 and np.hypot(err[1], err[2]) < 25.0 and np.all(np.abs(err) <= 2.0 * std), (err, std)


def test_search_limit_of_a_position_solve_is_each_stages(tmp_path):
    """With --solve heading,position each stage's correction is checked against its own reach about its own
    start: the heading stage's about the report, the position stage's (heading +- sigma_max * 0.2) about the
    heading stage's answer. The demo bay with the heading 4.2 deg off: --sigma-max 3 leaves the heading stage
    room (+-5.6 deg) and the position stage's heading +-1.1 deg about it, so neither is at its edge; before,
    the whole correction was checked against the position stage's reach and read `search_limit`."""
    chart, origin = write_demo_chart(tmp_path / "bay.geojson")
    truth = ShipState(origin[0], origin[1], 16.0, 57.3)
    sim = simulate_panorama(tmp_path / "pano.jpg", chart, truth, 0.0, DEMO_CAMERA, heading_error_deg=4.2,
                            position_error_m=(0.0, 0.0), seed=3)
    base = LocateParams(panorama=PARAMS, mask=sim.mask, solve="heading,position")
    p = dataclasses.replace(base, search=dataclasses.replace(base.search, sigma_max_deg=3.0))
    r = locate(sim.image, chart, DEMO_CAMERA, sim.reported, p)
    assert r.status.answered and abs(r.correction["heading_deg"] + 4.2) < 0.3, r.correction
    assert "search_limit" not in {w.code for w in r.warnings}, [w.message for w in r.warnings]
    q = dataclasses.replace(base, search=dataclasses.replace(base.search, sigma_max_deg=1.0))
    r = locate(sim.image, chart, DEMO_CAMERA, sim.reported, q)  # the heading stage's reach, 1.9 deg, is short
    assert any(w.code == "search_limit" and w.message.startswith("heading stage:") for w in r.warnings), r.warnings


def test_the_same_bay_at_low_contrast_is_flagged_for_weak_edges(bay, tmp_path):
    """The bay's panorama rendered with the water at 90 grey and the land at 120 (the default 55 / 170):
    the chart line's edges stand a few times less above the image's texture and noise, and locate
    does not give `ok` (weak_edges; bench_locate at that contrast: 11 of 37 `ok` answers were
    0.107-0.269 deg off). At the default contrast the same scene is `ok` well above the threshold."""
    from shoreviz.synthetic.panorama import PanoRenderParams

    folder, chart, truth, sim = bay
    r = locate(sim.image, chart, DEMO_CAMERA, sim.reported, LocateParams(panorama=PARAMS, mask=sim.mask))
    assert r.status == "ok" and r.edge_contrast > 1.5 * LocateParams().min_edge_contrast
    low = simulate_panorama(tmp_path / "low.jpg", chart, truth, 0.0, DEMO_CAMERA, heading_error_deg=4.2,
                            position_error_m=(0.0, 0.0), seed=3,
                            params=PanoRenderParams(water_grey=90.0, land_grey=120.0))
    r2 = locate(low.image, chart, DEMO_CAMERA, low.reported, LocateParams(panorama=PARAMS, mask=low.mask))
    assert r2.edge_contrast < 0.5 * r.edge_contrast
    assert r2.edge_contrast < LocateParams().min_edge_contrast
    assert r2.status != "ok"
    if r2.corrected is not None:  # whatever the verdict's status
        assert "weak_edges" in {w.code for w in r2.warnings}
        # ambiguous (exit 4), not degenerate (exit 0): the valley and std of a cost pinned by the wrong edges
        # say nothing of the error
        assert r2.status == "ambiguous" and r2.exit_code == 4, (r2.status, [w.code for w in r2.warnings])
    d = json.loads(json.dumps(r2.as_dict()))
    assert d["edge_contrast"] == pytest.approx(r2.edge_contrast)
    with pytest.raises(InputError, match="edge contrast"):
        LocateParams(min_edge_contrast=-1.0)


@pytest.mark.parametrize("field", ["pitch_deg", "roll_deg"])
def test_a_ship_heeled_beyond_a_quarter_turn_is_refused(field):
    """The IMU's pitch and roll of a ship are within +-90 deg; beyond, the value is a slip (InputError, exit 2),
    not a state to render or search from. 90 itself is taken."""
    with pytest.raises(InputError, match=field.removesuffix("_deg") + ".*out of range"):
        ShipState(47.3, -122.4, 15.0, 10.0, **{field: 120.0})
    assert getattr(ShipState(47.3, -122.4, 15.0, 10.0, **{field: -90.0}), field) == -90.0
