"""Inspect a match step by step: one harbour photo, every iteration of the coarse-to-fine search.

    python examples/inspect_match.py [--seed 3] [--recording recordings/inspect_match.rrd]

1. Picks a view over a shared NOAA harbour cell with piers in it and renders the 20 MP photo
   a drone would take there, with INS errors on the reported angles (shoreviz.synthetic).
2. Corrects it with a Recorder observer: the recording holds, per iteration, the chart line of
   the best candidate over the photo, the chart points with and without an edge within the
   radius l, and the paper's statistics.
3. Reads the recording back (rerun.chunk.RrdReader) and prints the per-iteration table the
   viewer plots: the radius l shrinking level by level, the points found, the corrections
   converging to the true INS error.
Open the recording afterwards with `shoreviz view recordings/inspect_match.rrd`.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np
from _common import ENC, RECORDINGS, need

from shoreviz.drone.pipeline import CorrectParams, correct
from shoreviz.geo.frames import wrap_deg
from shoreviz.recording import Recorder
from shoreviz.synthetic import pick_views, scene_from_chart, simulate_photo

CHART = ENC / "US5MD1MC" / "US5MD1MC.000"  # Annapolis, MD: 1154 charted piers


def series(store, entity: str) -> dict[int, float]:
    """One scalar series of the recording, by iteration."""
    out: dict[int, float] = {}
    for chunk in store.stream().filter(content=entity, has_timeline="iteration").to_chunks():
        rb = chunk.to_record_batch()
        for t, v in zip(rb.column("iteration").to_pylist(), rb.column("Scalars:scalars").to_pylist(), strict=True):
            out[int(t)] = float(v[0] if isinstance(v, list) else v)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--recording", type=Path, default=RECORDINGS / "inspect_match.rrd")
    args = ap.parse_args()
    chart = need(CHART)

    # 1. a harbour view (two piers at least) and its photo, with known INS errors
    pose = pick_views(chart, 1, seed=args.seed, min_structures=2)[0]
    d = 0.004
    scene = scene_from_chart(chart, (pose.lon_deg - 1.5 * d, pose.lat_deg - d, pose.lon_deg + 1.5 * d,
                                     pose.lat_deg + d), 0.0, seed=args.seed)
    ins_error = (1.2, -0.7, 0.5)  # yaw, pitch, roll (deg) added to the true angles in the photo's XMP
    with tempfile.TemporaryDirectory(prefix="shoreviz-example-") as tmp:
        photo = simulate_photo(Path(tmp) / "harbour.jpg", scene, pose, ins_error, seed=args.seed)
        print(f"photo: a 5472 x 3648 view of {chart.name} at {pose.lat_deg:.5f}, {pose.lon_deg:.5f}, "
              f"{pose.alt_m:.0f} m, INS error yaw {ins_error[0]:+.2f}, pitch {ins_error[1]:+.2f}, "
              f"roll {ins_error[2]:+.2f} deg")

        # 2. the correction, recorded (the same as `shoreviz correct PHOTO --chart CELL --shore-height 0`)
        result = correct(photo.path, chart, CorrectParams(shore_height_m=0.0), observers=[Recorder(args.recording)])
    if result.corrected_deg is None or result.correction_deg is None:
        raise SystemExit(f"error: no correction (status {result.status}); see the log in {args.recording}")
    err = np.array(result.corrected_deg) - np.array(pose.angles())
    err[0] = wrap_deg(err[0])
    print(f"status {result.status} after {len(result.iterations)} iterations; error of the corrected angles "
          f"yaw {err[0]:+.4f}, pitch {err[1]:+.4f}, roll {err[2]:+.4f} deg")

    # 3. the recording read back: what the viewer's time series show, iteration by iteration
    from rerun.chunk import RrdReader

    store = RrdReader(args.recording).store()
    cols = {name: series(store, f"/{name}") for name in (
        "stats/radius_px", "stats/n_seeking", "stats/n_found", "stats/d_min_mean_px", "stats/score",
        "corrections/yaw_deg", "corrections/pitch_deg", "corrections/roll_deg")}
    print(f"\nper iteration, from {args.recording}:")
    print(f"{'it':>3} {'sigma_deg':>9} {'radius_px':>9} {'seeking':>8} {'found':>7} {'d_min_px':>8} {'score':>10}"
          f" {'corr_yaw':>9} {'corr_pitch':>10} {'corr_roll':>9}")
    for it in result.iterations:
        i = it.index
        print(f"{i:>3} {it.sigma_deg:>9.4f} {cols['stats/radius_px'][i]:>9.1f} {cols['stats/n_seeking'][i]:>8.0f} "
              f"{cols['stats/n_found'][i]:>7.0f} {cols['stats/d_min_mean_px'][i]:>8.2f} {cols['stats/score'][i]:>10.4g}"
              f" {cols['corrections/yaw_deg'][i]:>+9.4f} {cols['corrections/pitch_deg'][i]:>+10.4f}"
              f" {cols['corrections/roll_deg'][i]:>+9.4f}")
    c = result.correction_deg
    print(f"{'':>3} {'refined':>9} {'':>9} {'':>8} {'':>7} {'':>8} {'':>10} {c[0]:>+9.4f} {c[1]:>+10.4f} {c[2]:>+9.4f}")
    print(f"{'':>3} {'true':>9} {'':>9} {'':>8} {'':>7} {'':>8} {'':>10} {-ins_error[0]:>+9.4f} "
          f"{-ins_error[1]:>+10.4f} {-ins_error[2]:>+9.4f}")
    print(f"""
what to look at (shoreviz view {args.recording}; add --web for the browser):
- the photo (your file's own pixels) with the Canny edges in yellow and the chart line at the
  reported angles in red (photo/enc/initial);
- drag the time cursor over `iteration`: the cyan line (photo/enc/best) walks onto the quays and
  piers; green points have an edge within the white circle l (photo/enc/radius), magenta ones not;
- the time series: l and d_min shrink together (Fig. 10-11), the found points stay most of those
  seeking (Fig. 12-15), and the corrections settle to minus the INS error (Fig. 16-17).""")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
