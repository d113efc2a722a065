"""Shoreline points in the local frame (paper section 2.2.2), and drawing projected lines.

The chart's shoreline nodes are put in the camera's local level frame at the shoreline's
ellipsoidal height and densified at no more than one ground pixel (the paper's Bresenham
step). Projecting them is the camera model's job (:mod:`shoreviz.cameras`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..cameras.frame import FrameCamera
from .frames import LocalFrame


@dataclass(frozen=True, eq=False)
class ShorePoints:
    """Densified shoreline in the local level frame of the camera (metres, ENU)."""

    enu_m: np.ndarray  # (N, 3) float64
    line_id: np.ndarray  # (N,) int32: index of the source line, for drawing polylines
    spacing_m: float
    uncertainty_m: np.ndarray  # (N,) position uncertainty (modelled structure sides; 0 elsewhere)

    def __len__(self) -> int:
        return int(self.enu_m.shape[0])

    def subset(self, mask_or_index) -> ShorePoints:
        """The points selected by a mask or an index array."""
        return ShorePoints(self.enu_m[mask_or_index], self.line_id[mask_or_index], self.spacing_m,
                           self.uncertainty_m[mask_or_index])


def lines_to_enu(lines_lonlat, frame: LocalFrame, height_m: float) -> list[np.ndarray]:
    """Each (lon, lat) line as an (M, 3) array of local coordinates at ``height_m``; a line with its
    own heights (lon, lat, z with some z != 0: a 3-D line, e.g. a pier deck) at those, in the same
    datum as ``height_m``."""
    out = []
    for line in lines_lonlat:
        c = np.asarray(line.coords if hasattr(line, "coords") else line, dtype=float)
        if len(c) < 2:
            continue
        h = c[:, 2] if c.shape[1] > 2 and np.any(c[:, 2]) else height_m
        out.append(frame.enu_from_geodetic(c[:, 1], c[:, 0], h))
    return out


def densify(lines_enu: list[np.ndarray], step_m: float, uncertainty_m=None) -> ShorePoints:
    """Points along each polyline at a spacing of at most ``step_m`` (both ends kept).

    ``uncertainty_m``: optional position uncertainty of each polyline, copied to its points.
    """
    if step_m <= 0:
        raise ValueError("step_m must be positive")
    pts: list[np.ndarray] = []
    ids: list[np.ndarray] = []
    for i, line in enumerate(lines_enu):
        seg = np.diff(line, axis=0)
        length = np.linalg.norm(seg, axis=1)
        n = np.maximum(1, np.ceil(length / step_m).astype(int))
        # parameter t in [0, 1) for each new point of each segment, then the last node
        seg_idx = np.repeat(np.arange(len(seg)), n)
        t = (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)) / np.repeat(n, n)
        p = line[seg_idx] + seg[seg_idx] * t[:, None]
        p = np.vstack([p, line[-1:]])
        pts.append(p)
        ids.append(np.full(len(p), i, dtype=np.int32))
    if not pts:
        return ShorePoints(np.zeros((0, 3)), np.zeros(0, dtype=np.int32), step_m, np.zeros(0))
    line_id = np.concatenate(ids)
    unc = np.asarray(uncertainty_m, dtype=float)[line_id] if uncertainty_m is not None else np.zeros(len(line_id))
    return ShorePoints(np.vstack(pts), line_id, step_m, unc)


def ground_sample_distance_m(camera: FrameCamera, height_above_shore_m: float) -> float:
    """Ground size of one pixel at nadir (the densification step)."""
    return abs(height_above_shore_m) / camera.focal_px


def polylines_px(u_px: np.ndarray, v_px: np.ndarray, valid: np.ndarray, line_id: np.ndarray,
                 max_gap: int = 1) -> list[np.ndarray]:
    """Split projected points (u, v) into drawable (M, 2) strips at invalid points and line breaks."""
    ok = valid
    strips: list[np.ndarray] = []
    if not np.any(ok):
        return strips
    idx = np.flatnonzero(ok)
    breaks = np.flatnonzero((np.diff(idx) > max_gap) | (np.diff(line_id[idx]) != 0)) + 1
    for part in np.split(idx, breaks):
        if len(part) >= 2:
            strips.append(np.stack([u_px[part], v_px[part]], axis=-1).astype(np.float32))
    return strips
