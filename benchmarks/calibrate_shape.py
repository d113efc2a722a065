"""Calibrate the straight-shoreline rule and the observability rule on simulated scenes.

    python benchmarks/calibrate_shape.py [--straight 12] [--curved 12] [--seed 0]

Straight scenes: a straight quay (land on one side of a straight line) or breakwater
filling the view, random azimuth, offset, height 80-120 m, tilt up to 5 deg. Curved scenes:
harbour views over each shared chart (the same view picker as the end-to-end tests).
Every scene is rendered with clutter (5472 x 3648, the paper's camera), INS errors up to
2 deg yaw, 1 deg pitch/roll, and corrected. Prints, per scene, the shape measures before
matching, the observability after matching and the true error, then the flag rates.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

from shoreviz.drone.pipeline import CorrectParams, correct
from shoreviz.geo.frames import wrap_deg
from shoreviz.synthetic import Pose, pick_views, scene_from_chart, simulate_photo, straight_scene, write_geojson

ROOT = Path(__file__).resolve().parents[1]
ENC = ROOT.parent / "shared" / "data" / "enc"


def scenes(folder: Path, n_straight: int, n_curved: int, seed: int):
    rng = np.random.default_rng(seed)
    for i in range(n_straight):
        kind = "breakwater" if i % 3 == 2 else "quay"
        lat, lon = 47.27 + rng.uniform(-0.01, 0.01), -122.42 + rng.uniform(-0.01, 0.01)
        scene, chart = straight_scene(lat, lon, rng.uniform(0, 180), kind, offset_m=rng.uniform(-25, 25),
                                      width_m=rng.uniform(6, 12), seed=i)
        cpath = folder / f"straight_{i}.geojson"
        write_geojson(cpath, chart)
        pose = Pose(lat, lon, rng.uniform(80, 120), rng.uniform(-180, 180), rng.uniform(-5, 5), rng.uniform(-5, 5))
        yield "straight", kind, scene, cpath, pose
    for j, cell in enumerate(sorted(ENC.glob("*/*.000"))):
        for k, pose in enumerate(pick_views(cell, n_curved, seed=seed + 1000 + j)):
            d = 0.01
            scene = scene_from_chart(cell, (pose.lon_deg - 2 * d, pose.lat_deg - d, pose.lon_deg + 2 * d,
                                            pose.lat_deg + d), 0.0, seed=seed + k)
            yield "curved", cell.stem, scene, cell, pose


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--straight", type=int, default=12)
    ap.add_argument("--curved", type=int, default=12, help="per shared chart")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(args.seed + 7)
    rows = []
    print(f"{'set':<9}{'scene':<11}{'spread':>9}{'bends':>6}{'dev_max_m':>10}{'curv':>10}{'straight':>9}"
          f"{'eig_ratio':>11}{'weak':>6}{'status':>12}{'max_err':>9}  weakest")
    with tempfile.TemporaryDirectory() as tmp:
        for i, (group, name, scene, chart, pose) in enumerate(scenes(Path(tmp), args.straight, args.curved, args.seed)):
            err = (rng.uniform(-2, 2), rng.uniform(-1, 1), rng.uniform(-1, 1))
            path = Path(tmp) / f"p{i}.jpg"
            simulate_photo(path, scene, pose, err, seed=i)
            r = correct(path, chart, CorrectParams(shore_height_m=scene.shore_height_m))
            sh = r.setup.shape
            obs = r.observability
            e = np.array(r.corrected_deg) - np.array(pose.angles()) if r.corrected_deg else np.full(3, np.nan)
            e[0] = wrap_deg(e[0])
            rows.append((group, sh.straight, bool(obs and obs.weak), float(np.nanmax(np.abs(e)))))
            print(f"{group:<9}{name:<11}{sh.direction_spread:>9.4f}{sh.n_bends:>6d}{sh.deviation_max_m:>10.3f}"
                  f"{sh.snake_curvature:>10.1f}{str(sh.straight):>9}"
                  f"{(obs.eigen_ratio if obs else float('nan')):>11.2e}{str(bool(obs and obs.weak)):>6}"
                  f"{r.status:>12}{rows[-1][3]:>9.4f}  {obs.weakest_words if obs else ''}", flush=True)
    for group in ("straight", "curved"):
        g = [r for r in rows if r[0] == group]
        if not g:
            continue
        shape_rate = np.mean([r[1] for r in g])
        obs_rate = np.mean([r[2] for r in g])
        either = np.mean([r[1] or r[2] for r in g])
        ok = np.mean([r[3] < 0.05 for r in g])
        print(f"{group}: {len(g)} scenes; flagged straight by the shape check {100 * shape_rate:.0f}%, "
              f"weakly observable {100 * obs_rate:.0f}%, either {100 * either:.0f}%; within 0.05 deg {100 * ok:.0f}%")
    return 0


if __name__ == "__main__":
    sys.exit(main())
