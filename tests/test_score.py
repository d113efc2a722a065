import numpy as np
import pytest

from shoreviz.matcher.score import lookup_distance, match_stats, neutral_cost, out_of_frame_cost, scores


def test_scores_truncate_and_out_of_frame():
    d = np.array([[0.0, 1.0, 5.0, np.nan]], dtype=np.float32)
    assert scores(d, 2.0, 0.0)[0] == pytest.approx(0 + 1 + 4)
    assert scores(d, 2.0, 3.0)[0] == pytest.approx(0 + 1 + 4 + 3)
    st = match_stats(d[0], 2.0, 0.0)
    assert (st.n_seeking, st.n_found) == (3, 2)
    assert st.d_min_mean_px == pytest.approx(0.5)


def test_lookup_and_neutral_cost():
    dist = np.arange(12, dtype=np.float32).reshape(3, 4)
    dist[0, 0] = -1  # no image content
    d = lookup_distance(dist, np.array([1.2, 0.0, 10.0, np.nan]), np.array([1.6, 0.0, 1.0, 1.0]))
    assert d[0] == dist[2, 1] and np.isnan(d[1:]).all()
    full = np.full((40, 40), 10.0, np.float32)
    assert neutral_cost(full, 3.0) == pytest.approx(9.0)
    assert neutral_cost(full, 30.0) == pytest.approx(100.0)
    assert out_of_frame_cost("max", full, 3.0) == 9.0 and out_of_frame_cost("drop", full, 3.0) == 0.0
    with pytest.raises(ValueError):
        out_of_frame_cost("zero", full, 3.0)


def test_median_is_numpys_without_numpy_ma():
    """score.median: np.median's value, dtype and type (NaN propagated, axis None/0/1, even and
    odd lengths, ties), and a fresh process that calls it does not import numpy.ma."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    from shoreviz.matcher.score import median

    rng = np.random.default_rng(0)
    for trial in range(600):
        n = int(rng.integers(1, 30))
        shape = (n,) if trial % 3 else (int(rng.integers(1, 5)), n)
        a = rng.normal(size=shape).astype((np.float32, np.float64)[trial % 2])
        if trial % 5 == 0:
            a.flat[rng.integers(0, a.size)] = np.nan
        if trial % 7 == 0:
            a = np.round(a, 1)
        for axis in ([None] if a.ndim == 1 else [None, 0, 1]):
            want, got = np.median(a, axis=axis), median(a, axis=axis)
            assert type(got) is type(want) and np.asarray(got).dtype == np.asarray(want).dtype
            assert np.array_equal(np.asarray(got), np.asarray(want), equal_nan=True), (a, axis)
    code = ("import sys, numpy as np\nfrom shoreviz.matcher.score import median\n"
            "median(np.arange(7.0)); median(np.ones((3, 4), np.float32), axis=1)\nprint('numpy.ma' in sys.modules)")
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, env=env)
    assert p.stdout.split() == ["False"], p.stdout + p.stderr
