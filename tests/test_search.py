"""Search on synthetic edge maps drawn from the chart line at a known pose."""

import cv2
import numpy as np
import pytest

from shoreviz.camera import Camera
from shoreviz.edges import EdgeMap, distance_field
from shoreviz.projection import densify
from shoreviz.search import SearchParams, project_angles, search

CAM = Camera(1500, 1000, 1000.0, 1000.0)


def _scene(seed):
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 1, 40)
    # a curved coastline and a right-angled quay, 100 m below the camera, all within the
    # view whatever the yaw (the footprint is 150 m x 100 m)
    a = np.column_stack([-45 + 90 * t, 12 * np.sin(6 * t + seed) - 15, np.full_like(t, -100.0)])
    b = np.array([[-25, 40, -100.0], [-25, 12, -100.0], [20, 12, -100.0], [20, 40, -100.0]])
    pts = densify([a, b], 0.1)
    return pts.enu_m, rng


def _edges(points, angles, clutter_rng=None):
    u, v = project_angles(points, *angles, CAM)
    img = np.zeros((CAM.height_px, CAM.width_px), np.uint8)
    ok = np.isfinite(u)
    img[np.clip(np.rint(v[ok]).astype(int), 0, CAM.height_px - 1), np.clip(np.rint(u[ok]).astype(int), 0, CAM.width_px - 1)] = 255
    if clutter_rng is not None:
        for _ in range(30):
            x, y = clutter_rng.integers(0, CAM.width_px), clutter_rng.integers(0, CAM.height_px)
            cv2.rectangle(img, (int(x), int(y)), (int(x) + 40, int(y) + 25), 255, 1)
    valid = np.ones(img.shape, bool)
    return EdgeMap(edges=img, distance_px=distance_field(img, valid), valid=valid)


@pytest.mark.parametrize("method", ["robust", "paper"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_recovers_true_angles(method, seed):
    pts, rng = _scene(seed)
    truth = np.array([rng.uniform(0, 360), rng.uniform(-4, 4), rng.uniform(-4, 4)])
    init = truth + [rng.uniform(-2, 2), rng.uniform(-1, 1), rng.uniform(-1, 1)]
    em = _edges(pts, truth)
    its = list(search(pts, CAM, em, tuple(init), SearchParams(method=method)))
    assert len(its) == len([s for s in [3 / 2 ** i for i in range(12)] if s >= CAM.r_nom_deg])
    err = np.array([its[-1].yaw_deg, its[-1].pitch_deg, its[-1].roll_deg]) - truth
    err[0] = (err[0] + 180) % 360 - 180
    assert np.all(np.abs(err) < CAM.r_nom_deg), err  # to the angular resolution (0.057 deg)
    # the radius halves with sigma and the score falls as the line settles
    assert its[1].radius_px == pytest.approx(its[0].radius_px / 2)
    assert its[-1].n_found > 0.9 * its[-1].n_seeking
    assert its[0].candidates.shape == (125, 4)


def test_robust_keeps_several_candidates():
    pts, rng = _scene(4)
    truth = np.array([10.0, 1.0, -2.0])
    em = _edges(pts, truth, clutter_rng=rng)
    its = list(search(pts, CAM, em, (11.5, 0.2, -1.3), SearchParams(method="robust", keep_best=4)))
    assert len(its[1].candidates) > 125  # 4 parents expanded, duplicates removed
    err = np.array([its[-1].yaw_deg, its[-1].pitch_deg, its[-1].roll_deg]) - truth
    assert np.all(np.abs(err) < CAM.r_nom_deg), err  # to the angular resolution (0.057 deg)


def test_params_validation():
    with pytest.raises(ValueError):
        SearchParams(method="fast")
    with pytest.raises(ValueError):
        SearchParams(sigma_max_deg=0)
    assert SearchParams(method="paper").out_of_frame_mode == "drop"
    assert SearchParams().out_of_frame_mode == "neutral"


def test_score_angles_equals_the_plain_sum():
    """The vectorised scorer (remap gather, chunks) gives sum(min(d, l)^2) per candidate, with the
    out-of-frame cost for points off the photo or on pixels without image content."""
    from shoreviz.score import lookup_distance, scores
    from shoreviz.search import score_angles

    pts, rng = _scene(3)
    em = _edges(pts, (10.0, 0.5, -0.5), rng)
    dist = em.distance_px.copy()
    dist[:, :200] = -1.0  # no image content on the left (as off-photo)
    cands = np.array([(10.0, 0.5, -0.5)]) + rng.uniform(-8, 8, (37, 3))  # many points leave the photo
    p32 = pts[::7].astype(np.float32)
    got = score_angles(p32, cands, CAM, dist, 25.0, 300.0, chunk=5)
    want = []
    for c in cands:
        u, v = project_angles(p32, *c, CAM)
        want.append(scores(lookup_distance(dist, u, v)[None, :], 25.0, 300.0)[0])
    assert np.allclose(got, want, rtol=1e-5)
    assert len(set(np.round(want, 3))) > 30  # the candidates differ (the test is not vacuous)


def test_read_nearest_any_size():
    """More points than cv2.remap takes in one row (the paper method scores every chart point)."""
    from shoreviz.edges import read_nearest
    from shoreviz.score import lookup_distance

    rng = np.random.default_rng(0)
    field = rng.uniform(0, 50, (300, 400)).astype(np.float32)
    u = rng.uniform(-20, 420, (3, 40_001)).astype(np.float32)
    v = rng.uniform(-20, 320, (3, 40_001)).astype(np.float32)
    u[0, :5] = np.nan
    got = read_nearest(field, u, v)
    want = lookup_distance(field, u, v)
    assert got.shape == u.shape
    assert np.array_equal(np.where(np.isnan(want), -1.0, want), got)
