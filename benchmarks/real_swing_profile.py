"""What the Narrabeen frames say about the swing: the shoreline cost's profile along the swing
about the optical axis, at the GCP truth (issue 23).

    python benchmarks/real_swing_profile.py [--frames 15] [--edges auto] [--range 2.5] [--step 0.25]

For each frame, the camera at its GCP position, the chart line (the 0.7 m AHD survey line) is
projected at the truth's azimuth and tilt turned by a grid (+-1.2 deg, step 0.1) and at swings
from -range to +range deg about the truth's; at each swing the best azimuth/tilt pair is kept
(the profile: what the image says about the swing when the other two are free). The cost is
the matcher's own (the sum of squared distances to the nearest edge, truncated at 5 px, on the
edges ``correct --edges`` would use at the truth). Printed per frame: the swing (from the
truth's) where the profile is lowest, the profile there and at the truth's swing, and the share
of chart points within 2 px of an edge at both. A profile whose lowest point lies far from the
truth, or at the grid's end, says the shoreline does not determine the swing (or points it the
wrong way); the GCP solution's own swing is uncertain by 1.7 deg per pixel of pick noise
(../shared/data/README.md).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import real_photos as rp  # noqa: E402  (the frames and the correction's parameters)

from shoreviz.cameras.pose import ATTITUDE, pixels  # noqa: E402
from shoreviz.drone.pipeline import prepare, water_or_grey  # noqa: E402
from shoreviz.geo.frames import (  # noqa: E402
    angles_from_camera_rotation,
    ats_from_camera,
    camera_from_ats,
    camera_from_enu,
)
from shoreviz.matcher.edges import prepare_photo, read_nearest  # noqa: E402

RADIUS_PX = 5.0


def profile(fr, edges: str, swings: np.ndarray, grid: np.ndarray) -> dict:
    """The swing profile of one frame at its truth (see the module docstring)."""
    truth = fr.truth_deg
    params = rp.params_for(fr, {"edges": edges})
    setup = prepare(fr.photo, fr.chart, params, rp.overrides_for(fr, truth))
    edge_map = water_or_grey(setup, prepare_photo(fr.photo, setup.camera, params.resolved_edges()), params, [])
    cam = edge_map.camera_for(setup.camera)
    pts = setup.points.enu_m[::3].astype(np.float32)
    az0, tilt0, sw0 = ats_from_camera(camera_from_enu(*truth))
    da, dt = (g.ravel() for g in np.meshgrid(grid, grid, indexing="ij"))
    rows = []
    for ds in swings:
        cand = np.array([angles_from_camera_rotation(camera_from_ats(az0 + a, tilt0 + t, sw0 + ds))
                         for a, t in zip(da, dt)])
        u, v = pixels(cam, ATTITUDE, pts, cand)
        d = read_nearest(edge_map.distance_px, u, v)
        d = np.where(d < 0, RADIUS_PX, d)  # off the photo: the truncation
        cost = (np.minimum(d, RADIUS_PX) ** 2).mean(axis=1)
        j = int(np.argmin(cost))
        rows.append((float(ds), float(cost[j]), float((d[j] < 2.0).mean()), float(da[j]), float(dt[j])))
    rows_a = np.array(rows)
    k = int(np.argmin(rows_a[:, 1]))
    at_truth = int(np.argmin(np.abs(rows_a[:, 0])))
    return {"frame": fr.photo.name, "edges": edge_map.source, "best_swing_deg": rows_a[k, 0],
            "best_cost": rows_a[k, 1], "best_share": rows_a[k, 2], "truth_cost": rows_a[at_truth, 1],
            "truth_share": rows_a[at_truth, 2], "at_end": k in (0, len(rows_a) - 1), "profile": rows}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--frames", type=int, default=15)
    ap.add_argument("--edges", default="auto", choices=("grey", "water", "auto"))
    ap.add_argument("--range", type=float, default=2.5, help="swing range about the truth's (deg)")
    ap.add_argument("--step", type=float, default=0.25, help="swing step (deg)")
    ap.add_argument("-v", "--verbose", action="store_true", help="print each frame's whole profile")
    a = ap.parse_args(argv)
    if not rp.REAL.is_dir():
        print(f"{rp.REAL}: the shared real frames are not here", file=sys.stderr)
        return 2
    frames = rp.frames({"narrabeen"}, a.frames)
    swings = np.arange(-a.range, a.range + 1e-9, a.step)
    grid = np.arange(-1.2, 1.2 + 1e-9, 0.1)
    t0 = time.perf_counter()
    out = []
    for fr in frames:
        r = profile(fr, a.edges, swings, grid)
        out.append(r)
        print(f"{r['frame']}: {r['edges']} edges; lowest at swing {r['best_swing_deg']:+.2f} deg from the truth's"
              f"{' (the grid end)' if r['at_end'] else ''}: cost {r['best_cost']:.2f}, {100 * r['best_share']:.0f}% "
              f"within 2 px; at the truth's swing: cost {r['truth_cost']:.2f}, {100 * r['truth_share']:.0f}%",
              flush=True)
        if a.verbose:
            for ds, c, sh, da, dt in r["profile"]:
                print(f"    swing {ds:+.2f}: cost {c:.3f}, {100 * sh:.0f}% within 2 px "
                      f"(azimuth {da:+.1f}, tilt {dt:+.1f})")
    best = np.array([r["best_swing_deg"] for r in out])
    print(f"{len(out)} frames in {time.perf_counter() - t0:.0f} s; the profile's lowest swing from the truth's: "
          f"median {np.median(best):+.2f} deg, range {best.min():+.2f}..{best.max():+.2f}; "
          f"{sum(r['at_end'] for r in out)} at the grid's end; "
          f"{sum(r['best_cost'] < r['truth_cost'] for r in out)} fit better than the truth's swing")
    return 0


if __name__ == "__main__":
    sys.exit(main())
