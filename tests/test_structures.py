"""Line-charted structures: two-sided model, widths from the chart or estimated from the photo."""

import dataclasses

import cv2
import numpy as np
import pytest
import shapely

from shoreviz.cameras import ATTITUDE, FrameCamera, pixels_at
from shoreviz.drone.structures import (
    NOMINAL_SIDE_UNCERTAINTY,
    NOMINAL_WIDTH_M,
    WidthFit,
    WidthParams,
    estimate_width,
    estimate_widths,
    is_two_sided,
    model_structures,
)
from shoreviz.matcher.edges import EdgeMap, blur, detect_edges, distance_field
from shoreviz.matcher.refine import refine
from shoreviz.matcher.search import SearchParams, search
from shoreviz.sources.chart import ShorelineFeature

CAM = FrameCamera(2400, 1600, 2000.0, 2000.0)  # 100 m up: 5 cm per pixel
DZ = -100.0
GSD = 100.0 / 2000.0
TRUTH = (25.0, 0.8, -0.6)


def _feature(kind="SLCONS", from_polygon=False, **attrs):
    return ShorelineFeature(shapely.LineString([(0, 0), (1, 1)]), kind, attrs, from_polygon)


def _enu(xy):
    xy = np.asarray(xy, dtype=float)
    return np.column_stack([xy, np.full(len(xy), DZ)])


def _render(polygons, angles, rng_seed=0):
    """Ground polygons (ENU metres, z = DZ) drawn supersampled 8x: unbiased edges."""
    s = 8
    big = np.full((CAM.height_px * s, CAM.width_px * s), 50, np.uint8)
    for poly, grey in polygons:
        ring = np.asarray(shapely.Polygon(poly).exterior.segmentize(0.2).coords)
        u, v = pixels_at(CAM, ATTITUDE, _enu(ring), angles)
        ok = np.isfinite(u)
        hi = np.round(((np.column_stack([u[ok], v[ok]]) + 0.5) * s - 0.5) * 16).astype(np.int32)
        cv2.fillPoly(big, [hi], grey, lineType=cv2.LINE_8, shift=4)
    img = cv2.resize(big, (CAM.width_px, CAM.height_px), interpolation=cv2.INTER_AREA)
    noise = np.random.default_rng(rng_seed).normal(0, 2, img.shape)
    return np.clip(img + noise, 0, 255).astype(np.uint8)


def _edge_map(img):
    b = blur(img)
    e = detect_edges(img, blurred=b)
    valid = np.ones(e.shape, bool)
    return EdgeMap(edges=e, distance_px=distance_field(e, valid), valid=valid, blurred=b)


def _pier(x0, y0, x1, y1, width):
    return shapely.LineString([(x0, y0), (x1, y1)]).buffer(width / 2, cap_style="flat")


# ---------------------------------------------------------------- the model
def test_two_sided_categories():
    assert is_two_sided(_feature(CATSLC=4))  # pier
    assert is_two_sided(_feature(CATSLC=1))  # breakwater
    assert is_two_sided(_feature())  # SLCONS without a category
    assert not is_two_sided(_feature(CATSLC=10))  # sea wall: one face
    assert not is_two_sided(_feature(CATSLC=6))  # wharf
    assert not is_two_sided(_feature(CATSLC=4, from_polygon=True))  # polygon: its outline
    assert not is_two_sided(_feature("COALNE"))


def test_model_splits_piers_from_quay_faces():
    coast = _enu([(-100, 0), (100, 0)])
    quay = _enu([(-50, 0.3), (50, 0.3)])  # on the land border: one edge
    pier = _enu([(0, 0), (0, 60)])  # stands out into the water
    wall = _enu([(-60, 30), (-20, 30)])  # a sea wall off the border: one edge
    feats = [_feature("COALNE"), _feature(CATSLC=4), _feature(CATSLC=4, HORWID=6.5), _feature(CATSLC=10)]
    m = model_structures(feats, [coast, quay, pier, wall], [], 0.5)
    assert [s.index for s in m.structures] == [2]
    (w,) = m.initial_widths()
    assert (w.source, w.width_m) == ("chart", 6.5)
    feats[2] = _feature(CATSLC=4)
    (w,) = model_structures(feats, [coast, quay, pier, wall], [], 0.5).initial_widths()
    assert (w.source, w.width_m) == ("nominal", NOMINAL_WIDTH_M[4])
    assert w.side_uncertainty_m == pytest.approx(NOMINAL_SIDE_UNCERTAINTY * w.width_m)
    assert not model_structures(feats, [coast, quay, pier, wall], [], 0.5, model="centre").structures


def test_sides_at_half_width_and_fixed_layout():
    feats = [_feature(CATSLC=4)]
    m = model_structures(feats, [_enu([(0, 0), (30, 40)])], [], 0.5)
    (s,) = m.structures
    p1 = m.points()
    p2 = m.points((dataclasses.replace(m.initial_widths()[0], width_m=7.0),))
    assert len(p1) == len(p2) == 2 * len(s.centre_enu)
    assert np.array_equal(p1.line_id, p2.line_id)
    line = shapely.LineString(s.centre_enu[:, :2])
    d = np.array([line.distance(shapely.Point(p)) for p in p2.enu_m[:, :2]])
    assert np.allclose(d, 3.5, atol=1e-6)


# ---------------------------------------------------------------- the estimate
@pytest.fixture(scope="module")
def harbour():
    """A straight coast, two piers (4.2 m and 2.3 m wide) with boats alongside one side."""
    land = shapely.Polygon([(-150, -120), (150, -120), (150, -20), (-150, -20)])
    p1, p2 = _pier(-30, -20, -30, 50, 4.2), _pier(35, -20, 45, 45, 2.3)
    boats = [shapely.box(-27.9 + 0.5, 0, -27.9 + 0.5 + 4.0, 18),  # 0.5 m off the east side, 4 m beam
             shapely.box(-32.1 - 0.6 - 3.0, 25, -32.1 - 0.6, 40)]
    img = _render([(land, 170), (p1, 200), (p2, 190)] + [(b, 240) for b in boats], TRUTH)
    coast = _enu([(-150, -20), (150, -20)])
    feats = [_feature("COALNE"), _feature(CATSLC=4), _feature(CATSLC=4)]
    lines = [coast, _enu([(-30, -20), (-30, 50)]), _enu([(35, -20), (45, 45)])]
    return _edge_map(img), model_structures(feats, lines, [], GSD)


@pytest.mark.parametrize("k, width", [(0, 4.2), (1, 2.3)])
def test_width_estimated_past_boats(harbour, k, width):
    em, model = harbour
    est = estimate_width(model.structures[k], TRUTH, CAM, em.distance_px, GSD, 3.0)
    assert est is not None and est.support > 0.8
    assert est.width_m == pytest.approx(width, abs=0.1)


def test_width_estimate_tolerates_pose_error(harbour):
    em, model = harbour
    off = (TRUTH[0] + 0.05, TRUTH[1] - 0.03, TRUTH[2] + 0.03)  # ~1.5-2.5 m on the ground
    est = estimate_width(model.structures[0], off, CAM, em.distance_px, GSD, 60.0)
    assert est is not None and est.width_m == pytest.approx(4.2, abs=1.0)


def test_one_sided_edges_give_no_width():
    """A pier-shaped line with an edge on one side only (a quay face, a single boat) is not a width."""
    img = _render([(shapely.Polygon([(-150, -100), (150, -100), (150, 2.0), (-150, 2.0)]), 180)], TRUTH)
    em = _edge_map(img)
    model = model_structures([_feature(CATSLC=4)], [_enu([(-60, 0), (60, 0)])], [], GSD)
    fit = WidthFit(model, CAM, em.distance_px, GSD)
    fit.update(TRUTH, 3.0)
    (w,) = fit.widths
    assert w.source == "nominal" and w.width_m == NOMINAL_WIDTH_M[4]
    assert w.support is not None and w.support < WidthParams().min_support


def _search_and_refine(em, model, params: WidthParams):
    fit = WidthFit(model, CAM, em.distance_px, GSD, params)
    p = fit.points()
    start = (TRUTH[0] - 1.2, TRUTH[1] + 0.6, TRUTH[2] - 0.5)
    its = list(search(p.enu_m, CAM, em, start, SearchParams(), uncertainty_px=p.uncertainty_m / GSD, refit=fit))
    last = its[-1]
    p = fit.points()
    assert len(last.points_enu) == len(p)  # the side points moved, not their number
    r = refine(p.enu_m, CAM, em, (last.yaw_deg, last.pitch_deg, last.roll_deg), uncertainty_px=p.uncertainty_m / GSD)
    return fit, last, np.array(r.solution) - TRUTH


def test_search_with_width_fit_recovers_angles_and_widths(harbour):
    em, model = harbour
    fit, last, err = _search_and_refine(em, model, WidthParams())
    grid_err = np.array([last.yaw_deg, last.pitch_deg, last.roll_deg]) - TRUTH
    assert np.all(np.abs(grid_err) <= last.sigma_deg), grid_err  # within the last level's step range
    assert np.all(np.abs(err) < 0.005), err
    assert [w.width_m for w in fit.widths] == pytest.approx([4.2, 2.3], abs=0.15)
    assert all(w.source == "photo" for w in fit.widths) and fit.history


def test_nominal_widths_fail_this_scene(harbour):
    """The same scene at the nominal 3 m: the sides of the 4.2 m pier pull the answer off."""
    em, model = harbour
    _, _, err = _search_and_refine(em, model, WidthParams(estimate=False))
    assert np.max(np.abs(err)) > 0.05


def test_batched_estimates_equal_single_ones(harbour):
    em, model = harbour
    s0, s1 = model.structures
    batch = estimate_widths([s0, s1], TRUTH, CAM, em.distance_px, GSD, 5.0)
    single = [estimate_width(s, TRUTH, CAM, em.distance_px, GSD, 5.0) for s in (s0, s1)]
    assert batch == single and all(b is not None for b in batch)


def test_row_of_piers_gives_each_its_own_width():
    """Parallel piers 12 m apart: the middle one's sides at +-(12 - w/2) also meet edges on
    both sides (its neighbours'); the narrowest good match is its own width."""
    xs = (-24.0, -12.0, 0.0, 12.0, 24.0)
    land = shapely.Polygon([(-150, -120), (150, -120), (150, -20), (-150, -20)])
    img = _render([(land, 170)] + [(_pier(x, -20, x, 40, 3.1), 205) for x in xs], TRUTH)
    em = _edge_map(img)
    model = model_structures([_feature(CATSLC=4)], [_enu([(0.0, -20), (0.0, 40)])], [], GSD)
    est = estimate_width(model.structures[0], TRUTH, CAM, em.distance_px, GSD, 3.0)
    assert est is not None and est.width_m == pytest.approx(3.1, abs=0.1)


def test_a_wrong_earlier_estimate_does_not_stick(harbour):
    """Every estimate scans all widths: a width once taken from the wrong edges (a coarse
    level's boats or neighbours) is not kept just because it came first."""
    em, model = harbour
    fit = WidthFit(model, CAM, em.distance_px, GSD)
    fit.widths = tuple(dataclasses.replace(w, width_m=11.0, source="photo", side_uncertainty_m=0.01)
                       for w in fit.widths)
    fit.update(TRUTH, 3.0)
    assert [w.width_m for w in fit.widths] == pytest.approx([4.2, 2.3], abs=0.1)
