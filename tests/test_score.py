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
