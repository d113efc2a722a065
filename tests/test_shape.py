"""Shape measures on known shapes, and independence from digitisation density."""

import math

import numpy as np
import pytest
import shapely

from shoreviz.drone.shape import check_shape

GSD = 0.03  # m per pixel (~110 m above the water with the paper's camera)
FOOT = shapely.box(-80, -55, 80, 55)


def line(n=2):
    return [np.column_stack([np.linspace(-70, 70, n), np.linspace(-10, 12, n)])]


def right_angle(n=2):
    a = np.column_stack([np.linspace(-60, 0, n), np.zeros(n)])
    b = np.column_stack([np.zeros(n), np.linspace(0, 45, n)])
    return [np.vstack([a, b[1:]])]


def arc(n=40, radius=60.0, turn_deg=90.0):
    t = np.radians(np.linspace(0, turn_deg, n))
    return [np.column_stack([radius * np.cos(t) - 30, radius * np.sin(t) - 40])]


def zigzag(n_per=2, teeth=8, amp=6.0):
    xs = np.linspace(-70, 70, teeth + 1)
    ys = np.where(np.arange(teeth + 1) % 2 == 0, -amp, amp)
    pts = np.column_stack([xs, ys])
    out = [pts[0]]
    for p, q in zip(pts[:-1], pts[1:], strict=True):
        for s in np.linspace(0, 1, n_per)[1:]:
            out.append(p + s * (q - p))
    return [np.array(out)]


def densify(lines, factor):
    """The same polylines with ``factor`` times the vertices (every original vertex kept)."""
    out = []
    for xy in lines:
        pts = [xy[0]]
        for p, q in zip(xy[:-1], xy[1:], strict=True):
            for s in np.linspace(0, 1, factor + 1)[1:]:
                pts.append(p + s * (q - p))
        out.append(np.array(pts))
    return out


def test_straight_line():
    r = check_shape(line(), FOOT, GSD)
    assert r.straight
    assert r.n_bends == 0 and r.direction_spread < 1e-6
    assert r.deviation_max_m < 1e-9 and r.snake_curvature < 1e-6
    assert r.snake_continuity == pytest.approx(1.0)
    # main direction: atan(140 / 22) east of north
    assert r.main_direction_deg == pytest.approx(math.degrees(math.atan2(140, 22)), abs=0.1)
    # a noisy straight line (chart digitisation jitter of a few cm) is still straight
    rng = np.random.default_rng(0)
    xy = line(300)[0] + rng.normal(0, 0.05, (300, 2))
    assert check_shape([xy], FOOT, GSD).straight


def test_right_angle():
    r = check_shape(right_angle(), FOOT, GSD)
    assert not r.straight
    assert r.n_bends == 1
    assert r.direction_spread == pytest.approx(45 / 60, rel=0.05)  # arm lengths 60 and 45 m
    assert r.deviation_max_m < 0.05


def test_circle_arc():
    r = check_shape(arc(), FOOT, GSD)
    assert not r.straight
    # normals spread uniformly over 90 deg: eigenvalues 1/2 +- 1/pi, ratio 0.222
    assert r.direction_spread == pytest.approx((0.5 - 1 / math.pi) / (0.5 + 1 / math.pi), rel=0.02)
    # curvature energy L * integral(kappa^2) = theta^2 for an arc turning by theta
    assert r.snake_curvature == pytest.approx((math.pi / 2) ** 2, rel=0.2)  # ends are smoothed flat
    # a gentle arc (turning 3 deg over 100 m) is nearly straight
    assert check_shape(arc(radius=2000.0, turn_deg=3.0), shapely.box(-5000, -5000, 5000, 5000), GSD).straight


def test_zigzag():
    r = check_shape(zigzag(), FOOT, GSD)
    assert not r.straight
    assert r.n_bends == 7
    assert r.deviation_max_m < r.tolerance_m  # RDP keeps every tooth (6 m amplitude >> tolerance)
    assert r.snake_continuity < 0.2


@pytest.mark.parametrize("shape", [line, right_angle, arc, zigzag])
def test_density_independence(shape):
    base = shape()
    dense = densify(base, 10)
    a, b = check_shape(base, FOOT, GSD), check_shape(dense, FOOT, GSD)
    assert a.straight == b.straight
    assert a.n_bends == b.n_bends
    assert b.direction_spread == pytest.approx(a.direction_spread, abs=0.01)
    assert b.snake_curvature == pytest.approx(a.snake_curvature, rel=0.05, abs=1e-6)
    assert b.deviation_max_m == pytest.approx(a.deviation_max_m, abs=0.02)


def test_clipped_to_footprint_and_empty():
    # only the part inside the footprint counts: the arm outside does not make it bent
    lines = right_angle()
    r = check_shape(lines, shapely.box(-80, -20, -5, 20), GSD)
    assert r.straight
    r = check_shape(lines, shapely.box(500, 500, 600, 600), GSD)
    assert r.length_m == 0 and r.n_lines == 0
