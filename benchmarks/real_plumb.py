"""Could plumb lines give the swing the shoreline does not? (issue 23): the swing about the optical
axis from the vertical edges of buildings, poles and pilings, against the GCP truth.

    python benchmarks/real_plumb.py [--sites narrabeen,duck,tower] [--seed 5]

A world vertical seen by a camera lies in a plane through the camera centre that contains the up
direction; the up direction in the camera frame depends on the tilt and the swing only (not on the
azimuth). Line segments are found with OpenCV's LSD on the grey photo (longer than 1.2% of the
width), their end points undistorted through the frame's calibration, and the swing fitted by
Gauss-Newton on the angles between each segment's plane and the up direction, with the gate
narrowed 4 -> 2 -> 1 -> 0.5 deg, from the truth's swing turned by a uniform +-1 deg. The tilt and
azimuth are the GCP truth's: the best case for the plumb lines, which in use would take the
shoreline's tilt.

Printed per frame: the segments, the inliers at the last gate, the swing error against the truth
and its least-squares std. At Duck (drone and tower) the truth is good to about 0.1 deg, so an
error well beyond the std there says the plumb lines are biased (buildings that are not plumb,
edges that are not vertical, the lens model at the image's edges), and they cannot decide the
swing at Narrabeen, whose truth is looser. (Measured in session 8: see docs/real-photos.md.)
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np
import real_photos as rp

from shoreviz.cameras import FrameCamera
from shoreviz.geo.frames import ats_from_camera, camera_from_ats, camera_from_enu
from shoreviz.matcher.edges import decode_photo
from shoreviz.sources.camera_files import read_camera_file


def segments(grey: np.ndarray, min_len_px: float) -> np.ndarray:
    """(N, 4) LSD segments x1, y1, x2, y2 longer than ``min_len_px``."""
    import cv2

    found = cv2.createLineSegmentDetector(cv2.LSD_REFINE_STD).detect(grey)[0]
    seg = np.zeros((0, 4)) if found is None else found.reshape(-1, 4).astype(float)
    return seg[np.hypot(seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1]) > min_len_px]


def planes(cam: FrameCamera, seg: np.ndarray) -> np.ndarray:
    """Unit normals (N, 3), camera frame (x right, y up, z optical axis), of the planes through the
    camera centre and each segment."""
    x1, y1 = cam.normalized_from_pixel(seg[:, 0], seg[:, 1])
    x2, y2 = cam.normalized_from_pixel(seg[:, 2], seg[:, 3])
    n = np.cross(np.column_stack([x1, -y1, np.ones_like(x1)]), np.column_stack([x2, -y2, np.ones_like(x2)]))
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def off_vertical_deg(n: np.ndarray, az: float, tilt: float, swing: float) -> np.ndarray:
    """Angle (deg) between each plane and the up direction of a camera at (az, tilt, swing)."""
    up = camera_from_ats(az, tilt, swing)[:, 2]
    return np.degrees(np.arcsin(np.clip(n @ up, -1.0, 1.0)))


def fit_swing(n: np.ndarray, w: np.ndarray, az: float, tilt: float, swing: float, gate_deg: float):
    """Gauss-Newton on the swing over the planes within ``gate_deg``: (swing, inliers, std) or None."""
    for _ in range(20):
        r = off_vertical_deg(n, az, tilt, swing)
        inl = np.abs(r) < gate_deg
        if inl.sum() < 8:
            return None
        j = (off_vertical_deg(n, az, tilt, swing + 1e-3) - r) / 1e-3
        ww = w * inl
        step = -float(np.sum(ww * j * r) / np.sum(ww * j * j))
        swing += step
        if abs(step) < 1e-5:
            break
    r = off_vertical_deg(n, az, tilt, swing)
    inl = np.abs(r) < gate_deg
    ww = w * inl
    s2 = float(np.sum(ww * r ** 2) / max(inl.sum() - 1, 1))
    return swing, int(inl.sum()), math.sqrt(s2 / float(np.sum(ww * j * j)))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sites", default="narrabeen,duck,tower")
    ap.add_argument("--seed", type=int, default=5)
    a = ap.parse_args(argv)
    if not rp.REAL.exists():
        sys.exit(f"no real frames under {rp.REAL}")
    rng = np.random.default_rng(a.seed)
    per_site: dict[str, list[float]] = {}
    for fr in rp.frames(set(a.sites.split(",")), None):
        if fr.camera is None:
            continue
        grey = decode_photo(fr.photo)
        h, w = grey.shape[:2]
        cam = FrameCamera(**read_camera_file(fr.camera, (w, h)))
        seg = segments(grey, 0.012 * w)
        n = planes(cam, seg)
        length = np.hypot(seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1])
        az, tilt, swing = ats_from_camera(camera_from_enu(*fr.truth_deg))
        s, res = swing + rng.uniform(-1.0, 1.0), None
        for gate in (4.0, 2.0, 1.0, 0.5):
            step = fit_swing(n, length, az, tilt, s, gate)
            if step is None:
                break
            s, res = step[0], step
        if res is None:
            print(f"{fr.site:9s} {fr.photo.name:26s} {len(seg):5d} segments: too few near-vertical ones")
            continue
        err = (res[0] - swing + 180.0) % 360.0 - 180.0
        per_site.setdefault(fr.site, []).append(err)
        print(f"{fr.site:9s} {fr.photo.name:26s} {len(seg):5d} segments, {res[1]:3d} inliers: swing error "
              f"{err:+.3f} deg (std {res[2]:.3f})")
    for site, errs in per_site.items():
        e = np.abs(errs)
        print(f"{site}: {len(e)} frames; |swing error| median {np.median(e):.3f}, max {e.max():.3f} deg")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
