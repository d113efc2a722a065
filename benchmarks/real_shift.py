"""Can the day's waterline be solved as a shift of the chart line? (issue 23, "the day's
waterline is not the survey line"): the search with and without a fourth parameter.

    python benchmarks/real_shift.py [--sites narrabeen] [--frames 15] [--seed 0] [--metres-per-deg 15]

For each real frame, from the same start as ``benchmarks/real_photos.py`` (its truth turned by a
gimbal-like error, same seed), on the edges ``correct --edges auto`` uses, the matcher's
coarse-to-fine search is run twice:

- over the three angles (what ``correct`` does);
- over the three angles and a horizontal shift of the whole line along its mean normal (a pose
  model defined here, :class:`ShiftedLinePose`: the shift enters as the camera moving the other
  way; ``--metres-per-deg`` is its search unit, so the first level spans +-3 units).

Printed per frame: the slant-range spread of the line on the photo (far / near, the 90th over the
10th percentile: what separates a shift from a rotation), the answers' total rotation from the
GCP truth, the shift found, the azimuth/tilt/swing errors of the four-parameter answer and both
searches' final costs (the matcher's S on the same points). A shift that the image determined
would lower the cost and bring the angles nearer the truth.
"""

from __future__ import annotations

import argparse
import sys
import time
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import real_photos as rp  # noqa: E402  (the frames, their starts and the error measures)

from shoreviz.cameras.base import in_image  # noqa: E402
from shoreviz.cameras.pose import ATTITUDE, pixels_at  # noqa: E402
from shoreviz.drone.pipeline import prepare, water_or_grey  # noqa: E402
from shoreviz.geo.frames import camera_from_enu, rotation_angle_deg  # noqa: E402
from shoreviz.matcher.edges import prepare_photo  # noqa: E402
from shoreviz.matcher.search import search  # noqa: E402


@dataclass(frozen=True)
class ShiftedLinePose:
    """Yaw, pitch, roll (deg) and a horizontal shift (m) of the chart line along ``direction_en``."""

    direction_en: tuple[float, float]
    metres_per_deg: float
    names: tuple[str, ...] = ("yaw", "pitch", "roll", "shift")
    units: tuple[str, ...] = ("deg", "deg", "deg", "m")

    @property
    def scale(self) -> tuple[float, ...]:
        return 1.0, 1.0, 1.0, self.metres_per_deg

    def poses(self, params):
        p = np.asarray(params, dtype=np.float64).reshape(-1, 4)
        rotations, _ = ATTITUDE.poses(p[:, :3])
        centres = np.zeros((len(p), 3))
        centres[:, :2] = -p[:, 3:4] * np.asarray(self.direction_en, dtype=np.float64)[None, :]
        return rotations, centres


def spread(points_enu: np.ndarray, camera, at) -> tuple[float, np.ndarray]:
    """(far / near slant range of the points on the photo, their mean horizontal normal)."""
    u, v = pixels_at(camera, ATTITUDE, points_enu, at)
    pts = points_enu[in_image(u, v, camera.width_px, camera.height_px)]
    near, far = np.percentile(np.linalg.norm(pts, axis=1), [10.0, 90.0])
    xy = pts[:, :2] - pts[:, :2].mean(axis=0)
    normal = np.linalg.eigh(xy.T @ xy)[1][:, 0]
    return float(far / near), normal


def run(fr, seed: int, metres_per_deg: float) -> str:
    rng = np.random.default_rng(1000 * seed + zlib.crc32(fr.photo.name.encode()) % 1000)
    start = rp.gimbal_error_start(fr.truth_deg, rng)
    params = rp.params_for(fr, {"edges": "auto"})
    ov = rp.overrides_for(fr, start)
    setup = prepare(fr.photo, fr.chart, params, ov)
    edge_map = water_or_grey(setup, prepare_photo(fr.photo, setup.camera, params.resolved_edges()), params, [])
    cam = edge_map.camera_for(setup.camera)
    ratio, normal = spread(setup.points.enu_m, cam, start)
    truth = camera_from_enu(*fr.truth_deg)
    three = list(search(setup.points.enu_m, cam, edge_map, start, params.search))[-1]
    pose = ShiftedLinePose((float(normal[0]), float(normal[1])), metres_per_deg)
    four = list(search(setup.points.enu_m, cam, edge_map, tuple(start) + (0.0,), params.search, pose=pose))[-1]
    e3 = rotation_angle_deg(camera_from_enu(*three.best), truth)
    e4 = rotation_angle_deg(camera_from_enu(*four.best[:3]), truth)
    ats = rp.ats_error(four.best[:3], fr.truth_deg)
    c3, c4 = three.candidates[:, -1].min(), four.candidates[:, -1].min()
    return (f"{fr.site:9s} {fr.photo.name:26s} {edge_map.source} edges, far/near {ratio:.1f}: three angles "
            f"{e3:.2f} deg; with the shift {e4:.2f} deg, shift {four.best[3]:+.1f} m (az {ats[0]:+.2f} tilt "
            f"{ats[1]:+.2f} swing {ats[2]:+.2f}); cost {c3:.0f} -> {c4:.0f} ({100 * (c4 / c3 - 1):+.1f}%)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sites", default="narrabeen", help="comma-separated: narrabeen, duck, tower")
    ap.add_argument("--frames", type=int, default=15, help="at most this many frames per site")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--metres-per-deg", type=float, default=15.0)
    a = ap.parse_args(argv)
    if not rp.REAL.is_dir():
        print(f"{rp.REAL}: the shared real frames are not here", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    frames = rp.frames(set(a.sites.split(",")), a.frames)
    for fr in frames:
        print(run(fr, a.seed, a.metres_per_deg), flush=True)
    print(f"{len(frames)} frames in {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
