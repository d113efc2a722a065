"""Search on synthetic edge maps drawn from the chart line at a known pose."""

import cv2
import numpy as np
import pytest

from shoreviz.cameras import ATTITUDE, FrameCamera, pixels, pixels_at
from shoreviz.geo.projection import densify
from shoreviz.matcher.edges import EdgeMap, distance_field
from shoreviz.matcher.search import SearchParams, search

CAM = FrameCamera(1500, 1000, 1000.0, 1000.0)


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
    u, v = pixels_at(CAM, ATTITUDE, points, angles)
    img = np.zeros((CAM.height_px, CAM.width_px), np.uint8)
    ok = np.isfinite(u)
    rows = np.clip(np.rint(v[ok]).astype(int), 0, CAM.height_px - 1)
    img[rows, np.clip(np.rint(u[ok]).astype(int), 0, CAM.width_px - 1)] = 255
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


def _plain_nearest(field, u, v):
    """The field at the nearest pixel by plain indexing; NaN off the image or where field < 0."""
    h, w = field.shape
    with np.errstate(invalid="ignore"):
        ui, vi = np.rint(u), np.rint(v)
        inside = (ui >= 0) & (ui <= w - 1) & (vi >= 0) & (vi <= h - 1)
    d = field[np.where(inside, vi, 0).astype(int), np.where(inside, ui, 0).astype(int)]
    return np.where(inside & (d >= 0), d, np.nan)


def test_score_params_equals_the_plain_sum():
    """The vectorised scorer (remap gather, chunks) gives sum(min(d, l)^2) per candidate, with the
    out-of-frame cost for points off the photo or on pixels without image content."""
    from shoreviz.matcher.score import scores
    from shoreviz.matcher.search import score_params

    pts, rng = _scene(3)
    em = _edges(pts, (10.0, 0.5, -0.5), rng)
    dist = em.distance_px.copy()
    dist[:, :200] = -1.0  # no image content on the left (as off-photo)
    cands = np.array([(10.0, 0.5, -0.5)]) + rng.uniform(-8, 8, (37, 3))  # many points leave the photo
    p32 = pts[::7].astype(np.float32)
    got = score_params(p32, cands, CAM, dist, 25.0, 300.0, chunk=5)
    want = []
    for c in cands:
        u, v = pixels_at(CAM, ATTITUDE, p32, c)
        want.append(scores(_plain_nearest(dist, u, v)[None, :], 25.0, 300.0)[0])
    assert np.allclose(got, want, rtol=1e-5)
    assert len(set(np.round(want, 3))) > 30  # the candidates differ (the test is not vacuous)


def test_read_nearest_any_size():
    """More points than cv2.remap takes in one row (the paper method scores every chart point)."""
    from shoreviz.matcher.edges import read_nearest

    rng = np.random.default_rng(0)
    field = rng.uniform(0, 50, (300, 400)).astype(np.float32)
    u = rng.uniform(-20, 420, (3, 40_001)).astype(np.float32)
    v = rng.uniform(-20, 320, (3, 40_001)).astype(np.float32)
    u[0, :5] = np.nan
    got = read_nearest(field, u, v)
    want = _plain_nearest(field, u, v)
    assert got.shape == u.shape
    assert np.isfinite(want).sum() > 90_000 and np.isnan(want).sum() > 1_000  # both cases occur
    assert np.array_equal(np.where(np.isnan(want), -1.0, want), got)
    small_u, small_v = u[:, :700].reshape(3, 700), v[:, :700]  # a (K, N) map passed to remap as it is
    assert np.array_equal(read_nearest(field, small_u, small_v), got[:, :700])


# a distorted camera like the paper's (barrel distortion, decentring), so the model is not trivial
DIST_CAM = FrameCamera(1500, 1000, 1000.0, 1000.0, k1=-0.12, k2=0.05, k3=-0.01, p1=0.001, p2=-0.0005)


def test_local_pixel_model_is_second_order():
    """The per-point local model reproduces the exact projection to a small fraction of a pixel at
    fine steps, and its error shrinks like sigma^3 (it omits only third-order terms)."""
    from shoreviz.matcher.search import _geometry, local_design, local_pixel_model

    corners = _geometry(3)[2]

    pts, rng = _scene(5)
    p32 = pts[::5].astype(np.float32)
    centre = np.array([30.0, 2.0, -1.5])
    worst = []
    for sigma in (4.0, 2.0, 1.0, 0.5, 0.1):
        mu, mv = local_pixel_model(p32, centre, sigma, DIST_CAM)
        offs = np.vstack([sigma * corners, rng.uniform(-sigma, sigma, (40, 3))])
        ue, ve = pixels(DIST_CAM, ATTITUDE, p32, centre + offs)
        a = local_design(offs)
        inside = (ue >= 0) & (ue < DIST_CAM.width_px) & (ve >= 0) & (ve < DIST_CAM.height_px)
        assert inside.sum() > 0.5 * inside.size
        worst.append(float(np.max(np.hypot(a @ mu - ue, a @ mv - ve)[inside])))
    assert worst[-1] < 0.01, worst
    assert worst[0] > 0.25, worst  # the coarse step is not within the tolerance: the check has work to do
    # third order: halving sigma divides the error by about 8 until float32 rounding (~1e-3 px) is reached
    assert worst[1] < worst[0] / 5 and worst[2] < worst[1] / 5, worst


@pytest.mark.parametrize("sigma", [0.05, 0.2, 1.5])
def test_level_scores_from_the_local_model_match_exact_projection(sigma):
    """_score_level with the local model gives the exact projection's scores up to the odd point
    read at a neighbouring pixel, ranks alike, and falls back to exact projection where the model
    misses its tolerance."""
    from shoreviz.matcher.search import _geometry, _score_level, score_params

    offsets = _geometry(3)[3]

    pts, rng = _scene(6)
    truth = np.array([20.0, 1.0, -1.0])
    u, v = pixels_at(DIST_CAM, ATTITUDE, pts, truth)
    img = np.zeros((DIST_CAM.height_px, DIST_CAM.width_px), np.uint8)
    ok = np.isfinite(u) & (u >= 0) & (u <= DIST_CAM.width_px - 1) & (v >= 0) & (v <= DIST_CAM.height_px - 1)
    img[np.rint(v[ok]).astype(int), np.rint(u[ok]).astype(int)] = 255
    dist = distance_field(img)
    parents = truth + sigma * rng.uniform(-1, 1, (3, 3))
    cand = (parents[:, None, :] + sigma * offsets[None]).reshape(-1, 3)
    owner = np.repeat(np.arange(3), len(offsets))
    p32 = pts[::9].astype(np.float32)
    radius = 0.75 * sigma / DIST_CAM.r_nom_deg
    want = score_params(p32, cand, DIST_CAM, dist, radius, 50.0)
    assert np.ptp(want) > 0.1 * want.min()  # the candidates differ
    got = _score_level(p32, parents, cand, owner, sigma, DIST_CAM, dist, radius, 50.0, SearchParams())
    assert not np.array_equal(got, want)  # the model was used
    # a point read at a neighbouring pixel changes its capped cost by at most l^2: at most 1% of them do
    flips = 0.01 * len(p32) * radius ** 2
    assert np.max(np.abs(got - want)) <= flips
    assert want[np.argmin(got)] - want.min() <= flips < 0.1 * np.ptp(want)
    strict = _score_level(p32, parents, cand, owner, sigma, DIST_CAM, dist, radius, 50.0,
                          SearchParams(local_tol_px=1e-6))
    assert np.array_equal(strict, want)  # no model meets 1e-6 px: every candidate projected exactly
    off = _score_level(p32, parents, cand, owner, sigma, DIST_CAM, dist, radius, 50.0, SearchParams(local_model=False))
    assert np.array_equal(off, want)


def test_search_with_and_without_local_model_agree():
    pts, rng = _scene(7)
    truth = np.array([200.0, -1.0, 2.0])
    em = _edges(pts, truth, clutter_rng=rng)
    runs = [list(search(pts, CAM, em, (201.2, -0.4, 1.3), SearchParams(local_model=lm)))[-1] for lm in (True, False)]
    a, b = ((r.yaw_deg, r.pitch_deg, r.roll_deg) for r in runs)
    assert np.allclose(a, b, atol=1e-9)
    assert np.all(np.abs(np.array(a) - truth) < CAM.r_nom_deg)
