"""How tightly the GCPs fix the swing when the camera's position is held (issue 23).

    python benchmarks/real_gcp_swing.py [--figure docs/img/real_narrabeen_truth_line.jpg]

shoreviz is given the camera's position and corrects the three angles only. The data README
states the GCP solution's swing as 1.7 deg per pixel of pick noise at Narrabeen, but that is the
six-parameter solution (position free, four GCPs nearly on one line). This script asks the
question the tool faces: with the position held at the GCP solution's, how far can the swing
move before the GCPs no longer fit? For each frame with GCP picks (Narrabeen frame 1, Duck TIF
frame 0) it projects the GCPs through the project's own camera model, at the truth's swing
turned by -4..+4 deg, the azimuth and tilt refitted (a coarse-to-fine grid), and prints the
RMS of the reprojection against the picks. A swing the shoreline cost prefers (Narrabeen: 3-4
deg off, ``benchmarks/real_swing_profile.py``) is a wrong one if the GCPs miss by tens of px
there. ``--figure`` draws Narrabeen frame 1 with the survey line at the truth (red) and at that
+3 deg swing (cyan), the azimuth and tilt refitted to the GCPs as above.
"""

from __future__ import annotations

import argparse
import csv
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import real_photos as rp  # noqa: E402  (the frames and the correction's parameters)

from shoreviz.cameras.pose import ATTITUDE, pixels  # noqa: E402
from shoreviz.drone.pipeline import prepare  # noqa: E402
from shoreviz.geo.frames import (  # noqa: E402
    LocalFrame,
    angles_from_camera_rotation,
    ats_from_camera,
    camera_from_ats,
    camera_from_enu,
)

SWINGS_DEG = (-4.0, -3.0, -2.0, -1.0, -0.5, 0.0, 0.5, 1.0, 2.0, 3.0, 4.0)


@dataclass(frozen=True)
class GcpCase:
    """One frame with GCP picks, set up as the tool sees it at the truth."""

    site: str
    frame: rp.Frame
    camera: object  # the frame's CameraModel
    chart_enu_m: np.ndarray  # the survey line's points, local ENU (m)
    gcps_enu_m: np.ndarray  # (N, 3) the picked GCPs, local ENU (m)
    picks_px: np.ndarray  # (N, 2) the authors' picks (OpenCV pixel origin)
    gcp_numbers: tuple[int, ...]
    truth_ats_deg: tuple[float, float, float]  # the truth as azimuth, tilt, swing


def gcp_case(site: str) -> GcpCase:
    """Narrabeen frame 1 or Duck TIF frame 0, its GCPs in the camera's local frame and their picks."""
    from pyproj import Transformer

    if site == "narrabeen":
        d = rp.REAL / "narrabeen"
        picks = {int(r["num"]): (float(r["u_px"]), float(r["v_px"]))
                 for r in csv.DictReader((d / "gcp_picks_frame0001.csv").open())}
        pts = {int(r["num"]): (float(r["easting_m"]), float(r["northing_m"]), float(r["height_ahd_m"]))
               for r in csv.DictReader((d / "gcps_mga56_ahd.csv").open())}
        name, crs = "narrabeenFrames0001.jpg", "EPSG:28356"
    else:
        d = rp.REAL / "duck"
        picks = {int(r["num"]): (float(r["u_px"]), float(r["v_px"]))
                 for r in csv.DictReader((d / "gcp_picks_tif_frame0.csv").open())}
        pts = {}
        for ln in (d / "gcps_ncsp_navd88.txt").read_text().split():
            n, x, y, z = (float(v) for v in ln.split(","))
            pts[int(n)] = (x, y, z)
        name, crs = "00001000.jpg", "EPSG:32119"
    nums = sorted(set(picks) & set(pts))
    xyz = np.array([pts[n] for n in nums])
    fr = next(f for f in rp.frames({site}, None) if f.photo.name == name)
    setup = prepare(fr.photo, fr.chart, rp.params_for(fr, {"edges": "grey"}), rp.overrides_for(fr, fr.truth_deg))
    lon, lat = Transformer.from_crs(crs, "EPSG:4326", always_xy=True).transform(xyz[:, 0], xyz[:, 1])
    # the camera's and the GCPs' heights are in one sea-level datum: the geoid's slope over a
    # few hundred metres is far below the figures here
    enu = LocalFrame(fr.lat_deg, fr.lon_deg, fr.alt_m).enu_from_geodetic(np.asarray(lat), np.asarray(lon), xyz[:, 2])
    return GcpCase(site, fr, setup.camera, setup.points.enu_m, enu, np.array([picks[n] for n in nums]), tuple(nums),
                   ats_from_camera(camera_from_enu(*fr.truth_deg)))


def rms_px(cam, enu: np.ndarray, picks: np.ndarray, az: np.ndarray, tilt: np.ndarray, swing: float) -> np.ndarray:
    ang = np.array([angles_from_camera_rotation(camera_from_ats(a, t, swing)) for a, t in zip(az, tilt)])
    u, v = pixels(cam, ATTITUDE, enu.astype(np.float32), ang)
    return np.sqrt(np.mean((u - picks[None, :, 0]) ** 2 + (v - picks[None, :, 1]) ** 2, axis=1))


def best_fit(cam, enu, picks, az0: float, t0: float, swing: float) -> tuple[float, float, float]:
    """The lowest RMS over azimuth and tilt at a fixed swing: (rms px, d azimuth, d tilt) deg."""
    ca = ct = 0.0
    step = 0.1
    for _ in range(5):
        g = np.arange(-15, 16) * step
        a, t = (x.ravel() for x in np.meshgrid(ca + g, ct + g, indexing="ij"))
        e = rms_px(cam, enu, picks, az0 + a, t0 + t, swing)
        k = int(np.nanargmin(e))
        ca, ct, best = float(a[k]), float(t[k]), float(e[k])
        step /= 5.0
    return best, ca, ct


def figure(path: Path, cam, chart_enu: np.ndarray, photo: Path, az0: float, t0: float, s0: float,
           fit_plus3: tuple[float, float]) -> None:
    """Frame 1 (half size) with the survey line at the truth and at the +3 deg swing, written atomically."""
    import os

    import cv2

    img = cv2.imread(str(photo))
    for (ds, da, dt), colour in (((0.0, 0.0, 0.0), (0, 0, 255)), ((3.0, *fit_plus3), (255, 255, 0))):
        ang = np.array([angles_from_camera_rotation(camera_from_ats(az0 + da, t0 + dt, s0 + ds))])
        u, v = pixels(cam, ATTITUDE, chart_enu.astype(np.float32), ang)
        ok = np.isfinite(u[0]) & np.isfinite(v[0])
        pl = np.stack([u[0][ok], v[0][ok]], axis=1).round().astype(np.int32)
        cv2.polylines(img, [pl], False, colour, 3, cv2.LINE_AA)
    small = cv2.resize(img, (img.shape[1] // 2, img.shape[0] // 2), interpolation=cv2.INTER_AREA)
    tmp = path.with_name(path.name + ".tmp.jpg")
    cv2.imwrite(str(tmp), small, [cv2.IMWRITE_JPEG_QUALITY, 80])
    os.replace(tmp, path)
    print(f"wrote {path}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--figure", type=Path, help="write Narrabeen frame 1 with the line at the truth and at +3 swing")
    a = ap.parse_args(argv)
    if not rp.REAL.is_dir():
        print(f"{rp.REAL}: the shared real frames are not here", file=sys.stderr)
        return 2

    for site in ("narrabeen", "duck"):
        c = gcp_case(site)
        az0, t0, s0 = c.truth_ats_deg
        at_truth = float(rms_px(c.camera, c.gcps_enu_m, c.picks_px, np.array([az0]), np.array([t0]), s0)[0])
        print(f"{site} {c.frame.photo.name}: GCPs {list(c.gcp_numbers)} ({len(c.gcp_numbers)}), position held at the "
              f"GCP solution's; RMS at the truth {at_truth:.2f} px")
        print("  swing from truth (deg)   best RMS (px)   azimuth, tilt refitted (deg)")
        fits = {}
        for ds in SWINGS_DEG:
            r, da, dt = best_fit(c.camera, c.gcps_enu_m, c.picks_px, az0, t0, s0 + ds)
            fits[ds] = (da, dt)
            print(f"  {ds:+6.1f}                 {r:8.2f}        {da:+.3f}, {dt:+.3f}")
        if a.figure is not None and site == "narrabeen":
            figure(a.figure, c.camera, c.chart_enu_m, c.frame.photo, az0, t0, s0, fits[3.0])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
