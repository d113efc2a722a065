"""Real photos of real coasts: a Narrabeen video frame and a Duck tower camera, as a user runs them.

    python examples/real_beach.py [--frame narrabeenFrames0001.jpg] [--tower c4_1444314601_timex.jpg]
        [--out recordings/real_beach]

1. Writes a pose file for the Narrabeen frame: its GCP truth (``truth.csv``) turned by a
   gimbal-like error (azimuth +2, tilt -1.5, swing +0.8 deg), in azimuth/tilt/swing.
2. Runs ``shoreviz correct FRAME --chart NARRABEEN_reference_shoreline.geojson --camera
   camera_video.json --shore-height 0.7 --poses POSES --edges auto`` (the camera and the
   shoreline in AHD; the line matched to the water/land boundary of the colour frame), with a
   recording, and compares the answer with the truth as one rotation angle and as azimuth /
   tilt / swing.
3. Runs the tower camera the same way and prints what its sea horizon says: sharp or not, and
   the tilt and swing it fixes against the truth.
Open the recordings with ``shoreviz view OUT/<frame>.rrd``: the chart line per level over the
frame, the edges, and ``photo/horizon`` (predicted, the boundary found, fitted).
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
from pathlib import Path

from _common import RECORDINGS, SHARED_DATA, need

from shoreviz.geo.frames import ats_from_camera, camera_from_enu, rotation_angle_deg
from shoreviz.matcher.horizon import tilt_swing_between

REAL = SHARED_DATA / "real"


def truth_row(csv_path: Path, name: str) -> dict:
    for r in csv.DictReader(csv_path.open()):
        if (r.get("frame") or r.get("photo")) == name:
            return r
    sys.exit(f"error: {csv_path} has no row for {name}")


def pose_file(out: Path, name: str, row: dict, height_column: str, error=(2.0, -1.5, 0.8)) -> Path:
    """The truth turned by a gimbal-like error, written as an azimuth/tilt/swing pose file."""
    az, tilt, swing = ats_from_camera(camera_from_enu(float(row["yaw_deg"]), float(row["pitch_deg"]),
                                                      float(row["roll_deg"])))
    p = out / f"{Path(name).stem}.poses.csv"
    p.write_text(f"photo,lat_deg,lon_deg,{height_column},azimuth_deg,tilt_deg,swing_deg\n"
                 f"{name},{row['lat_deg']},{row['lon_deg']},{row[height_column]},"
                 f"{az + error[0]},{tilt + error[1]},{swing + error[2]}\n")
    return p


def correct(photo: Path, chart: Path, camera: Path, shore_h: float, poses: Path, out: Path) -> dict:
    res = out / f"{photo.stem}.json"
    cmd = [sys.executable, "-m", "shoreviz", "correct", str(photo), "--chart", str(chart), "--camera", str(camera),
           "--shore-height", str(shore_h), "--poses", str(poses), "--edges", "auto", "--json", str(res),
           "--recording", str(out / f"{photo.stem}.rrd"), "--quiet"]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode not in (0, 3, 4):
        sys.exit(p.stderr.strip())
    return json.loads(res.read_text())


def angles(d: dict | None):
    return None if d is None else (d["yaw_deg"], d["pitch_deg"], d["roll_deg"])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frame", default="narrabeenFrames0001.jpg")
    ap.add_argument("--tower", default="c4_1444314601_timex.jpg")
    ap.add_argument("--out", type=Path, default=RECORDINGS / "real_beach")
    a = ap.parse_args(argv)
    a.out.mkdir(parents=True, exist_ok=True)

    nb = REAL / "narrabeen"
    row = truth_row(need(nb / "truth.csv"), a.frame)
    truth = camera_from_enu(float(row["yaw_deg"]), float(row["pitch_deg"]), float(row["roll_deg"]))
    r = correct(need(nb / a.frame), nb / "NARRABEEN_reference_shoreline.geojson", nb / "camera_video.json", 0.7,
                pose_file(a.out, a.frame, row, "height_ahd_m"), a.out)
    start = rotation_angle_deg(camera_from_enu(*angles(r["initial"])), truth)
    print(f"{a.frame}: status {r['status']}; start {start:.2f} deg from the GCP truth", end="")
    if r["corrected"] is not None:
        c = camera_from_enu(*angles(r["corrected"]))
        d = [x - y for x, y in zip(ats_from_camera(c), ats_from_camera(truth))]
        print(f", answer {rotation_angle_deg(c, truth):.2f} deg (azimuth {d[0]:+.2f}, tilt {d[1]:+.2f}, "
              f"swing {d[2]:+.2f}; edges {r['edges']['source']})")
    else:
        print(", no answer")
    for w in r["warnings"]:
        print(f"  [{w['code']}] {w['message'][:150]}")

    tw = REAL / "duck_tower"
    row = truth_row(need(tw / "truth.csv"), a.tower)
    truth = camera_from_enu(float(row["yaw_deg"]), float(row["pitch_deg"]), float(row["roll_deg"]))
    r = correct(need(tw / a.tower), tw / "DUCK_reference_shoreline.geojson", tw / row["camera"], 0.4,
                pose_file(a.out, a.tower, row, "height_navd88_m"), a.out)
    hz = r.get("horizon")
    print(f"{a.tower}: status {r['status']} (the survey line is not this day's waterline)")
    if hz is None:
        print("  no horizon in view")
    elif not hz["sharp"]:
        print(f"  horizon not sharp: {hz['reason']}")
    else:
        d_tilt, d_swing = tilt_swing_between(camera_from_enu(*angles(hz["angles"])), truth)
        print(f"  sharp horizon (contrast {hz['contrast']:.3f}, slope {hz['gradient_per_deg']:.0f} grey/deg, "
              f"IQR {hz['residual_iqr_deg']:.3f} deg): tilt {d_tilt:+.3f} deg, swing {d_swing:+.3f} deg from the "
              "GCP truth (the start was 1.5 and 0.8 deg off)")
    print(f"recordings in {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
