"""The trust decision (shoreviz/matcher/trust.py): never a wrong answer reported `ok`.

Three rendered scenes (the paper's camera, clutter on): a quay with a long structure charted
parallel to it a few metres off and piers beyond it, a straight quay filling the view, and
a gently curved shore.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from shoreviz.drone.pipeline import CorrectParams, correct
from shoreviz.geo.frames import wrap_deg
from shoreviz.matcher.trust import TrustParams, mapped_std
from shoreviz.synthetic import (
    Pose,
    curved_shore_scene,
    quay_harbour_scene,
    simulate_photo,
    straight_scene,
    write_geojson,
)

LAT, LON = 47.27, -122.42


DEFAULTS = CorrectParams(shore_height_m=0.0)


def _run(tmp_path, name, scene_chart, pose, err, params=DEFAULTS):
    scene, chart = scene_chart
    cpath = tmp_path / f"{name}.geojson"
    write_geojson(cpath, chart)
    sp = simulate_photo(tmp_path / f"{name}.jpg", scene, pose, err, seed=2)
    r = correct(sp.path, cpath, params)
    e = np.array(r.corrected_deg) - np.array(pose.angles())
    e[0] = float(wrap_deg(e[0]))
    return r, e


def _off_quay(az_deg: float, off_m: float) -> tuple[float, float]:
    a = math.radians(az_deg)
    return LAT + off_m * -math.sin(a) / 111_000.0, LON + off_m * math.cos(a) / 75_000.0


@pytest.mark.slow
@pytest.mark.parametrize("seed", [5, 11])
def test_parallel_structure_is_ambiguous_or_right(tmp_path, seed):
    az = 30.0
    sc = quay_harbour_scene(LAT, LON, az, "parallel", gap_m=4.0, structure_width_m=3.0, seed=seed)
    lat, lon = _off_quay(az, 25.0)
    r, e = _run(tmp_path, "parallel", sc, Pose(lat, lon, 100.0, 75.0, 2.0, -1.0), (1.2, 0.8, -0.7))
    right = np.abs(e).max() <= 0.05
    print(f"parallel seed {seed}: {r.status} {r.trust.reasons} error {np.round(e, 4)} ratio "
          f"{r.trust.ambiguity.runner_up_ratio:.3f}")
    assert r.status == "ambiguous" or right, (r.status, e)
    assert not (r.status == "ok" and not right)
    data = r.as_dict()
    json.dumps(data, allow_nan=False)
    assert "runner_up_ratio" in data["trust"]["ambiguity"]
    if r.status == "ambiguous":
        assert r.exit_code == 4
        assert any(w.code == "ambiguous" for w in r.warnings) or "low_match" in r.trust.reasons


@pytest.mark.slow
def test_pier_row_is_ambiguous_or_right(tmp_path):
    """Eight finger piers 5 m apart: a shift by one spacing matches all but one pier."""
    az = 30.0
    sc = quay_harbour_scene(LAT, LON, az, "pier_row", n_piers=8, pier_spacing_m=5.0, pier_length_m=12.0,
                            pier_width_m=1.0, seed=6)
    lat, lon = _off_quay(az, 10.0)
    r, e = _run(tmp_path, "row", sc, Pose(lat, lon, 100.0, 75.0, 2.0, -1.0), (1.2, 0.8, -0.7))
    right = np.abs(e).max() <= 0.05
    print(f"pier row: {r.status} {r.trust.reasons} error {np.round(e, 4)} "
          f"ratio {r.trust.ambiguity.runner_up_ratio:.3f}")
    assert r.status == "ambiguous" or (right and r.status == "ok"), (r.status, e)
    if r.status == "ambiguous":
        assert r.exit_code == 4
        warn = [w for w in r.warnings if w.code == "ambiguous"]
        assert warn and "runner-up (yaw" in warn[0].message  # both poses named
        std = r.trust.std_deg
        assert np.all(np.abs(e) <= 2.0 * std), (e, std)  # the std covers the other basin


@pytest.mark.slow
def test_straight_quay_is_degenerate_with_a_wide_valley_and_an_honest_std(tmp_path):
    # the quay as built is off its charted line by 0.15 m of noise of its own (as real quays are): the
    # photo cannot pin the slide along it (charted exactly, the shared wiggles would)
    sc = straight_scene(LAT, LON, 35.0, "quay", offset_m=8.0, seed=1, scene_jitter_m=0.15)
    r, e = _run(tmp_path, "quay", sc, Pose(LAT, LON, 100.0, 120.0, 2.0, -1.0), (1.5, -0.8, 0.6))
    assert r.status == "degenerate", r.trust.reasons
    t = r.trust
    assert t.valley_halfwidth_deg > t.tolerance_deg
    data = r.as_dict()
    assert data["trust"]["valley_halfwidth_deg"] > 0.05
    std = np.array([data["std_deg"][k] for k in ("yaw_deg", "pitch_deg", "roll_deg")])
    assert np.all(np.abs(e) <= 2.0 * std), (e, std)
    assert np.all(std >= t.linearised_std_deg - 1e-12)  # the linearised std is a floor
    # the same rule through the identity is the same std: the azimuth/tilt/swing std is that rule
    # through the Jacobian of azimuth/tilt/swing (shoreviz/matcher/trust.py mapped_std)
    ru = t.ambiguity.runner_up
    diff = None if ru is None else np.array([float(wrap_deg(ru[0] - r.corrected_deg[0])),
                                             ru[1] - r.corrected_deg[1], ru[2] - r.corrected_deg[2]])
    assert np.allclose(mapped_std(t, r.observability, np.eye(3), diff, DEFAULTS.trust), t.std_deg, rtol=1e-9)
    assert set(data["std_ats_deg"]) == {"azimuth_deg", "tilt_deg", "swing_deg"}
    assert all(v is not None and v > 0 for v in data["std_ats_deg"].values())
    # the recording holds the valley profiles as series, equal to the JSON's scan
    from rerun.chunk import RrdReader

    from shoreviz.recording import Recorder

    rrd = tmp_path / "quay.rrd"
    with Recorder(rrd) as rec:
        rr_result = correct(r.setup.photo, r.setup.chart, CorrectParams(shore_height_m=0.0, keep_image=False),
                            observers=[rec])
    store = RrdReader(rrd).store()
    for k, vl in enumerate(rr_result.trust.valleys):
        values = []
        for c in store.stream().filter(content=f"/trust/valley/{k}", has_timeline="valley_offset").to_chunks():
            col = c.to_record_batch().column("Scalars:scalars").to_pylist()
            values += [v[0] if isinstance(v, list) else v for v in col]
        assert np.allclose(sorted(values), sorted(vl.cost))
    # a tolerance wider than the valley (and than 4/3 of the std) makes the same answer ok
    tol = 2.0 * t.valley_halfwidth_deg + 3.0
    assert float(np.max(t.std_deg)) < 0.75 * tol
    wide = CorrectParams(shore_height_m=0.0, trust=dataclasses.replace(DEFAULTS.trust, tolerance_deg=tol))
    r2 = correct(r.setup.photo, r.setup.chart, wide)
    assert r2.trust.reasons == tuple(x for x in t.reasons if x not in ("wide_valley", "wide_std"))


@pytest.mark.slow
def test_gently_curved_shore_that_matches_is_ok(tmp_path):
    sc = curved_shore_scene(LAT, LON, 35.0, radius_m=150.0, seed=3)
    r, e = _run(tmp_path, "curved", sc, Pose(LAT, LON, 100.0, 120.0, 2.0, -1.0), (1.5, -0.8, 0.6))
    assert np.abs(e).max() <= 0.05
    assert r.status == "ok", (r.trust.reasons, [v.halfwidth_deg for v in r.trust.valleys])
    assert r.exit_code == 0
    assert r.trust.match_share >= 0.5
    assert not any(w.code == "low_match" for w in r.warnings)


def test_tolerance_must_be_positive():
    with pytest.raises(ValueError, match="tolerance"):
        TrustParams(tolerance_deg=0.0)


def _reference_sums(field, u, v, l2):
    """The cost's sums as they were computed before issue 20's fifth turn: numpy's masks on
    :func:`_bilinear`'s distances, NaN as l^2."""
    from shoreviz.matcher.trust import _bilinear

    d = _bilinear(field, u.reshape(-1), v.reshape(-1)).reshape(u.shape)
    d *= d
    return np.sum(np.fmin(d, np.float32(l2), out=d), axis=1)


@pytest.mark.parametrize("shape", [(1, 500), (9, 3000), (384, 600), (1, 40000), (40, 1200)])
def test_the_costs_reads_are_the_bilinear_distances_squared(shape):
    """The faster reads of the cost (OpenCV's masks, the maps in long rows, point by point)
    give the same sums, to the bit, as the numpy reads: off the photo, on its last pixel,
    next to pixels without content (-1), at NaN and infinite pixels."""
    from shoreviz.matcher.trust import ATTITUDE, Cost, _read_sq

    rng = np.random.default_rng(7)
    h, w = 300, 400
    field = rng.uniform(0.0, 12.0, (h, w)).astype(np.float32)
    field[rng.random((h, w)) < 0.05] = -1.0  # no content
    field[:, :20] = -1.0
    k, n = shape
    u = rng.uniform(-3.0, w + 2.0, shape).astype(np.float32)
    v = rng.uniform(-3.0, h + 2.0, shape).astype(np.float32)
    edge = [np.nan, np.inf, -np.inf, 0.0, w - 1.0, -1e-6, w - 1.0 + 1e-3, 1e30, -0.0]
    u.reshape(-1)[: len(edge)] = edge
    v.reshape(-1)[len(edge): 2 * len(edge)] = [x * (h - 1) / (w - 1) if np.isfinite(x) and abs(x) < 1e3 else x
                                               for x in edge]
    cost = Cost(np.zeros((n, 3), np.float32), None, field, 2.5, ATTITUDE)
    for l2 in (2.5 ** 2, 16.0, 1.7 ** 2):
        ref = _reference_sums(field, u, v, l2)
        got = cost._sums(u, v, l2)
        assert got.dtype == ref.dtype and np.array_equal(got, ref)
        d = np.ascontiguousarray(u), np.ascontiguousarray(v)
        sq = _read_sq(field, d[0], d[1], l2)
        assert sq.shape == shape and np.isfinite(sq).all() and float(sq.max()) <= np.float32(l2)



@pytest.mark.parametrize("shape", [(1, 500), (40, 1200)])
def test_the_reads_of_pixels_all_on_the_photo_skip_the_bounds_test_to_the_same_sums(shape):
    """Every pixel on the photo (its first and last rows and columns included): the bounds are
    checked once by the extremes, not pixel by pixel; the sums are the numpy reads', to the bit,
    next to pixels without content and at NaN pixels of the field."""
    from shoreviz.matcher.trust import ATTITUDE, Cost

    rng = np.random.default_rng(11)
    h, w = 300, 400
    field = rng.uniform(0.0, 12.0, (h, w)).astype(np.float32)
    field[rng.random((h, w)) < 0.05] = -1.0
    field[5, 5:50] = np.nan
    k, n = shape
    u = rng.uniform(0.0, w - 1.0, shape).astype(np.float32)
    v = rng.uniform(0.0, h - 1.0, shape).astype(np.float32)
    u.reshape(-1)[:4] = [0.0, w - 1.0, 0.0, w - 1.0]
    v.reshape(-1)[:4] = [0.0, h - 1.0, h - 1.0, 0.0]
    v.reshape(-1)[4:40] = 5.25
    cost = Cost(np.zeros((n, 3), np.float32), None, field, 2.5, ATTITUDE)
    for l2 in (2.5 ** 2, 16.0):
        ref = _reference_sums(field, u, v, l2)
        assert np.array_equal(cost._sums(u, v, l2), ref)
    u.reshape(-1)[7] = np.nan  # one pixel not a pixel: the pixel-by-pixel test again
    assert np.array_equal(cost._sums(u, v, 16.0), _reference_sums(field, u, v, 16.0))

class _Bowl:
    """A cost with a bent valley along the first axis (as a straight shore's), for the walk."""

    pose = __import__("shoreviz.cameras.pose", fromlist=["ATTITUDE"]).ATTITUDE

    def __call__(self, x):
        x = np.atleast_2d(np.asarray(x, dtype=float))
        a, b, c = x[:, 0], x[:, 1] - 0.3 * x[:, 0] ** 2, x[:, 2]
        return 400.0 + 1e5 * a ** 2 + 2e6 * (a ** 4) + 4e6 * b ** 2 + 9e6 * c ** 2


@pytest.mark.parametrize("scale", [1.0, 0.1, 20.0])
def test_the_walk_that_stops_at_the_rise_keeps_the_halfwidth(scale):
    """The valley walk stops at the first offset past the rise (``walk_rises`` 1): the half-width,
    read there, and the profile up to there are those of the walk to 4 rises."""
    from shoreviz.matcher.trust import valley

    bowl = _Bowl()
    ans = np.zeros(3)
    across = np.eye(3)[:, 1:]
    rise = 50.0 * scale
    kw = dict(across=across, across_step_deg=np.array([0.002, 0.002]))
    short = valley(bowl, ans, np.array([1.0, 0.0, 0.0]), 3.0, rise, stop_rises=1.0, **kw)
    long = valley(bowl, ans, np.array([1.0, 0.0, 0.0]), 3.0, rise, stop_rises=4.0, **kw)
    assert short.halfwidth_deg == long.halfwidth_deg and short.saturated == long.saturated
    assert len(short.offsets_deg) < len(long.offsets_deg)
    prof = dict(zip(long.offsets_deg.tolist(), long.cost.tolist()))
    assert all(prof[t] == s for t, s in zip(short.offsets_deg.tolist(), short.cost.tolist()))
    assert max(short.cost[short.offsets_deg > 0]) > rise and max(short.cost[short.offsets_deg < 0]) > rise
    with pytest.raises(ValueError, match="walk_rises"):
        TrustParams(walk_rises=0.5)


@pytest.mark.parametrize("kw", [{"scan_step_px": 0.0}, {"scan_step_px": -1.0}, {"scan_points": 0}])
def test_the_runner_up_scans_need_a_step_and_points(kw):
    with pytest.raises(ValueError, match="runner-up scans"):
        TrustParams(**kw)


@pytest.mark.parametrize("m", [1, 2, 7, 8, 250, 259])
def test_the_medians_comparisons_by_counting_are_the_medians(m):
    """The estimate's band compares medians by counting (no partition): the same answers as
    comparing :func:`median`'s values, ties in the middle of an even row included."""
    from shoreviz.matcher.score import median
    from shoreviz.matcher.trust import _median_above, _median_below

    rng = np.random.default_rng(m)
    a = np.round(rng.uniform(0.0, 4.0, (400, m)) * 2.0) / 2.0  # many equal values: ties at every bound
    for x in (0.0, 0.5, 1.0, 1.25, 2.0, 3.75, 4.0):
        med = median(a, axis=1)
        assert np.array_equal(_median_above(a, x), med > x)
        assert np.array_equal(_median_below(a, x), med < x)


def _scene_cost():
    """A cost on chart points a pinhole camera images at an answer, its field a smooth bowl."""
    from shoreviz.cameras.frame import FrameCamera
    from shoreviz.cameras.pose import pixels_at
    from shoreviz.matcher.trust import ATTITUDE, Cost

    cam = FrameCamera(1200, 800, 1000.0, 1010.0)
    ans = np.array([30.0, -60.0, 2.0])
    rng = np.random.default_rng(3)
    d = rng.normal(size=(20000, 3))
    pts = (100.0 * d / np.linalg.norm(d, axis=1)[:, None]).astype(np.float32)
    u, v = pixels_at(cam, ATTITUDE, pts, ans)
    keep = np.isfinite(u) & (u > 5) & (u < 1195) & (v > 5) & (v < 795)
    pts = pts[keep][:1500]
    yy, xx = np.mgrid[0:800, 0:1200]
    field = (np.hypot(xx - 600.3, yy - 400.7) % 9.0).astype(np.float32)  # a distance-like field
    return Cost(pts, cam, field, 4.0, ATTITUDE), ans


def test_the_costs_groups_read_at_once_are_each_groups_cost():
    """``Cost.each`` reads the field once for several groups of poses: each group's values are
    those of the cost called on it alone, to the bit, with the walk's local model and without."""
    cost, ans = _scene_cost()
    assert cost.n > 500
    rng = np.random.default_rng(4)
    groups = [ans[None] + rng.normal(scale=s, size=(k, 3)) for k, s in ((9, 0.01), (8, 0.02), (1, 0.0), (5, 0.3))]
    for c in (cost, cost.near(ans)):
        got = c.each(groups)
        assert [len(g) for g in got] == [9, 8, 1, 5]
        for g, s in zip(groups, got):
            assert np.array_equal(s, c(g))


def test_the_walks_in_step_are_the_walks_alone():
    """The valley walks go in step (all their sides' grids in one read): each valley is the one
    its walk alone gives, profile and half-width to the bit."""
    from shoreviz.matcher.trust import ValleySpec, valley, valleys

    cost, ans = _scene_cost()
    walk = cost.near(ans)
    evec = np.linalg.qr(np.array([[1.0, 0.2, 0.1], [0.3, 1.0, -0.2], [0.0, 0.4, 1.0]]))[0]
    step = np.array([0.01, 0.02, 0.015])
    rise = 0.5 * cost.n
    specs = [ValleySpec(evec[:, k], evec[:, [i for i in range(3) if i != k]], step[[i for i in range(3) if i != k]],
                        1.0) for k in range(2)]
    together = valleys(walk, ans, specs, 3.0, rise, 1.0)
    for spec, got in zip(specs, together):
        alone = valley(walk, ans, spec.direction, 3.0, rise, across=spec.across, across_step_deg=spec.across_step_deg,
                       metric=spec.metric, stop_rises=1.0)
        assert np.array_equal(got.offsets_deg, alone.offsets_deg) and np.array_equal(got.cost, alone.cost)
        assert got.halfwidth_deg == alone.halfwidth_deg and got.saturated == alone.saturated
        assert len(got.offsets_deg) >= 3


def test_the_first_distinct_poses_of_each_group_are_the_projected_ones():
    """The level candidates' first distinct poses, routed by the estimate's band and projected a
    few at a time in one batch for all groups, are those that projecting every pose gives."""
    cost, ans = _scene_cost()
    rng = np.random.default_rng(5)
    groups = [ans[None] + rng.normal(scale=s, size=(40, 3)) * rng.uniform(0, 1, (40, 1))
              for s in (0.05, 0.2, 0.5, 1.0, 0.02)]
    groups.append(np.zeros((0, 3)))
    thr = 6.0
    want = []
    for g in groups:
        far = np.flatnonzero(cost.displacements_px(g, ans) > thr) if len(g) else []
        want.append(int(far[0]) if len(far) else None)
    assert cost.first_distinct_each(groups, ans, thr) == want
    assert any(w is None for w in want) and sum(w is not None for w in want) >= 3


def test_moves_beyond_a_threshold_are_the_projected_medians_compared():
    """moves_beyond (the medians decided by counting) answers as displacements_px > threshold:
    at thresholds on the medians themselves (an even number of points: the mean of the middle
    two), and for poses that put points behind the camera (NaN moves, the rows one by one)."""
    cost, ans = _scene_cost()
    rng = np.random.default_rng(9)
    xs = ans[None] + rng.normal(scale=0.4, size=(60, 3))
    xs[:3] = ans[None] + np.array([[179.0, 0.0, 0.0], [120.0, 10.0, 0.0], [0.0, 89.0, 0.0]])  # points behind
    assert not np.isfinite(pixels_of(cost, xs[:3])).all()
    for c in (cost, cost.subset(cost.points[: cost.n - 1], cost.radius_px)):  # an odd and an even number of points
        for batch in (xs[3:], xs):  # every point imaged (the rows at once), and with the points behind (row by row)
            med = c.displacements_px(batch, ans)
            for thr in [0.5, 3.0, 10.0, 50.0, *med[-8:].tolist()]:
                assert np.array_equal(c.moves_beyond(batch, ans, thr), med > thr)


def pixels_of(cost, xs):
    from shoreviz.cameras.pose import pixels

    return np.stack(pixels(cost.camera, cost.pose, cost.points, xs * cost.scale))
