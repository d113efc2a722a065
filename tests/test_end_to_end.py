"""End to end on simulated photos with known truth over the two real shared charts.

Photos: 5472 x 3648 (the paper's camera, distorted), 80-120 m above the shoreline, clutter
on (buildings, containers, ships, sun glint, noise), INS errors up to 2 deg yaw and 1 deg
pitch/roll; one photo already undistorted (DewarpFlag = 1).
"""

import json

import numpy as np
import pytest
from conftest import MD, WA, need

from shoreviz.drone.pipeline import CorrectParams, correct
from shoreviz.geo.frames import wrap_deg
from shoreviz.sources.metadata import read_metadata
from shoreviz.synthetic import (
    DEMO_GEOID_HEIGHT_M,
    DEMO_ORIGIN,
    Pose,
    demo_scene,
    pick_views,
    scene_from_chart,
    simulate_photo,
    write_geojson,
)

pytestmark = pytest.mark.slow  # 20 MP simulated photos over both charts, end to end

N_PER_CHART = 10
TOL_DEG = 0.05


def _errors(result, truth):
    c = np.array(result.corrected_deg)
    e = c - np.array(truth.angles())
    e[0] = wrap_deg(e[0])
    return e


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    out = tmp_path_factory.mktemp("sim")
    rng = np.random.default_rng(2021)
    cases = []
    for chart, seed in ((need(MD), 101), (need(WA), 202)):
        for i, pose in enumerate(pick_views(chart, N_PER_CHART, seed=seed)):
            d = 0.01
            scene = scene_from_chart(chart, (pose.lon_deg - 2 * d, pose.lat_deg - d, pose.lon_deg + 2 * d,
                                             pose.lat_deg + d), 0.0, seed=seed + i)
            err = (rng.uniform(-2, 2), rng.uniform(-1, 1), rng.uniform(-1, 1))
            path = out / f"{chart.stem}_{i}.jpg"
            sp = simulate_photo(path, scene, pose, err, dewarp_flag=int(i == 0 and chart == WA), seed=seed + i)
            cases.append((sp, chart))
    scene, lines = demo_scene()
    demo_chart = out / "demo.geojson"
    write_geojson(demo_chart, lines)
    truth = Pose(DEMO_ORIGIN[0], DEMO_ORIGIN[1], DEMO_GEOID_HEIGHT_M + 95.0, 140.0, 2.0, -1.0)
    cases.append((simulate_photo(out / "demo.jpg", scene, truth, (-1.7, 0.8, -0.9), seed=5), demo_chart))
    return cases


def test_enough_scenes(simulated):
    assert len(simulated) >= 21
    assert sum(sp.dewarp_flag for sp, _ in simulated) == 1
    assert read_metadata(simulated[N_PER_CHART][0].path).dewarp_flag == 1


def test_recovered_within_005_deg(simulated):
    rows = []
    n_straight = 0
    for sp, chart in simulated:
        r = correct(sp.path, chart, CorrectParams(shore_height_m=sp.shore_height_m))
        # a view whose shoreline the shape check finds straight is never ok (degenerate: docs/background/trust.md);
        # its answer is held to the same accuracy below
        straight = any(w.code == "straight_shoreline" for w in r.warnings)
        assert r.status == ("degenerate" if straight else "ok"), (sp.path, r.warnings)
        n_straight += straight
        e = _errors(r, sp.truth)
        initial = np.array(r.setup.initial_deg)
        assert np.allclose(initial, sp.reported.angles(), atol=1e-3)  # read back from the XMP
        rows.append(np.abs(e))
    rows = np.array(rows)
    good = np.all(rows < TOL_DEG, axis=1)
    rmse = np.sqrt(np.mean(rows[good] ** 2, axis=0))
    print("max abs errors (yaw, pitch, roll):", rows.max(axis=0), "rate", good.mean(), "RMSE of the good", rmse)
    assert good.mean() >= 0.95, rows
    assert n_straight < len(rows) / 2  # the views are picked for a curved coast in view
    # past the paper: the refined answer is not quantised to the last grid step (0.0117 deg)
    assert np.all(rmse <= 0.01), rmse


def test_no_refine_keeps_grid_answer(simulated):
    from shoreviz.matcher.refine import RefineParams

    sp, chart = simulated[-1]
    r = correct(sp.path, chart, CorrectParams(shore_height_m=sp.shore_height_m, refine=RefineParams(enabled=False)))
    last = r.iterations[-1]
    assert r.refinement is None
    assert r.corrected_deg == pytest.approx((float(wrap_deg(last.yaw_deg)), last.pitch_deg, last.roll_deg))


def test_paper_method_runs_literally(simulated):
    from shoreviz.matcher.search import SearchParams

    sp, chart = simulated[-1]
    r = correct(sp.path, chart, CorrectParams(shore_height_m=sp.shore_height_m, search=SearchParams(method="paper")))
    assert len(r.iterations) == 8
    assert all(len(it.candidates) == 125 for it in r.iterations)
    assert all(it.out_cost == 0.0 for it in r.iterations)


def test_json_contract(simulated, tmp_path):
    sp, chart = simulated[-1]
    from typer.testing import CliRunner

    from shoreviz.cli import app

    out = tmp_path / "r.json"
    res = CliRunner().invoke(app, ["correct", sp.path, "--chart", str(chart), "--shore-height",
                                   str(sp.shore_height_m), "--json", str(out)])
    assert res.exit_code == 0, res.output
    data = json.loads(out.read_text())
    for key in ("photo", "chart", "status", "initial", "corrected", "correction", "corrected_gimbal",
                "iterations", "warnings", "timings_s"):
        assert key in data
    assert data["status"] == "ok"
    assert data["shape"]["straight"] is False and data["observability"]["weak"] is False
    assert all(v is not None and 0 < v < 0.05 for v in data["std_deg"].values())
    for k in ("yaw_deg", "pitch_deg", "roll_deg"):
        assert data["correction"][k] == pytest.approx(
            float(wrap_deg(data["corrected"][k] - data["initial"][k])) if k == "yaw_deg"
            else data["corrected"][k] - data["initial"][k])
    assert data["corrected_gimbal"]["pitch_deg"] == pytest.approx(data["corrected"]["pitch_deg"] - 90.0)
    it = data["iterations"][0]
    assert set(it) >= {"index", "sigma_deg", "radius_px", "yaw_deg", "pitch_deg", "roll_deg", "score",
                       "d_min_mean_px", "d_min_std_px", "n_seeking", "n_found"}
    assert [i["index"] for i in data["iterations"]] == list(range(1, 9))
    # the refinement moves the answer by less than two steps of the last grid level
    last = data["iterations"][-1]
    assert data["refinement"] is not None
    for k in ("yaw_deg", "pitch_deg", "roll_deg"):
        assert abs(data["corrected"][k] - last[k]) <= 2 * last["sigma_deg"]
    assert "yaw" in res.output and "std (deg)" in res.output
