"""shoreviz.matcher.edges: the sampled neutral cost the search uses, and ``read_nearest`` against plain indexing."""

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shoreviz.matcher.edges import OUTSIDE, EdgeMap, NeutralCost, distance_field, read_nearest
from shoreviz.matcher.score import NeutralCost as ScoreNeutralCost
from shoreviz.matcher.score import neutral_cost, out_of_frame_cost

RADII = np.arange(1, 151, dtype=float)


def _field(h: int, w: int, n_lines: int, seed: int) -> np.ndarray:
    """A distance field like a photo's: random edge segments, a wide band without edges (distances
    beyond 150 px), and an undistortion-like border of OUTSIDE pixels."""
    rng = np.random.default_rng(seed)
    edges = np.zeros((h, w), np.uint8)
    for _ in range(n_lines):
        x0, y0, a, length = rng.uniform(0, w), rng.uniform(0, h), rng.uniform(0, np.pi), rng.uniform(5, 200)
        cv2.line(edges, (int(x0), int(y0)), (int(x0 + length * np.cos(a)), int(y0 + length * np.sin(a))), 255, 1)
    edges[:, int(0.6 * w):] = 0
    yy, xx = np.mgrid[:h, :w]
    valid = ((xx - w / 2) / (0.62 * w)) ** 2 + ((yy - h / 2) / (0.62 * h)) ** 2 < 1
    edges[~valid] = 0
    return distance_field(edges, valid)


@pytest.fixture(scope="module")
def field():
    f = _field(912, 1368, 300, seed=0)
    assert f.max() > 2 * RADII[-1] and (f == OUTSIDE).mean() > 0.01  # radii below and beyond, OUTSIDE pixels
    return f


def test_neutral_cost_is_reexported_by_score():
    assert ScoreNeutralCost is NeutralCost


def test_neutral_cost_every_pixel_equals_the_expectation(field):
    """With every pixel in the sample, the sorted-prefix-sum answer is the exact mean of min(d, l)^2."""
    nc = NeutralCost(field, stride=1)
    radii = np.concatenate([RADII, [0.25, 0.5, 1.5, np.sqrt(2), 2.2360679, 99.9, 149.75]])
    got = np.array([nc(r) for r in radii])
    want = np.array([neutral_cost(field, r, stride=1) for r in radii])
    assert np.allclose(got, want, rtol=1e-9, atol=0)


@pytest.mark.parametrize("stride", [2, 3, 5])
def test_neutral_cost_stride_samples_the_same_grid(field, stride):
    """A given stride samples exactly the pixels ``score.neutral_cost`` does with that stride."""
    nc = NeutralCost(field, stride=stride)
    got = np.array([nc(r) for r in RADII])
    want = np.array([neutral_cost(field, r, stride=stride) for r in RADII])
    assert np.allclose(got, want, rtol=1e-9, atol=0)


@pytest.mark.parametrize("shape, n_lines, seed", [((912, 1368), 300, 0), ((600, 800), 50, 2)])
def test_search_neutral_cost_matches_all_pixels(shape, n_lines, seed):
    """The cost the search uses (``EdgeMap.neutral``: about 100 000 sampled pixels) against the exact
    expectation over every pixel, at radii 1..150 px: within 0.25% (measured: <= 0.14%)."""
    f = _field(*shape, n_lines, seed)
    em = EdgeMap(edges=np.zeros(f.shape, np.uint8), distance_px=f, valid=f >= 0)
    assert f.size > 4 * 100_000  # the sample is a strict subset (stride >= 2)
    got = np.array([em.neutral(r) for r in RADII])
    want = np.array([neutral_cost(f, r, stride=1) for r in RADII])
    rel = np.abs(got / want - 1)
    assert rel.max() < 2.5e-3, (rel.max(), RADII[rel.argmax()])
    assert rel.max() > 0  # a sample, not every pixel (the test is not the one above)
    # the search asks for it through out_of_frame_cost
    assert out_of_frame_cost("neutral", f, 37.0, neutral=em.neutral) == em.neutral(37.0)


def test_neutral_cost_edge_cases():
    # no pixels, or no pixel with image content: every out-of-frame point costs l^2 (like score.neutral_cost)
    for empty in (np.zeros((0, 0), np.float32), np.zeros((0, 7), np.float32),
                  np.full((50, 60), OUTSIDE, np.float32)):
        nc = NeutralCost(empty)
        for r in (0.0, 1.0, 7.5, 150.0):
            assert nc(r) == r * r
            if empty.size:
                assert neutral_cost(empty, r, stride=1) == r * r
    # a radius beyond the largest distance: the plain mean of d^2 over pixels with content, for any such radius
    rng = np.random.default_rng(5)
    f = rng.uniform(0, 40, (90, 70)).astype(np.float32)
    f[:10] = OUTSIDE
    mean_sq = float(np.mean(f[f >= 0].astype(np.float64) ** 2))
    nc = NeutralCost(f)
    for r in (float(f.max()), 40.0, 41.0, 150.0, 1e6):
        assert nc(r) == pytest.approx(mean_sq, rel=1e-12)
    assert nc(0.0) == 0.0
    # one pixel with content
    one = np.full((4, 4), OUTSIDE, np.float32)
    one[2, 3] = 3.0
    assert [NeutralCost(one)(r) for r in (1.0, 3.0, 5.0)] == [1.0, 9.0, 9.0]
    # a constant field: l^2 below the constant, the constant^2 above
    c = np.full((40, 40), 10.0, np.float32)
    assert NeutralCost(c)(3.0) == pytest.approx(9.0) and NeutralCost(c)(30.0) == pytest.approx(100.0)


# --------------------------------------------------------------------------- read_nearest


def _nearest_by_indexing(field: np.ndarray, u, v, off_image: float) -> np.ndarray:
    """The field at the nearest pixel (round half to even, in float32 as read_nearest takes them),
    ``off_image`` where that pixel is not on the image or a coordinate is NaN: plain numpy indexing."""
    h, w = field.shape
    u = np.asarray(u, np.float32).astype(np.float64)
    v = np.asarray(v, np.float32).astype(np.float64)
    with np.errstate(invalid="ignore"):
        ui, vi = np.rint(u), np.rint(v)
        inside = (ui >= 0) & (ui <= w - 1) & (vi >= 0) & (vi <= h - 1)
    out = np.full(u.shape, off_image, np.float32)
    out[inside] = field[vi[inside].astype(int), ui[inside].astype(int)]
    return out


SPECIAL = [np.nan, np.inf, -np.inf, -0.5, 0.5, -0.49, 1e9, -1e9, 40_000.0, -40_000.0]


@st.composite
def _nearest_case(draw):
    h, w = draw(st.integers(1, 40)), draw(st.integers(1, 40))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    field = rng.uniform(-1, 100, (h, w)).astype(np.float32)
    shape = draw(st.sampled_from([(), (0,), (1,), (7,), (3, 0), (4, 5), (2, 3, 4), (16_385,), (3, 6_000),
                                  (2, 16_384), (1, 20_000), (40_000,)]))
    n = int(np.prod(shape))
    # coordinates around the image, half of them on exact half-pixel ties
    u = rng.uniform(-3, w + 3, n)
    v = rng.uniform(-3, h + 3, n)
    ties = rng.random(n) < 0.5
    u[ties] = np.round(u[ties] * 2) / 2
    v[ties] = np.round(v[ties] * 2) / 2
    # a few special values drawn by hypothesis at drawn places
    if n:
        for _ in range(draw(st.integers(0, 6))):
            i = draw(st.integers(0, n - 1))
            which = draw(st.sampled_from(["u", "v"]))
            (u if which == "u" else v)[i] = draw(st.sampled_from(SPECIAL))
    off = draw(st.sampled_from([-1.0, 0.0, 12345.0, float(OUTSIDE)]))
    return field, u.reshape(shape), v.reshape(shape), off


@settings(max_examples=60, deadline=None)
@given(_nearest_case())
def test_read_nearest_equals_indexing(case):
    field, u, v, off = case
    got = read_nearest(field, u, v, off_image=off)
    assert got.shape == np.shape(u) and got.dtype == np.float32
    assert np.array_equal(got, _nearest_by_indexing(field, u, v, off))


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 30), st.integers(1, 30),
       st.lists(st.tuples(st.floats(allow_nan=True, allow_infinity=True, width=32),
                          st.floats(allow_nan=True, allow_infinity=True, width=32)), max_size=30))
def test_read_nearest_any_float_coordinates(h, w, points):
    """Any float32 coordinates at all (hypothesis' own choice: subnormals, huge values, -0.0, ties)."""
    field = np.arange(h * w, dtype=np.float32).reshape(h, w)
    u = np.array([p[0] for p in points], np.float32)
    v = np.array([p[1] for p in points], np.float32)
    assert np.array_equal(read_nearest(field, u, v), _nearest_by_indexing(field, u, v, -1.0))
    if len(points):  # and as a 2-D map (the search's (K, N) layout)
        assert np.array_equal(read_nearest(field, u[None, :], v[None, :]),
                              _nearest_by_indexing(field, u[None, :], v[None, :], -1.0))


def test_line_contrast_is_the_lines_gradient_over_the_images():
    """A vertical step of C grey levels in noise of sigma 4: the ratio of the strongest gradient
    next to the step's pixels to the image's median gradient grows with C, and is NaN without
    points on the valid pixels."""
    import math

    from shoreviz.matcher.edges import edge_map_from_image, line_contrast

    rng = np.random.default_rng(1)
    ratios = []
    for c in (10.0, 30.0, 120.0):
        img = np.full((200, 200), 80.0) + rng.normal(0.0, 4.0, (200, 200))
        img[:, 100:] += c
        em = edge_map_from_image(np.clip(img, 0, 255).astype(np.uint8))
        v = np.arange(20.0, 180.0)
        ratios.append(line_contrast(em, np.full(len(v), 99.5), v))
        # the step's gradient: 4 c (the L1 Sobel of a step, blurred a little) over the noise's
        assert line_contrast(em, np.full(len(v), 40.0), v) < 0.5 * ratios[-1] or c == 10.0
    assert ratios[0] < ratios[1] < ratios[2]
    assert ratios[2] > 10 * ratios[0] / 3
    assert math.isnan(line_contrast(em, np.array([-5.0]), np.array([-5.0])))
