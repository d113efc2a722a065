"""Match score of a projected chart line against the photo's edges (paper eq. 20).

For each chart point the nearest edge distance d_min is read from the distance field;
``d = min(d_min, l)`` and ``S = sum d^2``. Points that fall outside the photo have no
d_min. The paper drops them (cost 0), which rewards poses that push the chart line out
of the frame; giving them the worst cost l^2 rewards poses that pull more line into the
frame onto clutter. The default gives them a *neutral* cost: the expected truncated
cost of a random image position, ``E[min(d, l)^2]`` over the photo.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .edges import NeutralCost, read_nearest  # noqa: F401  (NeutralCost: re-exported)
from .params import OUT_OF_FRAME


def lookup_distance(distance_px: np.ndarray, u_px: np.ndarray, v_px: np.ndarray) -> np.ndarray:
    """d_min at each (u, v) (nearest pixel); NaN where the point is outside the photo or on
    a pixel without image content."""
    d = read_nearest(distance_px, u_px, v_px)
    np.copyto(d, np.float32(np.nan), where=d < 0)
    return d


def neutral_cost(distance_px: np.ndarray, radius_px: float, stride: int = 4) -> float:
    """Expected truncated cost E[min(d, l)^2] of a random position in the photo."""
    d = distance_px[::stride, ::stride]
    d = d[d >= 0]
    if d.size == 0:
        return float(radius_px) ** 2
    return float(np.mean(np.minimum(d, radius_px, dtype=np.float64) ** 2))


def out_of_frame_cost(mode: str, distance_px: np.ndarray, radius_px: float, neutral=None) -> float:
    """The cost of a chart point outside the photo: neutral (expected truncated cost), 0 or l^2."""
    if mode == "neutral":
        return neutral(radius_px) if neutral is not None else neutral_cost(distance_px, radius_px)
    if mode == "drop":
        return 0.0
    if mode == "max":
        return float(radius_px) ** 2
    raise ValueError(f"out_of_frame must be one of {OUT_OF_FRAME}, not {mode!r}")


def scores(d: np.ndarray, radius_px: float, out_cost: float) -> np.ndarray:
    """S for each row of d (K, N): sum of min(d, l)^2, out-of-frame points cost ``out_cost``."""
    capped = np.minimum(d, np.float32(radius_px))
    sq = np.where(np.isnan(d), np.float32(out_cost), capped * capped)
    return sq.sum(axis=-1, dtype=np.float64)


@dataclass(frozen=True)
class MatchStats:
    """The paper's per-iteration statistics of one pose: S, d_min mean/std, points seeking and found."""

    score: float
    n_points: int
    n_seeking: int  # chart points inside the photo
    n_found: int  # of which an edge lies within the radius l
    d_min_mean_px: float  # mean and std of d_min over found points
    d_min_std_px: float


def match_stats(d: np.ndarray, radius_px: float, out_cost: float) -> MatchStats:
    """Statistics of one candidate (d: (N,) distances, NaN out of frame)."""
    seeking = ~np.isnan(d)
    found = d < radius_px  # False at NaN
    df = d[found].astype(np.float64)
    n_seeking = int(np.count_nonzero(seeking))
    n_found = len(df)
    score = float(np.square(df).sum() + (n_seeking - n_found) * float(radius_px) ** 2
                  + (d.size - n_seeking) * float(out_cost))
    return MatchStats(
        score=score,
        n_points=int(d.size),
        n_seeking=n_seeking,
        n_found=n_found,
        d_min_mean_px=float(df.mean()) if n_found else float("nan"),
        d_min_std_px=float(df.std()) if n_found else float("nan"),
    )


def median(a, axis: int | None = None):
    """``np.median(a, axis)``, the same value, without the import of numpy.ma that np.median
    does on its first call (its NaN check asks ``np.ma.isMaskedArray``): about 10 ms of CPU and
    25-70 ms of a start-up's wall clock on the shared machine, for every ``shoreviz correct``.
    The same partition, the same mean of the middle one or two values, NaN where a NaN is."""
    a = np.asanyarray(a)
    if a.size == 0 or not np.issubdtype(a.dtype, np.inexact) or type(a) is not np.ndarray:  # numpy's own
        return np.median(a, axis=axis)
    if axis is None:
        a = a.ravel()
        axis = 0
    sz = a.shape[axis]
    kth = [sz // 2 - 1, sz // 2] if sz % 2 == 0 else [(sz - 1) // 2]
    part = np.partition(a, kth + [-1], axis=axis)
    index = sz // 2
    indexer = [slice(None)] * part.ndim
    indexer[axis] = slice(index, index + 1) if sz % 2 == 1 else slice(index - 1, index + 1)
    out = np.mean(part[tuple(indexer)], axis=axis)
    last = part.take(-1, axis=axis)
    nan = np.isnan(last)
    if not nan.any():
        return out
    if isinstance(out, np.generic):
        return last
    np.copyto(out, last, where=nan)
    return out
