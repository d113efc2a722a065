"""Water/land edges (shoreviz/matcher/water.py): the land side voted from the colours, and only
the R-B edges whose colour rises landward kept.

The scene: blue water on the right, yellow sand in the middle, a grey building block on the
left whose front runs parallel to the beach (the trap of the real Narrabeen frames: its edge
is as long and as straight as the shoreline, with sand on its *seaward* side)."""

import numpy as np
import pytest

from shoreviz.matcher.edges import EdgeParams, edge_map_from_image
from shoreviz.matcher.water import is_colour, land_side, red_minus_blue, water_edge_map

H, W = 300, 400
SHORE_X, FRONT_X = 250, 120  # water x > 250, sand 120..250, building x < 120


def scene(seed=0) -> np.ndarray:
    img = np.empty((H, W, 3), np.uint8)
    img[:, :] = (170, 120, 60)  # BGR water: blue
    img[:, :SHORE_X] = (90, 170, 200)  # sand: yellow
    img[:, :FRONT_X] = (120, 120, 125)  # building: grey
    rng = np.random.default_rng(seed)
    return np.clip(img + rng.normal(0, 3, img.shape), 0, 255).astype(np.uint8)


def line(x: float, n: int = 200) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    v = np.linspace(10, H - 10, n)
    return np.full(n, float(x)), v, np.zeros(n, np.int64)


def test_colour_or_grey():
    assert is_colour(scene())
    grey = np.repeat(scene()[..., :1], 3, axis=2)
    assert not is_colour(grey)
    assert not is_colour(scene()[..., 0])


@pytest.mark.parametrize("start_x", [SHORE_X, SHORE_X - 60, SHORE_X + 60, FRONT_X + 20])
def test_land_side_from_a_start_off_the_shore(start_x):
    # the line's normal (-dv, du) points to -x for a line drawn downwards; land is -x
    rb = red_minus_blue(scene(), 3.0)
    u, v, lid = line(start_x)
    side = land_side(rb, u, v, lid, reach_px=150.0)
    assert side.agreement > 0.9
    assert np.all(side.normal_u < -0.99)  # landward = towards the sand, whatever the start


def test_the_building_front_is_dropped_and_the_shore_kept():
    img = scene()
    grey_map = edge_map_from_image(img[..., 1], EdgeParams())
    u, v, lid = line(SHORE_X - 40)
    water, side = water_edge_map(img, grey_map, u, v, lid, 150.0, EdgeParams(source="water"))
    assert water is not None and side is not None
    cols = np.flatnonzero(water.edges[50:250].any(axis=0))
    assert cols.size and np.all(np.abs(cols - SHORE_X) <= 3), cols  # only the water/sand boundary
    # the grey Canny sees both, with a strong building front
    grey_cols = np.flatnonzero(edge_map_from_image(img, EdgeParams(canny_low=20, canny_high=40)).edges.any(axis=0))
    assert np.any(np.abs(grey_cols - FRONT_X) <= 3)
    assert water.distance_px[150, SHORE_X] <= 1.5 and water.distance_px[150, FRONT_X] > 100


def test_a_line_in_the_water_does_not_decide():
    # the chart line far out in uniform water: no water/land step within reach, no vote
    img = scene()
    img[:, :] = (170, 120, 60)
    img = np.clip(img + np.random.default_rng(1).normal(0, 3, img.shape), 0, 255).astype(np.uint8)
    grey_map = edge_map_from_image(img[..., 1], EdgeParams())
    u, v, lid = line(200)
    water, side = water_edge_map(img, grey_map, u, v, lid, 100.0, EdgeParams(source="water"))
    assert water is None and side is not None and side.agreement < 0.7


def test_grey_photo_gives_no_water_map():
    img = np.repeat(scene()[..., :1], 3, axis=2)
    grey_map = edge_map_from_image(img[..., 0], EdgeParams())
    u, v, lid = line(SHORE_X)
    water, side = water_edge_map(img, grey_map, u, v, lid, 150.0, EdgeParams(source="water"))
    assert water is None and side is None


def test_bad_source_is_an_error():
    with pytest.raises(ValueError, match="edge source"):
        EdgeParams(source="colour")
